"""The sequencer study (issue 6, 2d): unconstrained backends give the same closed loop."""

from __future__ import annotations

import pytest

from mpcshare.sweep.cells import backend_group
from mpcshare.sweep.study import narrow
from mpcshare.sweep.trials import BACKENDS, compare_backends


@pytest.fixture(scope="module")
def quick(run_quick, study_spec):
    """paper-doorway at M = 1 and 10, one seed: every backend's group of each horizon."""
    rows, rep = run_quick(narrow(study_spec("sequencer_doorway"), seeds=(0,)), compare_backends)
    groups = [{"M": m, "backend": b,
               **backend_group([r for r in rows if int(r["sequencer.horizon"]) == m], b)}
              for m in sorted({int(r["sequencer.horizon"]) for r in rows}) for b in BACKENDS]
    return rep, {"groups": groups}


def test_every_backend_and_horizon_has_a_group(quick):
    rep, res = quick
    assert rep.failed == 0
    assert {g["backend"] for g in res["groups"]} == set(BACKENDS)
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
