"""The buildings study's parts, on a floor plan the test draws (no ../shared/realdata)."""

from __future__ import annotations

import math
import tomllib
from pathlib import Path

import numpy as np
import pytest

from mpcshare.scenario import builtin_scenarios, scenario_from_dict
from mpcshare.sweep.buildings import (
    FREEZE_S,
    building_doc,
    group_stats,
    run_building_trial,
    trial_outcome,
)
from mpcshare.world.gridroute import GridPlanner, GridRouteParams
from mpcshare.world.maps import OccupancyGrid, save_map


def floor_plan(tmp_path: Path) -> Path:
    """Two 3 m rooms joined by a 1.2 m doorway, written as a map_server map."""
    occ = np.zeros((64, 124), dtype=bool)
    occ[:2, :] = occ[-2:, :] = occ[:, :2] = occ[:, -2:] = True
    occ[:, 61:63] = True
    occ[20:44, 61:63] = False
    path = tmp_path / "plan.yaml"
    save_map(OccupancyGrid.from_occupied(occ, 0.05), path)
    return path


def _doc(tmp_path: Path):
    base = tomllib.loads(builtin_scenarios()["paper-doorway"].read_text())
    base.pop("obstacles")
    yaml = floor_plan(tmp_path)
    from mpcshare.world.maps import load_map

    pl = GridPlanner(load_map(yaml), GridRouteParams(r_min=0.4, r_pref=0.7))
    start, goal = (0.9, 0.9), (5.2, 2.2)
    route = pl.route(start, goal)
    assert route is not None
    return building_doc(base, "plan", str(yaml), start, goal, route), route


def test_a_building_trial_runs_the_loop_on_the_map(tmp_path):
    doc, route = _doc(tmp_path)
    sc = scenario_from_dict(doc)
    assert sc.obstacles[0].type == "map" and sc.human.route[-1] == tuple(route[-1])
    assert sc.start[2] == pytest.approx(math.atan2(route[0][1] - 0.9, route[0][0] - 0.9))
    for mode in ("human", "collaborative"):
        out = run_building_trial({"doc": doc, "mode": mode, "seed": 0, "group": mode})
        assert out["termination"] == "goal" and out["success"] and not out["freeze"]
        assert out["group"] == mode and len(out["xy"]) > 10
        assert out["min_clearance_m"] > 0.05
        assert (out["mean_intervention_m"] == 0.0) == (mode == "human")


class _Rec:
    def __init__(self, x, alpha=0.0):
        self.x, self.y, self.alpha = x, 0.0, alpha
        self.u_x = self.uh_x = self.u_y = self.uh_y = 0.0
        self.clearance = 1.0


class _Res:
    def __init__(self, xs, termination="timeout", goal=(10.0, 0.0)):
        doc = {"name": "t", "goal": [goal[0], goal[1], 0.0]}
        self.scenario = scenario_from_dict(doc)
        self.records = [_Rec(x) for x in xs]
        self.termination, self.hit = termination, None


def test_a_freeze_is_five_seconds_standing_still_away_from_the_goal():
    T = 0.1
    steps = int(round(FREEZE_S / T))
    moving = list(np.arange(0, 3, 0.01))
    assert not trial_outcome(_Res(moving))["freeze"]
    held = moving + [moving[-1]] * (steps + 1) + [moving[-1] + 0.01 * i for i in range(50)]
    assert trial_outcome(_Res(held))["freeze"]
    short = moving + [moving[-1]] * (steps // 2) + [moving[-1] + 0.01 * i for i in range(50)]
    assert not trial_outcome(_Res(short))["freeze"]
    at_goal = moving + [10.0] * (steps + 5)
    assert not trial_outcome(_Res(at_goal, "goal"))["freeze"]


def test_group_stats_wilson_intervals():
    trials = [{"success": i < 7, "collision": i >= 7, "fall": False, "freeze": False,
               "timeout": False, "mean_intervention_m": 0.01, "alpha_total_variation": 1.0,
               "mean_alpha": 0.1, "min_clearance_m": 0.2} for i in range(10)]
    s = group_stats(trials)
    assert (s["success"], s["collision"], s["n"]) == (7, 3, 10)
    lo, hi = s["success_ci"]
    assert lo < 0.7 < hi and lo == pytest.approx(0.3968, abs=1e-3)


def corridor_plan(tmp_path: Path, width: float) -> Path:
    """A 12 m corridor ``width`` wide (walls 0.1 m), along x from 0 at y in [-w/2, w/2]."""
    rows = int(round((width + 0.4) / 0.05))
    occ = np.zeros((rows, 250), dtype=bool)
    wall = 2
    occ[:wall + 2, :] = occ[-wall - 2:, :] = True
    occ[:, :2] = occ[:, -2:] = True
    path = tmp_path / f"corridor-{width}.yaml"
    save_map(OccupancyGrid.from_occupied(occ, 0.05, origin=(-0.5, -(width + 0.4) / 2, 0.0)),
             path)
    return path


def test_a_pair_is_placed_on_the_route_with_room_on_the_other_side(tmp_path):
    # In a 2.6 m corridor the box stands on the straight route (its centre within 10 cm of
    # the line), the hazard on one side and at least 0.38 m off the line; in a 1.3 m one
    # there is no room to pass the box on the side away from the hazard: no place (the room
    # check removed from place_pair, a pair is placed there: tried).
    from mpcshare.execution.params import PlatformParams
    from mpcshare.sweep.buildings import place_pair
    from mpcshare.world.maps import load_map

    route = [(x, 0.0) for x in np.arange(0.5, 11.01, 0.5)]
    pl = PlatformParams(width=0.55, length=0.65)
    wide = GridPlanner(load_map(corridor_plan(tmp_path, 2.6)), GridRouteParams(coarsen=2))
    for seed in range(4):
        got = place_pair(np.random.default_rng(seed), wide, pl, (0.0, 0.0, 0.0), route)
        assert got is not None
        box, hazard = got["obstacles"]
        bx, by = np.mean(box["vertices"], axis=0)
        hy = np.asarray(hazard["vertices"])[:, 1]
        assert 2.0 <= bx <= 9.0 and 0.01 - 1e-9 <= abs(by) <= 0.1 + 1e-9
        assert np.all(np.sign(hy) == -np.sign(by)) and np.min(np.abs(hy)) >= 0.38 - 1e-9
        assert got["human"]["dangers"] == [hazard["vertices"]]
    narrow = GridPlanner(load_map(corridor_plan(tmp_path, 1.3)), GridRouteParams(coarsen=2))
    assert place_pair(np.random.default_rng(0), narrow, pl, (0.0, 0.0, 0.0), route) is None
