"""Values written as TOML text: what ``--set`` and a scenario file parse back equal.

Below the scenario file format (:func:`mpcshare.scenario.scenario_to_toml`) and the sweep
specs (:mod:`mpcshare.sweep.spec`), which both write it.
"""

from __future__ import annotations

import math
from typing import Any


def toml_value(value: Any) -> str:
    """Write a value as TOML, so that ``parse_value(toml_value(v)) == v``.

    Parameters
    ----------
    value : bool, int, float, str, list or dict
        A value as TOML reads it (floats are written exactly, ``nan`` and ``inf`` included).

    Raises
    ------
    TypeError
        For a value TOML cannot hold (None, a date, an object).
    """
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return _toml_string(value)
    if isinstance(value, list | tuple):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        items = (f"{_toml_string(str(k))} = {toml_value(v)}" for k, v in value.items())
        return "{" + ", ".join(items) + "}"
    raise TypeError(f"a {type(value).__name__} has no TOML form")


def _toml_string(text: str) -> str:
    """A TOML basic string: quote, backslash and control characters escaped."""
    out = []
    for ch in text:
        if ch in ('"', "\\"):
            out.append("\\" + ch)
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04x}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'
