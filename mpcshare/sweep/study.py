"""The skeleton every sweep study in ``experiments/study_*.py`` shares.

A study runs a sweep with its own trial function (one that reads the trace, not only the
summary; :mod:`mpcshare.analysis` computes what it reads) into a resumable store, then
reports from the store's rows. :class:`Study` holds the steps every study repeats: its
output files (``studies/NAME.md`` and ``NAME.png``), its store (``runs/NAME.sqlite``, or a
temporary one in the quick setting), its workers (serial when quick) and its clock::

    with Study("tremor", out_dir, quick, runs=RUNS, workers=2) as st:
        rows, rep = st.run(sweep, tremor_trial)
        ...                                   # group rows, draw the figure into st.png
        st.write(fragment(..., st.elapsed(), quick))
"""

from __future__ import annotations

import concurrent.futures as cf
import json
import multiprocessing
import sys
import tempfile
import time
from collections import defaultdict
from collections.abc import Callable, Iterable, Sequence
from dataclasses import replace
from datetime import datetime
from pathlib import Path
from typing import Any

from mpcshare.analysis import wilson_interval
from mpcshare.markdown import fmt_value, md_table
from mpcshare.sweep.executor import default_window, run_sweep
from mpcshare.sweep.spec import Sweep, Trial
from mpcshare.sweep.store import Store
from mpcshare.sweep.trialfn import trial_fn_name

__all__ = [
    "Study", "by_trial", "fmt_value", "from_json", "group_rows", "md_table", "narrow",
    "realdata_present", "revisions_text", "run_study_sweep", "store_timing", "study_options",
    "timing_text", "wilson_interval",
]


class Study:
    """One study's run: output files, store, workers and clock (see the module docstring).

    Parameters
    ----------
    name : str
        The study's name: ``studies/NAME.md``, ``studies/NAME.png``, ``runs/NAME.sqlite``.
    out_dir : str or Path
        The figures folder (its ``studies/`` is created).
    quick : bool
        A handful of trials for the tests: serially, into a temporary store.
    runs : Path
        The folder of the resumable stores.
    workers : int
        Worker processes of a full run.
    """

    def __init__(self, name: str, out_dir: str | Path, quick: bool, runs: Path,
                 workers: int = 2) -> None:
        self.name, self.quick = name, bool(quick)
        self.folder = Path(out_dir) / "studies"
        self.runs = Path(runs)
        self.workers = 1 if quick else int(workers)
        self._tmp: tempfile.TemporaryDirectory[str] | None = None
        self._t0 = time.perf_counter()

    def __enter__(self) -> Study:
        self.folder.mkdir(parents=True, exist_ok=True)
        if self.quick:
            self._tmp = tempfile.TemporaryDirectory()
        return self

    def __exit__(self, *exc: object) -> None:
        if self._tmp is not None:
            self._tmp.cleanup()
            self._tmp = None

    @property
    def store(self) -> Path:
        """The study's SQLite store (a temporary one in the quick setting)."""
        where = Path(self._tmp.name) if self._tmp is not None else self.runs
        return where / f"{self.name}.sqlite"

    @property
    def png(self) -> Path:
        """The study's figure, ``studies/NAME.png``."""
        return self.folder / f"{self.name}.png"

    @property
    def md(self) -> Path:
        """The study's Markdown fragment, ``studies/NAME.md``."""
        return self.folder / f"{self.name}.md"

    def run(self, sweep: Sweep, fn: Any) -> tuple[list, Any]:
        """Run ``sweep`` with the trial function ``fn``; return (ok rows, report)."""
        return run_study_sweep(sweep, self.store, fn, self.workers)

    def run_each(self, sweeps: Sequence[Sweep], fn: Any
                 ) -> tuple[list[dict[str, Any]], list[Any], tuple[float, int]]:
        """Run several sweeps with ``fn``: (ok rows, reports, timing).

        Each row is tagged ``scenario_name`` (its sweep's scenario); the timing is theirs
        together (trial seconds summed, the most workers), as :func:`timing_text` takes it.
        """
        rows: list[dict[str, Any]] = []
        reports, timings = [], []
        for sw in sweeps:
            r, rep = self.run(sw, fn)
            rows += [{**x, "scenario_name": sw.scenario} for x in r]
            reports.append(rep)
            timings.append(store_timing(r))
        return rows, reports, (sum(t[0] for t in timings), max(t[1] for t in timings))

    def elapsed(self) -> float:
        """Seconds since the study was made (figures included, when asked last)."""
        return time.perf_counter() - self._t0

    def write(self, text: str) -> Path:
        """Write the fragment, whole or not at all; return its path."""
        from mpcshare.atomic import atomic_write_text

        atomic_write_text(self.md, text)
        return self.md


def study_options(argv: Sequence[str], workers: int) -> dict[str, Any]:
    """A sweep study's command line as ``main``'s keywords (the scripts' shared options).

    ``[OUT_DIR] [--quick] [--report] [--workers=N] [--schemes=A,B]``: ``out_dir`` (default
    ``figures``), ``quick``, ``run`` (False with ``--report``), ``workers`` (default
    ``workers``) and ``only`` (the schemes named, or None for all).
    """
    args = [a for a in argv if not a.startswith("--")]
    return {
        "out_dir": args[0] if args else "figures",
        "quick": "--quick" in argv,
        "run": "--report" not in argv,
        "workers": next((int(a.split("=")[1]) for a in argv if a.startswith("--workers=")),
                        workers),
        "only": next((tuple(a.split("=", 1)[1].split(",")) for a in argv
                      if a.startswith("--schemes=")), None),
    }


def realdata_present(study: str, folder: Path, what: str) -> bool:
    """Whether ``folder``, the real recordings a study reads, is there.

    If not, one line on stderr says the study ``study`` is skipped (``what`` is read from
    there).
    """
    if folder.is_dir():
        return True
    print(f"{study}: skipped: {folder} not found ({what} read from there; a fresh clone has "
          "no ../shared/)", file=sys.stderr)
    return False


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


def group_rows(rows: Iterable[dict[str, Any]], key: Callable[[dict[str, Any]], tuple],
               names: Sequence[str], stats: Callable[[list[dict[str, Any]]], dict[str, Any]],
               order: Callable[[tuple], Any] | None = None) -> list[dict[str, Any]]:
    """A study's cells: its rows grouped by ``key``, one dict per group.

    Parameters
    ----------
    rows : iterable of dict
        The store's rows.
    key : callable
        ``key(row) -> tuple``: the group's fields (hashable, one per name).
    names : sequence of str
        The fields' names in each cell.
    stats : callable
        ``stats(group's rows) -> dict``, e.g. one of :mod:`mpcshare.sweep.cells`.
    order : callable, optional
        ``order(key) -> sort key`` of the cells (default: the key itself).

    Returns
    -------
    list of dict
        ``{name: field, ..., **stats(rows)}`` per group, sorted.
    """
    groups: dict[tuple, list[dict[str, Any]]] = defaultdict(list)
    for r in rows:
        groups[key(r)].append(r)
    items = sorted(groups.items(), key=lambda kv: kv[0] if order is None else order(kv[0]))
    return [{**dict(zip(names, k, strict=True)), **stats(g)} for k, g in items]


def narrow(sweep: Sweep, grid: dict[str, Sequence[Any]] | None = None,
           seeds: Sequence[int] | None = None) -> Sweep:
    """The sweep on fewer values (a quick setting): ``grid`` replaces those keys' values."""
    out = replace(sweep, grid={**sweep.grid, **{k: tuple(v) for k, v in (grid or {}).items()}})
    return out if seeds is None else replace(out, seeds=tuple(seeds))


def from_json(text: Any) -> Any:
    """A store's JSON column as Python (lists are stored as JSON text)."""
    return json.loads(text) if isinstance(text, str) else text


def by_trial(sweep: Sweep, rows: Iterable[dict[str, Any]]) -> list[tuple[Trial, dict[str, Any]]]:
    """Each trial of ``sweep`` (in its order) with its ``ok`` row of the store.

    ``rows`` may hold other sweeps' rows too (those of :func:`mpcshare.sweep.scenes.run_sweeps`):
    a row is found by its trial key.

    Raises
    ------
    KeyError
        If a trial has no ``ok`` row.
    """
    ok = {r["trial_key"]: r for r in rows if r["status"] == "ok"}
    return [(t, ok[t.key]) for t in sweep.trials()]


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


def revisions_text(rows: Iterable[dict[str, Any]], series_of: Callable[[dict[str, Any]], str]
                   ) -> str:
    """Which code ran the rows: per series, the count per git revision (``git_rev``, short).

    A revision run from a checkout whose tracked files differed from it (``git_dirty``) is
    marked ``+dirty``. Series in the order first met.
    """
    per: dict[str, dict[str, int]] = defaultdict(lambda: defaultdict(int))
    for r in rows:
        rev = str(r.get("git_rev") or "unknown")[:7] + ("+dirty" if r.get("git_dirty") else "")
        per[series_of(r)][rev] += 1
    return "; ".join(f"`{s}` " + ", ".join(f"{n} at {rev}" for rev, n in sorted(revs.items()))
                     for s, revs in per.items())
