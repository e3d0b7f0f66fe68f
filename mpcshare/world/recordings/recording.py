"""What every reader returns: a :class:`Recording`, and the pose arithmetic they share."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from mpcshare.errors import InputError
from mpcshare.world.scan import LaserScan

#: Joy axes read as the driver's command: (forward deflection, turn deflection), the common
#: layout of a gamepad's left stick (``axes[1]`` up = forward, ``axes[0]`` left = turn left).
JOY_AXES = (1, 0)
#: Period in [s] given to the scans of a recording without time stamps.
DEFAULT_PERIOD = 0.2


@dataclass(frozen=True, eq=False)
class Recording:
    """A real recording: scans, the platform's poses at them, the driver's command.

    Attributes
    ----------
    source : str
        The file (or ROS 2 folder) read.
    format : {"ros1", "ros2", "carmen"}
        What it was.
    scans : list of LaserScan
        The scans in time order; each ``pose`` is the scanner's world pose [m, m, rad] and
        ``time`` its stamp [s] (from the recording's start).
    poses : numpy.ndarray
        (n, 3) the platform's (base frame's) pose at each scan, in [m, m, rad].
    mount : (float, float, float)
        The scanner's pose in the base frame (x [m], y [m], yaw [rad]).
    commands : numpy.ndarray or None
        (n, 2) the driver's recorded command at each scan: (v [m/s], omega [rad/s]) for a
        Twist, (forward, turn) deflections in [-1, 1] for a Joy; None if none was recorded.
    command_kind : {"twist", "joy", None}
        Which of the two ``commands`` holds.
    pose_source : str
        Where the poses came from (``odometry``, ``tf``, ``carmen``, ``none``).
    topics : dict
        The topics (or CARMEN messages) read, by role: ``scan``, ``odom``, ``cmd``.
    synthetic_time : bool
        True when the recording had no time stamps and scan k was put at ``k * period``.
    """

    source: str
    format: str
    scans: list[LaserScan]
    poses: np.ndarray
    mount: tuple[float, float, float] = (0.0, 0.0, 0.0)
    commands: np.ndarray | None = None
    command_kind: str | None = None
    pose_source: str = "none"
    topics: dict[str, str] = field(default_factory=dict)
    synthetic_time: bool = False

    @property
    def times(self) -> np.ndarray:
        """(n,) scan time stamps in [s]."""
        return np.array([s.time for s in self.scans])

    @property
    def duration(self) -> float:
        """Time from the first scan to the last in [s]."""
        t = self.times
        return float(t[-1] - t[0]) if len(t) > 1 else 0.0

    def __len__(self) -> int:
        return len(self.scans)


def wrap(a: np.ndarray | float) -> Any:
    """Angles wrapped to [-pi, pi) [rad]."""
    return (np.asarray(a) + math.pi) % (2.0 * math.pi) - math.pi


def compose(a: Sequence[float], b: Sequence[float]) -> tuple[float, float, float]:
    """Pose b (in a's frame) in the frame a is expressed in: a * b (SE(2))."""
    c, s = math.cos(a[2]), math.sin(a[2])
    return (a[0] + c * b[0] - s * b[1], a[1] + s * b[0] + c * b[1], a[2] + b[2])


def invert(a: Sequence[float]) -> tuple[float, float, float]:
    """The inverse pose a^-1 (SE(2)): the frame a is expressed in, seen from a."""
    c, s = math.cos(a[2]), math.sin(a[2])
    return (-(c * a[0] + s * a[1]), s * a[0] - c * a[1], -a[2])


def interpolate_poses(t: np.ndarray, pose: np.ndarray, at: np.ndarray) -> np.ndarray:
    """(m, 3) poses at times ``at`` from (n, 3) ``pose`` at sorted times ``t``.

    Linear in x and y, the heading along the shorter arc; held at the first and last pose
    outside ``t``'s span.
    """
    if len(t) == 1:
        return np.repeat(pose[:1], len(at), axis=0)
    th = np.unwrap(pose[:, 2])
    out = np.column_stack([np.interp(at, t, pose[:, 0]), np.interp(at, t, pose[:, 1]),
                           np.interp(at, t, th)])
    out[:, 2] = wrap(out[:, 2])
    return out


def check_finite_pose(where: str, key: str, p: Sequence[float]) -> None:
    """Raise :class:`~mpcshare.errors.InputError` (``where``, ``key``) on a non-finite pose."""
    if not all(math.isfinite(v) for v in p):
        raise InputError(where, key, f"pose is not finite: {tuple(float(v) for v in p)}")


def error_text(e: BaseException) -> str:
    """An exception's message on one line, at most 200 characters (for an error line)."""
    text = " ".join(str(e).split()) or type(e).__name__
    return text[:200]
