"""Markdown tables: the one writer behind every table mpcshare prints or writes.

``figures/README.md``, the studies' ``figures/studies/*.md``, ``mpcshare bench`` and the
README's list of ``--set`` keys all come out of :func:`md_table`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import Any

__all__ = ["dict_table", "fmt_value", "md_table"]


def fmt_value(v: Any, digits: int = 3) -> str:
    """A table cell: floats to ``digits`` significant digits, NaN as ``-``."""
    if isinstance(v, float):
        return "-" if math.isnan(v) else f"{v:.{digits}g}"
    return str(v)


def md_table(
    header: Sequence[str],
    rows: Iterable[Sequence[Any]],
    cell: Callable[[Any], str] = fmt_value,
    align: Sequence[str] | None = None,
) -> str:
    """A Markdown table.

    Parameters
    ----------
    header : sequence of str
        The column names.
    rows : iterable of sequences
        One sequence of cell values per row.
    cell : callable
        Turns a value into its cell's text (default :func:`fmt_value`: floats to 3
        significant digits, NaN as ``-``).
    align : sequence of str, optional
        Per column ``"l"`` (the default ``---``) or ``"r"`` (``---:``).
    """
    marks = ["---:" if a == "r" else "---" for a in (align or ["l"] * len(header))]
    out = ["| " + " | ".join(header) + " |", "|" + "".join(m + "|" for m in marks)]
    out += ["| " + " | ".join(cell(v) for v in r) + " |" for r in rows]
    return "\n".join(out)


def dict_table(rows: Sequence[Mapping[str, Any]], cell: Callable[[Any], str] = fmt_value) -> str:
    """A Markdown table of dict rows, with the first row's keys as its columns ("" if none).

    A key a later row lacks is an empty cell.
    """
    if not rows:
        return ""
    cols = list(rows[0])
    return md_table(cols, ([r.get(c, "") for c in cols] for r in rows), cell)
