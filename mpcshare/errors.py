"""User-facing input errors.

Every problem with a file or an argument a user gave becomes one :class:`InputError`,
printed by the CLI as one line ``error: FILE: KEY: message`` with exit code 2.
"""

from __future__ import annotations


class InputError(Exception):
    """Bad input from a user: a file, a key in it, and what is wrong.

    Parameters
    ----------
    file : str
        The file (or ``"argument"`` / ``"--set"`` for command-line input).
    key : str
        The dotted key inside the file, or the argument's name.
    message : str
        What is wrong, in one line.
    """

    def __init__(self, file: str, key: str, message: str) -> None:
        self.file = printable(str(file))
        self.key = printable(str(key))
        self.message = printable(" ".join(str(message).split()))
        super().__init__(f"{self.file}: {self.key}: {self.message}")


#: Longest file, key or message echoed in an error line, in characters.
MAX_ECHO = 300


def printable(text: str) -> str:
    """``text`` safe to echo on one terminal line: control characters escaped, cut short.

    A user's file name, key or value may hold a newline or an escape sequence; echoed raw it
    would break the one-line error or drive the terminal.
    """
    if text.isprintable() and len(text) <= MAX_ECHO:
        return text
    out = "".join(ch if ch.isprintable() else ascii(ch)[1:-1] for ch in text)
    return out if len(out) <= MAX_ECHO else out[: MAX_ECHO - 3] + "..."
