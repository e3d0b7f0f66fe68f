"""Sec. 2.4's limitation on the built-in scenario ``paper-limitation``, from the simulation.

The paper's scheme (the file's own settings: VFH, mu_h = 0, Riccati M = 1) steers left round
the box C into the ditch H; ours (the scheme ``paper-stick``, fig. 9's ``FIX``: VFH+ with
mu_human on the stick's direction) goes round the right and reaches E; the fix's settings
keep the paper's outcomes on paper-obstacles and paper-doorway
(``tests/loop/test_paper_outcomes.py`` checks them under both schemes).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from mpcshare.analysis import Z95, wilson_interval
from mpcshare.limitation import CLEARANCE, ditch
from mpcshare.runner import simulate
from mpcshare.scenario import load_scenario, read_toml
from mpcshare.schemes import get_scheme
from mpcshare.sweep import load_spec, spec_from_dict
from mpcshare.world.obstacles import Hole, Polygon

#: Fig. 9's Monte Carlo: the ditch's offset and the person's steering, as the figure draws.
MC_SPEC = Path(__file__).resolve().parents[2] / "experiments" / "sweeps" / "fig9_montecarlo.toml"
FIX = list(get_scheme("paper-stick").settings)  # fig. 9's FIX is this scheme
SC = "paper-limitation"


@pytest.fixture(scope="module")
def paper():
    return simulate(SC, "collaborative", 0)


@pytest.fixture(scope="module")
def ours():
    return simulate(SC, "collaborative", 0, FIX)


def test_the_scenario_is_the_case_of_sec_2_4():
    sc = load_scenario(SC)
    obs = {o.id: o for o in sc.obstacles}
    h, c = obs["H"], obs["C"]
    assert isinstance(h, Hole) and h.perceived_by_human  # S_h: the human only
    assert isinstance(c, Polygon) and not c.perceived_by_human and c.height > sc.laser.height
    hv, cv = np.asarray(h.vertices), np.asarray(c.vertices)
    assert hv[:, 1].min() > sc.platform.width / 2  # on the left, off the straight path
    assert cv[:, 0].min() > 0 and cv[:, 1].min() < 0 < cv[:, 1].max()  # in front, on it
    # The person perceives the ditch as it is.
    assert [list(map(tuple, d)) for d in sc.human.dangers] == [list(map(tuple, hv))]
    # The paper's scheme is the file's own setting.
    assert sc.anm.vfh.method == "vfh" and sc.anm.vfh.mu_human == 0.0
    assert sc.sequencer.backend == "riccati" and sc.sequencer.horizon == 1
    assert sc.sequencer.clearance is None


def test_the_paper_scheme_steers_left_into_the_ditch(paper):
    res, s = paper
    assert s["termination"] == "fall" and s["hit"] == "H", s
    y = res.column("y")
    assert y.max() > 0.1 and y.min() > -0.05  # it went left, never right of the path
    assert res.column("x").max() < 2.3  # before reaching the box
    # The ANM drove it there: correction phase with alpha > 0.5 on the way.
    assert res.column("alpha").max() > 0.5


def test_ours_goes_round_the_right_and_reaches_e(ours):
    res, s = ours
    assert s["termination"] == "goal", s
    assert not s["fell"] and not s["collided"] and s["min_clearance_m"] > 0.0
    x, y = res.column("x"), res.column("y")
    beside = (x > 2.3) & (x < 2.7)
    assert beside.any() and y[beside].max() < -0.21 - 0.275  # right of C, the body clear
    assert y.max() < 0.45 - 0.275  # never over the ditch's edge


def test_the_person_steered_away_in_both_runs(paper, ours):
    # The same person: their reaction is visible on the stick in both schemes; only ours
    # lets it choose the side.
    for res, _ in (paper, ours):
        assert res.column("jw").min() < -0.5


@pytest.mark.parametrize("name, overrides", [
    ("clearance constraints alone", list(CLEARANCE)),
    ("mu_human on U_h's motion direction", ["anm.vfh.method=vfh+", "anm.vfh.mu_human=5"]),
    ("plain VFH+", ["anm.vfh.method=vfh+"]),
    ("ours with a person who does not react", FIX + ["human.avoid_distance=0"]),
])
def test_what_does_not_keep_the_platform_out_of_the_ditch(name, overrides):
    _, s = simulate(SC, "collaborative", 0, overrides)
    assert s["termination"] == "fall" and s["hit"] == "H", (name, s)


def test_ours_with_clearance_constraints_still_reaches_e():
    _, s = simulate(SC, "collaborative", 0, FIX + list(CLEARANCE))
    assert s["termination"] == "goal", s


# -- the experiment's helpers --------------------------------------------------------------------
def test_wilson_interval_analytic_values():
    z = Z95
    lo, hi = wilson_interval(0, 10)
    assert lo == 0.0 and hi == pytest.approx(z * z / (10 + z * z))
    lo, hi = wilson_interval(10, 10)
    assert hi == pytest.approx(1.0) and lo == pytest.approx(10 / (10 + z * z))
    # 50 of 100 at z = 1.96: the Wilson score interval [0.4038, 0.5962].
    assert wilson_interval(50, 100) == pytest.approx((0.4038, 0.5962), abs=1e-4)


def test_monte_carlo_draws_are_seeded_and_inside_their_ranges():
    # The draws are the spec's, the same whatever scheme's settings the figure adds as its
    # [set]; tests/sweep/test_spec_derived.py checks them against the legacy draws.
    mc = load_spec(MC_SPEC)
    ours = spec_from_dict({**read_toml(MC_SPEC), "set": FIX}, str(MC_SPEC), MC_SPEC.parent)
    a, b = mc.draws, ours.draws
    assert a == b and len(a) == 200
    assert list(mc.variables) == ["edge", "avoid_turn", "avoid_distance", "lookahead"]
    for d in a:
        for k in mc.variables:
            assert mc.random[k].low <= d[k] <= mc.random[k].high


def test_the_ditch_override_moves_the_hole_and_its_perception_together():
    sc = load_scenario(SC, list(ditch(0.6)))
    h = next(o for o in sc.obstacles if o.id == "H")
    assert min(v[1] for v in h.vertices) == pytest.approx(0.6)
    assert [list(map(tuple, d)) for d in sc.human.dangers] == [list(map(tuple, h.vertices))]
    assert load_scenario(SC, list(ditch(0.45))) == load_scenario(SC)
