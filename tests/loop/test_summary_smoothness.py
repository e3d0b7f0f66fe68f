"""summary.json's alpha_total_variation and mean_intervention_m, on traces built by hand."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from mpcshare.analysis import alpha_total_variation, disagreement, mean_intervention
from mpcshare.execution import UnicycleState
from mpcshare.loop import RunResult, StepRecord
from mpcshare.runner import SUMMARY_KEYS, summarize
from mpcshare.runspec import RunSpec
from mpcshare.scenario import load_scenario

_ZERO = {f.name: (0.0 if f.type in ("float", float) else "") for f in
         dataclasses.fields(StepRecord)}


def record(k: int, alpha: float = 0.0, u=(0.0, 0.0, 0.0), uh=(0.0, 0.0, 0.0)) -> StepRecord:
    """A step record with everything zero but its index, alpha, U and U_h."""
    kw = {**_ZERO, "k": k, "blocked": False, "protective": False, "phase": "supervision",
          "solver_status": "optimal", "clearance": 1.0, "fault": "", "alpha": alpha}
    kw.update(u_x=u[0], u_y=u[1], u_theta=u[2], uh_x=uh[0], uh_y=uh[1], uh_theta=uh[2])
    return StepRecord(**kw)


def run_of(records: list[StepRecord]) -> RunResult:
    return RunResult(load_scenario("paper-obstacles"), "collaborative", 0, records, "timeout",
                     None, 0.0, 0, "riccati", 1, UnicycleState(0.0, 0.0, 0.0, 0.0, 0.0))


def test_total_variation_of_on_off_pulses_is_two_per_pulse():
    # 0, 0.9, 0, 0.9, 0 (two pulses of 0.9) -> 4 x 0.9; a ramp 0 -> 1 in 10 steps -> 1.
    assert alpha_total_variation([0, 0.9, 0, 0.9, 0]) == pytest.approx(3.6)
    assert alpha_total_variation([i / 10 for i in range(11)]) == pytest.approx(1.0)
    assert alpha_total_variation([0.4] * 7) == 0.0
    assert alpha_total_variation([0.7]) == 0.0 and alpha_total_variation([]) == 0.0


def test_mean_intervention_is_the_mean_position_distance():
    # Steps: U = U_h (0), U off by (0.03, 0.04) (0.05 m), U off by (0, -0.01) (0.01 m); the
    # heading part (here 0.5 rad) does not count.
    u = [(0.03, 0.0), (0.06, 0.04), (0.0, 0.0)]
    uh = [(0.03, 0.0), (0.03, 0.0), (0.0, 0.01)]
    assert mean_intervention(u, uh) == pytest.approx((0.0 + 0.05 + 0.01) / 3)
    assert mean_intervention([], []) == 0.0


def test_summary_carries_both_from_the_records():
    recs = [record(0, 0.0, (0.03, 0.0, 0.5), (0.03, 0.0, 0.0)),
            record(1, 0.9, (0.06, 0.04, 0.0), (0.03, 0.0, 0.0)),
            record(2, 0.0, (0.0, 0.0, 0.0), (0.0, 0.01, 0.0)),
            record(3, 0.5, (0.0, 0.0, 0.0))]
    s = summarize(run_of(recs))
    assert s["alpha_total_variation"] == pytest.approx(0.9 + 0.9 + 0.5)
    assert s["mean_intervention_m"] == pytest.approx((0.0 + 0.05 + 0.01 + 0.0) / 4)
    assert list(s)[: len(SUMMARY_KEYS)] == list(SUMMARY_KEYS)


def test_mean_intervention_agrees_with_the_disagreement_of_the_arbitration_study():
    # Two methods over one trace: the summary's mean_intervention_m and analysis.disagreement.
    res = RunSpec("paper-obstacles", mode="collaborative",
                  overrides=("sim.t_max=15.0",)).make_loop().run()
    assert summarize(res)["mean_intervention_m"] == pytest.approx(
        1e-3 * disagreement(res)["disagreement_mm"], rel=1e-12, abs=1e-15)


def test_human_alone_is_never_intervened_on():
    # In human mode alpha = 0 at every step and U = U_h: both are exactly 0.
    res = RunSpec("paper-obstacles", mode="human", overrides=("sim.t_max=8.0",)).make_loop().run()
    s = summarize(res)
    assert s["alpha_total_variation"] == 0.0 and s["mean_intervention_m"] == 0.0


def test_paper_scheme_on_scenario_1_has_alpha_pulses():
    # Collaboration on paper-obstacles corrects round C: alpha leaves 0 and comes back (in
    # pulses: 16.2 over the run, measured), so its total variation is at least twice its
    # maximum; U departs from U_h, by no more than |U| + |U_h| (the triangle inequality).
    res = RunSpec("paper-obstacles", mode="collaborative").make_loop().run()
    s = summarize(res)
    assert s["alpha_total_variation"] >= 2 * s["max_alpha"] > 0
    bound = (np.hypot(res.column("u_x"), res.column("u_y"))
             + np.hypot(res.column("uh_x"), res.column("uh_y"))).mean()
    assert 0.0 < s["mean_intervention_m"] <= bound
