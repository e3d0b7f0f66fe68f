"""ROS 1 and ROS 2 bags in (``rosbags``, pure Python: no ROS install).

One reader for both: ``rosbags.highlevel.AnyReader`` opens a ROS 1 ``.bag`` file and a
ROS 2 folder alike and gives the same messages, so what differs between the two formats is
only where the bag is (:func:`bag_path`). Reading goes in four steps, one function each:
the topics of each role (:func:`pick_topics`), the messages gathered by role
(:func:`read_messages`), the poses at each scan's stamp (:func:`scan_poses`), and the
scans and commands built from them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from mpcshare.errors import InputError
from mpcshare.inputs import check_input
from mpcshare.world.recordings.recording import (
    DEFAULT_PERIOD,
    JOY_AXES,
    Recording,
    check_finite_pose,
    compose,
    error_text,
    interpolate_poses,
)
from mpcshare.world.scan import LaserScan

SCAN_TYPES = ("sensor_msgs/msg/LaserScan",)
ODOM_TYPES = ("nav_msgs/msg/Odometry",)
TF_TYPES = ("tf2_msgs/msg/TFMessage",)
CMD_TYPES = ("geometry_msgs/msg/Twist", "geometry_msgs/msg/TwistStamped", "sensor_msgs/msg/Joy")

Pose = tuple[float, float, float]


@dataclass
class Topics:
    """The bag's connections read, by role (scan, odometry, command, and the tf wanted)."""

    scan: list[Any]
    odom: list[Any]
    cmd: list[Any]
    wanted: list[Any]


@dataclass
class Messages:
    """The messages of a bag gathered by role, each with its stamp [s]."""

    scans: list[tuple[float, str, Any]] = field(default_factory=list)
    odom: list[tuple[float, float, float, float]] = field(default_factory=list)
    cmds: list[tuple[float, float, float]] = field(default_factory=list)
    tf_dyn: dict[tuple[str, str], list[tuple[float, float, float, float]]] = \
        field(default_factory=dict)
    tf_static: dict[tuple[str, str], Pose] = field(default_factory=dict)
    cmd_kind: str | None = None


def yaw_of(q: Any) -> float:
    """Yaw of a geometry_msgs/Quaternion in [rad]."""
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def stamp_of(header: Any) -> float:
    """A std_msgs/Header's stamp in [s] (0 when unset)."""
    return float(header.stamp.sec) + 1e-9 * float(header.stamp.nanosec)


def check_bag_files(where: str, p: Path) -> None:
    """A ROS 1 bag, or a ROS 2 bag's metadata.yaml and storage files, checked unread.

    :mod:`mpcshare.inputs`: regular files within their bounds (rosbags opens them itself).
    """
    if not p.is_dir():
        check_input(p, "bag", where)
        return
    check_input(p / "metadata.yaml", "bag-metadata", str(p / "metadata.yaml"))
    for f in sorted(p.iterdir()):
        if f.suffix in (".db3", ".mcap"):
            check_input(f, "bag", str(f))


def bag_path(path: Path) -> Path:
    """The bag to open: a ROS 2 bag's folder for its metadata.yaml or storage file."""
    if path.is_file() and (path.name == "metadata.yaml" or path.suffix in (".db3", ".mcap")):
        return path.parent
    return path


def topic_listing(conns: list[Any]) -> str:
    """The bag's topics and their types, for an error line: ``/odom (nav_msgs/...), ...``."""
    types = {c.topic: c.msgtype for c in conns}
    return ", ".join(f"{t} ({types[t]})" for t in sorted(types)) or "none"


def pick(where: str, conns: list[Any], name: str | None, types: Sequence[str], role: str,
         flag: str, required: bool) -> list[Any]:
    """The connections of one role: the named topic (checked), or the best of its types."""
    by_topic: dict[str, list[Any]] = {}
    for c in conns:
        by_topic.setdefault(c.topic, []).append(c)
    listing = topic_listing(conns)
    if name is not None:
        if name not in by_topic:
            raise InputError(where, flag, f"no topic {name!r} in the bag (topics: {listing})")
        got = by_topic[name]
        if got[0].msgtype not in types:
            raise InputError(where, flag, f"topic {name!r} is {got[0].msgtype}, not "
                             f"{' or '.join(types)}")
        return got
    cands = [(t, cs) for t, cs in by_topic.items() if cs[0].msgtype in types]
    if not cands:
        if required:
            raise InputError(where, flag, f"no {role} topic ({' or '.join(types)}) in the bag "
                             f"(topics: {listing})")
        return []
    # The type listed first wins (Twist before Joy), then the most messages, then the name.
    cands.sort(key=lambda tc: (types.index(tc[1][0].msgtype),
                               -sum(c.msgcount for c in tc[1]), tc[0]))
    return cands[0][1]


def pick_topics(where: str, conns: list[Any], scan: str | None, odom: str | None,
                cmd: str | None) -> Topics:
    """The scan, odometry and command topics (named, or found by type) and the tf to read."""
    scan_c = pick(where, conns, scan, SCAN_TYPES, "laser scan", "--scan", True)
    tf_topics = [c for c in conns if c.msgtype in TF_TYPES]
    if odom is not None and odom in ("/tf", "tf"):
        if not any(not c.topic.endswith("tf_static") for c in tf_topics):
            raise InputError(where, "--odom", f"no topic '/tf' in the bag (topics: "
                             f"{topic_listing(conns)})")
        odom_c: list[Any] = []
    else:
        odom_c = pick(where, conns, odom, ODOM_TYPES, "odometry", "--odom", False)
    cmd_c = pick(where, conns, cmd, CMD_TYPES, "command", "--cmd", False)
    # The static transforms (the scanner's mount) always; /tf only without odometry.
    wanted = scan_c + odom_c + cmd_c + [
        c for c in tf_topics if not odom_c or c.topic.endswith("tf_static")]
    return Topics(scan=scan_c, odom=odom_c, cmd=cmd_c, wanted=wanted)


def _add_command(where: str, got: Messages, con: Any, msg: Any, t_bag: float) -> None:
    """A Joy's (forward, turn) deflections or a Twist's (v, omega), at its stamp."""
    if con.msgtype.endswith("/Joy"):
        got.cmd_kind = "joy"
        ax = list(msg.axes)
        need = max(JOY_AXES) + 1
        if len(ax) < need:
            raise InputError(where, con.topic, f"Joy message {len(got.cmds)} has "
                             f"{len(ax)} axes, need {need}")
        t = stamp_of(msg.header) or t_bag
        got.cmds.append((t, float(ax[JOY_AXES[0]]), float(ax[JOY_AXES[1]])))
    else:
        got.cmd_kind = "twist"
        tw = msg.twist if con.msgtype.endswith("TwistStamped") else msg
        t = (stamp_of(msg.header) or t_bag) if con.msgtype.endswith("Stamped") else t_bag
        got.cmds.append((t, float(tw.linear.x), float(tw.angular.z)))


def _add_transforms(where: str, got: Messages, con: Any, msg: Any, t_bag: float) -> None:
    """A TFMessage's transforms, static (the latest kept) or dynamic (every sample)."""
    static = con.topic.endswith("tf_static")
    for tr in msg.transforms:
        tt = tr.transform
        rel = (float(tt.translation.x), float(tt.translation.y), yaw_of(tt.rotation))
        key = (tr.header.frame_id.lstrip("/"), tr.child_frame_id.lstrip("/"))
        check_finite_pose(where, f"{con.topic} {key[0]}->{key[1]}", rel)
        if static:
            got.tf_static[key] = rel
        else:
            got.tf_dyn.setdefault(key, []).append((stamp_of(tr.header) or t_bag, *rel))


def read_messages(where: str, reader: Any, topics: Topics) -> Messages:
    """Every message of the wanted topics, deserialised and gathered by role."""
    got = Messages()
    scan_ids = {id(c) for c in topics.scan}
    odom_ids = {id(c) for c in topics.odom}
    cmd_ids = {id(c) for c in topics.cmd}
    for con, t_ns, raw in reader.messages(connections=topics.wanted):
        msg = reader.deserialize(raw, con.msgtype)
        t_bag = 1e-9 * t_ns
        if id(con) in scan_ids:
            t = stamp_of(msg.header) or t_bag
            got.scans.append((t, msg.header.frame_id, msg))
        elif id(con) in odom_ids:
            t = stamp_of(msg.header) or t_bag
            pp = msg.pose.pose
            pose = (float(pp.position.x), float(pp.position.y), yaw_of(pp.orientation))
            check_finite_pose(where, f"{con.topic} message {len(got.odom)}", pose)
            got.odom.append((t, *pose))
        elif id(con) in cmd_ids:
            _add_command(where, got, con, msg, t_bag)
        else:  # tf
            _add_transforms(where, got, con, msg, t_bag)
    return got


def _read_bag_messages(where: str, p: Path, scan: str | None, odom: str | None,
                       cmd: str | None) -> tuple[Topics, Messages]:
    """Open the bag, pick its topics and read their messages (rosbags' errors as input's)."""
    from rosbags.highlevel import AnyReader

    try:
        reader = AnyReader([p])
        reader.open()
    except InputError:
        raise
    except Exception as e:  # rosbags raises its own errors, struct and OS errors alike
        raise InputError(where, "(bag)", f"cannot open the bag: {error_text(e)}") from None
    try:
        topics = pick_topics(where, list(reader.connections), scan, odom, cmd)
        return topics, read_messages(where, reader, topics)
    except InputError:
        raise
    except Exception as e:
        raise InputError(where, "(bag)", f"corrupt or truncated bag: {error_text(e)}") from None
    finally:
        try:
            reader.close()
        except Exception:  # pragma: no cover - closing a half-read bag
            pass


def static_chain(tf_static: dict[tuple[str, str], Pose], frame: str) -> Pose | None:
    """The pose of ``frame`` in the root of its static subtree (the base), or None."""
    parent = {c: (p, rel) for (p, c), rel in tf_static.items()}
    if frame not in parent:
        return None
    pose = (0.0, 0.0, 0.0)
    node, seen = frame, set()
    while node in parent and node not in seen:
        seen.add(node)
        p, rel = parent[node]
        pose = compose(rel, pose)
        node = p
    return pose


def tf_poses(where: str, tf_dyn: dict, tf_static: dict, frame: str, times: np.ndarray,
             t0: float) -> tuple[np.ndarray, Pose, str | None]:
    """The scanner frame's poses in the tf tree's root at each scan, and its static mount."""
    parent: dict[str, tuple[str, Any]] = {}
    for (p, c), rel in tf_static.items():
        parent[c] = (p, ("static", rel))
    for (p, c), samples in tf_dyn.items():
        arr = np.array(sorted(samples), dtype=float)
        parent[c] = (p, ("dynamic", arr))
    if frame not in parent:
        raise InputError(where, "/tf", f"no transform reaches the scan's frame {frame!r} "
                         f"(frames: {', '.join(sorted(parent)) or 'none'})")
    chain: list[Any] = []
    node, seen = frame, set()
    while node in parent and node not in seen:
        seen.add(node)
        p, link = parent[node]
        chain.append(link)
        node = p
    # The static links at the scanner's end are its mount on the base.
    n_mount = 0
    for link in chain:
        if link[0] != "static":
            break
        n_mount += 1
    mount = (0.0, 0.0, 0.0)
    for link in reversed(chain[:n_mount]):
        mount = compose(mount, link[1])
    poses = np.zeros((len(times), 3))
    for i, t in enumerate(times):
        pose = (0.0, 0.0, 0.0)
        for link in reversed(chain[n_mount:]):
            if link[0] == "static":
                rel = link[1]
            else:
                arr = link[1]
                rel = tuple(interpolate_poses(arr[:, 0] - t0, arr[:, 1:], np.array([t]))[0])
            pose = compose(pose, rel)
        poses[i] = pose
    return poses, mount, node


def scan_times(got: Messages, period: float) -> tuple[np.ndarray, float, bool]:
    """The scans' stamps [s], the first one, and whether they were made up (none stamped).

    Sorts ``got.scans`` by stamp. Without stamps (all equal) scan k is at ``k * period``.
    """
    got.scans.sort(key=lambda s: s[0])
    t0 = got.scans[0][0]
    times = np.array([s[0] for s in got.scans])
    synthetic = False
    if not np.all(np.diff(times) > 0) and np.all(times == times[0]):
        times = np.arange(len(times)) * float(period)
        t0, synthetic = 0.0, True
    return times, t0, synthetic


def scan_poses(where: str, topics: Topics, got: Messages, frame: str, times: np.ndarray,
               t0: float, synthetic: bool) -> tuple[np.ndarray, Pose, str]:
    """The base's pose at each scan, the scanner's mount on it, and where they came from.

    From the odometry (interpolated at the scans' stamps; paired by order when nothing is
    stamped) with the mount from the static transforms, else from the tf tree, else the
    origin.
    """
    if topics.odom:
        arr = np.array(sorted(got.odom), dtype=float).reshape(-1, 4)
        if not len(arr):
            raise InputError(where, topics.odom[0].topic, "the odometry topic has no messages")
        if synthetic and len(arr) == len(times):  # no stamps anywhere: pair by order
            poses = arr[:, 1:].copy()
        else:
            poses = interpolate_poses(arr[:, 0] - t0, arr[:, 1:], times - t0)
        # The scanner on the base: a static transform from the odometry's child frame.
        mount = static_chain(got.tf_static, frame) or (0.0, 0.0, 0.0)
        return poses, mount, "odometry"
    if got.tf_dyn or got.tf_static:
        poses, mount, _base_frame = tf_poses(where, got.tf_dyn, got.tf_static, frame,
                                             times - t0, t0)
        return poses, mount, "tf"
    return np.zeros((len(times), 3)), (0.0, 0.0, 0.0), "none"


def laser_scans(where: str, topic: str, got: Messages, poses: np.ndarray, mount: Pose,
                times: np.ndarray, t0: float) -> list[LaserScan]:
    """The scans as :class:`LaserScan`, each at the scanner's world pose (base * mount)."""
    scans: list[LaserScan] = []
    for i, (_, _, m) in enumerate(got.scans):
        r = np.asarray(m.ranges, dtype=float)
        sp = compose(poses[i], mount)
        scans.append(LaserScan(
            angle_min=float(m.angle_min), angle_max=float(m.angle_max),
            angle_increment=float(m.angle_increment), range_min=float(m.range_min),
            range_max=float(m.range_max), ranges=r, pose=sp,
            time=float(times[i] - t0),
        ))
        if not (math.isfinite(m.angle_increment) and m.angle_increment != 0.0
                and math.isfinite(m.angle_min)):
            raise InputError(where, topic, f"scan {i}: angle_increment "
                             f"{m.angle_increment} / angle_min {m.angle_min} unusable")
    return scans


def commands_at(cmds: list[tuple[float, float, float]], scans: list[LaserScan],
                t0: float) -> np.ndarray:
    """(n, 2) the last command at or before each scan (zero before the first)."""
    c = np.array(sorted(cmds), dtype=float)
    at = np.array([s.time for s in scans]) + t0
    idx = np.searchsorted(c[:, 0], at + 1e-6, side="right") - 1  # 1 us: stamp rounding
    return np.where(idx[:, None] >= 0, c[np.maximum(idx, 0), 1:], 0.0)


def read_bag(
    path: str | Path,
    scan: str | None = None,
    odom: str | None = None,
    cmd: str | None = None,
    period: float = DEFAULT_PERIOD,
) -> Recording:
    """Read a ROS 1 or ROS 2 bag (see :func:`~mpcshare.world.recordings.read_recording`)."""
    where = str(path)
    p = bag_path(Path(path))
    check_bag_files(where, p)
    fmt = "ros2" if p.is_dir() else "ros1"
    topics, got = _read_bag_messages(where, p, scan, odom, cmd)
    if not got.scans:
        raise InputError(where, topics.scan[0].topic, "the scan topic has no messages")
    times, t0, synthetic = scan_times(got, period)
    frame = got.scans[0][1].lstrip("/")
    poses, mount, pose_source = scan_poses(where, topics, got, frame, times, t0, synthetic)
    scans = laser_scans(where, topics.scan[0].topic, got, poses, mount, times, t0)
    commands = commands_at(got.cmds, scans, t0) if got.cmds else None
    names = {"scan": topics.scan[0].topic}
    if topics.odom:
        names["odom"] = topics.odom[0].topic
    elif pose_source == "tf":
        names["odom"] = "/tf"
    if topics.cmd:
        names["cmd"] = topics.cmd[0].topic
    return Recording(source=where, format=fmt, scans=scans, poses=poses, mount=mount,
                     commands=commands, command_kind=got.cmd_kind if got.cmds else None,
                     pose_source=pose_source, topics=names, synthetic_time=synthetic)
