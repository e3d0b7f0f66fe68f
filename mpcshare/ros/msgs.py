"""ROS 1's message classes (genpy's, from Debian's python3-*-msgs) in one namespace.

The names are those :mod:`mpcshare.node.messages` builds messages with, so that the
simulated robot and the latency probe are written once for ROS 1 and ROS 2.
"""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

__all__ = ["ros1_types"]


def ros1_types() -> Any:
    """The genpy message classes under the names :mod:`mpcshare.node.messages` uses."""
    import geometry_msgs.msg as geo
    import nav_msgs.msg as nav
    import rosgraph_msgs.msg as rosgraph
    import sensor_msgs.msg as sensor
    import std_msgs.msg as std

    return SimpleNamespace(
        Header=std.Header, Odometry=nav.Odometry, PoseWithCovariance=geo.PoseWithCovariance,
        TwistWithCovariance=geo.TwistWithCovariance, Pose=geo.Pose, Point=geo.Point,
        Quaternion=geo.Quaternion, Twist=geo.Twist, Vector3=geo.Vector3, Joy=sensor.Joy,
        LaserScan=sensor.LaserScan, Clock=rosgraph.Clock)
