"""Study 2d (issue 6): the sequencer's backends on the same trials.

riccati (the paper's recursion), casadi (``qpsol`` with the osqp plugin), osqp and daqp solve
the same unconstrained problem (the scenarios' sequencer: Q_a = I, R_a = 1e-3 I, no bounds),
so they must give the same closed loop. Each trial of the sweeps
(``experiments/sweeps/sequencer_obstacles.toml``, ``sequencer_doorway.toml``: horizons 1 and
10 x 30 seeds on paper-obstacles and on paper-doorway) runs one seed with all four backends
one after the other in the same worker (:func:`mpcshare.sweep.trials.compare_backends`) and
records, for each backend against riccati: the termination, the steps, the largest pose and
increment differences along the traces, the fallbacks, and the solve-time distribution
(per-step wall time of the sequencer's step, as ``solve_us`` in the trace). Local process pool (fork
start), into ``runs/sequencer.sqlite`` (resumable)::

    python experiments/study_sequencer.py figures
"""

from __future__ import annotations

import sys
from dataclasses import replace
from pathlib import Path
from typing import Any

from mpcshare import plotting
from mpcshare.sweep import Sweep, load_spec
from mpcshare.sweep.cells import backend_group
from mpcshare.sweep.study import Study, group_rows, md_table, timing_text
from mpcshare.sweep.trials import BACKENDS, EDGES_US, compare_backends

NAME = "sequencer"
HERE = Path(__file__).resolve().parent
SPECS = (HERE / "sweeps" / "sequencer_obstacles.toml", HERE / "sweeps" / "sequencer_doorway.toml")
RUNS = HERE.parent / "runs"
WORKERS = 2


def main(out_dir: str | Path = "figures", quick: bool = False) -> dict[str, Any]:
    """Run both sweeps and write ``studies/sequencer.md`` and ``studies/sequencer.png``.

    ``out_dir`` and ``quick`` as every study takes them
    (:class:`~mpcshare.sweep.study.Study`). Returns ``groups`` (one per scenario x horizon x
    backend), ``markdown``, ``figure``, ``reports``.
    """
    study = Study(NAME, out_dir, quick, runs=RUNS, workers=WORKERS)
    sweeps = [load_spec(p) for p in SPECS]
    if quick:
        sweeps = [replace(sweeps[1], seeds=(0,))]  # paper-doorway at M = 1 and 10, one seed
    with study:
        rows, reports, timing = study.run_each(sweeps, compare_backends)
    runs = group_rows(rows, lambda r: (r["scenario_name"], int(r["sequencer.horizon"])),
                      ("scenario", "M"), lambda g: {"rows": g})
    groups = [{"scenario": c["scenario"], "M": c["M"], "backend": b,
               **backend_group(c["rows"], b)} for c in runs for b in BACKENDS]
    fig = plotting.plot_solve_times(
        groups, EDGES_US,
        title="Sequencer step wall time per backend (same trials; 2 worker processes on a "
              "shared 2-core machine)")
    png = study.png
    plotting.save_figure(fig, png)
    md = study.write(fragment(sweeps, groups, reports, timing, study.elapsed(), quick))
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
