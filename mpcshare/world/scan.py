"""The laser scan message, with the ROS ``sensor_msgs/LaserScan`` field names.

Ranges follow REP 117: ``+inf`` where a beam has no return within ``range_max``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

__all__ = ["LaserScan", "segment_scan"]

Segment = tuple[tuple[float, float], tuple[float, float]]


@dataclass(frozen=True)
class LaserScan:
    """One planar scan.

    Attributes
    ----------
    angle_min, angle_max : float
        First and last beam angle in the scanner frame in [rad].
    angle_increment : float
        Beam spacing in [rad].
    range_min, range_max : float
        Valid range in [m].
    ranges : numpy.ndarray
        (n,) ranges in [m]; ``+inf`` where there is no return (REP 117), NaN for an invalid
        reading.
    pose : (float, float, float)
        The scanner's pose (x, y, theta) in the world frame when the scan was taken, in
        [m, m, rad] (not a ROS field: the simulator knows it; a real robot gets it from tf).
    time : float
        Time stamp in [s].
    """

    angle_min: float
    angle_max: float
    angle_increment: float
    range_min: float
    range_max: float
    ranges: np.ndarray
    pose: tuple[float, float, float] = (0.0, 0.0, 0.0)
    time: float = 0.0
    _angles: np.ndarray | None = field(default=None, repr=False, compare=False)

    @property
    def angles(self) -> np.ndarray:
        """(n,) beam angles in the scanner frame in [rad]."""
        if self._angles is not None:
            return self._angles
        n = len(self.ranges)
        return self.angle_min + self.angle_increment * np.arange(n)

    def valid(self) -> np.ndarray:
        """(n,) mask of finite returns within [range_min, range_max]."""
        r = self.ranges
        return np.isfinite(r) & (r >= self.range_min) & (r <= self.range_max)

    def hit_points(self, max_range: float | None = None) -> np.ndarray:
        """(k, 2) world-frame points of the valid returns, in [m].

        ``max_range`` [m], if given, keeps only the returns no farther than that from the
        scanner (the trigonometry is then done for those beams only).
        """
        ok = self.valid()
        if max_range is not None:
            ok &= self.ranges <= max_range
        a = self.angles[ok] + self.pose[2]
        r = self.ranges[ok]
        return np.column_stack((self.pose[0] + r * np.cos(a), self.pose[1] + r * np.sin(a)))


def segment_scan(pose: Sequence[float], segments: Sequence[Segment],
                 angle_min: float = -math.pi / 2, angle_max: float = math.pi / 2,
                 inc: float = math.radians(0.5), range_max: float = 8.191) -> LaserScan:
    """A noiseless scan of line segments ``((x0, y0), (x1, y1))`` [m] from ``pose``.

    The scanner is at ``pose`` (x, y, theta) [m, m, rad]; each beam reads its exact
    distance to the nearest segment it crosses, ``+inf`` for none within ``range_max``;
    beams from ``angle_min`` by ``inc`` [rad] to ``angle_max``, ``range_min`` 0.05 m.
    For tests and benchmarks that want a scene without the world's simulated laser.
    """
    n = int(round((angle_max - angle_min) / inc)) + 1
    ang = angle_min + inc * np.arange(n) + pose[2]
    ux, uy = np.cos(ang), np.sin(ang)
    r = np.full(n, np.inf)
    for (x0, y0), (x1, y1) in segments:
        ex, ey = x1 - x0, y1 - y0
        wx, wy = x0 - pose[0], y0 - pose[1]
        den = ux * ey - uy * ex
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (wx * ey - wy * ex) / den
            s = (wx * uy - wy * ux) / den
        ok = (np.abs(den) > 1e-12) & (t > 0) & (s >= 0) & (s <= 1)
        r = np.where(ok & (t < r), t, r)
    r = np.where(r <= range_max, r, np.inf)
    return LaserScan(angle_min, angle_min + inc * (n - 1), inc, 0.05, range_max, r,
                     pose=(float(pose[0]), float(pose[1]), float(pose[2])))
