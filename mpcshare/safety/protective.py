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

The memory holds, in world coordinates, the valid returns that came within reach of the
platform (the farthest a point can be and still be touched within one period and a stop),
added whenever the platform has moved 2 cm or turned 3 degrees since the last scan it kept,
and dropped once the platform is ``memory`` metres from them: the LMS200 sees 180 degrees
ahead, so an obstacle the platform drives up to and then turns beside is out of view when
the turn would swing the footprint into it, and it must not be forgotten while the platform
stands still (a first version that forgot after 3 s did, and hit C). The world is taken to
be static. What the laser cannot see (a hole, an obstacle below the scan plane, anything
behind the platform that never came into view) the field cannot see either: it prevents
collisions with perceived obstacles, not falls.

Choices, stated in :class:`~mpcshare.safety.params.SafetyParams`: off by default (the
paper's scheme has none, and figs. 6-9 reproduce it), ``protective_margin`` 0.02 m (at the
level of the laser's noise, so that passing C at 1 cm in scenario 1 still counts as close
rather than as contact; the check samples the path every ``T / 5`` at most, about 1 cm at
the platform's top speed), ``protective_memory`` 1.5 m.
"""

from __future__ import annotations

import math

import numpy as np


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
    c = np.cos(poses[:, 2])[:, None]
    s = np.sin(poses[:, 2])[:, None]
    dx = pts[None, :, 0] - poses[:, 0:1]
    dy = pts[None, :, 1] - poses[:, 1:2]
    qx = np.abs(c * dx + s * dy) - half_length
    qy = np.abs(c * dy - s * dx) - half_width
    outside = np.hypot(np.maximum(qx, 0.0), np.maximum(qy, 0.0))
    inside = np.minimum(np.maximum(qx, qy), 0.0)
    return (outside + inside).min(axis=1)


#: The memory keeps a scan when the platform has moved this far [m] or turned this much [rad]
#: since the last scan it kept (a platform standing still does not pile up copies).
KEEP_MOVE, KEEP_TURN = 0.02, math.radians(3.0)
#: Remembered points are merged onto a grid of this cell [m] when there are more than
#: :data:`MERGE_ABOVE` of them (a wall passed slowly is seen many times over).
MERGE_CELL, MERGE_ABOVE = 0.005, 3000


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
        checked nor remembered (they cannot be touched within one period and a stop); set
        by the loop from the platform's limits.

    Attributes
    ----------
    stops : int
        Steps in which a command was refused since :meth:`reset`.
    """

    def __init__(self, half_length: float, half_width: float, margin: float, memory: float,
                 reach: float) -> None:
        for name, val in (("half_length", half_length), ("half_width", half_width),
                          ("reach", reach)):
            if not (math.isfinite(val) and val > 0):
                raise ValueError(f"{name}: must be a positive length in [m], got {val}")
        if not (math.isfinite(margin) and margin >= 0):
            raise ValueError(f"margin: must be >= 0 in [m], got {margin}")
        if not (math.isfinite(memory) and memory >= 0):
            raise ValueError(f"memory: must be >= 0 in [m], got {memory}")
        self.half_length = float(half_length)
        self.half_width = float(half_width)
        self.margin = float(margin)
        self.memory = max(float(memory), float(reach))
        self.reach = float(reach)
        self.reset()

    def reset(self) -> None:
        """Forget every point; zero the count of stops."""
        self._memory = np.zeros((0, 2))
        self._current = np.zeros((0, 2))
        self._points = self._memory
        self._kept_at: tuple[float, float, float] | None = None
        self.stops = 0

    def observe(self, pose: np.ndarray, points: np.ndarray | None) -> None:
        """Take one scan's returns (world frame, [m]) seen from ``pose`` [m, m, rad].

        ``None`` (a scan the supervisor rejected) adds nothing. Returns beyond ``reach`` are
        dropped; those within it are checked this step and remembered if the platform has
        moved since the last scan kept; remembered points beyond ``memory`` are forgotten.
        """
        x, y, th = float(pose[0]), float(pose[1]), float(pose[2])
        cur = np.zeros((0, 2))
        if points is not None:
            pts = np.asarray(points, dtype=float).reshape(-1, 2)
            near = np.hypot(pts[:, 0] - x, pts[:, 1] - y) <= self.reach  # False for NaN
            cur = pts[near]
        mem = self._memory
        if mem.shape[0]:
            mem = mem[np.hypot(mem[:, 0] - x, mem[:, 1] - y) <= self.memory]
        k = self._kept_at
        kept = False
        if cur.shape[0] and (k is None or math.hypot(x - k[0], y - k[1]) >= KEEP_MOVE
                             or abs(math.remainder(th - k[2], math.tau)) >= KEEP_TURN):
            mem = np.concatenate([mem, cur])
            self._kept_at = (x, y, th)
            kept = True
            if mem.shape[0] > MERGE_ABOVE:
                cells = np.round(mem / MERGE_CELL).astype(np.int64)
                _, first = np.unique(cells, axis=0, return_index=True)
                mem = mem[np.sort(first)]
        self._memory = mem
        self._current = cur
        self._points = np.concatenate([mem, cur]) if cur.shape[0] and not kept else mem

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
        near = np.hypot(pts[:, 0] - float(pose[0]), pts[:, 1] - float(pose[1])) <= self.reach
        if not near.any():
            return True
        pts = pts[near]
        now = float(footprint_clearance(np.asarray(pose, dtype=float)[None, :], pts,
                                        self.half_length, self.half_width)[0])
        along = float(footprint_clearance(path, pts, self.half_length, self.half_width).min())
        return along >= min(self.margin, now) - 1e-9
