"""``mpcshare bench``: medians and p99 of every layer's hot path, and the sequencer backends.

Each area has a module here with ``run(quick: bool) -> list[dict]`` returning rows
``{"name", "backend", "M", "constrained", "median_us", "p99_us"}``. The machine is noisy:
compare ratios measured in one run, not figures from different runs.
"""

from __future__ import annotations

import importlib
import sys
import time
from collections.abc import Callable
from typing import Any

SECTIONS = ("world", "execution", "human", "deliberative", "sequencer", "loop", "predictive",
            "node", "ros", "ros2", "recordings")


def measure(fn: Callable[[], Any], repeat: int, warmup: int = 20) -> tuple[float, float]:
    """Median and p99 wall time of ``fn()`` in [us] over ``repeat`` calls."""
    import numpy as np

    for _ in range(warmup):
        fn()
    ts = np.empty(repeat)
    clock = time.perf_counter_ns
    for i in range(repeat):
        t0 = clock()
        fn()
        ts[i] = clock() - t0
    ts /= 1000.0
    return float(np.median(ts)), float(np.percentile(ts, 99))


def row(name: str, median_us: float, p99_us: float, backend: str | None = None,
        M: int | None = None, constrained: bool | None = None) -> dict[str, Any]:
    """One benchmark row in the ``--json`` schema."""
    return {"name": name, "backend": backend, "M": M, "constrained": constrained,
            "median_us": round(median_us, 3), "p99_us": round(p99_us, 3)}


def format_table(rows: list[dict[str, Any]]) -> str:
    """The rows as a Markdown table."""
    from mpcshare.markdown import md_table

    cells = [[r["name"], r.get("backend") or "", "" if r.get("M") is None else str(r["M"]),
              "" if r.get("constrained") is None else ("yes" if r["constrained"] else "no"),
              f"{r['median_us']:.1f}", f"{r['p99_us']:.1f}"] for r in rows]
    return md_table(["name", "backend", "M", "constrained", "median [us]", "p99 [us]"], cells,
                    cell=str, align="llllrr")


def run_sections(sections: list[str], quick: bool) -> list[dict[str, Any]]:
    """The rows of the named sections (one unavailable for want of an extra is skipped)."""
    rows: list[dict[str, Any]] = []
    for name in sections:
        try:
            mod = importlib.import_module(f"mpcshare.bench.{name}")
        except ImportError as e:
            print(f"bench: section {name} unavailable: {e}", file=sys.stderr)
            continue
        print(f"bench: {name} ...", file=sys.stderr, flush=True)
        rows.extend(mod.run(bool(quick)))
    return rows
