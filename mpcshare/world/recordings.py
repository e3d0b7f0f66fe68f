"""Real recordings in: ROS 1 and ROS 2 bags (through ``rosbags``) and CARMEN logs.

:func:`read_recording` turns a recording into a :class:`Recording`: the laser scans as the
project's :class:`~mpcshare.world.scan.LaserScan` (each with the scanner's world pose at its
time stamp), the platform's poses at the same instants, and the driver's command where one
was recorded.

ROS bags (``rosbags``, pure Python: no ROS install). ROS 1 is one ``.bag`` file; ROS 2 a
folder with ``metadata.yaml`` (or its ``.db3`` / ``.mcap`` file). Topics are found by type
when not named:

- scans: ``sensor_msgs/LaserScan``; ranges follow REP 117 and are kept as they mean:
  ``+inf`` no return within ``range_max``, ``-inf`` too close (below ``range_min``), NaN an
  invalid reading.
- poses: ``nav_msgs/Odometry`` (the base frame's pose in the odometry frame), else ``tf``
  (``tf2_msgs/TFMessage`` on ``/tf`` and ``/tf_static``: the chain from the tree's root to
  the scan's frame). The scanner's mount on the base comes from the static transforms when
  the bag has them. Poses are interpolated at each scan's stamp (linearly; the heading
  along the shorter arc) and held at the ends. A bag with neither holds the scanner still at
  the origin.
- the driver's command: ``geometry_msgs/Twist`` or ``TwistStamped`` (v, omega), or
  ``sensor_msgs/Joy`` (axes ``JOY_AXES``: forward deflection, turn deflection); the last
  sample at or before each scan.

CARMEN logs (text, or gzip): ``FLASER`` / ``RLASER`` (old format: ``n r_1 .. r_n x y theta
odom_x odom_y odom_theta timestamp host logger_timestamp``; 180 deg in front, or behind for
``RLASER``, with CARMEN's beam-spacing rule of :func:`carmen_beam_geometry`),
``ROBOTLASER1`` (which states its own angles, resolution and maximum range), ``RAWLASER1-4``
(no pose: it comes from ``ODOM``) and ``ODOM`` (``x y theta tv rv accel timestamp host
logger_timestamp``). Other messages (``PARAM``, ``SYNC``, ``NEFF``, ``TRUEPOS``, ...) are
skipped, except ``PARAM robot_frontlaser_offset`` (the scanner's forward mount). ``NaN``
readings stay NaN; a reading at or above ``range_max`` (ROBOTLASER1's maximum range, or for
FLASER the log's largest reading when it recurs: the scanner's no-return code, e.g. a SICK
LMS's 81.83 m) is a no-return, ``+inf``; without such a code, ``range_max`` is the log's
largest reading. Zero or missing time stamps: the logger's stamp, else scan k at
``k * period``.

Bad input raises :class:`~mpcshare.errors.InputError` naming the file and what is there.
"""

from __future__ import annotations

import gzip
import math
import zlib
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from mpcshare.errors import InputError
from mpcshare.world.scan import LaserScan

#: Joy axes read as the driver's command: (forward deflection, turn deflection), the common
#: layout of a gamepad's left stick (``axes[1]`` up = forward, ``axes[0]`` left = turn left).
JOY_AXES = (1, 0)
#: Period in [s] given to the scans of a recording without time stamps.
DEFAULT_PERIOD = 0.2

SCAN_TYPES = ("sensor_msgs/msg/LaserScan",)
ODOM_TYPES = ("nav_msgs/msg/Odometry",)
TF_TYPES = ("tf2_msgs/msg/TFMessage",)
CMD_TYPES = ("geometry_msgs/msg/Twist", "geometry_msgs/msg/TwistStamped", "sensor_msgs/msg/Joy")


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


# -- helpers -------------------------------------------------------------------------------


def _wrap(a: np.ndarray | float) -> Any:
    return (np.asarray(a) + math.pi) % (2.0 * math.pi) - math.pi


def _compose(a: Sequence[float], b: Sequence[float]) -> tuple[float, float, float]:
    """Pose b (in a's frame) in the frame a is expressed in: a * b (SE(2))."""
    c, s = math.cos(a[2]), math.sin(a[2])
    return (a[0] + c * b[0] - s * b[1], a[1] + s * b[0] + c * b[1], a[2] + b[2])


def _invert(a: Sequence[float]) -> tuple[float, float, float]:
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
    out[:, 2] = _wrap(out[:, 2])
    return out


def _yaw(q: Any) -> float:
    """Yaw of a geometry_msgs/Quaternion in [rad]."""
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def _stamp(header: Any) -> float:
    return float(header.stamp.sec) + 1e-9 * float(header.stamp.nanosec)


def _finite_pose(where: str, key: str, p: Sequence[float]) -> None:
    if not all(math.isfinite(v) for v in p):
        raise InputError(where, key, f"pose is not finite: {tuple(float(v) for v in p)}")


# -- format detection ----------------------------------------------------------------------


def detect_format(path: str | Path) -> str:
    """``ros1``, ``ros2`` or ``carmen`` from a path's content (not its name).

    Raises
    ------
    InputError
        If the path is missing, unreadable, or none of the three.
    """
    p = Path(path)
    where = str(path)
    if p.is_dir():
        if (p / "metadata.yaml").is_file():
            return "ros2"
        raise InputError(where, "(file)", "a folder without metadata.yaml: not a ROS 2 bag")
    try:
        with open(p, "rb") as f:
            head = f.read(64)
    except FileNotFoundError:
        raise InputError(where, "(file)", "no such recording") from None
    except OSError as e:
        raise InputError(where, "(file)", f"cannot read: {e.strerror}") from None
    if not head:
        raise InputError(where, "(file)", "empty file")
    if head.startswith(b"#ROSBAG V2.0"):
        return "ros1"
    if head.startswith(b"#ROSBAG"):
        raise InputError(where, "(file)", f"ROS bag version {head[8:11].decode(errors='replace')}"
                         " is not supported (only 2.0)")
    if p.name == "metadata.yaml" or p.suffix in (".db3", ".mcap"):
        return "ros2"
    if head.startswith(b"\x1f\x8b") or p.suffix in (".log", ".clf", ".gz"):
        return "carmen"
    try:
        head.decode("ascii")
    except UnicodeDecodeError:
        raise InputError(where, "(file)", "neither a ROS bag nor a CARMEN log") from None
    return "carmen"


def read_recording(
    path: str | Path,
    scan: str | None = None,
    odom: str | None = None,
    cmd: str | None = None,
    period: float = DEFAULT_PERIOD,
) -> Recording:
    """Read a ROS 1 / ROS 2 bag or a CARMEN log (see the module docstring).

    Parameters
    ----------
    path : str or Path
        The ``.bag`` file, the ROS 2 bag folder (or its metadata.yaml / storage file), or
        the CARMEN log (text or gzip).
    scan, odom, cmd : str, optional
        Topic names (bags) of the scans, the poses (an Odometry topic, or ``/tf``) and the
        driver's command; found by type when None. For a CARMEN log, ``scan`` may name the
        message (``FLASER``, ``RLASER``, ``ROBOTLASER1``, ``RAWLASER1``...).
    period : float
        Scan period in [s] assumed when the recording has no time stamps.

    Raises
    ------
    InputError
        A missing, truncated or corrupt file; a topic missing or of the wrong type; a line
        with fewer ranges than it declares; a NaN pose; no scans.
    """
    fmt = detect_format(path)
    if fmt == "carmen":
        if odom is not None or cmd is not None:
            bad = "--odom" if odom is not None else "--cmd"
            raise InputError(str(path), bad, "a CARMEN log has no topics (its poses are in "
                             "the laser lines and ODOM)")
        return read_carmen(path, message=scan, period=period)
    return read_bag(path, scan=scan, odom=odom, cmd=cmd, period=period)


# -- ROS bags ------------------------------------------------------------------------------


def _bag_path(path: Path) -> Path:
    if path.is_file() and (path.name == "metadata.yaml" or path.suffix in (".db3", ".mcap")):
        return path.parent
    return path


def _pick(where: str, conns: list[Any], name: str | None, types: Sequence[str], role: str,
          flag: str, required: bool) -> list[Any]:
    """The connections of one role: the named topic (checked), or the best of its types."""
    by_topic: dict[str, list[Any]] = {}
    for c in conns:
        by_topic.setdefault(c.topic, []).append(c)
    listing = ", ".join(f"{t} ({cs[0].msgtype})" for t, cs in sorted(by_topic.items())) or "none"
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


def read_bag(
    path: str | Path,
    scan: str | None = None,
    odom: str | None = None,
    cmd: str | None = None,
    period: float = DEFAULT_PERIOD,
) -> Recording:
    """Read a ROS 1 or ROS 2 bag (see :func:`read_recording`)."""
    from rosbags.highlevel import AnyReader

    where = str(path)
    p = _bag_path(Path(path))
    fmt = "ros2" if p.is_dir() else "ros1"
    try:
        reader = AnyReader([p])
        reader.open()
    except InputError:
        raise
    except Exception as e:  # rosbags raises its own errors, struct and OS errors alike
        raise InputError(where, "(bag)", f"cannot open the bag: {_msg(e)}") from None
    try:
        conns = list(reader.connections)
        scan_c = _pick(where, conns, scan, SCAN_TYPES, "laser scan", "--scan", True)
        tf_topics = [c for c in conns if c.msgtype in TF_TYPES]
        if odom is not None and odom in ("/tf", "tf"):
            odom_c: list[Any] = []
        else:
            odom_c = _pick(where, conns, odom, ODOM_TYPES, "odometry", "--odom", False)
        cmd_c = _pick(where, conns, cmd, CMD_TYPES, "command", "--cmd", False)
        # The static transforms (the scanner's mount) always; /tf only without odometry.
        wanted = scan_c + odom_c + cmd_c + [
            c for c in tf_topics if not odom_c or c.topic.endswith("tf_static")]
        scans_raw: list[tuple[float, str, Any]] = []
        odo: list[tuple[float, float, float, float]] = []
        cmds: list[tuple[float, float, float]] = []
        tf_dyn: dict[tuple[str, str], list[tuple[float, float, float, float]]] = {}
        tf_static: dict[tuple[str, str], tuple[float, float, float]] = {}
        cmd_kind = None
        scan_ids = {id(c) for c in scan_c}
        odom_ids = {id(c) for c in odom_c}
        cmd_ids = {id(c) for c in cmd_c}
        k = 0
        for con, t_ns, raw in reader.messages(connections=wanted):
            msg = reader.deserialize(raw, con.msgtype)
            t_bag = 1e-9 * t_ns
            if id(con) in scan_ids:
                t = _stamp(msg.header) or t_bag
                scans_raw.append((t, msg.header.frame_id, msg))
                k += 1
            elif id(con) in odom_ids:
                t = _stamp(msg.header) or t_bag
                pp = msg.pose.pose
                pose = (float(pp.position.x), float(pp.position.y), _yaw(pp.orientation))
                _finite_pose(where, f"{con.topic} message {len(odo)}", pose)
                odo.append((t, *pose))
            elif id(con) in cmd_ids:
                if con.msgtype.endswith("/Joy"):
                    cmd_kind = "joy"
                    ax = list(msg.axes)
                    need = max(JOY_AXES) + 1
                    if len(ax) < need:
                        raise InputError(where, con.topic, f"Joy message {len(cmds)} has "
                                         f"{len(ax)} axes, need {need}")
                    t = _stamp(msg.header) or t_bag
                    cmds.append((t, float(ax[JOY_AXES[0]]), float(ax[JOY_AXES[1]])))
                else:
                    cmd_kind = "twist"
                    tw = msg.twist if con.msgtype.endswith("TwistStamped") else msg
                    t = (_stamp(msg.header) or t_bag) if con.msgtype.endswith("Stamped") \
                        else t_bag
                    cmds.append((t, float(tw.linear.x), float(tw.angular.z)))
            else:  # tf
                static = con.topic.endswith("tf_static")
                for tr in msg.transforms:
                    tt = tr.transform
                    rel = (float(tt.translation.x), float(tt.translation.y), _yaw(tt.rotation))
                    key = (tr.header.frame_id.lstrip("/"), tr.child_frame_id.lstrip("/"))
                    _finite_pose(where, f"{con.topic} {key[0]}->{key[1]}", rel)
                    if static:
                        tf_static[key] = rel
                    else:
                        tf_dyn.setdefault(key, []).append(
                            (_stamp(tr.header) or t_bag, *rel))
    except InputError:
        raise
    except Exception as e:
        raise InputError(where, "(bag)", f"corrupt or truncated bag: {_msg(e)}") from None
    finally:
        try:
            reader.close()
        except Exception:  # pragma: no cover - closing a half-read bag
            pass
    if not scans_raw:
        raise InputError(where, scan_c[0].topic, "the scan topic has no messages")
    scans_raw.sort(key=lambda s: s[0])
    t0 = scans_raw[0][0]
    times = np.array([s[0] for s in scans_raw])
    synthetic = False
    if not np.all(np.diff(times) > 0) and np.all(times == times[0]):
        times = np.arange(len(times)) * float(period)
        t0, synthetic = 0.0, True
    frame = scans_raw[0][1].lstrip("/")

    pose_source = "none"
    mount = (0.0, 0.0, 0.0)
    base_frame = None
    if odom_c:
        pose_source = "odometry"
        arr = np.array(sorted(odo), dtype=float).reshape(-1, 4)
        if not len(arr):
            raise InputError(where, odom_c[0].topic, "the odometry topic has no messages")
        if synthetic and len(arr) == len(times):  # no stamps anywhere: pair by order
            poses = arr[:, 1:].copy()
        else:
            poses = interpolate_poses(arr[:, 0] - t0, arr[:, 1:], times - t0)
        base_frame = None
        # The scanner on the base: a static transform from the odometry's child frame.
        mount = _static_chain(tf_static, frame) or (0.0, 0.0, 0.0)
    elif tf_dyn or tf_static:
        pose_source = "tf"
        poses, mount, base_frame = _tf_poses(where, tf_dyn, tf_static, frame,
                                             times - t0, t0)
    else:
        poses = np.zeros((len(times), 3))
    del base_frame
    scans: list[LaserScan] = []
    for i, (_, _, m) in enumerate(scans_raw):
        r = np.asarray(m.ranges, dtype=float)
        sp = _compose(poses[i], mount)
        scans.append(LaserScan(
            angle_min=float(m.angle_min), angle_max=float(m.angle_max),
            angle_increment=float(m.angle_increment), range_min=float(m.range_min),
            range_max=float(m.range_max), ranges=r, pose=sp,
            time=float(times[i] - t0),
        ))
        if not (math.isfinite(m.angle_increment) and m.angle_increment != 0.0
                and math.isfinite(m.angle_min)):
            raise InputError(where, scan_c[0].topic, f"scan {i}: angle_increment "
                             f"{m.angle_increment} / angle_min {m.angle_min} unusable")
    commands = None
    if cmds:
        c = np.array(sorted(cmds), dtype=float)
        at = np.array([s.time for s in scans]) + t0
        idx = np.searchsorted(c[:, 0], at + 1e-6, side="right") - 1  # 1 us: stamp rounding
        commands = np.where(idx[:, None] >= 0, c[np.maximum(idx, 0), 1:], 0.0)
    topics = {"scan": scan_c[0].topic}
    if odom_c:
        topics["odom"] = odom_c[0].topic
    elif pose_source == "tf":
        topics["odom"] = "/tf"
    if cmd_c:
        topics["cmd"] = cmd_c[0].topic
    return Recording(source=where, format=fmt, scans=scans, poses=poses, mount=mount,
                     commands=commands, command_kind=cmd_kind if cmds else None,
                     pose_source=pose_source, topics=topics, synthetic_time=synthetic)


def _msg(e: BaseException) -> str:
    text = " ".join(str(e).split()) or type(e).__name__
    return text[:200]


def _static_chain(tf_static: dict[tuple[str, str], tuple[float, float, float]],
                  frame: str) -> tuple[float, float, float] | None:
    """The pose of ``frame`` in the root of its static subtree (the base), or None."""
    parent = {c: (p, rel) for (p, c), rel in tf_static.items()}
    if frame not in parent:
        return None
    pose = (0.0, 0.0, 0.0)
    node, seen = frame, set()
    while node in parent and node not in seen:
        seen.add(node)
        p, rel = parent[node]
        pose = _compose(rel, pose)
        node = p
    return pose


def _tf_poses(where: str, tf_dyn: dict, tf_static: dict, frame: str, times: np.ndarray,
              t0: float) -> tuple[np.ndarray, tuple[float, float, float], str | None]:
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
        mount = _compose(mount, link[1])
    poses = np.zeros((len(times), 3))
    for i, t in enumerate(times):
        pose = (0.0, 0.0, 0.0)
        for link in reversed(chain[n_mount:]):
            if link[0] == "static":
                rel = link[1]
            else:
                arr = link[1]
                rel = tuple(interpolate_poses(arr[:, 0] - t0, arr[:, 1:], np.array([t]))[0])
            pose = _compose(pose, rel)
        poses[i] = pose
    return poses, mount, node


# -- CARMEN logs ---------------------------------------------------------------------------


def carmen_beam_geometry(n: int) -> tuple[float, float]:
    """(angle_min, angle_increment) in [rad] of an old-format CARMEN laser of n beams.

    CARMEN's rule (``carmen_laser_guess_fov`` / ``..._angle_increment``): 181 and 361
    beams span 180 deg at 1 and 0.5 deg; 180 and 360 beams keep those steps and drop the
    last beam (179 and 179.5 deg); 401 / 400 beams: 100 deg at 0.25 deg; otherwise 180 deg
    over n - 1 steps. The first beam is at minus half the field of view (the right).
    """
    deg = math.pi / 180.0
    table = {181: (180.0, 1.0), 180: (179.0, 1.0), 361: (180.0, 0.5), 360: (179.5, 0.5),
             401: (100.0, 0.25), 400: (99.75, 0.25)}
    if n in table:
        fov, inc = table[n]
        return -0.5 * fov * deg, inc * deg
    inc = math.pi / max(n - 1, 1)
    return -0.5 * math.pi, inc


_LASER_OLD = ("FLASER", "RLASER")
_LASER_NEW = ("ROBOTLASER1", "ROBOTLASER2", "RAWLASER1", "RAWLASER2", "RAWLASER3",
              "RAWLASER4")


def _open_text(where: str, path: Path) -> Iterable[str]:
    try:
        with open(path, "rb") as f:
            gz = f.read(2) == b"\x1f\x8b"
        data = gzip.decompress(path.read_bytes()) if gz else path.read_bytes()
    except (EOFError, gzip.BadGzipFile, zlib.error) as e:
        raise InputError(where, "(gzip)", f"truncated or corrupt gzip: {_msg(e)}") from None
    except OSError as e:
        raise InputError(where, "(file)", f"cannot read: {e.strerror or _msg(e)}") from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        raise InputError(where, "(file)", "not text: neither a ROS bag nor a CARMEN log") \
            from None
    return text.splitlines()


def _floats(where: str, lineno: int, toks: Sequence[str], what: str) -> list[float]:
    try:
        return [float(t) for t in toks]
    except ValueError:
        bad = next(t for t in toks if not _is_float(t))
        raise InputError(where, f"line {lineno}", f"{what}: {bad!r} is not a number") from None


def _is_float(t: str) -> bool:
    try:
        float(t)
        return True
    except ValueError:
        return False


def read_carmen(path: str | Path, message: str | None = None,
                period: float = DEFAULT_PERIOD) -> Recording:
    """Read a CARMEN log (see the module docstring and :func:`read_recording`)."""
    where = str(path)
    lines = _open_text(where, Path(path))
    if message is not None and message not in _LASER_OLD + _LASER_NEW:
        raise InputError(where, "--scan", f"{message!r} is not a CARMEN laser message "
                         f"({', '.join(_LASER_OLD + _LASER_NEW)})")
    front_offset = 0.0
    lasers: dict[str, list[dict[str, Any]]] = {}
    odom: list[tuple[float, float, float, float]] = []
    known = 0
    for lineno, line in enumerate(lines, 1):
        toks = line.split()
        if not toks or toks[0].startswith("#"):
            continue
        kind = toks[0]
        if kind == "PARAM":
            known += 1
            if len(toks) >= 3 and toks[1] == "robot_frontlaser_offset" and _is_float(toks[2]):
                front_offset = float(toks[2])
            continue
        if kind == "ODOM":
            known += 1
            if len(toks) < 7:
                raise InputError(where, f"line {lineno}", f"ODOM has {len(toks) - 1} fields, "
                                 "need x y theta tv rv accel timestamp")
            v = _floats(where, lineno, toks[1:4], "ODOM pose")
            _finite_pose(where, f"line {lineno}", v)
            ts = _timestamps(toks[7:], 0)
            odom.append((ts, *v))
            continue
        if kind in _LASER_OLD:
            known += 1
            lasers.setdefault(kind, []).append(_old_laser(where, lineno, toks))
        elif kind in _LASER_NEW:
            known += 1
            lasers.setdefault(kind, []).append(_new_laser(where, lineno, toks))
    if not lasers:
        what = "no laser lines (FLASER, RLASER, ROBOTLASER1, RAWLASER1-4)"
        if not known:
            raise InputError(where, "(file)", f"not a CARMEN log: {what}")
        raise InputError(where, "(file)", f"{what}; it has only "
                         f"{'ODOM and PARAM' if odom else 'PARAM'} lines")
    if message is None:
        order = ["FLASER", "ROBOTLASER1", "RAWLASER1", "RLASER", "ROBOTLASER2", "RAWLASER2",
                 "RAWLASER3", "RAWLASER4"]
        message = max(lasers, key=lambda m: (len(lasers[m]), -order.index(m)))
    if message not in lasers:
        raise InputError(where, "--scan", f"no {message} lines (the log has "
                         f"{', '.join(f'{m} x {len(v)}' for m, v in lasers.items())})")
    rows = lasers[message]

    # Time stamps: the message's own, else the logger's; all zero: k * period.
    times = np.array([r["t"] for r in rows], dtype=float)
    synthetic = not np.any(times > 0)
    if synthetic:
        times = np.arange(len(rows)) * float(period)
    t0 = float(times[0])
    od = np.array(sorted(odom), dtype=float).reshape(-1, 4)

    # No-return code of an old-format laser: the log's largest reading when it recurs.
    code = math.inf
    fin_all = np.concatenate([r["ranges"] for r in rows])
    fin_all = fin_all[np.isfinite(fin_all)]
    top_reading = float(fin_all.max()) if fin_all.size and fin_all.max() > 0 else 1.0
    if message in _LASER_OLD:
        fin = fin_all
        if fin.size:
            top = float(fin.max())
            at_top = np.count_nonzero(fin >= top - 1e-9)
            near = np.count_nonzero((fin >= 0.95 * top) & (fin < top - 1e-9))
            if at_top >= 10 and at_top > 5 * near:  # a spike at the top: a code
                code = top

    rear = message == "RLASER"
    # The scanner on the base: FLASER / ROBOTLASER1 face forward, ``robot_frontlaser_offset``
    # ahead of the base; RLASER faces backwards.
    mount = (0.0, 0.0, math.pi) if rear else (front_offset, 0.0, 0.0)
    scans: list[LaserScan] = []
    poses = np.zeros((len(rows), 3))
    pose_source = "carmen"
    for i, r in enumerate(rows):
        if r["robot"] is not None:  # ROBOTLASER: both poses stated
            base, sp = r["robot"], r["pose"]
        elif r["pose"] is not None:
            # The old format's first pose is the laser's (SLAM-corrected in Radish's
            # corrected logs), with the robot's heading; the base is behind it by the mount.
            lp = r["pose"]
            base = lp if rear else _compose(lp, _invert(mount))
            sp = _compose(base, mount)
        elif len(od):
            pose_source = "odometry"
            if synthetic:
                base = tuple(od[min(i, len(od) - 1), 1:])
            else:
                base = tuple(interpolate_poses(od[:, 0], od[:, 1:], np.array([r["t"]]))[0])
            sp = _compose(base, mount)
        else:
            pose_source = "none"
            base, sp = (0.0, 0.0, 0.0), mount
        poses[i] = base
        rmax = r["range_max"] if r["range_max"] is not None else code
        rr = r["ranges"].copy()
        with np.errstate(invalid="ignore"):
            rr[rr >= rmax - 1e-9] = np.inf
            rr[rr < 0] = np.nan
        if not math.isfinite(rmax):  # no no-return code: the log's largest reading
            rmax = top_reading
        amin, inc = r["angle_min"], r["angle_increment"]
        scans.append(LaserScan(
            angle_min=amin, angle_max=amin + (len(rr) - 1) * inc, angle_increment=inc,
            range_min=0.0, range_max=float(rmax), ranges=rr,
            pose=(float(sp[0]), float(sp[1]), float(sp[2])), time=float(times[i] - t0),
        ))
    return Recording(source=where, format="carmen", scans=scans, poses=poses, mount=mount,
                     pose_source=pose_source, topics={"scan": message},
                     synthetic_time=synthetic)


def _timestamps(tail: Sequence[str], lineno: int) -> float:
    """The message's time stamp, else the logger's (``timestamp host logger_timestamp``)."""
    vals = [float(t) for i, t in enumerate(tail[:3]) if i != 1 and _is_float(t)]
    for v in vals:
        if math.isfinite(v) and v > 0:
            return v
    return 0.0


def _old_laser(where: str, lineno: int, toks: list[str]) -> dict[str, Any]:
    kind = toks[0]
    if len(toks) < 2 or not toks[1].isdigit():
        raise InputError(where, f"line {lineno}", f"{kind}: the beam count is missing")
    n = int(toks[1])
    if n < 1:
        raise InputError(where, f"line {lineno}", f"{kind} declares {n} ranges")
    have = len(toks) - 2
    if have < n + 6:
        got = min(have, n)
        raise InputError(where, f"line {lineno}", f"{kind} declares {n} ranges but has "
                         f"{got}{' and no pose' if have <= n else ' and an incomplete pose'}")
    ranges = np.array(_floats(where, lineno, toks[2:2 + n], f"{kind} range"), dtype=float)
    pose = _floats(where, lineno, toks[2 + n:2 + n + 3], f"{kind} pose")
    _finite_pose(where, f"line {lineno}", pose)
    amin, inc = carmen_beam_geometry(n)
    return {"ranges": ranges, "pose": tuple(pose), "robot": None,
            "t": _timestamps(toks[2 + n + 6:], lineno), "range_max": None,
            "angle_min": amin, "angle_increment": inc}


def _new_laser(where: str, lineno: int, toks: list[str]) -> dict[str, Any]:
    kind = toks[0]
    at = f"line {lineno}"
    if len(toks) < 9:
        raise InputError(where, at, f"{kind} has {len(toks) - 1} fields, need at least 8")
    head = _floats(where, lineno, toks[1:8], f"{kind} header")
    _, start, fov, res, maxr, _, _ = head
    if not toks[8].isdigit():
        raise InputError(where, at, f"{kind}: the beam count {toks[8]!r} is not a count")
    n = int(toks[8])
    body = toks[9:]
    if len(body) < n + 1:
        raise InputError(where, at, f"{kind} declares {n} ranges but has "
                         f"{min(len(body), n)}")
    ranges = np.array(_floats(where, lineno, body[:n], f"{kind} range"), dtype=float)
    rest = body[n:]
    if not rest[0].isdigit():
        raise InputError(where, at, f"{kind}: the remission count {rest[0]!r} is not a count")
    nrem = int(rest[0])
    rest = rest[1 + nrem:]
    pose = robot = None
    if kind.startswith("ROBOTLASER"):
        if len(rest) < 6:
            raise InputError(where, at, f"{kind}: the laser and robot poses are incomplete")
        v = _floats(where, lineno, rest[:6], f"{kind} pose")
        _finite_pose(where, at, v)
        pose, robot = tuple(v[:3]), tuple(v[3:6])
        rest = rest[11:]
    if not (math.isfinite(res) and res > 0):
        raise InputError(where, at, f"{kind}: angular resolution {res} is not > 0")
    del fov
    return {"ranges": ranges, "pose": pose, "robot": robot, "t": _timestamps(rest, lineno),
            "range_max": float(maxr) if math.isfinite(maxr) and maxr > 0 else None,
            "angle_min": float(start), "angle_increment": float(res)}


# -- writing (simulated runs as bags, for tests and for other tools) -----------------------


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
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS1_NOETIC if version == 1 else Stores.ROS2_HUMBLE)
    if "tf2_msgs/msg/TFMessage" not in store.types:  # noetic's store leaves tf2_msgs out
        from rosbags.typesys import get_types_from_msg

        store.register(get_types_from_msg("geometry_msgs/TransformStamped[] transforms",
                                          "tf2_msgs/msg/TFMessage"))
    T = store.types
    Time = T["builtin_interfaces/msg/Time"]

    def header(t: float, frame: str, seq: int) -> Any:
        sec = int(math.floor(t))
        stamp = Time(sec=sec, nanosec=int(round((t - sec) * 1e9)) % 1_000_000_000)
        if version == 1:
            return T["std_msgs/msg/Header"](seq=seq, stamp=stamp, frame_id=frame)
        return T["std_msgs/msg/Header"](stamp=stamp, frame_id=frame)

    def quat(yaw: float) -> Any:
        return T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=math.sin(yaw / 2),
                                                 w=math.cos(yaw / 2))

    def vec(x: float = 0.0, y: float = 0.0, z: float = 0.0) -> Any:
        return T["geometry_msgs/msg/Vector3"](x=x, y=y, z=z)

    def transform(t: float, parent: str, child: str, p: Sequence[float]) -> Any:
        return T["geometry_msgs/msg/TransformStamped"](
            header=header(t, parent, 0), child_frame_id=child,
            transform=T["geometry_msgs/msg/Transform"](translation=vec(p[0], p[1]),
                                                       rotation=quat(p[2])))

    ser = store.serialize_ros1 if version == 1 else store.serialize_cdr
    path = Path(path)
    writer = Writer1(path) if version == 1 else Writer2(path, version=8)
    with writer:
        c_scan = writer.add_connection(scan_topic, "sensor_msgs/msg/LaserScan", typestore=store)
        c_odom = (writer.add_connection(odom_topic, "nav_msgs/msg/Odometry", typestore=store)
                  if odom_topic else None)
        c_tf = (writer.add_connection("/tf", "tf2_msgs/msg/TFMessage", typestore=store)
                if not odom_topic else None)
        c_cmd = None
        if commands is not None:
            kind = "sensor_msgs/msg/Joy" if command_kind == "joy" else "geometry_msgs/msg/Twist"
            c_cmd = writer.add_connection(cmd_topic, kind, typestore=store)
        if mount is not None:
            c_static = writer.add_connection("/tf_static", "tf2_msgs/msg/TFMessage",
                                             typestore=store)
            msg = T["tf2_msgs/msg/TFMessage"](
                transforms=[transform(t0, "base_link", "laser", mount)])
            writer.write(c_static, int(t0 * 1e9), ser(msg, "tf2_msgs/msg/TFMessage"))
        for i, s in enumerate(scans):
            t = t0 + float(s.time)
            ns = int(round(t * 1e9))
            p = [float(v) for v in poses[i]]
            if c_cmd is not None:
                a, b = (float(v) for v in commands[i])  # type: ignore[index]
                if command_kind == "joy":
                    m = T["sensor_msgs/msg/Joy"](header=header(t, "", i),
                                                 axes=np.array([b, a], dtype=np.float32),
                                                 buttons=np.zeros(0, dtype=np.int32))
                    writer.write(c_cmd, ns, ser(m, "sensor_msgs/msg/Joy"))
                else:
                    m = T["geometry_msgs/msg/Twist"](linear=vec(a), angular=vec(0.0, 0.0, b))
                    writer.write(c_cmd, ns, ser(m, "geometry_msgs/msg/Twist"))
            if c_odom is not None:
                pose = T["geometry_msgs/msg/PoseWithCovariance"](
                    pose=T["geometry_msgs/msg/Pose"](
                        position=T["geometry_msgs/msg/Point"](x=p[0], y=p[1], z=0.0),
                        orientation=quat(p[2])),
                    covariance=np.zeros(36))
                tw = T["geometry_msgs/msg/TwistWithCovariance"](
                    twist=T["geometry_msgs/msg/Twist"](linear=vec(), angular=vec()),
                    covariance=np.zeros(36))
                m = T["nav_msgs/msg/Odometry"](header=header(t, "odom", i),
                                               child_frame_id="base_link", pose=pose, twist=tw)
                writer.write(c_odom, ns, ser(m, "nav_msgs/msg/Odometry"))
            elif c_tf is not None:
                m = T["tf2_msgs/msg/TFMessage"](
                    transforms=[transform(t, "odom", "base_link", p)])
                writer.write(c_tf, ns, ser(m, "tf2_msgs/msg/TFMessage"))
            m = T["sensor_msgs/msg/LaserScan"](
                header=header(t, "laser", i), angle_min=float(s.angle_min),
                angle_max=float(s.angle_max), angle_increment=float(s.angle_increment),
                time_increment=0.0, scan_time=0.0, range_min=float(s.range_min),
                range_max=float(s.range_max),
                ranges=np.asarray(s.ranges, dtype=np.float32),
                intensities=np.zeros(0, dtype=np.float32))
            writer.write(c_scan, ns, ser(m, "sensor_msgs/msg/LaserScan"))
    return path


def carmen_text(scans: Sequence[LaserScan], poses: np.ndarray, message: str = "FLASER",
                t0: float = 1.0e9, odom: bool = True) -> str:
    """Scans and poses as CARMEN log text (old-format laser lines, ODOM lines).

    No-returns (``+inf``) are written as ``range_max`` (CARMEN's convention); NaN stays
    ``nan``. For ``FLASER`` the scans must have 180, 181, 360 or 361 beams (the geometry of
    :func:`carmen_beam_geometry`); ``ROBOTLASER1`` states its geometry and range.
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
