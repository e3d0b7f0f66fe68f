"""Simulated runs written as recordings: ROS 1 / ROS 2 bags and CARMEN text.

For the tests and for other tools; what is written here, the readers read back.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from mpcshare.world.scan import LaserScan


def _typestore(version: int) -> Any:
    """The message types of ROS 1 noetic or ROS 2 humble (rosbags'), tf2_msgs included."""
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS1_NOETIC if version == 1 else Stores.ROS2_HUMBLE)
    if "tf2_msgs/msg/TFMessage" not in store.types:  # noetic's store leaves tf2_msgs out
        from rosbags.typesys import get_types_from_msg

        store.register(get_types_from_msg("geometry_msgs/TransformStamped[] transforms",
                                          "tf2_msgs/msg/TFMessage"))
    return store


@dataclass
class _Messages:
    """Builds the messages written, in one ROS version's types."""

    store: Any
    version: int

    def make(self, name: str, **kw: Any) -> Any:
        """A message of type ``name`` (``pkg/msg/Name``)."""
        return self.store.types[name](**kw)

    def header(self, t: float, frame: str, seq: int) -> Any:
        """A header stamped t [s] (ROS 1's with its sequence number)."""
        sec = int(math.floor(t))
        stamp = self.make("builtin_interfaces/msg/Time", sec=sec,
                          nanosec=int(round((t - sec) * 1e9)) % 1_000_000_000)
        if self.version == 1:
            return self.make("std_msgs/msg/Header", seq=seq, stamp=stamp, frame_id=frame)
        return self.make("std_msgs/msg/Header", stamp=stamp, frame_id=frame)

    def quat(self, yaw: float) -> Any:
        """The quaternion of a rotation by yaw [rad] about z."""
        return self.make("geometry_msgs/msg/Quaternion", x=0.0, y=0.0, z=math.sin(yaw / 2),
                         w=math.cos(yaw / 2))

    def vec(self, x: float = 0.0, y: float = 0.0, z: float = 0.0) -> Any:
        """A Vector3."""
        return self.make("geometry_msgs/msg/Vector3", x=x, y=y, z=z)

    def transform(self, t: float, parent: str, child: str, p: Sequence[float]) -> Any:
        """A TransformStamped parent -> child of the planar pose p (x, y, yaw)."""
        return self.make(
            "geometry_msgs/msg/TransformStamped",
            header=self.header(t, parent, 0), child_frame_id=child,
            transform=self.make("geometry_msgs/msg/Transform",
                                translation=self.vec(p[0], p[1]), rotation=self.quat(p[2])))

    def tf(self, transforms: list[Any]) -> Any:
        """A TFMessage."""
        return self.make("tf2_msgs/msg/TFMessage", transforms=transforms)

    def joy(self, t: float, i: int, forward: float, turn: float) -> Any:
        """A Joy message with the deflections on ``JOY_AXES`` (turn first, then forward)."""
        return self.make("sensor_msgs/msg/Joy", header=self.header(t, "", i),
                         axes=np.array([turn, forward], dtype=np.float32),
                         buttons=np.zeros(0, dtype=np.int32))

    def twist(self, v: float, omega: float) -> Any:
        """A Twist (v [m/s] along x, omega [rad/s] about z)."""
        return self.make("geometry_msgs/msg/Twist", linear=self.vec(v),
                         angular=self.vec(0.0, 0.0, omega))

    def odometry(self, t: float, i: int, p: Sequence[float]) -> Any:
        """An Odometry message: base_link at p in frame odom, at rest."""
        pose = self.make(
            "geometry_msgs/msg/PoseWithCovariance",
            pose=self.make("geometry_msgs/msg/Pose",
                           position=self.make("geometry_msgs/msg/Point", x=p[0], y=p[1],
                                              z=0.0),
                           orientation=self.quat(p[2])),
            covariance=np.zeros(36))
        tw = self.make("geometry_msgs/msg/TwistWithCovariance",
                       twist=self.make("geometry_msgs/msg/Twist", linear=self.vec(),
                                       angular=self.vec()),
                       covariance=np.zeros(36))
        return self.make("nav_msgs/msg/Odometry", header=self.header(t, "odom", i),
                         child_frame_id="base_link", pose=pose, twist=tw)

    def scan(self, t: float, i: int, s: LaserScan) -> Any:
        """A LaserScan in frame ``laser`` (ranges as float32)."""
        return self.make(
            "sensor_msgs/msg/LaserScan",
            header=self.header(t, "laser", i), angle_min=float(s.angle_min),
            angle_max=float(s.angle_max), angle_increment=float(s.angle_increment),
            time_increment=0.0, scan_time=0.0, range_min=float(s.range_min),
            range_max=float(s.range_max),
            ranges=np.asarray(s.ranges, dtype=np.float32),
            intensities=np.zeros(0, dtype=np.float32))


def write_bag(
    path: str | Path,
    scans: Sequence[LaserScan],
    poses: np.ndarray,
    commands: np.ndarray | None = None,
    version: int = 1,
    mount: tuple[float, float, float] | None = None,
    command_kind: str = "twist",
    scan_topic: str = "/scan",
    odom_topic: str | None = "/odom",
    cmd_topic: str = "/cmd_vel",
    t0: float = 1.0e9,
) -> Path:
    """Write scans, poses and commands as a ROS 1 (``.bag``) or ROS 2 (folder) bag.

    Parameters
    ----------
    path : str or Path
        The bag file (ROS 1) or folder (ROS 2); must not exist.
    scans : sequence of LaserScan
        Written as ``sensor_msgs/LaserScan`` in frame ``laser`` (ranges as float32).
    poses : (n, 3) array
        The base's pose at each scan, as ``nav_msgs/Odometry`` (frame ``odom``, child
        ``base_link``) on ``odom_topic`` (None: as ``/tf`` odom -> base_link instead).
    commands : (n, 2) array, optional
        Twist (v [m/s], omega [rad/s]) or Joy (forward, turn deflections) per scan.
    version : {1, 2}
        ROS 1 or ROS 2 (sqlite3).
    mount : (x, y, yaw), optional
        The scanner on the base, written as a static transform base_link -> laser.
    command_kind : {"twist", "joy"}
        How ``commands`` are written.
    t0 : float
        Time stamp of the first scan in [s] (scans keep their ``time`` offsets).

    Returns
    -------
    Path
        The bag written.
    """
    from rosbags.rosbag1 import Writer as Writer1
    from rosbags.rosbag2 import Writer as Writer2

    store = _typestore(version)
    mk = _Messages(store, version)
    ser = store.serialize_ros1 if version == 1 else store.serialize_cdr
    path = Path(path)
    writer = Writer1(path) if version == 1 else Writer2(path, version=8)
    with writer:
        conns: dict[str, tuple[Any, str]] = {}

        def connect(role: str, topic: str, msgtype: str) -> None:
            conns[role] = (writer.add_connection(topic, msgtype, typestore=store), msgtype)

        def write(role: str, ns: int, msg: Any) -> None:
            con, msgtype = conns[role]
            writer.write(con, ns, ser(msg, msgtype))

        connect("scan", scan_topic, "sensor_msgs/msg/LaserScan")
        if odom_topic:
            connect("odom", odom_topic, "nav_msgs/msg/Odometry")
        else:
            connect("tf", "/tf", "tf2_msgs/msg/TFMessage")
        if commands is not None:
            connect("cmd", cmd_topic, "sensor_msgs/msg/Joy" if command_kind == "joy"
                    else "geometry_msgs/msg/Twist")
        if mount is not None:
            connect("static", "/tf_static", "tf2_msgs/msg/TFMessage")
            write("static", int(t0 * 1e9), mk.tf([mk.transform(t0, "base_link", "laser",
                                                                mount)]))
        for i, s in enumerate(scans):
            t = t0 + float(s.time)
            ns = int(round(t * 1e9))
            p = [float(v) for v in poses[i]]
            if commands is not None:
                a, b = (float(v) for v in commands[i])
                write("cmd", ns, mk.joy(t, i, a, b) if command_kind == "joy" else mk.twist(a, b))
            if odom_topic:
                write("odom", ns, mk.odometry(t, i, p))
            else:
                write("tf", ns, mk.tf([mk.transform(t, "odom", "base_link", p)]))
            write("scan", ns, mk.scan(t, i, s))
    return path


def carmen_text(scans: Sequence[LaserScan], poses: np.ndarray, message: str = "FLASER",
                t0: float = 1.0e9, odom: bool = True) -> str:
    """Scans and poses as CARMEN log text (old-format laser lines, ODOM lines).

    No-returns (``+inf``) are written as ``range_max`` (CARMEN's convention); NaN stays
    ``nan``. For ``FLASER`` the scans must have 180, 181, 360 or 361 beams (the geometry of
    :func:`~mpcshare.world.recordings.carmen.carmen_beam_geometry`); ``ROBOTLASER1`` states
    its geometry and range.
    """
    out = ["# message formats defined: PARAM SYNC ODOM FLASER RLASER ROBOTLASER1"]
    for i, s in enumerate(scans):
        t = t0 + float(s.time)
        p = poses[i]
        r = np.where(np.isposinf(s.ranges), s.range_max, s.ranges)
        rs = " ".join("nan" if math.isnan(v) else f"{v:.6g}" for v in r)
        sp = s.pose
        if odom:
            out.append(f"ODOM {p[0]:.9g} {p[1]:.9g} {p[2]:.9g} 0 0 0 {t:.6f} test {t:.6f}")
        if message == "ROBOTLASER1":
            out.append(
                f"ROBOTLASER1 0 {s.angle_min:.9g} {s.angle_max - s.angle_min:.9g} "
                f"{s.angle_increment:.9g} {s.range_max:.9g} 0.01 0 {len(r)} {rs} 0 "
                f"{sp[0]:.9g} {sp[1]:.9g} {sp[2]:.9g} {p[0]:.9g} {p[1]:.9g} {p[2]:.9g} "
                f"0 0 0 0 0 {t:.6f} test {t:.6f}")
        else:
            out.append(f"{message} {len(r)} {rs} {sp[0]:.9g} {sp[1]:.9g} {sp[2]:.9g} "
                       f"{p[0]:.9g} {p[1]:.9g} {p[2]:.9g} {t:.6f} test {t:.6f}")
    return "\n".join(out) + "\n"
