"""Write targets checked before long work: an output folder or file a command will write.

A command that runs for minutes and then cannot write its result has wasted the minutes and
lost the result. :func:`check_folder` and :func:`check_file` refuse, up front, a target that
cannot be written: an empty path, a file where a folder is wanted (or the reverse), a path
below a file, a folder that is read-only (``os.access`` says so for a read-only mount too).
They create nothing. A full disk cannot be seen in advance: writers turn the ``OSError`` into
an :class:`~mpcshare.errors.InputError` naming the target (:func:`write_error`).
"""

from __future__ import annotations

import os
from pathlib import Path

from mpcshare.errors import InputError


def _existing_ancestor(p: Path) -> Path:
    anc = p
    while not anc.exists() and anc != anc.parent:
        anc = anc.parent
    return anc


def _check_writable_folder(folder: Path, target: str, option: str) -> None:
    anc = _existing_ancestor(folder)
    if not anc.is_dir():
        raise InputError(target, option, f"{str(anc)!r} is a file, not a folder")
    if not os.access(anc, os.W_OK | os.X_OK):
        raise InputError(target, option, f"folder {str(anc)!r} is not writable")


def _os_guard(fn):  # a path the system refuses outright (too long, a loop): one line
    import functools

    @functools.wraps(fn)
    def wrapped(path, option, *args, **kw):
        if "\x00" in os.fspath(path):
            raise InputError("argument", option, "a path cannot hold a NUL character")
        try:
            return fn(path, option, *args, **kw)
        except OSError as e:
            raise InputError(os.fspath(path)[:200], option,
                             f"cannot use this path: {e.strerror or e}") from None
    return wrapped


@_os_guard
def check_folder(path: str | os.PathLike[str], option: str) -> Path:
    """An output folder that exists or can be created, and can be written into.

    Raises
    ------
    InputError
        ``PATH: OPTION: why`` for an empty path, a file, a path below a file, a read-only
        folder.
    """
    text = os.fspath(path)
    if not text.strip():
        raise InputError("argument", option, "empty path: give a folder")
    p = Path(text)
    if p.exists() and not p.is_dir():
        raise InputError(text, option, "is a file, not a folder")
    _check_writable_folder(p, text, option)
    return p


@_os_guard
def check_file(path: str | os.PathLike[str], option: str, create_folder: bool = True) -> Path:
    """An output file whose folder exists (or can be created) and can be written into.

    Parameters
    ----------
    path : str or path
        The file to be written.
    option : str
        The option that names it, for the error line.
    create_folder : bool
        Whether the writer creates a missing folder; if not, a missing folder is refused.

    Raises
    ------
    InputError
        For an empty path, a folder, a missing folder (unless ``create_folder``), a path
        below a file, a read-only folder.
    """
    text = os.fspath(path)
    if not text.strip():
        raise InputError("argument", option, "empty path: give a file name")
    p = Path(text)
    if p.is_dir():
        raise InputError(text, option, "is a folder, not a file name")
    if not create_folder and not p.parent.is_dir():
        raise InputError(text, option, f"folder {str(p.parent)!r} does not exist")
    if p.exists() and not os.access(p, os.W_OK):
        raise InputError(text, option, "the file is not writable")
    _check_writable_folder(p.parent, text, option)
    return p


def write_error(target: str | os.PathLike[str], option: str, err: OSError) -> InputError:
    """The one-line error of a write that failed (a full disk, a folder gone)."""
    name = err.filename if isinstance(err.filename, str) else os.fspath(target)
    return InputError(name, option, f"cannot write: {err.strerror or err}")
