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
from mpcshare.generate.two_perception import Leg, TwoPerceptionParams, draw_choices, draw_pair
from mpcshare.scenario import scenario_from_dict
from mpcshare.sweep.study import wilson_interval
from mpcshare.world.route import RouteParams, route_clearance
from mpcshare.world.world import World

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


def _clearance_at(planner: Any, xy: Sequence[float]) -> float:
    """The planner's clearance [m] at a world point (0 off the map)."""
    r, c = planner.cell(xy)
    rows, cols = planner.clear.shape
    if not (0 <= r < rows and 0 <= c < cols):
        return 0.0
    return float(planner.clear[r, c])


def _along(pts: np.ndarray, cum: np.ndarray, s: float) -> np.ndarray:
    """The point [m] at arc length ``s`` along the polyline ``pts`` (cumulative ``cum``)."""
    i = int(np.clip(np.searchsorted(cum, s) - 1, 0, len(pts) - 2))
    t = (s - cum[i]) / max(cum[i + 1] - cum[i], 1e-12)
    return pts[i] + t * (pts[i + 1] - pts[i])


def place_pair(rng: np.random.Generator, planner: Any, platform: Any,
               start: Sequence[float], route: Sequence[Sequence[float]],
               params: Any = None, tries: int = 30) -> dict[str, Any] | None:
    """A laser-only box on a building route and a person-only hazard beside its detour.

    The pair of :func:`mpcshare.generate.two_perception.draw_pair` (the box leaning away
    from the hazard, the hazard on the nearer detour's side) is put on a straight stretch of
    the route (every route point within 1.2 m either side within 0.15 m of the local line),
    in its middle 30-70 % and at least 2 m from both ends, where the map leaves room for a
    detour on the side away from the hazard (the planner's clearance at least the half width
    plus 0.1 m, 0.75 m off the line, over 1.2 m along). The person's route must keep 0.1 m
    from the hazard (:func:`mpcshare.world.route.route_clearance`). Randomness from ``rng``.

    Returns
    -------
    dict or None
        ``obstacles`` (the two scenario dicts), ``human`` (``dangers`` and the reaction's
        parameters), ``text``; None if no place passes in ``tries`` draws.
    """
    p = params or TwoPerceptionParams()
    pts = np.vstack([np.asarray(start[:2], dtype=float), np.asarray(route, dtype=float)])
    cum = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(pts, axis=0).T))])
    total = float(cum[-1])
    lo, hi = max(0.3 * total, 2.0), min(0.7 * total, total - 2.0)
    hw = 0.5 * platform.width
    for _ in range(tries):
        if hi <= lo:
            return None
        s = float(rng.uniform(lo, hi))
        a, b = _along(pts, cum, s - 1.2), _along(pts, cum, s + 1.2)
        heading = math.atan2(b[1] - a[1], b[0] - a[0])
        n = np.array([-math.sin(heading), math.cos(heading)])
        near = pts[(cum >= s - 1.2) & (cum <= s + 1.2)]
        if near.size and np.max(np.abs((near - a) @ n)) > 0.15:
            continue
        kind, placement, side = draw_choices(rng, p)
        mid = _along(pts, cum, s)
        leg = Leg(float(mid[0]), float(mid[1]), heading)
        room = [leg.at(ds, -side * 0.75) for ds in (-0.6, 0.0, 0.6)]
        if min(_clearance_at(planner, xy) for xy in room) < hw + 0.1:
            continue
        pair = draw_pair(rng, p, leg, 0.0, math.inf, kind, placement, side)
        if pair is None:
            continue
        hazard = pair.obstacles[1]
        sc = scenario_from_dict({"name": "draft", "goal": [0.0, 0.0, 0.0],
                                 "obstacles": [hazard]})
        if route_clearance(World(sc.obstacles), platform, start, route,
                           RouteParams(clearance=0.1)) < 0.1:
            continue
        human = {**pair.human, "dangers": [hazard["vertices"]]}
        return {"obstacles": pair.obstacles, "human": human,
                "text": f"at {s:.1f} m of {total:.1f} m: {pair.text}"}
    return None
