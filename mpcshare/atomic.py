"""Files written whole or not at all.

Every output file of mpcshare (a run's ``trace.csv`` and ``summary.json``, a session
recording, a study's Markdown, the figures' README, a benchmark's JSON) is first written
to a temporary file in its own folder, flushed to disk, and then renamed into place: an
interrupted or failing write (Ctrl-C, disk full, read-only folder) leaves either the old
file or the new one, never a part of one.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Sequence
from pathlib import Path

__all__ = ["OutputError", "atomic_write_files", "atomic_write_text"]


class OutputError(OSError):
    """Writing an output file failed; ``filename`` is the file that was being written."""


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _write_temp(path: Path, text: str) -> str:
    """Write ``text`` to a new temporary file beside ``path``; return its name."""
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        os.fchmod(fd, 0o666 & ~_umask())  # the mode open() would give, not mkstemp's 0600
        with os.fdopen(fd, "w", encoding="utf-8", newline="") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return tmp


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write a file whole or not at all (a temporary file in the same folder, renamed)."""
    path = Path(path)
    tmp = _write_temp(path, text)
    try:
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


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
