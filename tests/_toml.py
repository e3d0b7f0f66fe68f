"""A TOML writer for the tests: :func:`mpcshare.sweep.toml_value` plus dates and times.

The package writes only what a scenario or a sweep spec can hold and refuses dates on
purpose (a ``TypeError``). The hostile-input tests must write back any document
``tomllib`` returns, dates and times included, and their fuzzers plant dates where numbers
belong, so they use this writer and :func:`value_paths` (one copy for ``tests/hostile`` and
``tests/safety``). Import it as ``from _toml import to_toml`` (``tests/`` is on pytest's
``pythonpath``).
"""

from __future__ import annotations

import copy
import datetime as dt
import functools
import tomllib
from typing import Any

from mpcshare.sweep import toml_value as _package_value


def toml_value(v: Any) -> str:
    """One value in TOML's inline form (dates and times in ISO form, tables inline).

    Raises
    ------
    TypeError
        For a value TOML has no form for (None, an object).
    """
    if isinstance(v, dt.date | dt.time):  # dt.datetime is a dt.date
        return v.isoformat()
    if isinstance(v, list | tuple):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_package_value(str(k))} = {toml_value(x)}"
                               for k, x in v.items()) + "}"
    return _package_value(v)


def to_toml(doc: dict[str, Any], unrepresentable: str | None = None) -> str:
    """A TOML document of ``"key" = value`` lines, one per top-level key.

    Parameters
    ----------
    doc : dict
        The document.
    unrepresentable : str, optional
        Written in place of a value TOML cannot hold (an integer beyond 64 bits, which
        ``tomllib`` refuses to read back; None, an object); None: such a value raises.
    """
    lines = []
    for k, v in doc.items():
        if unrepresentable is None:
            text = toml_value(v)
        else:
            try:
                text = toml_value(v)
            except TypeError:
                text = unrepresentable
            if not _reads_back(text):
                text = unrepresentable
        lines.append(f"{_package_value(str(k))} = {text}\n")
    return "".join(lines)


@functools.lru_cache(maxsize=4096)
def _reads_back(text: str) -> bool:
    """Whether ``v = TEXT`` is TOML that ``tomllib`` reads (remembered: the fuzzers write the
    same untouched tables back thousands of times)."""
    try:
        tomllib.loads(f"v = {text}")
    except tomllib.TOMLDecodeError:
        return False
    return True


@functools.cache
def _parsed(text: str) -> dict[str, Any]:
    return tomllib.loads(text)


def parsed(text: str) -> dict[str, Any]:
    """``tomllib.loads(text)``, a fresh copy each call (parsed once: the fuzzers edit the same
    few documents thousands of times)."""
    return copy.deepcopy(_parsed(text))


def value_paths(node: Any, prefix: tuple = ()) -> list[tuple]:
    """Every key path in a document (tables and arrays entered), parents before children."""
    out = []
    items = node.items() if isinstance(node, dict) else enumerate(node)
    for k, v in items:
        out.append((*prefix, k))
        if isinstance(v, dict | list):
            out.extend(value_paths(v, (*prefix, k)))
    return out
