"""The sequencer study (issue 6, 2d): unconstrained backends give the same closed loop."""

from __future__ import annotations

from pathlib import Path

import pytest

from mpcshare.cli.figures import load_experiment

EXPERIMENTS = Path(__file__).resolve().parents[2] / "experiments"
STUDY = load_experiment(EXPERIMENTS / "study_sequencer.py")


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("sequencer")
    return out, STUDY.main(out, quick=True)


def test_quick_run_writes_fragment_and_figure(quick, check_outputs):
    out, res = quick
    check_outputs(out, "sequencer")
    assert all(r.failed == 0 for r in res["reports"])
    assert {g["backend"] for g in res["groups"]} == set(STUDY.BACKENDS)
    assert {g["M"] for g in res["groups"]} == {1, 10}


def test_unconstrained_backends_give_identical_outcomes(quick):
    # The same J solved four ways: same termination and steps as riccati, and traces that
    # agree far below anything the loop can resolve (QP tolerances are 1e-6).
    _, res = quick
    for g in res["groups"]:
        assert g["same"] == g["n"] > 0, g
        assert g["max_dpose_m"] < 1e-6 and g["max_dtheta_rad"] < 1e-6, g
        assert g["fallbacks"] == 0, g


def test_every_step_is_in_the_solve_time_histogram(quick):
    _, res = quick
    for g in res["groups"]:
        assert g["steps"] > 0 and g["hist"].sum() == g["steps"]
        assert g["pooled_p50_us"] <= g["pooled_p99_us"]
