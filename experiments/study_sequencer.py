"""Study 2d (issue 6): the sequencer's backends on the same trials.

riccati (the paper's recursion), casadi (``qpsol`` with the osqp plugin), osqp and daqp solve
the same unconstrained problem (the scenarios' sequencer: Q_a = I, R_a = 1e-3 I, no bounds),
so they must give the same closed loop. Each trial of the sweeps
(``experiments/sweeps/sequencer_obstacles.toml``, ``sequencer_doorway.toml``: horizons 1 and
10 x 30 seeds on paper-obstacles and on paper-doorway) runs one seed with all four backends
one after the other in the same worker (:func:`compare_backends`) and records, for each
backend against riccati: the termination, the steps, the largest pose and increment
differences along the traces, the fallbacks, and the solve-time distribution (per-step wall
time of the sequencer's step, as ``solve_us`` in the trace). Local process pool (fork
start), into ``runs/sequencer.sqlite`` (resumable)::

    python experiments/study_sequencer.py figures
"""

from __future__ import annotations

import json
import math
import sys
from collections import defaultdict
from collections.abc import Iterable
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from mpcshare import plotting
from mpcshare._angles import wrap_angle
from mpcshare.atomic import atomic_write_text
from mpcshare.runner import simulate
from mpcshare.runspec import RunSpec
from mpcshare.sweep import Sweep, load_spec
from mpcshare.sweep.study import Study, md_table, store_timing, timing_text

NAME = "sequencer"
HERE = Path(__file__).resolve().parent
SPECS = (HERE / "sweeps" / "sequencer_obstacles.toml", HERE / "sweeps" / "sequencer_doorway.toml")
RUNS = HERE.parent / "runs"
WORKERS = 2
BACKENDS = ("riccati", "casadi", "osqp", "daqp")
#: Edges of the solve-time histogram in [us]: 100 log-spaced bins from 1 us to 100 ms (a
#: step outside is counted in the first or last bin).
EDGES_US = np.logspace(0.0, 5.0, 101)


def compare_backends(spec: RunSpec) -> dict[str, Any]:
    """One seed run with every backend of :data:`BACKENDS`; each compared with riccati.

    ``backend`` is ignored (all four run); ``horizon`` as for ``run_trial`` (the sweeps set
    ``sequencer.horizon`` instead).

    Returns
    -------
    dict
        riccati's ``summary.json``, plus ``cmp``: per backend ``termination``, ``steps``,
        ``same_outcome`` (termination and steps equal to riccati's), ``max_dpose_m`` (largest
        |(x, y)| difference from riccati's trace over the steps both have) and
        ``max_dtheta_rad``, ``max_du`` (largest |U - U_riccati| component), ``fallbacks``,
        ``solve_us_median``, ``solve_us_p99`` and ``hist`` (counts of per-step solve times in
        the bins :data:`EDGES_US`).
    """
    traces: dict[str, Any] = {}
    summaries: dict[str, dict[str, Any]] = {}
    for b in BACKENDS:
        res, s = simulate(replace(spec, backend=b))
        traces[b], summaries[b] = res, s
    ref = traces["riccati"]
    cmp: dict[str, Any] = {}
    for b in BACKENDS:
        res = traces[b]
        n = min(len(res.records), len(ref.records))
        dxy = np.hypot(res.column("x")[:n] - ref.column("x")[:n],
                       res.column("y")[:n] - ref.column("y")[:n])
        dth = np.abs(wrap_angle(res.column("theta")[:n] - ref.column("theta")[:n]))
        du = np.max(np.abs(np.column_stack([res.column(f"u_{a}")[:n] - ref.column(f"u_{a}")[:n]
                                            for a in ("x", "y", "theta")])), axis=1)
        solve = res.column("solve_us")
        s = summaries[b]
        cmp[b] = {
            "termination": s["termination"], "steps": s["steps"],
            "same_outcome": s["termination"] == summaries["riccati"]["termination"]
            and s["steps"] == summaries["riccati"]["steps"],
            "max_dpose_m": float(dxy.max()) if n else 0.0,
            "max_dtheta_rad": float(dth.max()) if n else 0.0,
            "max_du": float(du.max()) if n else 0.0,
            "fallbacks": s["sequencer"]["fallbacks"],
            "solve_us_median": s["sequencer"]["solve_us_median"],
            "solve_us_p99": s["sequencer"]["solve_us_p99"],
            "hist": np.histogram(np.clip(solve, EDGES_US[0], EDGES_US[-1]),
                                 bins=EDGES_US)[0].tolist(),
        }
    return {**summaries["riccati"], "cmp": cmp}


def quantile_from_hist(counts: np.ndarray, q: float) -> float:
    """The q-quantile of pooled solve times from histogram counts (geometric bin centre)."""
    c = np.cumsum(counts)
    if c[-1] == 0:
        return float("nan")
    i = int(np.searchsorted(c, q * c[-1]))
    return float(math.sqrt(EDGES_US[i] * EDGES_US[i + 1]))


def group_stats(rows: Iterable[dict[str, Any]], backend: str) -> dict[str, Any]:
    """One (scenario, horizon, backend) group: agreement with riccati and solve times."""
    rows = list(rows)
    p = f"cmp_{backend}_"
    hist = np.sum([json.loads(r[p + "hist"]) for r in rows], axis=0) if rows \
        else np.zeros(len(EDGES_US) - 1)
    med = np.array([r[p + "solve_us_median"] for r in rows], dtype=float)
    p99 = np.array([r[p + "solve_us_p99"] for r in rows], dtype=float)
    return {
        "n": len(rows),
        "same": sum(int(r[p + "same_outcome"]) for r in rows),
        "goal": sum(r[p + "termination"] == "goal" for r in rows),
        "max_dpose_m": max((r[p + "max_dpose_m"] for r in rows), default=float("nan")),
        "max_dtheta_rad": max((r[p + "max_dtheta_rad"] for r in rows), default=float("nan")),
        "max_du": max((r[p + "max_du"] for r in rows), default=float("nan")),
        "fallbacks": sum(int(r[p + "fallbacks"]) for r in rows),
        "median_of_medians_us": float(np.median(med)) if med.size else float("nan"),
        "median_p99_us": float(np.median(p99)) if p99.size else float("nan"),
        "max_p99_us": float(np.max(p99)) if p99.size else float("nan"),
        "pooled_p50_us": quantile_from_hist(hist, 0.5),
        "pooled_p99_us": quantile_from_hist(hist, 0.99),
        "steps": int(hist.sum()),
        "hist": hist,
        "medians": med,
    }


def main(out_dir: str | Path = "figures", quick: bool = False) -> dict[str, Any]:
    """Run both sweeps and write ``studies/sequencer.md`` and ``studies/sequencer.png``.

    Parameters
    ----------
    out_dir : str or Path
        The figures folder; the fragment and figure go to its ``studies/``.
    quick : bool
        A handful of trials, serially, into a temporary store (for the tests).

    Returns
    -------
    dict
        ``groups`` (one per scenario x horizon x backend), ``markdown``, ``figure``,
        ``reports``.
    """
    study = Study(NAME, out_dir, quick, runs=RUNS, workers=WORKERS)
    out = study.folder
    sweeps = [load_spec(p) for p in SPECS]
    if quick:
        sweeps = [replace(sweeps[1], seeds=(0,))]  # paper-doorway at M = 1 and 10, one seed
    rows: list[dict[str, Any]] = []
    reports = []
    timings: list[tuple[float, int]] = []
    with study:
        for sw in sweeps:
            r, rep = study.run(sw, compare_backends)
            rows += [{**x, "scenario_name": sw.scenario} for x in r]
            reports.append(rep)
            timings.append(store_timing(r))
    by: dict[tuple, list] = defaultdict(list)
    for r in rows:
        by[(r["scenario_name"], int(r["sequencer.horizon"]))].append(r)
    groups = [{"scenario": sc, "M": m, "backend": b, **group_stats(g, b)}
              for (sc, m), g in sorted(by.items()) for b in BACKENDS]
    fig = plotting.plot_solve_times(
        groups, EDGES_US,
        title="Sequencer step wall time per backend (same trials; 2 worker processes on a "
              "shared 2-core machine)")
    png = out / f"{NAME}.png"
    plotting.save_figure(fig, png)
    elapsed = study.elapsed()
    md = out / f"{NAME}.md"
    atomic_write_text(md, fragment(sweeps, groups, reports,
                                   (sum(t[0] for t in timings), max(t[1] for t in timings)),
                                   elapsed, quick))
    return {"groups": groups, "markdown": md, "figure": png, "reports": reports}


def fragment(sweeps: list[Sweep], groups: list[dict], reports: list,
             timing: tuple[float, int], elapsed: float, quick: bool) -> str:
    """The Markdown fragment of the study (figures/studies/sequencer.md)."""
    total = sum(r.total for r in reports)
    run = sum(r.run for r in reports)
    skipped = sum(r.skipped for r in reports)
    failed = sum(r.failed for r in reports)
    qp = [g for g in groups if g["backend"] != "riccati"]
    n_same = sum(g["same"] for g in qp)
    n_all = sum(g["n"] for g in qp)
    worst = max(qp, key=lambda g: g["max_dpose_m"]) if qp else None
    agree = (f"{n_same} of {n_all} QP-backend runs end as riccati's does (same termination "
             "and number of steps)")
    if worst is not None:
        agree += (f"; the largest position difference from riccati's trace is "
                  f"{worst['max_dpose_m']:.2g} m ({worst['backend']}, {worst['scenario']}, "
                  f"M = {worst['M']}), the largest heading difference "
                  f"{max(g['max_dtheta_rad'] for g in qp):.2g} rad and the largest increment "
                  f"difference {max(g['max_du'] for g in qp):.2g}, with "
                  f"{sum(g['fallbacks'] for g in qp)} fallbacks in all")
    lines = [
        "## Study: sequencer backends on the same trials (issue 6, 2d)",
        "",
        ("QUICK setting (a handful of trials): not the committed study. " if quick else "")
        + "riccati, casadi (qpsol + osqp), osqp and daqp on the same seeds of "
        + " and ".join(sw.scenario for sw in sweeps)
        + " (the scenarios as shipped: paper-doorway with tremor 0.08, paper-obstacles "
        "without), collaborative, unconstrained (Q_a = I, R_a = 1e-3 I, no bounds; osqp and "
        "casadi at eps 1e-6), horizons M = 1 and 10, "
        f"{len(sweeps[0].seeds)} seeds each; every trial runs the four backends one after the "
        "other in the same worker process. " + agree + ". Solve time is the wall time of "
        "the sequencer's whole step (prediction, solve, fallback) in [us], as the trace "
        "records it; riccati at constant prediction is a closed form (U_a = g (u_m - U_h)). "
        "Times were taken with 2 worker processes on a 2-core machine shared with other "
        "work: read them as relative, not as a benchmark (`mpcshare bench` is that).",
        "",
        timing_text(total, run, skipped, failed, *timing, elapsed)
        + ", each trial running the four backends"
        " (`python experiments/study_sequencer.py figures`; "
        "specs `experiments/sweeps/sequencer_obstacles.toml` and `sequencer_doorway.toml`, "
        "store `runs/sequencer.sqlite`).",
        "",
        f"![solve times](studies/{NAME}.png)",
        "",
        md_table(
            ["scenario", "M", "backend", "trials", "same outcome as riccati", "goal",
             "max \\|dpose\\| [m]", "max \\|dtheta\\| [rad]", "max \\|dU\\|", "fallbacks",
             "median solve [us] (pooled)", "median of per-trial medians [us]",
             "p99 solve [us] (pooled)", "median of per-trial p99 [us]",
             "max per-trial p99 [us]"],
            [[g["scenario"], g["M"], g["backend"], g["n"], g["same"], g["goal"],
              g["max_dpose_m"], g["max_dtheta_rad"], g["max_du"], g["fallbacks"],
              g["pooled_p50_us"], g["median_of_medians_us"], g["pooled_p99_us"],
              g["median_p99_us"], g["max_p99_us"]]
             for g in groups]),
        "",
        "Median and p99 (pooled) are read from a histogram of every step's time (100 "
        "log-spaced bins from 1 us to 100 ms, bin centres), so they are good to about 6 %.",
    ]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "figures")
