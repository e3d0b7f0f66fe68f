"""Any recording, by its content: which format a path is, and reading it."""

from __future__ import annotations

from pathlib import Path

from mpcshare.errors import InputError
from mpcshare.inputs import open_input
from mpcshare.world.recordings.bag import read_bag
from mpcshare.world.recordings.carmen import read_carmen
from mpcshare.world.recordings.recording import DEFAULT_PERIOD, Recording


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
    if not p.exists():
        raise InputError(where, "(file)", "no such recording")
    with open_input(p, "recording", where) as f:  # a device, FIFO or socket: refused unread
        try:
            head = f.read(64)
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
