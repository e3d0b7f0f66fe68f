"""Plumbing shared by the sweep studies in ``experiments/study_*.py``.

A study runs a sweep with its own trial function (one that reads the trace, not only the
summary) into a resumable store, then reports from the store's rows: these are the steps
every study repeats.
"""

from __future__ import annotations

import concurrent.futures as cf
import math
import multiprocessing
from collections.abc import Iterable
from datetime import datetime
from pathlib import Path
from typing import Any

from mpcshare.markdown import fmt_value, md_table
from mpcshare.sweep.executor import default_window, run_sweep, trial_fn_name
from mpcshare.sweep.spec import Sweep
from mpcshare.sweep.store import Store

__all__ = [
    "fmt_value", "md_table", "run_study_sweep", "store_timing", "timing_text", "wilson_interval",
]


def run_study_sweep(sweep: Sweep, store_path: Path, fn: Any, workers: int) -> tuple[list, Any]:
    """Run ``sweep`` with trial function ``fn`` into ``store_path``; return (ok rows, report).

    ``workers > 1``: a process pool (fork start); otherwise serially in this process.
    """
    store_path.parent.mkdir(parents=True, exist_ok=True)
    with Store(store_path) as store:
        if workers > 1:
            ctx = multiprocessing.get_context("fork")
            with cf.ProcessPoolExecutor(workers, mp_context=ctx) as pool:
                rep = run_sweep(sweep, store, pool, trial_fn=fn,
                                max_in_flight=default_window(workers))
        else:
            rep = run_sweep(sweep, store, None, trial_fn=fn)
        spec_hash = sweep.with_trial(trial_fn_name(fn)).spec_hash
        rows = [r for r in store.rows(spec_hash) if r["status"] == "ok"]
    return rows, rep


def store_timing(rows: Iterable[dict[str, Any]]) -> tuple[float, int]:
    """(seconds from the first trial's start to the last one's finish, worker processes).

    Read from the store's ``started``, ``finished`` and ``worker`` columns, so it tells how
    long the sweep's trials took when they ran, even when this run took them all from the
    store.
    """
    rows = [r for r in rows if r.get("started") and r.get("finished")]
    if not rows:
        return 0.0, 0
    start = min(datetime.fromisoformat(r["started"]) for r in rows)
    end = max(datetime.fromisoformat(r["finished"]) for r in rows)
    return (end - start).total_seconds(), len({r["worker"] for r in rows})


def timing_text(total: int, run: int, skipped: int, failed: int, span: float, workers: int,
                elapsed: float) -> str:
    """How long the study took: its trials (as the store records them) and this invocation."""
    return (f"{total} trials ({failed} failed) ran in {span:.0f} s on {workers} worker "
            f"process{'es' if workers != 1 else ''} (first trial's start to last trial's "
            f"finish, from the store); this invocation ran {run} of them ({skipped} taken "
            f"from the store) and took {elapsed:.0f} s, figures included")


#: The standard normal's 97.5 % quantile (a two-sided 95 % interval).
Z95 = 1.959963984540054


def wilson_interval(k: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion.

    Parameters
    ----------
    k : int
        Successes, 0 <= k <= n.
    n : int
        Trials (n = 0 gives the uninformative interval (0, 1)).
    z : float
        Normal quantile of the two-sided level (1.96: 95 %).

    Returns
    -------
    (float, float)
        ``(p~ - h, p~ + h)`` with ``p~ = (k + z^2/2) / (n + z^2)`` and
        ``h = z sqrt(k (n - k) / n + z^2 / 4) / (n + z^2)`` (Wilson 1927).
    """
    if n <= 0:
        return 0.0, 1.0
    if not 0 <= k <= n:
        raise ValueError(f"need 0 <= k <= n, got k={k}, n={n}")
    z2 = z * z
    centre = (k + z2 / 2.0) / (n + z2)
    half = z * math.sqrt(k * (n - k) / n + z2 / 4.0) / (n + z2)
    return max(0.0, centre - half), min(1.0, centre + half)
