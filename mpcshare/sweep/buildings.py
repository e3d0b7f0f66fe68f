"""Trials in real floor plans: scenarios on maps built from recordings, and their outcomes.

A building trial is an ordinary scenario whose only obstacle is a map built from a recording
(a ``type = "map"`` obstacle naming the map's YAML), with a start, a goal and the human
model's route between them (:mod:`mpcshare.world.gridroute`), run through the one loop
(:meth:`mpcshare.runspec.RunSpec.make_loop`). Its outcome (:func:`trial_outcome`) adds to
the run's termination the measures a study compares schemes by:

- ``freeze``: the platform, away from the goal, moved less than ``FREEZE_DISTANCE`` over
  ``FREEZE_S`` at some point (the assist held it, or it was stuck);
- ``mean_intervention_m``: the mean of |U - U_h| (position part) over the steps;
- ``alpha_total_variation``: sum |alpha(k+1) - alpha(k)|.

:func:`group_stats` gives each group's rates with Wilson intervals
(:func:`mpcshare.sweep.study.wilson_interval`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from mpcshare.analysis import alpha_total_variation
from mpcshare.sweep.study import wilson_interval

#: A freeze: less than this displacement in [m] over FREEZE_S, away from the goal.
FREEZE_DISTANCE = 0.05
FREEZE_S = 5.0


def building_doc(
    base: dict[str, Any],
    name: str,
    map_yaml: str,
    start: Sequence[float],
    goal: Sequence[float],
    route: Sequence[Sequence[float]],
    human: dict[str, Any] | None = None,
    t_max_factor: float = 3.0,
) -> dict[str, Any]:
    """A scenario document: ``base``'s layers, the building's map, a start, goal and route.

    The start faces the route's first waypoint; ``sim.t_max`` is ``t_max_factor`` times the
    route's length over the human's speed, plus 20 s.
    """
    doc = {k: (dict(v) if isinstance(v, dict) else v) for k, v in base.items()}
    sx, sy = float(start[0]), float(start[1])
    fx, fy = route[0]
    th = math.atan2(fy - sy, fx - sx)
    pts = np.vstack([[sx, sy], np.asarray(route, dtype=float)])
    length = float(np.sum(np.hypot(*np.diff(pts, axis=0).T)))
    hum = dict(doc.get("human", {}))
    hum.update(human or {})
    hum["route"] = [[float(x), float(y)] for x, y in route]
    hum.pop("dangers", None)
    speed = float(hum.get("speed", 0.3))
    sim = dict(doc.get("sim", {}))
    sim["t_max"] = t_max_factor * length / speed + 20.0
    doc.update(name=name, description=f"{name}: a route through a map built from a recording",
               start=[sx, sy, th], goal=[float(goal[0]), float(goal[1]), 0.0],
               obstacles=[{"id": "building", "type": "map", "yaml": str(map_yaml),
                           "height": 2.0}],
               human=hum, sim=sim)
    return doc


def trial_outcome(res: Any) -> dict[str, Any]:
    """The outcome of one finished run (:class:`~mpcshare.loop.RunResult`)."""
    recs = res.records
    n = len(recs)
    T = res.scenario.sim.T
    xy = np.array([[r.x, r.y] for r in recs]).reshape(-1, 2)
    alpha = np.array([r.alpha for r in recs])
    du = np.array([math.hypot(r.u_x - r.uh_x, r.u_y - r.uh_y) for r in recs])
    goal = np.asarray(res.scenario.goal[:2], dtype=float)
    w = max(1, int(round(FREEZE_S / T)))
    freeze = False
    if n > w:
        moved = np.hypot(*(xy[w:] - xy[:-w]).T)
        away = np.hypot(*(xy[w:] - goal).T) > res.scenario.sim.goal_tolerance
        freeze = bool(np.any((moved < FREEZE_DISTANCE) & away))
    clear = [r.clearance for r in recs] + ([0.0] if res.termination == "collision" else [])
    return {
        "termination": res.termination,
        "hit": res.hit,
        "success": res.termination == "goal",
        "collision": res.termination == "collision",
        "fall": res.termination == "fall",
        "timeout": res.termination == "timeout",
        "freeze": freeze,
        "steps": n,
        "mean_alpha": float(alpha.mean()) if n else 0.0,
        "alpha_total_variation": alpha_total_variation(alpha),
        "mean_intervention_m": float(du.mean()) if n else 0.0,
        "min_clearance_m": float(min(clear)) if clear else math.nan,
        "path_length_m": float(np.sum(np.hypot(*np.diff(xy, axis=0).T))) if n > 1 else 0.0,
    }


def run_building_trial(job: dict[str, Any]) -> dict[str, Any]:
    """Run one trial of a job: a scenario document, a mode, a seed.

    ``job`` holds ``doc``, ``mode``, ``seed`` and optionally ``predictive`` (the loop's
    predictive mediator and sequencer).

    Returns the outcome, the job's labels (every key but ``doc``) and the path
    (``xy``, every 5th pose) for figures.
    """
    from mpcshare.runspec import RunSpec
    from mpcshare.scenario import scenario_from_dict

    sc = scenario_from_dict(job["doc"], job.get("source", "<building>"))
    spec = RunSpec(sc, mode=job.get("mode", "collaborative"), seed=int(job.get("seed", 0)))
    if job.get("predictive"):  # until a scheme key exists: the loop's predictive flag
        from mpcshare.loop import Loop

        res = Loop(spec.load(), mode=spec.mode, seed=spec.seed, predictive=True).run()
    else:
        res = spec.make_loop().run()
    out = trial_outcome(res)
    xy = np.array([[r.x, r.y] for r in res.records] + [res.final_pose[:2].tolist()])
    out["xy"] = xy[::5].tolist() + [xy[-1].tolist()]
    out.update({k: v for k, v in job.items() if k != "doc"})
    return out


def group_stats(trials: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Counts, rates with 95 % Wilson intervals, and means over a group of trial outcomes."""
    n = len(trials)
    out: dict[str, Any] = {"n": n}
    for key in ("success", "collision", "fall", "freeze", "timeout"):
        k = sum(bool(t[key]) for t in trials)
        lo, hi = wilson_interval(k, n)
        out[key] = k
        out[f"{key}_rate"] = k / n if n else math.nan
        out[f"{key}_ci"] = (lo, hi)
    for key in ("mean_intervention_m", "alpha_total_variation", "mean_alpha", "min_clearance_m"):
        v = [t[key] for t in trials if t[key] is not None and math.isfinite(t[key])]
        out[key] = float(np.mean(v)) if v else math.nan
    return out
