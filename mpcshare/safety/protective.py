"""A protective stop: no command is applied whose stop would touch what the laser has seen.

Beyond the paper. The paper's scheme corrects the human's direction, never the length of
his step (sec. 2.3: U_c takes the human's step length), so a stick held forward into an
obstacle, or a correction that comes too late, ends in contact: the fault study measured 25
collisions after a stick stuck forward and 20 with C without any fault (scenario 1 with
tremor). A safety laser scanner on an industrial vehicle (ISO 3691-4) answers this with a
protective field sized by the stopping distance; this module is that field, computed for
the command at hand instead of drawn in advance.

Each step, before a command is applied, the candidate motion is checked: the period the
position controller would drive (its substep poses) followed by a full stop within the
plant's limits from the state it would leave (:meth:`ExecutionLayer.braking_path`). The
command passes if, along that whole path, the footprint keeps a clearance of ``margin``
from every point in the field's memory, or, where the platform is already closer than
``margin``, gets no closer than it is now (so that it can always back away or turn off).
Otherwise the platform brakes instead (:meth:`ExecutionLayer.brake`), which the previous
step's check found safe unless something new came into view.

The memory holds what is out of the laser's view. The LMS200 sees 180 degrees ahead, so an
obstacle the platform drives up to and then stands or turns beside is out of view exactly
when a turn would swing the footprint into it. Every step, the returns within reach (the
farthest a point can be and still be touched within one period and a stop) are checked as
they are; those of the previous scan join the memory, and every remembered point the new
scan accounts for (inside its field of view, and measured again by a beam next to it or
free, every beam round it reaching beyond it: :func:`_seen`) is dropped; points are also
dropped once the platform is ``memory`` metres from them.
Returns within :data:`KEEP_WITHIN` of the footprint are remembered at once and never taken
as seen (the worst of the noisy samples stands). So the memory is the trail of returns that
left the view plus what is close, it grows only by merged samples while the platform stands
still, and it forgets nothing by age (a first version that forgot after
3 s let a platform stopped beside C forget it and turn into it). The world is taken to be
static between sightings. What the laser cannot see (a hole, an obstacle below the scan
plane, anything behind the platform that never came into view) the field cannot see
either: it prevents collisions with perceived obstacles, not falls.

Choices, stated in :class:`~mpcshare.safety.params.SafetyParams`: off by default (the
paper's scheme has none, and figs. 6-9 reproduce it), ``protective_margin`` 0.02 m (at the
level of the laser's noise, so that passing C at 1 cm in scenario 1 still counts as close
rather than as contact), ``protective_memory`` 1.5 m. The path is sampled every ``T / 2``
(:data:`SAMPLE_SUBSTEPS` substeps); between samples the footprint leaves the union of the
sampled placements by under 2 mm at the platform's limits (0.06 rad of turn and 5 cm of
travel along the heading per sample), well inside the margin.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from mpcshare.footprint import box_clearances

if TYPE_CHECKING:
    from mpcshare.execution.params import PlatformParams
    from mpcshare.world.scan import LaserScan


def _seen(scan: LaserScan, pts: np.ndarray, free_only: np.ndarray | None = None) -> np.ndarray:
    """Which remembered points (world frame, [m]) the scan accounts for.

    A point is accounted for when it is in the scan's field of view and either the scan
    measures it again (a beam next to its bearing, the nearest one or either neighbour,
    returns within :data:`REMEASURED` of its distance: the scan's own return stands for it)
    or the space is free (all three beams reach :data:`SEEN_TOLERANCE` beyond it, or read
    no return). Anything else keeps it: hidden behind a nearer return, beside the last beam,
    or only grazed, as the corner of a door post is once the platform is beside it (a
    version that took "the nearest beam reads farther" for free space lost that corner,
    and hit it).

    Readings are taken as REP 117 means them: a return is a finite range within
    [range_min, range_max]; ``+inf`` is no return within ``range_max`` (free); NaN, ``-inf``
    and any other value (a driver's no-return code such as 81.83 m or 0) are no measurement,
    so they neither re-measure nor free a point. A point whose bearing falls in a sector
    without beams (an explicit beam list with a gap) is out of view.

    ``free_only``: (n,) points that only free space accounts for (re-measured, they stay).
    """
    sx, sy, sth = (float(v) for v in scan.pose)
    dx, dy = pts[:, 0] - sx, pts[:, 1] - sy
    out = np.zeros(pts.shape[0], dtype=bool)
    ranges = np.asarray(scan.ranges, dtype=float)
    n = ranges.size
    inc = float(scan.angle_increment)
    if -math.pi / 2 <= scan.angle_min and scan.angle_min + (n - 0.5) * inc <= math.pi / 2:
        # A field of view within +/-90 degrees (the LMS200's): what lies behind the scanner
        # is out of it, and the memory is mostly that; only the rest needs a bearing.
        ahead = np.nonzero(dx * math.cos(sth) + dy * math.sin(sth) > 0.0)[0]
    else:
        ahead = np.arange(pts.shape[0])
    if ahead.size == 0:
        return out
    dx, dy = dx[ahead], dy[ahead]
    bearing = np.remainder(np.arctan2(dy, dx) - sth - scan.angle_min, math.tau)
    if scan._angles is None or _evenly_spaced(scan):
        idx = np.rint(bearing / inc).astype(np.int64)
        inside = idx < n
    else:  # an uneven layout: the nearest beam, and in view only within its spacing
        rel = np.asarray(scan.angles, dtype=float) - float(scan.angles[0])
        j = np.clip(np.searchsorted(rel, bearing), 1, n - 1)
        idx = np.where(bearing - rel[j - 1] <= rel[j] - bearing, j - 1, j).astype(np.int64)
        gap = np.diff(rel)
        local = np.minimum(np.r_[gap[:1], gap], np.r_[gap, gap[-1:]])[idx]
        inside = (np.abs(bearing - rel[idx]) <= 0.5 * local + 1e-12) & (bearing <= rel[-1]
                                                                        + 0.5 * local)
    d = np.hypot(dx, dy)
    r = ranges[np.clip(idx[:, None] + _AROUND, 0, n - 1)]  # (k, 3): the beam and neighbours
    dd = d[:, None]
    ret = (r >= scan.range_min) & (r <= scan.range_max)  # returns only (NaN compares False)
    near = (ret & (np.abs(r - dd) <= REMEASURED)).any(axis=1)
    free = (np.isposinf(r) | (ret & (r >= dd + SEEN_TOLERANCE))).all(axis=1)
    seen = near | free
    if free_only is not None:
        seen = np.where(free_only[ahead], free, seen)
    out[ahead] = inside & seen
    return out


def _evenly_spaced(scan: LaserScan) -> bool:
    """True when the scan's beams are ``angle_min + i angle_increment`` (to 1e-9 rad)."""
    a = np.asarray(scan.angles, dtype=float)
    even = scan.angle_min + scan.angle_increment * np.arange(a.size)
    return bool(a.size == 0 or np.max(np.abs(a - even)) <= 1e-9)


_AROUND = np.array([-1, 0, 1])


def supported(points: np.ndarray, previous: np.ndarray, radius: float) -> np.ndarray:
    """(n,) which points have another, or one of ``previous``, within ``radius`` [m].

    See :class:`ProtectiveField`'s ``support``.
    """
    n = points.shape[0]
    if n == 0:
        return np.zeros(0, dtype=bool)
    others = np.concatenate([points, previous]) if previous.shape[0] else points
    d2 = ((points[:, None, :] - others[None, :, :]) ** 2).sum(axis=2)
    near = d2 <= radius * radius
    near[np.arange(n), np.arange(n)] = False  # not itself
    return near.any(axis=1)


def footprint_clearance(
    poses: np.ndarray, points: np.ndarray, half_length: float, half_width: float
) -> np.ndarray:
    """Signed distance in [m] from each pose's rectangular footprint to the nearest point.

    Positive outside the footprint (the Euclidean distance to the rectangle), negative
    inside (minus the distance to its nearest side), 0 on its boundary.

    Parameters
    ----------
    poses : numpy.ndarray
        (P, 3) poses [m, m, rad]; the rectangle is ``2 half_length`` x ``2 half_width``,
        centred on (x, y) and aligned with the heading.
    points : numpy.ndarray
        (n, 2) points in [m], finite.
    half_length, half_width : float
        Half sizes of the footprint in [m].

    Returns
    -------
    numpy.ndarray
        (P,) the least signed distance over the points; ``+inf`` if there are none.
    """
    poses = np.asarray(poses, dtype=float).reshape(-1, 3)
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    if pts.shape[0] == 0:
        return np.full(poses.shape[0], math.inf)
    return point_clearances(poses, pts, half_length, half_width).min(axis=1)


def point_clearances(
    poses: np.ndarray, points: np.ndarray, half_length: float, half_width: float
) -> np.ndarray:
    """(P, n) signed distance in [m] of every point to every pose's footprint.

    As :func:`footprint_clearance`, before the minimum over the points: the footprint's
    exact distance of :func:`mpcshare.footprint.box_clearances`, which the predictive
    sequencer and mediator use too, on any array-like input.
    """
    poses = np.asarray(poses, dtype=float).reshape(-1, 3)
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    return box_clearances(poses, pts, half_length, half_width)


#: Substeps of the position controller's inner loop between two samples of a checked path.
SAMPLE_SUBSTEPS = 5
#: A remembered point is free space when the beams round its bearing reach this far [m]
#: beyond it (or read no return); it is measured again when one returns within
#: :data:`REMEASURED` [m] of it (twice the laser's noise).
SEEN_TOLERANCE, REMEASURED = 0.05, 0.01
#: Returns within this distance [m] of the footprint are remembered at once, every sample,
#: and never taken as seen again: the laser's noise (5 mm) would otherwise hand the check a
#: fresh, slightly farther sample each step, and the rule "no closer than now" for a
#: platform within the margin would let it creep into contact (hypothesis found this at a
#: door frame). Kept, the worst sample stands.
KEEP_WITHIN = 0.05
#: Remembered points are merged onto a grid of this cell [m] (keeping one real return per
#: cell, so a point may move by up to the cell's diagonal, 7 mm) when there are more than
#: :data:`MERGE_ABOVE` of them and twice as many as after the last merge.
MERGE_CELL, MERGE_ABOVE = 0.005, 128


class ProtectiveField:
    """The memory of perceived points and the check of a candidate motion.

    Parameters
    ----------
    half_length, half_width : float
        Half sizes of the platform's footprint in [m].
    margin : float
        Clearance in [m] a motion must keep from every remembered point (see the module
        docstring for a platform already closer).
    memory : float
        Remembered points farther than this from the platform's reference point are
        forgotten, in [m] (at least ``reach``).
    reach : float
        Points farther than this from the platform's reference point, in [m], are neither
        checked nor remembered (they cannot be touched within one period and a stop); see
        :meth:`for_platform`.
    support : float
        0 (default): every return within reach is remembered. Above 0 [m]: a return is
        remembered only when another return of this scan, or one of the previous scan,
        lies within ``support`` of it; an unsupported one is checked in its own step only.
        A real surface near the platform is hit by several beams, and where it is hit by
        one (a thin pole) it is hit there again in the next scan; a real scanner's mixed
        pixel or heavy-tail outlier is a lone point that does not come back at the same
        place. Without it such a phantom within :data:`KEEP_WITHIN` of the footprint would
        be kept for as long as the platform stands, and every plan near it refused (the
        predictive scheme froze on fitted real lasers so, issue 22).
    clear_close : bool
        False (default): a return within :data:`KEEP_WITHIN` of the footprint is kept for
        as long as it stays within the memory (the worst sample stands). True: it is also
        forgotten when a later scan shows free space beyond it (the beam on its bearing
        and both neighbours reach :data:`SEEN_TOLERANCE` beyond it, or read no return); a
        return near it still does not replace it, so the noise cannot walk it away. A
        heavy-tailed laser's outlier is several cm short of the surface (the leg-tracker
        preset: 3.4 % of beams, 6.3 cm); kept, the worst of hundreds of them stood between
        the platform and a surface it stood beside, and the predictive scheme froze there
        (issue 22). The next scans read past it, so it goes; a surface does not read free.
    lone : {"check", "drop"}
        What becomes of a return the support rule finds alone (with ``support`` > 0):
        "check" (default) checks it in its own step; "drop" leaves it out of the step's
        check as well, as ROS laser_filters' speckle filter removes isolated returns
        before any layer sees them. A heavy-tailed laser puts one on most surfaces near
        the platform every scan (3.4 % of beams 6.3 cm short on the leg-tracker preset):
        checked, they refused one plan in two beside a box and the predictive scheme went
        to and fro there until it timed out (issue 22). An object a single beam hits is
        hit again in the next scan, and then supported by the first: it is checked one
        period later.
    """

    def __init__(self, half_length: float, half_width: float, margin: float, memory: float,
                 reach: float, support: float = 0.0, clear_close: bool = False,
                 lone: str = "check") -> None:
        for name, val in (("half_length", half_length), ("half_width", half_width),
                          ("reach", reach)):
            if not (math.isfinite(val) and val > 0):
                raise ValueError(f"{name}: must be a positive length in [m], got {val}")
        if not (math.isfinite(margin) and margin >= 0):
            raise ValueError(f"margin: must be >= 0 in [m], got {margin}")
        if not (math.isfinite(memory) and memory >= 0):
            raise ValueError(f"memory: must be >= 0 in [m], got {memory}")
        if not (math.isfinite(support) and support >= 0):
            raise ValueError(f"support: must be >= 0 in [m], got {support}")
        self.support = float(support)
        self.clear_close = bool(clear_close)
        if lone not in ("check", "drop"):
            raise ValueError(f"lone: must be 'check' or 'drop', got {lone!r}")
        self.lone = lone
        self.half_length = float(half_length)
        self.half_width = float(half_width)
        self.margin = float(margin)
        self.memory = max(float(memory), float(reach))
        self.reach = float(reach)
        self.reset()

    @classmethod
    def for_platform(cls, platform: PlatformParams, T: float, margin: float,
                     memory: float, support: float = 0.0,
                     clear_close: bool = False, lone: str = "check") -> ProtectiveField:
        """The field of a platform driven with period ``T`` [s].

        Its reach is the farthest a point can be from the reference point and still be
        touched within one period and a stop: the travel at top speed over T, the stop
        from top speed v_max^2 / (2 a_max), the footprint's circumradius and the margin
        (plus 1 mm).
        """
        hl, hw = 0.5 * platform.length, 0.5 * platform.width
        reach = (platform.v_max * T + platform.v_max ** 2 / (2.0 * platform.a_max)
                 + math.hypot(hl, hw) + margin + 1e-3)
        return cls(hl, hw, margin, memory, reach, support, clear_close, lone)

    def reset(self) -> None:
        """Forget every point."""
        self._memory = np.zeros((0, 2))
        self._last = np.zeros((0, 2))
        self._prev = np.zeros((0, 2))  # the previous scan's returns within reach (support)
        self._points = self._memory
        self._merged = 0  # memory size after the last merge

    def observe(self, pose: np.ndarray, scan: LaserScan | None,
                points: np.ndarray | None = None) -> None:
        """Take one step's scan, seen from the platform's ``pose`` [m, m, rad].

        Parameters
        ----------
        pose : numpy.ndarray
            (3,) the platform's pose X(k).
        scan : LaserScan or None
            The scan (world-frame ``pose`` of the scanner, beams); None for a scan the
            supervisor rejected: nothing is added, and nothing is taken as seen.
        points : numpy.ndarray, optional
            (n, 2) its returns in world coordinates [m], if already computed
            (``scan.hit_points()`` by default). Without a scan, points are remembered as if
            out of view (for tests).
        """
        x, y = float(pose[0]), float(pose[1])
        cand = np.concatenate([self._memory, self._last]) if self._last.shape[0] \
            else self._memory
        if points is None and scan is not None:
            # Only beams that can end within reach of the platform: reach plus the
            # scanner's distance from the platform's reference point.
            sx, sy = float(scan.pose[0]), float(scan.pose[1])
            points = scan.hit_points(max_range=self.reach + math.hypot(sx - x, sy - y))
        elif points is None:
            points = np.zeros((0, 2))
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        cur = pts[np.hypot(pts[:, 0] - x, pts[:, 1] - y) <= self.reach]  # False for NaN
        lone = np.zeros((0, 2))
        if self.support > 0.0:
            ok = supported(cur, self._prev, self.support)
            self._prev = cur
            cur, lone = cur[ok], cur[~ok]
        # One footprint distance for the current returns and the candidates together.
        nc = cur.shape[0]
        both = np.concatenate([cur, cand]) if cand.shape[0] else cur
        close_fp = (point_clearances(np.asarray(pose, dtype=float)[None, :3], both,
                                     self.half_length, self.half_width)[0] < KEEP_WITHIN
                    if both.shape[0] else np.zeros(0, dtype=bool))
        close, rest = cur[close_fp[:nc]], cur[~close_fp[:nc]]
        if scan is not None and cand.shape[0] and np.asarray(scan.ranges).size:
            if self.clear_close:  # a close one only by free space beyond it
                cand = cand[~_seen(scan, cand, free_only=close_fp[nc:])]
            else:
                cand = cand[~_seen(scan, cand) | close_fp[nc:]]
        if close.shape[0]:
            cand = np.concatenate([cand, close])
        if cand.shape[0]:
            cand = cand[np.hypot(cand[:, 0] - x, cand[:, 1] - y) <= self.memory]
        if cand.shape[0] > max(MERGE_ABOVE, 2 * self._merged):
            cells = np.floor(cand / MERGE_CELL).astype(np.int64)
            key = (cells[:, 0] << 32) + (cells[:, 1] & 0xFFFFFFFF)  # one int per cell
            _, first = np.unique(key, return_index=True)
            cand = cand[np.sort(first)]
            self._merged = cand.shape[0]
        self._memory = cand
        self._last = rest  # the close ones are in the memory already
        self._points = np.concatenate([cand, rest]) if rest.shape[0] else cand
        if lone.shape[0] and self.lone == "check":  # checked in this step, not remembered
            self._points = np.concatenate([self._points, lone])

    @property
    def memory_points(self) -> np.ndarray:
        """(n, 2) the remembered points (out of the last scan's view) in [m]."""
        return self._memory

    @property
    def points(self) -> np.ndarray:
        """(n, 2) the points checked this step in [m]: the memory and the current scan's."""
        return self._points

    def allows(self, pose: np.ndarray, path: np.ndarray) -> bool:
        """Whether the candidate motion ``path`` from ``pose`` keeps its clearance.

        Parameters
        ----------
        pose : numpy.ndarray
            (3,) the current pose X(k) [m, m, rad].
        path : numpy.ndarray
            (P, 3) poses of the candidate motion: the period it would drive, then its stop.

        Returns
        -------
        bool
            True if the least clearance along ``path`` is at least ``margin``, or at least
            the current clearance when that is already below ``margin`` (less 1e-9 m).
        """
        pts = self._points
        if pts.shape[0] == 0:
            return True
        x, y, th = float(pose[0]), float(pose[1]), float(pose[2])
        path = np.asarray(path, dtype=float).reshape(-1, 3)
        # No point of the footprint moves farther than `move` along the path (the centre's
        # displacement plus the circumradius times the turn), and a signed distance to a
        # rigid body changes no faster than its points move: a point farther than
        # circumradius + move + margin cannot come within the margin.
        circum = math.hypot(self.half_length, self.half_width)
        move = float(np.max(np.hypot(path[:, 0] - x, path[:, 1] - y) + circum * np.abs(
            np.remainder(path[:, 2] - th + math.pi, math.tau) - math.pi))) if path.size else 0.0
        d = np.hypot(pts[:, 0] - x, pts[:, 1] - y)
        near = d <= min(self.reach, circum + move + self.margin)
        if not near.any():
            return True
        pts = pts[near]
        if path.size == 0:
            return True
        # One call for the pose now and the path (the numpy overhead is per call).
        d = footprint_clearance(np.vstack([[x, y, th], path]), pts, self.half_length,
                                self.half_width)
        now = float(d[0])
        return float(d[1:].min()) >= min(self.margin, now) - 1e-9
