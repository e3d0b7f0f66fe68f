"""The certainty grid of VFH, updated by histogramic in-motion mapping (HIMM).

Borenstein & Koren (1991), sec. II.A: a two-dimensional Cartesian grid of certainty values
c in [0, c_max]; each range reading increments the cell at its hit point by 3 and
decrements the cells along its ray by 1, so that evidence builds up where readings agree
and stale obstacles fade.

Our grid follows the robot: a fixed G x G window of world cells (cell (i, j) covers
[i h, (i+1) h) x [j h, (j+1) h), h the cell size) whose centre cell is re-centred on the
robot's cell by integer shifts; cells shifted out are forgotten, cells shifted in start at
0. World cells stay aligned with the world axes, so the grid is the same for any path to
the same place.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from mpcshare.world.scan import LaserScan

#: Directions of the precomputed ray table (0.25 deg apart; a multiple of 4, so that a
#: quarter turn maps the table onto itself).
RAY_DIRECTIONS = 1440


@functools.lru_cache(maxsize=8)
def ray_table(size: int, cell_size: float) -> tuple[np.ndarray, np.ndarray]:
    """The cells a ray crosses from the centre of its start cell, for every table direction.

    Parameters
    ----------
    size : int
        Grid side G in cells; rays reach G // 2 + 1 cells.
    cell_size : float
        Cell side in [m].

    Returns
    -------
    cells : (RAY_DIRECTIONS, L) int
        Flat offsets di * G + dj of the cells crossed, in order (padding 0).
    entry : (RAY_DIRECTIONS, L) float
        Distance in [m] from the start cell's centre at which the ray enters each cell
        (padding +inf), found by sampling every 1/16 cell.
    """
    fine = 1.0 / 16.0
    r = (np.arange(int((size // 2 + 1) / fine)) + 0.5) * fine
    phi = np.arange(RAY_DIRECTIONS) * (2.0 * math.pi / RAY_DIRECTIONS)
    di = np.floor(0.5 + np.multiply.outer(np.cos(phi), r)).astype(np.intp)
    dj = np.floor(0.5 + np.multiply.outer(np.sin(phi), r)).astype(np.intp)
    new = np.ones(di.shape, dtype=bool)
    new[:, 1:] = (di[:, 1:] != di[:, :-1]) | (dj[:, 1:] != dj[:, :-1])
    col = np.cumsum(new, axis=1) - 1  # each new cell's place in its row
    rows, samples = np.nonzero(new)
    cols = col[rows, samples]
    width = int(cols.max()) + 1
    cells = np.zeros((RAY_DIRECTIONS, width), dtype=np.intp)
    entry = np.full((RAY_DIRECTIONS, width), np.inf)
    cells[rows, cols] = di[rows, samples] * size + dj[rows, samples]
    entry[rows, cols] = (r[samples] - 0.5 * fine) * cell_size
    entry[:, 0] = 0.0
    return cells, entry


class CertaintyGrid:
    """A robot-following HIMM certainty grid.

    Parameters
    ----------
    cell_size : float
        Cell side h in [m].
    size : int
        Grid side G in cells (odd).
    c_max : int
        Largest certainty value (HIMM: 15).
    increment, decrement : int
        HIMM changes per reading: hit cell +increment, cells along the ray -decrement.

    Notes
    -----
    One scan is applied at once, vectorised: every beam adds ``increment`` to its hit
    cell (exactly, from the hit point), and rays subtract ``decrement`` once from each
    cell they cross; the net change is added and the result clamped to [0, c_max].

    The rays' cells come from a precomputed table (:func:`ray_table`): a ray starts at
    the centre of the scanner's cell, along the beam's world direction rounded to
    0.25 deg, and stops half a cell short of its hit. So a ray may run up to half a cell
    diagonal (0.07 m) beside the true one; it only clears free space, and the cells
    nearest its hit are left alone.

    Further departures from reading-by-reading HIMM, all for a dense laser (B&K had 24
    sonars): the clamp is applied per scan, not per reading; a cell that some beam of
    this scan hits is not decremented by the scan, so rays grazing past a wall do not
    erode it; and only every s-th beam casts a ray, s the largest stride that keeps
    adjacent rays within one cell of each other where they end (s = 5 for a 0.5 deg
    laser and a 41-cell grid), so every free cell in view is still crossed. Beams with
    no return (``+inf``, REP 117) clear their whole ray; NaN, ``-inf`` and any other
    reading outside [range_min, range_max] (a driver's no-return code is no measurement)
    are skipped: neither hit nor cleared. Rays are cut at the largest disc round the scanner's
    cell that stays inside the grid.
    """

    def __init__(
        self,
        cell_size: float,
        size: int,
        c_max: int = 15,
        increment: int = 3,
        decrement: int = 1,
    ) -> None:
        if size % 2 != 1:
            raise ValueError(f"size: must be odd, got {size}")
        self.cell_size = float(cell_size)
        self.size = int(size)
        self.c_max = int(c_max)
        self.increment = int(increment)
        self.decrement = int(decrement)
        self.values = np.zeros((size, size))
        self.origin = (0, 0)
        self._centred = False
        self._beam_key: tuple[int, float, float] | None = None
        self._beam_angles = np.zeros(0)
        self._stride = 1
        self._k0 = np.zeros(0, dtype=np.intp)

    def reset(self) -> None:
        """Forget everything."""
        self.values[:] = 0
        self._centred = False

    # -- geometry ---------------------------------------------------------------------

    def cell_of(self, x: float, y: float) -> tuple[int, int]:
        """World cell index (i, j) of a point (x, y) in [m]."""
        h = self.cell_size
        return math.floor(x / h), math.floor(y / h)

    def recentre(self, x: float, y: float) -> None:
        """Shift the grid by whole cells so that its centre cell holds (x, y) [m]."""
        ci, cj = self.cell_of(x, y)
        half = self.size // 2
        new = (ci - half, cj - half)
        if not self._centred:
            self.origin = new
            self._centred = True
            return
        di, dj = new[0] - self.origin[0], new[1] - self.origin[1]
        if di == 0 and dj == 0:
            return
        g = self.size
        old = self.values
        out = np.zeros_like(old)
        if abs(di) < g and abs(dj) < g:
            src_i = slice(max(di, 0), g + min(di, 0))
            dst_i = slice(max(-di, 0), g + min(-di, 0))
            src_j = slice(max(dj, 0), g + min(dj, 0))
            dst_j = slice(max(-dj, 0), g + min(-dj, 0))
            out[dst_i, dst_j] = old[src_i, src_j]
        self.values = out
        self.origin = new

    def cell_centres(self, ii: np.ndarray, jj: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World centres in [m] of grid cells given by array indices (ii, jj)."""
        h = self.cell_size
        return (self.origin[0] + ii + 0.5) * h, (self.origin[1] + jj + 0.5) * h

    def window(self, w: int) -> tuple[np.ndarray, int]:
        """The (w, w) active window centred on the grid's centre cell, and its offset."""
        off = (self.size - w) // 2
        return self.values[off : off + w, off : off + w], off

    def occupied_points(self, threshold: int) -> np.ndarray:
        """(k, 2) world centres in [m] of the cells with certainty >= threshold."""
        ii, jj = np.nonzero(self.values >= threshold)
        x, y = self.cell_centres(ii, jj)
        return np.column_stack((x, y))

    # -- HIMM -------------------------------------------------------------------------

    def _beams(self, scan: LaserScan) -> tuple[np.ndarray, int, np.ndarray]:
        key = (len(scan.ranges), float(scan.angle_min), float(scan.angle_increment))
        if key != self._beam_key:
            self._beam_angles = np.asarray(scan.angles, dtype=float)
            self._beam_key = key
            # Ray stride: adjacent rays at most one cell apart where rays end.
            reach = (self.size // 2) * self.cell_size
            inc = abs(float(scan.angle_increment))
            self._stride = max(1, int(self.cell_size / (reach * inc))) if inc > 0 else 1
            # Table direction of each ray-casting beam in the scanner frame.
            a = self._beam_angles[:: self._stride]
            self._k0 = np.rint(a * (RAY_DIRECTIONS / (2 * math.pi))).astype(np.intp)
        return self._beam_angles, self._stride, self._k0

    def update(self, scan: LaserScan) -> np.ndarray:
        """Apply one scan by HIMM (see the class notes).

        Returns
        -------
        (k, 2) float
            The scan's valid hit points in the world in [m] (as ``scan.hit_points()``).
        """
        if not self._centred:
            self.recentre(scan.pose[0], scan.pose[1])
        g = self.size
        h = self.cell_size
        inv_h = 1.0 / h
        pose = scan.pose  # plain indexing: a generator here costs more than the unpack
        sx, sy, st = float(pose[0]), float(pose[1]), float(pose[2])
        r = np.asarray(scan.ranges, dtype=float)
        ang, stride, k0 = self._beams(scan)
        cs = np.empty((2, ang.size))
        wa = ang + st
        np.cos(wa, out=cs[0])
        np.sin(wa, out=cs[1])
        i0, j0 = self.origin
        valid = (r >= scan.range_min) & (r <= scan.range_max)  # NaN compares False

        # Hits: +increment on each hit's cell. Cells outside the grid are dropped (a
        # negative index, seen as unsigned, is huge and fails the bound too).
        idx = valid.nonzero()[0]  # flatnonzero of a 1-D mask, minus its ravel wrapper
        pts = np.take(cs, idx, axis=1)
        pts *= np.take(r, idx)
        # Row-wise adds on views: the same sums as a broadcast (2, 1) array, without
        # building that array each scan.
        pts[0] += sx
        pts[1] += sy
        cell = np.floor(pts * inv_h).astype(np.int64)
        cell[0] -= i0
        cell[1] -= j0
        inside = cell.view(np.uint64) < g
        flat = cell[0] * g + cell[1]
        hits = np.bincount(flat[inside[0] & inside[1]], minlength=g * g)
        v = self.values.reshape(-1)
        v += hits * self.increment

        # Rays of every stride-th beam: -decrement on each cell crossed, from the table of
        # ray cells (see ray_table), cut at the largest disc round the scanner's cell that
        # stays inside the grid (so no bound checks).
        ci, cj = math.floor(sx * inv_h) - i0, math.floor(sy * inv_h) - j0
        cap = (min(ci, g - 1 - ci, cj, g - 1 - cj) + 0.5) * h
        if cap > 0.0 and self.decrement > 0:
            cells, entry = ray_table(g, h)
            shift = round(st * (RAY_DIRECTIONS / (2 * math.pi)))
            k = (k0 + shift) % RAY_DIRECTIONS
            rr = r[::stride]
            free_len = np.where(valid[::stride], rr - 0.5 * h, np.isposinf(rr) * cap)
            keep = entry[k] < np.minimum(free_len, cap)[:, None]
            crossed = np.bincount(cells[k][keep] + (ci * g + cj), minlength=g * g)
            crossed[hits > 0] = 0
            if self.decrement != 1:  # HIMM's default is 1: no product array to build
                crossed *= self.decrement
            v -= crossed
        np.minimum(np.maximum(v, 0.0, out=v), self.c_max, out=v)
        return pts.T
