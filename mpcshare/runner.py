"""A run and what it leaves: :func:`simulate`, :func:`summarize`, ``trace.csv``, ``summary.json``.

``mpcshare run SCENARIO --out DIR`` (:mod:`mpcshare.cli.run`) writes ``DIR/trace.csv`` (one
row per step, the columns of :class:`~mpcshare.loop.StepRecord`) and ``DIR/summary.json``
(:func:`summarize`) with :func:`write_outputs`, whole or not at all
(:mod:`mpcshare.atomic`). :func:`run_trial` is a sweep's unit: one run's summary.
"""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from mpcshare.analysis import (
    alpha_total_variation,
    direction_reversals,
    mean_intervention,
    time_stalled,
)
from mpcshare.atomic import atomic_write_files
from mpcshare.errors import InputError
from mpcshare.loop import TRACE_COLUMNS, RunResult
from mpcshare.runspec import RunSpec
from mpcshare.scenario import Scenario

#: The keys of summary.json, in order (a contract: other tools read them).
SUMMARY_KEYS = (
    "scenario", "mode", "seed", "termination", "reached_goal", "collided", "fell", "steps",
    "sim_time_s", "wall_time_s", "min_clearance_m", "path_length_m", "mean_alpha",
    "max_alpha", "correction_fraction", "alpha_total_variation", "mean_intervention_m",
    "final_pose", "sequencer",
)


def _finite(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def summarize(res: RunResult) -> dict[str, Any]:
    """The summary of a run (``summary.json``).

    ``min_clearance_m`` is the least distance from the footprint to a positive obstacle over
    the run (0 on contact); ``correction_fraction`` the fraction of steps in the correction
    phase; ``mean_alpha`` / ``max_alpha`` over all steps; ``alpha_total_variation`` and
    ``mean_intervention_m`` as :func:`mpcshare.analysis.alpha_total_variation` and
    :func:`mpcshare.analysis.mean_intervention` compute them; ``scheme`` the scenario's
    (:mod:`mpcshare.schemes`); ``plan_fallbacks`` the predictive sequencer's fallback steps
    (the previous plan shifted, or the stop; None when the scheme's layers are not
    predictive); ``direction_reversals`` and ``time_stalled_s`` as
    :func:`mpcshare.analysis.direction_reversals` and :func:`mpcshare.analysis.time_stalled`
    compute them from the trace's ``v``, ``omega`` and U_h (the sign changes of v outside a
    1 cm/s dead band; the time with |v| < 1 cm/s and |omega| < 0.05 rad/s while the person's
    U_h asks for at least one of those, over the run's steps).
    """
    recs = res.records
    n = len(recs)
    alpha = np.array([r.alpha for r in recs]) if n else np.zeros(0)
    final_pose = res.final_pose.tolist()
    xy = np.array([[r.x, r.y] for r in recs] + [final_pose[:2]])
    path = float(np.sum(np.hypot(*np.diff(xy, axis=0).T))) if len(xy) > 1 else 0.0
    clear = [r.clearance for r in recs]
    if res.termination == "collision":
        clear.append(0.0)
    solve = np.array([r.solve_us for r in recs]) if n else np.zeros(1)
    sim_time = n * res.scenario.sim.T
    out: dict[str, Any] = {
        "scenario": res.scenario.name,
        "mode": res.mode,
        "seed": res.seed,
        "termination": res.termination,
        "reached_goal": res.termination == "goal",
        "collided": res.termination == "collision",
        "fell": res.termination == "fall",
        "steps": n,
        "sim_time_s": sim_time,
        "wall_time_s": res.wall_time_s,
        "min_clearance_m": _finite(min(clear)) if clear else None,
        "path_length_m": path,
        "mean_alpha": float(alpha.mean()) if n else 0.0,
        "max_alpha": float(alpha.max()) if n else 0.0,
        "correction_fraction": (
            float(np.mean([r.phase == "correction" for r in recs])) if n else 0.0
        ),
        "alpha_total_variation": alpha_total_variation(alpha),
        "mean_intervention_m": mean_intervention([(r.u_x, r.u_y) for r in recs],
                                                 [(r.uh_x, r.uh_y) for r in recs]),
        "final_pose": [float(v) for v in final_pose],
        "sequencer": {
            "backend": res.backend,
            "horizon": res.horizon,
            "fallbacks": res.fallbacks,
            "solve_us_median": float(np.median(solve)),
            "solve_us_p99": float(np.percentile(solve, 99)),
        },
    }
    if res.hit is not None:
        out["hit"] = res.hit
    if res.fault is not None:
        out["fault"] = res.fault
    if res.protective_stops is not None:  # the protective stop is on
        out["protective_stops"] = res.protective_stops
    out["scheme"] = res.scenario.scheme
    out["plan_fallbacks"] = res.plan_fallbacks
    T = res.scenario.sim.T
    out["direction_reversals"] = direction_reversals([r.v for r in recs])
    out["time_stalled_s"] = time_stalled(
        [r.v for r in recs], [r.omega for r in recs],
        [math.hypot(r.uh_x, r.uh_y) / T for r in recs], [r.uh_theta / T for r in recs], T)
    return out


def simulate(
    spec: RunSpec | str | Path | Scenario,
    mode: str = "collaborative",
    seed: int = 0,
    overrides: Sequence[str] = (),
    backend: str | None = None,
    horizon: int | None = None,
    progress: Callable[[int, int], Any] | None = None,
) -> tuple[RunResult, dict[str, Any]]:
    """Run one :class:`~mpcshare.runspec.RunSpec` to its end; return the result and summary.

    ``spec`` is a RunSpec, or the scenario of one built from the other arguments. Bad
    input raises :class:`~mpcshare.errors.InputError` (:meth:`RunSpec.make_loop`).
    ``progress(steps_done, most_steps)`` is called after each step (``most_steps``: t_max
    over T, where a timeout ends the run).
    """
    if not isinstance(spec, RunSpec):
        spec = RunSpec(spec, mode, seed, tuple(overrides), backend, horizon)
    loop = spec.make_loop()
    if progress is None:
        res = loop.run()
    else:
        most = int(math.ceil(loop.scenario.sim.t_max / loop.T - 1e-9))
        done = iter(range(1, 1 << 62))
        res = loop.run(on_step=lambda _: progress(next(done), most))
    return res, summarize(res)


def run_trial(spec: RunSpec) -> dict[str, Any]:
    """Run one trial and return its summary (exactly ``summary.json``): the sweep's unit."""
    return simulate(spec)[1]


def trace_csv(res: RunResult) -> str:
    """The run's records as CSV text with a header of :data:`TRACE_COLUMNS`."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(TRACE_COLUMNS)
    for r in res.records:
        row = []
        for name in TRACE_COLUMNS:
            v = getattr(r, name)
            if isinstance(v, bool):
                row.append(int(v))
            elif isinstance(v, float):
                v = float(v)  # numpy floats repr as np.float64(...)
                row.append(repr(v) if math.isfinite(v) else str(v))
            else:
                row.append(v)
        w.writerow(row)
    return buf.getvalue()


def write_outputs(out_dir: str | Path, res: RunResult, summary: dict[str, Any]) -> None:
    """Write ``trace.csv`` and ``summary.json`` into ``out_dir``, whole or not at all.

    Both are written to temporary files first; then the old summary is removed, the trace
    renamed into place and the summary last: ``summary.json`` is the commit marker, so a
    folder never holds a summary that does not belong to its trace. A failing write
    (disk full, read-only folder) raises :class:`~mpcshare.atomic.OutputError` (an OSError
    naming the file).
    """
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise InputError(str(out_dir), "--out", f"cannot create folder: {e.strerror}") from None
    atomic_write_files([(out / "trace.csv", trace_csv(res)),
                        (out / "summary.json", json.dumps(summary, indent=2) + "\n")])


def summary_row(s: dict[str, Any]) -> dict[str, Any]:
    """The columns of a summary shown in figures/README.md tables."""
    return {
        "mode": s["mode"], "seed": s["seed"], "termination": describe(s),
        "steps": s["steps"], "sim time [s]": s["sim_time_s"], "path [m]": s["path_length_m"],
        "min clearance [m]": s["min_clearance_m"], "mean alpha": s["mean_alpha"],
        "max alpha": s["max_alpha"], "correction fraction": s["correction_fraction"],
    }


def run_label(summary: dict[str, Any], *extra: str) -> str:
    """Which run a summary is, for a console line.

    ``paper-obstacles [collaborative, paper scheme, seed 0]``: the scheme is named, since
    the scenario's name alone does not say which one ran.
    """
    scheme = summary.get("scheme")
    parts = [summary["mode"], *([f"{scheme} scheme"] if scheme else []),
             f"seed {summary['seed']}", *extra]
    return f"{summary['scenario']} [{', '.join(parts)}]"


def describe(summary: dict[str, Any]) -> str:
    """How a run ended, as people read it: ``collision (C)``, ``goal``, ``fall (B)``."""
    hit = summary.get("hit")
    return summary["termination"] + (f" ({hit})" if hit is not None else "")
