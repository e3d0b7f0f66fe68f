"""The studies' trial functions: one run's ``summary.json`` plus what its trace says.

Each takes the :class:`~mpcshare.runspec.RunSpec` a sweep gives its trial function and
returns a dict (nested dicts become ``_``-joined store columns); the trace analysis is
:mod:`mpcshare.analysis`'s. They live in the package, not in ``experiments/``, so that a
worker process, a test and a spec's ``trial = "mpcshare.sweep.trials:NAME"`` all find the
same function under one name (a trial's key records it).
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np

from mpcshare._angles import wrap_angle
from mpcshare.analysis import band_energies, disagreement, door_pass_time, stop_after_fault
from mpcshare.runner import simulate
from mpcshare.runspec import RunSpec
from mpcshare.sequencer import first_step_gain

#: The door's obstacle id in paper-doorway (and the doorway study's scenes).
DOOR = "door"
#: ``fault_kind`` of a trial without a fault (the baseline of the faults study).
NO_FAULT = "none"
#: The signals whose band energies the tremor study compares: U_h, U and the blend U_m.
TREMOR_SIGNALS = ("uh", "u", "um")
#: The backends :func:`compare_backends` runs, the reference (riccati) first.
BACKENDS = ("riccati", "casadi", "osqp", "daqp")
#: Edges of the solve-time histogram in [us]: 100 log-spaced bins from 1 us to 100 ms (a
#: step outside is counted in the first or last bin).
EDGES_US = np.logspace(0.0, 5.0, 101)


def arbitration_trial(spec: RunSpec) -> dict[str, Any]:
    """One trial: ``summary.json`` plus the disagreement between U and U_h.

    :func:`mpcshare.analysis.disagreement`: ``disagreement_mm``, ``disagreement_mrad``,
    ``disagreement_corr_mm`` and ``step_mm``.
    """
    res, summary = simulate(spec)
    return {**summary, **disagreement(res)}


def door_trial(spec: RunSpec) -> dict[str, Any]:
    """One trial: ``summary.json`` plus the time to pass the door.

    ``pass_time_s``: :func:`mpcshare.analysis.door_pass_time` (None if never), and
    ``crossed_door`` (bool).
    """
    res, summary = simulate(spec)
    t_pass = door_pass_time(res, DOOR)
    return {**summary, "pass_time_s": t_pass, "crossed_door": t_pass is not None}


def fault_trial(spec: RunSpec) -> dict[str, Any]:
    """One trial with one injected fault: ``summary.json`` plus the stop it led to.

    :func:`mpcshare.analysis.stop_after_fault`; a trial without a fault (the baseline) has
    ``fault_kind`` :data:`NO_FAULT` and None for the rest.
    """
    res, summary = simulate(spec)
    stop = stop_after_fault(res)
    if stop["fault_kind"] is None:  # the baseline: the same seed without a fault
        stop["fault_kind"] = NO_FAULT
    return {**summary, **stop}


def tremor_trial(spec: RunSpec) -> dict[str, Any]:
    """One trial: ``summary.json`` plus, under ``band``, the band energies of U_h, U and U_m.

    :func:`mpcshare.analysis.band_energies`, with the sequencer's first-step gain g
    (:func:`mpcshare.sequencer.first_step_gain`, x axis).
    """
    res, summary = simulate(spec)
    g = float(first_step_gain(res.scenario.sequencer)[0])
    return {**summary, "band": band_energies(res, TREMOR_SIGNALS, gain=g)}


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


def laser_trial(spec: RunSpec) -> dict[str, Any]:
    """One trial: ``summary.json`` plus whether what it hit is something the laser sees.

    ``hit_seen_by_laser``: True when the run ended in a collision with an obstacle that
    crosses the scan plane (taller than ``laser.height``), False for one below it (what
    only the person perceives), None without a collision. A fault, where the spec injects
    one, adds :func:`mpcshare.analysis.stop_after_fault`'s fields as :func:`fault_trial`.
    """
    res, summary = simulate(spec)
    seen = None
    if summary.get("termination") == "collision" and summary.get("hit"):
        sc = res.scenario
        ob = next(o for o in sc.obstacles if o.id == summary["hit"])
        seen = bool(getattr(ob, "height", 0.0) > sc.laser.height)
    return {**summary, "hit_seen_by_laser": seen}
