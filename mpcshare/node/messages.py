"""ROS messages to and from the node's signals, for ROS 1 and ROS 2 alike.

ROS 1's and ROS 2's ``sensor_msgs/LaserScan``, ``sensor_msgs/Joy``, ``nav_msgs/Odometry``,
``geometry_msgs/Twist`` and ``geometry_msgs/PoseStamped`` have the same fields under the
same names; only their stamps differ (ROS 1 ``secs``/``nsecs`` with ``to_sec()``, ROS 2
``sec``/``nanosec``), and their classes come from different places (genpy's for rospy, the
IDL dataclasses of :mod:`mpcshare.ros2.msgs` for DDS). So the conversions here read and
build messages by field name, and a transport hands over the stamp in seconds and a
namespace of its message classes (:class:`MessageTypes`: any object with the attributes
``Header``, ``Odometry``, ``Joy``, ``LaserScan``, ``Twist``, ``Vector3``, ... as genpy's and
the dataclasses accept keyword arguments for their fields).
"""

from __future__ import annotations

import math
from typing import Any, Protocol

import numpy as np

from mpcshare.execution import UnicycleState
from mpcshare.human import HumanInput
from mpcshare.world.scan import LaserScan

__all__ = ["MessageTypes", "clock_msg", "joy_msg", "odom_msg", "scan_msg", "scan_of",
           "twist_msg"]


class MessageTypes(Protocol):
    """The message classes of one middleware (keyword constructors, ROS field names)."""

    Header: Any
    Odometry: Any
    PoseWithCovariance: Any
    TwistWithCovariance: Any
    Pose: Any
    Point: Any
    Quaternion: Any
    Twist: Any
    Vector3: Any
    Joy: Any
    LaserScan: Any
    Clock: Any


def scan_of(msg: Any, stamp: float) -> LaserScan:
    """A ``sensor_msgs/LaserScan`` as the node's scan in the laser's frame, at ``stamp`` [s]."""
    return LaserScan(msg.angle_min, msg.angle_max, msg.angle_increment, msg.range_min,
                     msg.range_max, np.asarray(msg.ranges, dtype=float), time=stamp)


# -- messages a simulated robot (or a probe) sends, and the node's twist --------------------
def twist_msg(m: MessageTypes, v: float, omega: float) -> Any:
    """``geometry_msgs/Twist`` of (v, omega) [m/s, rad/s]."""
    return m.Twist(linear=m.Vector3(x=float(v), y=0.0, z=0.0),
                   angular=m.Vector3(x=0.0, y=0.0, z=float(omega)))


def odom_msg(m: MessageTypes, stamp: Any, state: UnicycleState | tuple[float, ...]) -> Any:
    """``nav_msgs/Odometry`` (frame ``odom``, child ``base_link``) of a planar state.

    ``state`` has ``x, y, theta, v, omega`` (a :class:`UnicycleState`, or a tuple in that
    order); ``stamp`` is the middleware's time message.
    """
    x, y, th, v, w = ((state.x, state.y, state.theta, state.v, state.omega)
                      if isinstance(state, UnicycleState) else state)
    pose = m.Pose(position=m.Point(x=float(x), y=float(y), z=0.0),
                  orientation=m.Quaternion(x=0.0, y=0.0, z=math.sin(0.5 * th),
                                           w=math.cos(0.5 * th)))
    return m.Odometry(header=m.Header(stamp=stamp, frame_id="odom"),
                      child_frame_id="base_link",
                      pose=m.PoseWithCovariance(pose=pose),
                      twist=m.TwistWithCovariance(twist=twist_msg(m, v, w)))


def joy_msg(m: MessageTypes, stamp: Any, joy: HumanInput | tuple[float, float]) -> Any:
    """``sensor_msgs/Joy``: axes[0] turn, axes[1] forward (the gamepad convention)."""
    axes = ([float(joy.omega_axis), float(joy.v_axis)] if isinstance(joy, HumanInput)
            else [float(a) for a in joy])
    return m.Joy(header=m.Header(stamp=stamp, frame_id=""), axes=axes, buttons=[])


def scan_msg(m: MessageTypes, stamp: Any, scan: LaserScan, scan_time: float = 0.0,
             ranges: list[float] | None = None) -> Any:
    """``sensor_msgs/LaserScan`` of a simulated scan (frame ``laser``).

    ``ranges`` replaces the scan's (a malformed message, for tests).
    """
    return m.LaserScan(header=m.Header(stamp=stamp, frame_id="laser"),
                       angle_min=float(scan.angle_min), angle_max=float(scan.angle_max),
                       angle_increment=float(scan.angle_increment), time_increment=0.0,
                       scan_time=float(scan_time), range_min=float(scan.range_min),
                       range_max=float(scan.range_max),
                       ranges=scan.ranges.tolist() if ranges is None else list(ranges),
                       intensities=[])


def clock_msg(m: MessageTypes, stamp: Any) -> Any:
    """``rosgraph_msgs/Clock``."""
    return m.Clock(clock=stamp)
