"""ROS 2 messages as Cyclone DDS IDL structs: the types a ROS 2 node puts on the wire.

rosidl generates, for ``pkg/msg/Name``, the DDS type ``pkg::msg::dds_::Name_``; rmw_cyclonedds
writes it as classic CDR (XCDR1, encapsulation ``CDR_LE``), every struct final, fields in the
``.msg`` file's order. The structs below are those, field for field, from the ``.msg``
definitions of ROS 2 (Humble to Rolling: these messages have not changed since), with the
IDL's defaults (``Quaternion.w`` = 1). A test checks each against ``rosbags``' ROS 2
serializer, an independent implementation, byte for byte.

:data:`TYPES` holds them under the names :mod:`mpcshare.node.messages` builds messages with;
:func:`stamp` and :func:`seconds` convert ``builtin_interfaces/Time``.
"""

# No "from __future__ import annotations": cyclonedds resolves the field types from the
# annotations themselves.
import math
from dataclasses import dataclass, field
from types import SimpleNamespace

import cyclonedds.idl.types as t
from cyclonedds.idl import IdlStruct
from cyclonedds.idl.annotations import final

__all__ = ["ROS_NAMES", "TYPES", "Clock", "Header", "Joy", "LaserScan", "Odometry", "Pose",
           "PoseStamped", "String", "Time", "Twist", "dds_type_name", "seconds", "stamp"]


def dds_type_name(ros_name: str) -> str:
    """``pkg/msg/Name`` -> ``pkg::msg::dds_::Name_`` (rosidl's DDS name of a message)."""
    pkg, kind, name = ros_name.split("/")
    return f"{pkg}::{kind}::dds_::{name}_"


@final
@dataclass
class Time(IdlStruct, typename=dds_type_name("builtin_interfaces/msg/Time")):
    """``builtin_interfaces/msg/Time``: seconds and nanoseconds since the clock's epoch."""

    sec: t.int32 = 0
    nanosec: t.uint32 = 0


@final
@dataclass
class Header(IdlStruct, typename=dds_type_name("std_msgs/msg/Header")):
    """``std_msgs/msg/Header`` (ROS 2 has no ``seq``)."""

    stamp: Time = field(default_factory=Time)
    frame_id: str = ""


@final
@dataclass
class String(IdlStruct, typename=dds_type_name("std_msgs/msg/String")):
    """``std_msgs/msg/String``."""

    data: str = ""


@final
@dataclass
class Vector3(IdlStruct, typename=dds_type_name("geometry_msgs/msg/Vector3")):
    """``geometry_msgs/msg/Vector3``."""

    x: t.float64 = 0.0
    y: t.float64 = 0.0
    z: t.float64 = 0.0


@final
@dataclass
class Point(IdlStruct, typename=dds_type_name("geometry_msgs/msg/Point")):
    """``geometry_msgs/msg/Point``."""

    x: t.float64 = 0.0
    y: t.float64 = 0.0
    z: t.float64 = 0.0


@final
@dataclass
class Quaternion(IdlStruct, typename=dds_type_name("geometry_msgs/msg/Quaternion")):
    """``geometry_msgs/msg/Quaternion`` (the IDL's default is the identity, w = 1)."""

    x: t.float64 = 0.0
    y: t.float64 = 0.0
    z: t.float64 = 0.0
    w: t.float64 = 1.0


@final
@dataclass
class Twist(IdlStruct, typename=dds_type_name("geometry_msgs/msg/Twist")):
    """``geometry_msgs/msg/Twist``."""

    linear: Vector3 = field(default_factory=Vector3)
    angular: Vector3 = field(default_factory=Vector3)


@final
@dataclass
class Pose(IdlStruct, typename=dds_type_name("geometry_msgs/msg/Pose")):
    """``geometry_msgs/msg/Pose``."""

    position: Point = field(default_factory=Point)
    orientation: Quaternion = field(default_factory=Quaternion)


def _zeros36() -> list[float]:
    return [0.0] * 36


@final
@dataclass
class PoseWithCovariance(IdlStruct,
                         typename=dds_type_name("geometry_msgs/msg/PoseWithCovariance")):
    """``geometry_msgs/msg/PoseWithCovariance``."""

    pose: Pose = field(default_factory=Pose)
    covariance: t.array[t.float64, 36] = field(default_factory=_zeros36)


@final
@dataclass
class TwistWithCovariance(IdlStruct,
                          typename=dds_type_name("geometry_msgs/msg/TwistWithCovariance")):
    """``geometry_msgs/msg/TwistWithCovariance``."""

    twist: Twist = field(default_factory=Twist)
    covariance: t.array[t.float64, 36] = field(default_factory=_zeros36)


@final
@dataclass
class PoseStamped(IdlStruct, typename=dds_type_name("geometry_msgs/msg/PoseStamped")):
    """``geometry_msgs/msg/PoseStamped``."""

    header: Header = field(default_factory=Header)
    pose: Pose = field(default_factory=Pose)


@final
@dataclass
class Odometry(IdlStruct, typename=dds_type_name("nav_msgs/msg/Odometry")):
    """``nav_msgs/msg/Odometry``."""

    header: Header = field(default_factory=Header)
    child_frame_id: str = ""
    pose: PoseWithCovariance = field(default_factory=PoseWithCovariance)
    twist: TwistWithCovariance = field(default_factory=TwistWithCovariance)


@final
@dataclass
class LaserScan(IdlStruct, typename=dds_type_name("sensor_msgs/msg/LaserScan")):
    """``sensor_msgs/msg/LaserScan`` (angles [rad], times [s], ranges [m], float32)."""

    header: Header = field(default_factory=Header)
    angle_min: t.float32 = 0.0
    angle_max: t.float32 = 0.0
    angle_increment: t.float32 = 0.0
    time_increment: t.float32 = 0.0
    scan_time: t.float32 = 0.0
    range_min: t.float32 = 0.0
    range_max: t.float32 = 0.0
    ranges: t.sequence[t.float32] = field(default_factory=list)
    intensities: t.sequence[t.float32] = field(default_factory=list)


@final
@dataclass
class Joy(IdlStruct, typename=dds_type_name("sensor_msgs/msg/Joy")):
    """``sensor_msgs/msg/Joy``."""

    header: Header = field(default_factory=Header)
    axes: t.sequence[t.float32] = field(default_factory=list)
    buttons: t.sequence[t.int32] = field(default_factory=list)


@final
@dataclass
class Clock(IdlStruct, typename=dds_type_name("rosgraph_msgs/msg/Clock")):
    """``rosgraph_msgs/msg/Clock``."""

    clock: Time = field(default_factory=Time)


#: Each struct's ROS 2 name (``pkg/msg/Name``).
ROS_NAMES: dict[type, str] = {
    Time: "builtin_interfaces/msg/Time", Header: "std_msgs/msg/Header",
    String: "std_msgs/msg/String", Vector3: "geometry_msgs/msg/Vector3",
    Point: "geometry_msgs/msg/Point", Quaternion: "geometry_msgs/msg/Quaternion",
    Twist: "geometry_msgs/msg/Twist", Pose: "geometry_msgs/msg/Pose",
    PoseWithCovariance: "geometry_msgs/msg/PoseWithCovariance",
    TwistWithCovariance: "geometry_msgs/msg/TwistWithCovariance",
    PoseStamped: "geometry_msgs/msg/PoseStamped", Odometry: "nav_msgs/msg/Odometry",
    LaserScan: "sensor_msgs/msg/LaserScan", Joy: "sensor_msgs/msg/Joy",
    Clock: "rosgraph_msgs/msg/Clock",
}

#: The structs under the names of :class:`mpcshare.node.messages.MessageTypes`.
TYPES = SimpleNamespace(
    Header=Header, Odometry=Odometry, PoseWithCovariance=PoseWithCovariance,
    TwistWithCovariance=TwistWithCovariance, Pose=Pose, Point=Point, Quaternion=Quaternion,
    Twist=Twist, Vector3=Vector3, Joy=Joy, LaserScan=LaserScan, Clock=Clock,
    PoseStamped=PoseStamped, String=String, Time=Time)


def stamp(t_s: float) -> Time:
    """``builtin_interfaces/Time`` of ``t_s`` [s] (rounded to whole nanoseconds)."""
    ns = math.floor(float(t_s) * 1e9 + 0.5)
    return Time(sec=int(ns // 1_000_000_000), nanosec=int(ns % 1_000_000_000))


def seconds(time_msg: Time) -> float:
    """A ``builtin_interfaces/Time`` in [s]."""
    return float(time_msg.sec) + 1e-9 * float(time_msg.nanosec)
