"""Parameters of the node's inputs: how a joystick, an odometry and a laser are read.

Everything else (the platform, the layers, the supervisor, the period T) is the scenario's.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class NodeParams:
    """How the node maps its input messages onto the loop's signals.

    Attributes
    ----------
    joy_linear_axis : int
        Index into ``Joy.axes`` of the forward deflection (1: a gamepad's left stick, up).
    joy_angular_axis : int
        Index of the turn deflection (0: the left stick, left/right).
    joy_linear_scale : float
        Multiplies the forward axis (-1 flips its sign) [-].
    joy_angular_scale : float
        Multiplies the turn axis [-]. ROS's ``joy`` driver gives +1 for the stick to the
        left, which is a left (counter-clockwise) turn here: +1.
    joy_deadzone : float
        Deflections with ``|a| <= joy_deadzone`` read 0; beyond, the rest of the travel is
        rescaled to [0, 1] so that full deflection stays 1 [fraction of full deflection].
    laser_x, laser_y, laser_yaw : float or None
        The laser's pose in the base frame [m, m, rad]. None: the scenario's
        ``laser.mount_x`` ahead of the reference point, 0 and 0 (the simulated LMS200's).
    odom_timeout : float
        Odometry older than this at a tick [s] stops the platform (a zero command).
    odom_history : int
        Odometry samples kept to place a scan at the pose of its own time stamp [-].
    clock_tolerance : float
        A held scan, stick sample or odometry stamped more than this after a tick's time
        [s] is a clock fault: dropped at that tick and counted (``scan_future``,
        ``joy_future``, ``odom_future``), so that one message from a clock that jumped ahead
        cannot lock out the valid ones after it. Nearer future stamps are the supervisor's
        (``scan_invalid``, ``joystick_invalid``: a brake, and the sample kept).
    max_beams : int
        A scan with more beams than this is rejected (``scan_beams``) [-]: planar lasers
        give a few thousand; millions would stall every tick.
    """

    joy_linear_axis: int = 1
    joy_angular_axis: int = 0
    joy_linear_scale: float = 1.0
    joy_angular_scale: float = 1.0
    joy_deadzone: float = 0.0
    laser_x: float | None = None
    laser_y: float | None = None
    laser_yaw: float | None = None
    odom_timeout: float = 0.5
    odom_history: int = 64
    clock_tolerance: float = 1.0
    max_beams: int = 65536

    def __post_init__(self) -> None:
        for name in ("joy_linear_axis", "joy_angular_axis"):
            if int(getattr(self, name)) < 0:
                raise ValueError(f"{name}: must be an axis index >= 0, got {getattr(self, name)}")
        if not (0.0 <= float(self.joy_deadzone) < 1.0):
            raise ValueError(f"joy_deadzone: must be in [0, 1), got {self.joy_deadzone}")
        if not float(self.odom_timeout) > 0.0:
            raise ValueError(f"odom_timeout: must be > 0 s, got {self.odom_timeout}")
        if not float(self.clock_tolerance) > 0.0:
            raise ValueError(f"clock_tolerance: must be > 0 s, got {self.clock_tolerance}")
        if int(self.max_beams) < 1:
            raise ValueError(f"max_beams: must be >= 1, got {self.max_beams}")
        if int(self.odom_history) < 2:
            raise ValueError(f"odom_history: must be >= 2, got {self.odom_history}")
