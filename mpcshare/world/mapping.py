"""Occupancy grids built from recorded scans at their poses (``mpcshare map``).

The classic log-odds grid (Moravec & Elfes 1985; Thrun, Burgard & Fox, *Probabilistic
Robotics*, table 9.1 with an inverse sensor model of two values). Each scan updates each cell
at most once:

- the cell of a valid return gains ``l_occ`` = logit(p_hit);
- every other cell its beam crosses gains ``l_free`` = logit(p_miss) < 0;
- a no-return (``+inf``, REP 117: nothing within ``range_max``) clears its beam out to
  ``range_max`` (clipped to the map's extent), marking nothing occupied;
- NaN (invalid) and ``-inf`` (below ``range_min``) readings are skipped.

Summed without clamping, a cell's log-odds L is independent of the order of the scans.
A cell is occupied when L > logit(occupied_thresh), free when L < logit(free_thresh) and
unknown otherwise (never seen, or seen both ways evenly), written as ROS's ``map_saver``
writes a trinary map (0 occupied, 254 free, 205 unknown), so that
:func:`~mpcshare.world.maps.load_map` reads back exactly the cells built here.

The grid covers the scanner's poses and every valid return, plus ``margin``; its origin is
snapped to a multiple of the resolution, so maps of one place at one resolution share cells.
Beams are traversed by sampling every ``resolution / 2`` along them (a cell a beam only
grazes over less than that may be missed; the hit cell is exact).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Annotated

import numpy as np
from pydantic import ConfigDict, Field

from mpcshare.param_types import NonNeg, Pos
from mpcshare.world.maps import (
    MAX_MAP_CELLS,
    MAX_RESOLUTION,
    MIN_RESOLUTION,
    OccupancyGrid,
    cells_problem,
    extent_problem,
)
from mpcshare.world.params import MAX_COORDINATE
from mpcshare.world.scan import LaserScan

#: A grid larger than this is refused: the limit of :func:`~mpcshare.world.maps.load_map`,
#: so that every map built here can be read back.
MAX_CELLS = MAX_MAP_CELLS


def _logit(p: float) -> float:
    return math.log(p / (1.0 - p))


@dataclass(frozen=True)
class MapParams:
    """How a map is built from scans.

    Attributes
    ----------
    resolution : float
        Cell size in [m], within the limits :func:`~mpcshare.world.maps.load_map` reads
        (``MIN_RESOLUTION`` to ``MAX_RESOLUTION``).
    p_hit, p_miss : float
        Inverse sensor model: the occupancy probability a return gives its cell, and one a
        beam gives a cell it crosses (l_occ = logit(p_hit) > 0 > l_free = logit(p_miss)).
    occupied_thresh, free_thresh : float
        Probabilities above / below which a cell is occupied / free (map_server's
        defaults); written into the YAML.
    margin : float
        Extra border around the poses and returns in [m].
    max_clear : float or None
        Longest beam a no-return clears, in [m]; None: the scan's ``range_max``.
    """

    __pydantic_config__ = ConfigDict(extra="forbid")
    resolution: Annotated[float, Field(ge=MIN_RESOLUTION, le=MAX_RESOLUTION)] = 0.05
    p_hit: Annotated[float, Field(gt=0.5, lt=1)] = 0.7
    p_miss: Annotated[float, Field(gt=0, lt=0.5)] = 0.4
    occupied_thresh: Annotated[float, Field(gt=0.5, lt=1)] = 0.65
    free_thresh: Annotated[float, Field(gt=0, lt=0.5)] = 0.196
    margin: NonNeg = 1.0
    max_clear: Pos | None = None


@dataclass(frozen=True, eq=False)
class LogOddsMap:
    """A built map before thresholding.

    Attributes
    ----------
    log_odds : numpy.ndarray
        (rows, cols) summed log-odds, row 0 at the origin's row.
    hits, passes : numpy.ndarray
        (rows, cols) number of scans that put a return in / a beam through each cell.
    resolution : float
        [m] per cell.
    origin : (float, float, float)
        World pose of cell (0, 0)'s lower-left corner (yaw 0).
    params : MapParams
    """

    log_odds: np.ndarray
    hits: np.ndarray
    passes: np.ndarray
    resolution: float
    origin: tuple[float, float, float]
    params: MapParams

    def grid(self) -> OccupancyGrid:
        """The trinary map_server grid (0 occupied, 254 free, 205 unknown)."""
        p = self.params
        occ = self.log_odds > _logit(p.occupied_thresh)
        free = self.log_odds < _logit(p.free_thresh)
        seen = (self.hits + self.passes) > 0
        px = np.full(self.log_odds.shape, 205, dtype=np.uint8)
        px[free & seen] = 254
        px[occ] = 0
        return OccupancyGrid(px, self.resolution, self.origin,
                             occupied_thresh=p.occupied_thresh, free_thresh=p.free_thresh)


def _extent(scans: Sequence[LaserScan], margin: float) -> tuple[float, float, float, float]:
    xs, ys = [], []
    for s in scans:
        pts = s.hit_points()
        xs += [s.pose[0], *pts[:, 0].tolist()] if len(pts) else [s.pose[0]]
        ys += [s.pose[1], *pts[:, 1].tolist()] if len(pts) else [s.pose[1]]
    return min(xs) - margin, min(ys) - margin, max(xs) + margin, max(ys) + margin


def build_map(
    scans: Sequence[LaserScan],
    params: MapParams = MapParams(),
    progress: Callable[[int], None] | None = None,
    batch: int = 0,
) -> LogOddsMap:
    """Build a log-odds occupancy grid from scans at their (scanner) poses.

    Parameters
    ----------
    scans : sequence of LaserScan
        Each with its scanner's world pose; see the module docstring for the update.
    params : MapParams
        Resolution, sensor model, thresholds, margin.
    progress : callable, optional
        Called with the number of scans done after each batch.
    batch : int
        Scans per vectorised batch (0: as many as fit in masks of about 16 M cells).

    Returns
    -------
    LogOddsMap

    Raises
    ------
    ValueError
        No scans, poses or returns beyond ``MAX_COORDINATE``, or a grid of more than
        ``MAX_CELLS`` cells.
    """
    if not len(scans):
        raise ValueError("scans: need at least one scan")
    g = _grid(scans, params)
    hits = np.zeros(g.ncell, dtype=np.int64)
    passes = np.zeros(g.ncell, dtype=np.int64)
    if batch <= 0:  # a batch's masks take about 16 M cells
        batch = max(1, 16_000_000 // g.ncell)
    for b0 in range(0, len(scans), batch):
        chunk = scans[b0:b0 + batch]
        beams = _beams(chunk, b0, params)
        if beams is not None:
            hmask, fmask = _marked_cells(g, beams, len(chunk), b0)
            passes += fmask.reshape(len(chunk), g.ncell).sum(axis=0)
            hits += hmask.reshape(len(chunk), g.ncell).sum(axis=0)
        if progress is not None:
            progress(len(chunk))
    lo = hits * _logit(params.p_hit) + passes * _logit(params.p_miss)
    shape = (g.rows, g.cols)
    return LogOddsMap(lo.reshape(shape), hits.reshape(shape), passes.reshape(shape), g.res,
                      (g.ox, g.oy, 0.0), params)


@dataclass(frozen=True)
class _Grid:
    """The map's cells: origin (ox, oy) [m], resolution [m], rows x cols."""

    ox: float
    oy: float
    res: float
    rows: int
    cols: int

    @property
    def ncell(self) -> int:
        return self.rows * self.cols


def _grid(scans: Sequence[LaserScan], params: MapParams) -> _Grid:
    """The grid covering every scanner pose and return, with the margin, on whole cells."""
    res = float(params.resolution)
    x0, y0, x1, y1 = _extent(scans, params.margin)
    if not max(abs(x0), abs(y0), abs(x1), abs(y1)) <= MAX_COORDINATE:  # NaN too
        raise ValueError(f"scans: a pose or a return beyond {MAX_COORDINATE:g} m (x from {x0:g} "
                         f"to {x1:g}, y from {y0:g} to {y1:g}): not a floor a map can hold")
    ox, oy = math.floor(x0 / res) * res, math.floor(y0 / res) * res
    cols = int(math.floor((x1 - ox) / res)) + 1  # the cell holding x1 too
    rows = int(math.floor((y1 - oy) / res)) + 1
    why = cells_problem(cols, rows)
    if why is not None:
        raise ValueError(f"resolution: {why}; use a coarser resolution")
    why = extent_problem(res, cols, rows, (ox, oy))
    if why is not None:
        raise ValueError(f"resolution: {why}")
    return _Grid(ox, oy, res, rows, cols)


@dataclass(frozen=True)
class _Beams:
    """A batch's beams: scanner (x, y) [m], world angle [rad], length [m], hit, scan index."""

    x: np.ndarray
    y: np.ndarray
    angle: np.ndarray
    range: np.ndarray
    hit: np.ndarray
    scan: np.ndarray


def _beams(chunk: Sequence[LaserScan], b0: int, params: MapParams) -> _Beams | None:
    """The beams that update the map: returns (hits), and no-returns cleared to range_max.

    None when no scan of the batch has one.
    """
    sx, sy, ang, rng, hit, sid = [], [], [], [], [], []
    for j, s in enumerate(chunk):
        r = np.asarray(s.ranges, dtype=float)
        ok = s.valid()
        clear = np.isposinf(r)
        use = ok | clear
        if not np.count_nonzero(use):
            continue
        a = s.angles[use] + s.pose[2]
        rr = r[use].copy()
        rmax = s.range_max if params.max_clear is None else min(s.range_max,
                                                               params.max_clear)
        rr[~ok[use]] = rmax
        sx.append(np.full(len(a), s.pose[0]))
        sy.append(np.full(len(a), s.pose[1]))
        ang.append(a)
        rng.append(rr)
        hit.append(ok[use])
        sid.append(np.full(len(a), b0 + j, dtype=np.int64))
    if not ang:
        return None
    return _Beams(np.concatenate(sx), np.concatenate(sy), np.concatenate(ang),
                  np.concatenate(rng), np.concatenate(hit), np.concatenate(sid))


def _marked_cells(g: _Grid, beams: _Beams, n_scans: int, b0: int
                  ) -> tuple[np.ndarray, np.ndarray]:
    """(hit, passed) masks of (n_scans * ncell,) cells: each scan marks a cell at most once.

    Hit cells, then the cells the beams cross short of them (sampled every half cell);
    a hit wins its scan.
    """
    res, rows, cols, ncell = g.res, g.rows, g.cols, g.ncell
    bx, by = beams.x - g.ox, beams.y - g.oy
    a, r, is_hit = beams.angle, beams.range, beams.hit
    w, h = cols * res, rows * res
    step = res / 2.0
    dx, dy = np.cos(a), np.sin(a)
    # Clip each beam to the grid (slab method; the scanner is inside the grid).
    with np.errstate(divide="ignore", invalid="ignore"):
        tx = np.where(dx > 0, (w - bx) / dx, np.where(dx < 0, -bx / dx, np.inf))
        ty = np.where(dy > 0, (h - by) / dy, np.where(dy < 0, -by / dy, np.inf))
    r_free = np.minimum(r, np.minimum(tx, ty) - 1e-9)
    local = beams.scan - b0
    hx, hy = bx + r * dx, by + r * dy
    hc = np.floor(hx / res).astype(np.int64)
    hr = np.floor(hy / res).astype(np.int64)
    inside = is_hit & (hc >= 0) & (hc < cols) & (hr >= 0) & (hr < rows)
    hcell = np.where(inside, hr * cols + hc, -1)
    hmask = np.zeros(n_scans * ncell, dtype=bool)
    hmask[local[inside] * ncell + hcell[inside]] = True
    n = np.maximum(np.ceil(np.maximum(r_free, 0.0) / step).astype(np.int64), 0)
    total = int(n.sum())
    fmask = np.zeros(n_scans * ncell, dtype=bool)
    if total:
        beam = np.repeat(np.arange(len(n)), n)
        t = (np.arange(total) - np.repeat(np.cumsum(n) - n, n)) * step
        px, py = bx[beam] + t * dx[beam], by[beam] + t * dy[beam]
        c = np.minimum(np.floor(px / res).astype(np.int64), cols - 1)
        rw = np.minimum(np.floor(py / res).astype(np.int64), rows - 1)
        fmask[local[beam] * ncell + rw * cols + c] = True
    fmask &= ~hmask
    return hmask, fmask

