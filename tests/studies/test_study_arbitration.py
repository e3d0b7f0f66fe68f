"""The arbitration study (issue 6, 2b): quick run; disagreement is |U - U_h| of the trace."""

from __future__ import annotations

from pathlib import Path

import pytest

from mpcshare.cli.figures import load_experiment
from mpcshare.runspec import RunSpec

EXPERIMENTS = Path(__file__).resolve().parents[2] / "experiments"
STUDY = load_experiment(EXPERIMENTS / "study_arbitration.py")


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("arbitration")
    return out, STUDY.main(out, quick=True)


def test_quick_run_writes_fragment_and_both_figures(quick, check_outputs):
    out, res = quick
    check_outputs(out, "arbitration")
    assert (out / "studies" / "arbitration_lookahead.png").stat().st_size > 0
    assert all(r.failed == 0 for r in res["reports"])


def test_human_alone_has_no_disagreement_and_collaboration_has_some(quick):
    # In human mode alpha = 0, so X_m = X + U_h and the sequencer adds U_a = g (U_m - U_h) = 0:
    # U equals U_h at every step. Collaboration on paper-obstacles corrects round C.
    _, res = quick
    for c in res["lookahead"]:
        if c["mode"] == "human":
            assert c["dis_mm"] == 0.0 and c["mean_alpha"] == 0.0
        else:
            assert c["dis_mm"] > 0.0 and c["mean_alpha"] > 0.0


def test_disagreement_is_measured_on_the_trace():
    s = STUDY.arbitration_trial(RunSpec("paper-obstacles", "collaborative", 0,
                                        ("sim.t_max=12.0",)))
    # Bounded by the human's own step plus the ANM's (both about 30 mm at 0.3 m/s).
    assert 0.0 < s["disagreement_mm"] < 2 * s["step_mm"] + 1e-9
    assert s["disagreement_corr_mm"] > s["disagreement_mm"]  # all of it is in correction
