"""CARMEN logs in (text, or gzip): laser lines of the old and the new format, ODOM, PARAM.

Reading goes in steps, one function each: the lines parsed by message
(:func:`parse_lines`, one parser per laser format), the laser message chosen
(:func:`choose_message`), the stamps (:func:`scan_times`), the old format's no-return code
(:func:`no_return_code`), and the scans at their poses (:func:`carmen_scans`).
"""

from __future__ import annotations

import gzip
import io
import math
import zlib
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from mpcshare.errors import InputError
from mpcshare.inputs import LIMITS, describe_size, open_input, read_input
from mpcshare.world.params import MAX_COORDINATE
from mpcshare.world.recordings.recording import (
    DEFAULT_PERIOD,
    Recording,
    check_finite_pose,
    compose,
    error_text,
    interpolate_poses,
    invert,
)
from mpcshare.world.scan import LaserScan

LASER_OLD = ("FLASER", "RLASER")
LASER_NEW = ("ROBOTLASER1", "ROBOTLASER2", "RAWLASER1", "RAWLASER2", "RAWLASER3",
             "RAWLASER4")
#: Most beams of one laser line (a scanner of 0.01 deg steps over a full turn has 36 000).
MAX_BEAMS = 65536
#: Longest line in characters: MAX_BEAMS ranges and as many remissions at 12 characters
#: each, and the rest. A longer line is refused before it is split into values.
MAX_LINE_CHARS = 2 * MAX_BEAMS * 12 + 4096
#: Values after an old-format laser's ranges: ``x y theta odom_x odom_y odom_theta``, then
#: ``ipc_timestamp ipc_hostname logger_timestamp`` (the last three absent in old logs).
OLD_TAIL = (6, 9)
#: The laser message read when none is named: the most lines, ties in this order.
PREFERENCE = ("FLASER", "ROBOTLASER1", "RAWLASER1", "RLASER", "ROBOTLASER2", "RAWLASER2",
              "RAWLASER3", "RAWLASER4")


@dataclass
class Lines:
    """A log's lines by message: laser rows by message name, ODOM samples, the mount."""

    lasers: dict[str, list[dict[str, Any]]] = field(default_factory=dict)
    odom: list[tuple[float, float, float, float]] = field(default_factory=list)
    front_offset: float = 0.0
    known: int = 0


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


def _gunzip(where: str, raw: bytes) -> bytes:
    """A .gz log's text, never more than a log may be (a gzip bomb is refused)."""
    limit = LIMITS["carmen"]
    with gzip.GzipFile(fileobj=io.BytesIO(raw)) as g:
        data = g.read(limit + 1)
    if len(data) > limit:
        raise InputError(where, "(gzip)", f"decompresses to more than a CARMEN log may be "
                         f"({describe_size(limit)})")
    return data


def open_text(where: str, path: Path) -> Iterable[str]:
    """The log's lines (gunzipped when it is gzip), the file checked first (mpcshare.inputs)."""
    try:
        with open_input(path, "carmen", where) as f:
            gz = f.read(2) == b"\x1f\x8b"
        if gz:
            data = _gunzip(where, read_input(path, "carmen-gz", where))
        else:
            data = read_input(path, "carmen", where)
    except (EOFError, gzip.BadGzipFile, zlib.error) as e:
        raise InputError(where, "(gzip)", f"truncated or corrupt gzip: {error_text(e)}") \
            from None
    except OSError as e:
        raise InputError(where, "(file)", f"cannot read: {e.strerror or error_text(e)}") \
            from None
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


def _ranges(where: str, lineno: int, toks: Sequence[str], what: str) -> np.ndarray:
    """A line's ranges [m]; a reading beyond MAX_COORDINATE is no return (+inf).

    No laser measures 100 km: a reading that large (1e308, DBL_MAX) is a writer's mark for
    "nothing came back" in a format that cannot print inf, which REP 117 writes +inf. Read
    as a range it became the log's largest reading, hence the scans' range_max, and every
    layer's geometry overflowed.
    """
    r = np.array(_floats(where, lineno, toks, what), dtype=float)
    r[r > MAX_COORDINATE] = np.inf
    return r


def _is_float(t: str) -> bool:
    try:
        float(t)
        return True
    except ValueError:
        return False


def _timestamps(tail: Sequence[str], lineno: int) -> float:
    """The message's time stamp, else the logger's (``timestamp host logger_timestamp``)."""
    vals = [float(t) for i, t in enumerate(tail[:3]) if i != 1 and _is_float(t)]
    for v in vals:
        if math.isfinite(v) and v > 0:
            return v
    return 0.0


def old_laser(where: str, lineno: int, toks: list[str]) -> dict[str, Any]:
    """One ``FLASER`` / ``RLASER`` line: ``n r_1 .. r_n x y theta odom_x odom_y odom_theta``."""
    kind = toks[0]
    if len(toks) < 2 or not toks[1].isdigit():
        raise InputError(where, f"line {lineno}", f"{kind}: the beam count is missing")
    n = int(toks[1])
    if not 1 <= n <= MAX_BEAMS:
        raise InputError(where, f"line {lineno}", f"{kind} declares {n} ranges (a laser line "
                         f"has 1 to {MAX_BEAMS})")
    have = len(toks) - 2
    if have < n + OLD_TAIL[0]:
        got = min(have, n)
        raise InputError(where, f"line {lineno}", f"{kind} declares {n} ranges but has "
                         f"{got}{' and no pose' if have <= n else ' and an incomplete pose'}")
    if have > n + OLD_TAIL[1]:  # more values than ranges, pose and stamps: not this line
        raise InputError(where, f"line {lineno}", f"{kind} declares {n} ranges but has "
                         f"{have - OLD_TAIL[1]} values before its pose and stamps")
    ranges = _ranges(where, lineno, toks[2:2 + n], f"{kind} range")
    pose = _floats(where, lineno, toks[2 + n:2 + n + 3], f"{kind} pose")
    check_finite_pose(where, f"line {lineno}", pose)
    amin, inc = carmen_beam_geometry(n)
    return {"ranges": ranges, "pose": tuple(pose), "robot": None,
            "t": _timestamps(toks[2 + n + 6:], lineno), "range_max": None,
            "angle_min": amin, "angle_increment": inc}


def new_laser(where: str, lineno: int, toks: list[str]) -> dict[str, Any]:
    """One ``ROBOTLASER`` / ``RAWLASER`` line, which states its geometry and maximum range."""
    kind = toks[0]
    at = f"line {lineno}"
    if len(toks) < 9:
        raise InputError(where, at, f"{kind} has {len(toks) - 1} fields, need at least 8")
    head = _floats(where, lineno, toks[1:8], f"{kind} header")
    _, start, fov, res, maxr, _, _ = head
    if not toks[8].isdigit():
        raise InputError(where, at, f"{kind}: the beam count {toks[8]!r} is not a count")
    n = int(toks[8])
    if n > MAX_BEAMS:
        raise InputError(where, at, f"{kind} declares {n} ranges (at most {MAX_BEAMS})")
    body = toks[9:]
    if len(body) < n + 1:
        raise InputError(where, at, f"{kind} declares {n} ranges but has "
                         f"{min(len(body), n)}")
    ranges = _ranges(where, lineno, body[:n], f"{kind} range")
    rest = body[n:]
    if not rest[0].isdigit():
        raise InputError(where, at, f"{kind}: the remission count {rest[0]!r} is not a count")
    nrem = int(rest[0])
    if nrem > MAX_BEAMS:
        raise InputError(where, at, f"{kind} declares {nrem} remissions (at most {MAX_BEAMS})")
    rest = rest[1 + nrem:]
    pose = robot = None
    if kind.startswith("ROBOTLASER"):
        if len(rest) < 6:
            raise InputError(where, at, f"{kind}: the laser and robot poses are incomplete")
        v = _floats(where, lineno, rest[:6], f"{kind} pose")
        check_finite_pose(where, at, v)
        pose, robot = tuple(v[:3]), tuple(v[3:6])
        rest = rest[11:]
    if not (math.isfinite(res) and res > 0):
        raise InputError(where, at, f"{kind}: angular resolution {res} is not > 0")
    if maxr > MAX_COORDINATE:  # a header's claim, not a reading: no scanner reaches it
        raise InputError(where, at, f"{kind}: maximum range {maxr:g} m beyond "
                         f"{MAX_COORDINATE:g} m")
    del fov
    return {"ranges": ranges, "pose": pose, "robot": robot, "t": _timestamps(rest, lineno),
            "range_max": float(maxr) if math.isfinite(maxr) and maxr > 0 else None,
            "angle_min": float(start), "angle_increment": float(res)}


def parse_lines(where: str, lines: Iterable[str]) -> Lines:
    """Every line the reader knows, by message; other messages are skipped."""
    got = Lines()
    for lineno, line in enumerate(lines, 1):
        if len(line) > MAX_LINE_CHARS:  # before split(): 30 M values would be 30 M strings
            raise InputError(where, f"line {lineno}", f"longer than {MAX_LINE_CHARS} "
                             f"characters: no CARMEN line is ({MAX_BEAMS} beams at most)")
        toks = line.split()
        if not toks or toks[0].startswith("#"):
            continue
        kind = toks[0]
        if kind == "PARAM":
            got.known += 1
            if len(toks) >= 3 and toks[1] == "robot_frontlaser_offset" and _is_float(toks[2]):
                got.front_offset = float(toks[2])
            continue
        if kind == "ODOM":
            got.known += 1
            if len(toks) < 7:
                raise InputError(where, f"line {lineno}", f"ODOM has {len(toks) - 1} fields, "
                                 "need x y theta tv rv accel timestamp")
            v = _floats(where, lineno, toks[1:4], "ODOM pose")
            check_finite_pose(where, f"line {lineno}", v)
            ts = _timestamps(toks[7:], 0)
            got.odom.append((ts, *v))
            continue
        if kind in LASER_OLD:
            got.known += 1
            got.lasers.setdefault(kind, []).append(old_laser(where, lineno, toks))
        elif kind in LASER_NEW:
            got.known += 1
            got.lasers.setdefault(kind, []).append(new_laser(where, lineno, toks))
    return got


def choose_message(where: str, got: Lines, message: str | None) -> str:
    """The laser message to read: the one named, else the one with the most lines."""
    if not got.lasers:
        what = "no laser lines (FLASER, RLASER, ROBOTLASER1, RAWLASER1-4)"
        if not got.known:
            raise InputError(where, "(file)", f"not a CARMEN log: {what}")
        raise InputError(where, "(file)", f"{what}; it has only "
                         f"{'ODOM and PARAM' if got.odom else 'PARAM'} lines")
    if message is None:
        order = list(PREFERENCE)
        message = max(got.lasers, key=lambda m: (len(got.lasers[m]), -order.index(m)))
    if message not in got.lasers:
        raise InputError(where, "--scan", f"no {message} lines (the log has "
                         f"{', '.join(f'{m} x {len(v)}' for m, v in got.lasers.items())})")
    return message


def scan_times(rows: list[dict[str, Any]], period: float) -> tuple[np.ndarray, bool]:
    """The rows' stamps [s]: the message's own, else the logger's; all zero: k * period."""
    times = np.array([r["t"] for r in rows], dtype=float)
    synthetic = not np.any(times > 0)
    if synthetic:
        times = np.arange(len(rows)) * float(period)
    return times, synthetic


def no_return_code(rows: list[dict[str, Any]], message: str) -> tuple[float, float]:
    """(the no-return code [m] or inf, the log's largest finite reading [m] or 1).

    An old-format laser's code is the log's largest reading when it recurs (a spike at
    the top: at least 10 readings there, more than 5 times those within 5 % below it).
    """
    code = math.inf
    fin_all = np.concatenate([r["ranges"] for r in rows])
    fin_all = fin_all[np.isfinite(fin_all)]
    top_reading = float(fin_all.max()) if fin_all.size and fin_all.max() > 0 else 1.0
    if message in LASER_OLD:
        fin = fin_all
        if fin.size:
            top = float(fin.max())
            at_top = np.count_nonzero(fin >= top - 1e-9)
            near = np.count_nonzero((fin >= 0.95 * top) & (fin < top - 1e-9))
            if at_top >= 10 and at_top > 5 * near:  # a spike at the top: a code
                code = top
    return code, top_reading


def _row_poses(r: dict[str, Any], i: int, rear: bool, mount: tuple[float, float, float],
               od: np.ndarray, synthetic: bool) -> tuple[Any, Any, str]:
    """(the base's pose, the scanner's pose, where they came from) of one laser row."""
    if r["robot"] is not None:  # ROBOTLASER: both poses stated
        return r["robot"], r["pose"], "carmen"
    if r["pose"] is not None:
        # The old format's first pose is the laser's (SLAM-corrected in Radish's
        # corrected logs), with the robot's heading; the base is behind it by the mount.
        lp = r["pose"]
        base = lp if rear else compose(lp, invert(mount))
        return base, compose(base, mount), "carmen"
    if len(od):
        if synthetic:
            base = tuple(od[min(i, len(od) - 1), 1:])
        else:
            base = tuple(interpolate_poses(od[:, 0], od[:, 1:], np.array([r["t"]]))[0])
        return base, compose(base, mount), "odometry"
    return (0.0, 0.0, 0.0), mount, "none"


def _scan_of(r: dict[str, Any], sp: Any, time: float, code: float,
             top_reading: float) -> LaserScan:
    """One row's scan: readings at or above its maximum range no-returns, negatives NaN."""
    rmax = r["range_max"] if r["range_max"] is not None else code
    rr = r["ranges"].copy()
    with np.errstate(invalid="ignore"):
        rr[rr >= rmax - 1e-9] = np.inf
        rr[rr < 0] = np.nan
    if not math.isfinite(rmax):  # no no-return code: the log's largest reading
        rmax = top_reading
    amin, inc = r["angle_min"], r["angle_increment"]
    return LaserScan(
        angle_min=amin, angle_max=amin + (len(rr) - 1) * inc, angle_increment=inc,
        range_min=0.0, range_max=float(rmax), ranges=rr,
        pose=(float(sp[0]), float(sp[1]), float(sp[2])), time=time,
    )


def carmen_scans(rows: list[dict[str, Any]], rear: bool, mount: tuple[float, float, float],
                 od: np.ndarray, times: np.ndarray, synthetic: bool, code: float,
                 top_reading: float) -> tuple[list[LaserScan], np.ndarray, str]:
    """The scans, the base's poses at them, and where the poses came from."""
    scans: list[LaserScan] = []
    poses = np.zeros((len(rows), 3))
    pose_source = "carmen"
    t0 = float(times[0])
    for i, r in enumerate(rows):
        base, sp, source = _row_poses(r, i, rear, mount, od, synthetic)
        if source != "carmen":
            pose_source = source
        poses[i] = base
        scans.append(_scan_of(r, sp, float(times[i] - t0), code, top_reading))
    return scans, poses, pose_source


def read_carmen(path: str | Path, message: str | None = None,
                period: float = DEFAULT_PERIOD) -> Recording:
    """Read a CARMEN log (see :func:`~mpcshare.world.recordings.read_recording`)."""
    where = str(path)
    lines = open_text(where, Path(path))
    if message is not None and message not in LASER_OLD + LASER_NEW:
        raise InputError(where, "--scan", f"{message!r} is not a CARMEN laser message "
                         f"({', '.join(LASER_OLD + LASER_NEW)})")
    got = parse_lines(where, lines)
    message = choose_message(where, got, message)
    rows = got.lasers[message]
    times, synthetic = scan_times(rows, period)
    od = np.array(sorted(got.odom), dtype=float).reshape(-1, 4)
    code, top_reading = no_return_code(rows, message)
    rear = message == "RLASER"
    # The scanner on the base: FLASER / ROBOTLASER1 face forward, ``robot_frontlaser_offset``
    # ahead of the base; RLASER faces backwards.
    mount = (0.0, 0.0, math.pi) if rear else (got.front_offset, 0.0, 0.0)
    scans, poses, pose_source = carmen_scans(rows, rear, mount, od, times, synthetic, code,
                                             top_reading)
    return Recording(source=where, format="carmen", scans=scans, poses=poses, mount=mount,
                     pose_source=pose_source, topics={"scan": message},
                     synthetic_time=synthetic)
