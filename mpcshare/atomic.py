"""Files written whole or not at all.

Every output file of mpcshare (a run's ``trace.csv`` and ``summary.json``, a session
recording, a study's Markdown, the figures' README, a benchmark's JSON) is first written
to a temporary file in its own folder, flushed to disk, and then renamed into place: an
interrupted or failing write (Ctrl-C, disk full, read-only folder) leaves either the old
file or the new one, never a part of one.
"""

from __future__ import annotations

import os
import secrets
from collections.abc import Sequence
from pathlib import Path

__all__ = ["OutputError", "atomic_write_bytes", "atomic_write_files", "atomic_write_text",
           "temp_beside"]

#: The longest file name where the system does not say (Linux's NAME_MAX) [bytes].
NAME_MAX = 255
#: Random hex digits in a temporary file's name.
_RANDOM = 8


class OutputError(OSError):
    """Writing an output file failed; ``filename`` is the file that was being written."""


def _name_max(folder: Path) -> int:
    try:
        return int(os.pathconf(folder, "PC_NAME_MAX"))
    except (OSError, ValueError):
        return NAME_MAX


def temp_beside(path: str | Path, suffix: str = "") -> tuple[int, str]:
    """A new, empty temporary file beside ``path``: its descriptor and its name.

    The name is ``.NAME.XXXXXXXX`` + ``suffix``, with NAME cut (on a character boundary)
    so that the whole fits the folder's longest file name: any name that is legal as a
    target has a legal temporary. The mode is what ``open`` gives (0o666 less the umask),
    not ``mkstemp``'s 0600, so that the file renamed into place is as readable as any other
    output.
    """
    path = Path(path)
    room = _name_max(path.parent) - 2 - _RANDOM - len(os.fsencode(suffix))
    stem = os.fsencode(path.name)[: max(room, 1)].decode("utf-8", errors="ignore")
    while True:
        tmp = path.parent / f".{stem}.{secrets.token_hex(_RANDOM // 2)}{suffix}"
        try:
            return os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666), str(tmp)
        except FileExistsError:  # pragma: no cover - a 32-bit name collision
            continue


def _write_temp(path: Path, data: str | bytes) -> str:
    """Write ``data`` to a new temporary file beside ``path``; return its name."""
    fd, tmp = temp_beside(path)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data.encode("utf-8") if isinstance(data, str) else data)
            f.flush()
            os.fsync(f.fileno())
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return tmp


def atomic_write_bytes(path: str | Path, data: bytes) -> None:
    """Write a file whole or not at all (a temporary file in the same folder, renamed)."""
    path = Path(path)
    tmp = _write_temp(path, data)
    try:
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write a text file (UTF-8) whole or not at all (:func:`atomic_write_bytes`)."""
    atomic_write_bytes(path, text.encode("utf-8"))


def atomic_write_files(files: Sequence[tuple[str | Path, str]]) -> None:
    """Write several files as one: each whole, and the last one as the commit marker.

    Every file is written to a temporary file first; only when all are written is the last
    file's old version removed, the others renamed into place in order, and the last one
    renamed last. So a folder never holds a marker (e.g. ``summary.json``) that does not
    belong to the files written with it.

    Raises
    ------
    OutputError
        An OSError naming the file being written when a write or rename failed; no
        temporary file is left behind.
    """
    paths = [Path(p) for p, _ in files]
    tmps: list[str] = []
    current = paths[0] if paths else Path()
    try:
        for p, (_, text) in zip(paths, files, strict=True):
            current = p
            tmps.append(_write_temp(p, text))
        if paths:
            paths[-1].unlink(missing_ok=True)
        for p, tmp in zip(paths, tmps, strict=True):
            current = p
            os.replace(tmp, p)
    except OSError as e:
        raise OutputError(e.errno, e.strerror or str(e), str(current)) from None
    finally:
        for t in tmps:
            Path(t).unlink(missing_ok=True)
