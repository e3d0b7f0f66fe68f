"""Throughput of the sweep executors: serial, a process pool and a Dask LocalCluster.

Runs the same sweep (``--trials`` trials of ``paper-obstacles``) into a fresh store per run
and prints trials/s and the parallel efficiency ``T_serial / (workers * T_parallel)``, best
of ``--repeat`` runs (the machine may be shared), and the median over the repeats of the
Dask / pool ratio of two runs made back to back (less exposed to the machine's drift), in
an order that alternates from one repeat to the next.
``--trial busy`` is a stand-in that burns about 40 ms of one core
(:func:`mpcshare.sweep.testing.busy_trial`); ``--trial sleepy`` sleeps 0.2 s and needs no
CPU, so it measures the machinery alone even on a busy machine; ``--trial real`` runs the
closed loop (set ``--t-max`` to bound each run). Starting the pool or the cluster (until
every worker has run a task) is timed apart from the sweep. Example::

    python experiments/sweeps/bench_executors.py --trial busy --trials 200 --workers 2
"""

from __future__ import annotations

import argparse
import importlib
import statistics
import tempfile
import time
from pathlib import Path

from mpcshare.sweep import (
    Store,
    dask_executor,
    default_window,
    process_pool,
    run_sweep,
    spec_from_dict,
)


def _sweep(trial: str, n: int, t_max: float | None):
    doc: dict = {"scenario": "paper-obstacles", "seeds": n // 10,
                 "grid": {"mediator.C": [round(0.1 * i, 1) for i in range(1, 11)]}}
    if trial in ("busy", "sleepy"):
        doc["trial"] = f"mpcshare.sweep.testing:{trial}_trial"
    if t_max is not None:
        doc["set"] = {"sim.t_max": t_max}
    return spec_from_dict(doc, "<bench>")


def _warm(module: str) -> None:
    importlib.import_module("mpcshare.sweep.executor")
    importlib.import_module(module)
    time.sleep(0.5)  # long enough that each worker gets one


def _ready(ex, slots: int, module: str) -> None:
    """Wait until every worker is up and has imported the trial's module."""
    futures = [ex.submit(_warm, module) for _ in range(slots)]
    for f in futures:
        f.result()


def _time(kind: str, sweep, workers: int, tmp: Path) -> tuple[float, float]:
    """(start-up, run) times in [s]: starting the executor, then the sweep itself."""
    db = tmp / f"{kind}-{time.monotonic_ns()}.sqlite"
    t0 = time.perf_counter()
    with Store(db) as store:
        if kind == "serial":
            t1 = time.perf_counter()
            report = run_sweep(sweep, store, progress=False)
        else:
            module = sweep.trial.partition(":")[0]
            pool = process_pool(workers, [module]) if kind == "pool" \
                else dask_executor("local", workers)
            with pool as (ex, slots):
                _ready(ex, slots, module)
                t1 = time.perf_counter()
                report = run_sweep(sweep, store, ex, max_in_flight=default_window(slots),
                                   progress=False)
    t2 = time.perf_counter()
    assert report.run == sweep.n_trials() and report.failed == 0, report.failures[:3]
    return t1 - t0 - (0.5 if kind != "serial" else 0.0), t2 - t1


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trial", choices=["busy", "sleepy", "real"], default="busy")
    ap.add_argument("--trials", type=int, default=200)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--t-max", type=float, default=None, help="sim.t_max of each run [s]")
    args = ap.parse_args(argv)
    sweep = _sweep(args.trial, args.trials, args.t_max)
    best: dict[str, tuple[float, float]] = {}
    paired: list[float] = []
    with tempfile.TemporaryDirectory() as d:
        for i in range(args.repeat):
            this: dict[str, float] = {}
            # The order alternates: on a shared VM, whatever runs last after a long busy
            # stretch may run throttled, and a fixed order would charge that to one kind.
            order = ("serial", "pool", "dask") if i % 2 == 0 else ("dask", "pool", "serial")
            for kind in order:
                start, run = _time(kind, sweep, args.workers, Path(d))
                this[kind] = run
                old = best.get(kind, (float("inf"), float("inf")))
                best[kind] = (min(old[0], start), min(old[1], run))
            paired.append(this["dask"] / this["pool"])
    n = sweep.n_trials()
    print(f"{n} trials ({args.trial}), {args.workers} workers, best of {args.repeat}; "
          "efficiency = T_serial / (workers x T)")
    ser = best["serial"][1]
    for kind, (start, run) in best.items():
        eff = "" if kind == "serial" else (
            f"  efficiency {ser / (args.workers * run):.0%} running, "
            f"{ser / (args.workers * (start + run)):.0%} with start-up")
        print(f"  {kind:<7} start {start:5.2f} s  run {run:6.2f} s  {n / run:7.1f} trials/s{eff}")
    print(f"  dask / pool run time: {best['dask'][1] / best['pool'][1]:.2f}, with start-up: "
          f"{sum(best['dask']) / sum(best['pool']):.2f}; median of the paired run-time "
          f"ratios: {statistics.median(paired):.2f} "
          f"({', '.join(f'{r:.2f}' for r in paired)})")

if __name__ == "__main__":
    main()
