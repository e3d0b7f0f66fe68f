"""Input files checked before they are read: one check for every reader, bounds per format.

Asked to read ``/dev/zero`` a reader reads for ever; asked to read a FIFO it waits for a
writer that may never come; a socket is no file at all. :func:`open_input` opens a path
without blocking (``O_NONBLOCK``: a FIFO opens at once instead of waiting), looks at what
was opened (``fstat``, so the answer is about that very file) and refuses anything but a
regular file (a device, a FIFO, a socket, a folder) and a file larger than its format's
bound, before one byte is read. :func:`check_input` makes the same check for readers that
open the path themselves (``rosbags``, SQLite) and :func:`read_input` reads a whole file
once it has passed. Every refusal is one :class:`~mpcshare.errors.InputError`: ``FILE:
(file): why``.

The bounds (:data:`LIMITS`, in bytes) are far above any real file of the format and far
below what would exhaust memory: a reader holds its file's contents (scans, cells) in
memory. The README's table says them.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path
from typing import BinaryIO

from mpcshare.errors import InputError

__all__ = ["LIMITS", "check_input", "describe_size", "open_input", "read_input"]

#: Largest input of each format in [bytes]; what each bound is for.
LIMITS: dict[str, int] = {
    "scenario": 4 << 20,  # a scenario file or sweep spec (TOML)
    "map-yaml": 64 << 10,  # a map_server map's YAML
    "map-image": 64 << 20,  # its image (PGM, PNG); its pixels are bounded apart
    "session": 256 << 20,  # a driven session (mpcshare drive --record, JSON Lines)
    "recording": 2 << 30,  # any recording's file, before its format is known
    "bag": 2 << 30,  # a ROS 1 bag, or each storage file of a ROS 2 bag
    "bag-metadata": 16 << 20,  # a ROS 2 bag's metadata.yaml
    "carmen": 256 << 20,  # a CARMEN log as text (a .gz: decompressed); Radish's: 1-10 MB
    "carmen-gz": 64 << 20,  # a CARMEN log's .gz file itself
}

_KINDS = ((stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
          (stat.S_ISFIFO, "a FIFO (named pipe)"), (stat.S_ISSOCK, "a socket"))


def describe_size(n: int) -> str:
    """A byte count as people read it: ``4 MiB``, ``64 KiB``, ``2 GiB``."""
    for unit, shift in (("GiB", 30), ("MiB", 20), ("KiB", 10)):
        if n >= 1 << shift:
            v = n / (1 << shift)
            return f"{v:.0f} {unit}" if v == int(v) else f"{v:.1f} {unit}"
    return f"{n} bytes"


def _refusal(mode: int, size: int, fmt: str, where: str) -> InputError | None:
    if stat.S_ISDIR(mode):
        return InputError(where, "(file)", f"is a folder, not a {fmt} file")
    if not stat.S_ISREG(mode):
        kind = next((k for test, k in _KINDS if test(mode)), "not a regular file")
        return InputError(where, "(file)", f"is {kind}, not a {fmt} file: refused unread")
    limit = LIMITS[fmt]
    if size > limit:
        return InputError(where, "(file)", f"{describe_size(size)}: larger than a {fmt} "
                          f"file may be ({describe_size(limit)})")
    return None


def _os_error(e: OSError, where: str) -> InputError:
    if isinstance(e, FileNotFoundError):
        return InputError(where, "(file)", "no such file")
    return InputError(where, "(file)", f"cannot read: {e.strerror or e}")


def check_input(path: str | os.PathLike[str], fmt: str, where: str | None = None) -> int:
    """Check a file a reader will open itself; return its size in [bytes].

    Raises
    ------
    InputError
        ``where`` (the path by default) ``: (file):`` missing, unreadable, not a regular
        file, or larger than ``LIMITS[fmt]``.
    """
    where = os.fspath(path) if where is None else where
    try:
        st = os.stat(path)
    except OSError as e:
        raise _os_error(e, where) from None
    err = _refusal(st.st_mode, st.st_size, fmt, where)
    if err is not None:
        raise err
    return int(st.st_size)


def open_input(path: str | os.PathLike[str], fmt: str, where: str | None = None) -> BinaryIO:
    """Open a file for reading (binary) once it has passed the check of :func:`check_input`.

    The path is opened without blocking and checked through the open descriptor, so a FIFO
    is refused at once and a file swapped after a check is still the file checked.
    """
    where = os.fspath(path) if where is None else where
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except OSError as e:  # a socket cannot be opened at all: say what the path is
        check_input(path, fmt, where)
        raise _os_error(e, where) from None
    try:
        st = os.fstat(fd)
        err = _refusal(st.st_mode, st.st_size, fmt, where)
        if err is not None:
            raise err
        os.set_blocking(fd, True)
        return os.fdopen(fd, "rb")
    except BaseException:
        os.close(fd)
        raise


def read_input(path: str | os.PathLike[str], fmt: str, where: str | None = None) -> bytes:
    """The whole file, checked first (:func:`open_input`); never more than its bound.

    A file that grows past the bound while it is read is refused too.
    """
    where = os.fspath(path) if where is None else where
    limit = LIMITS[fmt]
    with open_input(path, fmt, where) as f:
        try:
            data = f.read(limit + 1)
        except OSError as e:
            raise _os_error(e, where) from None
    if len(data) > limit:
        raise InputError(where, "(file)", f"larger than a {fmt} file may be "
                         f"({describe_size(limit)})")
    return data


def is_regular(path: str | Path) -> bool:
    """Whether ``path`` is a regular file (never raises)."""
    try:
        return stat.S_ISREG(os.stat(path).st_mode)
    except (OSError, ValueError):
        return False
