"""Byte-level corruption of a file, for the hostile-input tests (one copy for tests/hostile).

Import it as ``from _corrupt import corrupted`` (``tests/`` is on pytest's ``pythonpath``).
"""

from __future__ import annotations

from hypothesis import strategies as st


@st.composite
def corrupted(draw, data: bytes) -> bytes:
    """The bytes with one corruption: a flipped run, garbage, a cut, a duplicate, zeros."""
    n = len(data)
    op = draw(st.sampled_from(["flip", "garbage", "truncate", "insert", "zero", "duplicate",
                               "swap-lines", "empty"]))
    at = draw(st.integers(0, max(n - 1, 0)))
    length = draw(st.sampled_from([1, 2, 8, 64, 1024, 4096]))
    if op == "empty":
        return b""
    if op == "truncate":
        return data[:at]
    if op == "flip":
        return data[:at] + bytes(b ^ 0xFF for b in data[at:at + length]) + data[at + length:]
    if op == "zero":
        return data[:at] + bytes(len(data[at:at + length])) + data[at + length:]
    if op == "garbage":
        junk = draw(st.binary(min_size=1, max_size=64)) * (length // 8 + 1)
        return data[:at] + junk[:length] + data[at + length:]
    if op == "insert":
        return data[:at] + draw(st.binary(min_size=1, max_size=32)) + data[at:]
    if op == "duplicate":
        return data[:at] + data[at:at + length] * 2 + data[at + length:]
    lines = data.split(b"\n")
    i, j = draw(st.integers(0, len(lines) - 1)), draw(st.integers(0, len(lines) - 1))
    lines[i], lines[j] = lines[j], lines[i]
    return b"\n".join(lines)
