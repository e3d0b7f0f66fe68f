"""The fault-injection study (issue 7, item 4): no collision, every fault stops."""

from __future__ import annotations

import pytest

from mpcshare.safety import SafetySupervisor
from mpcshare.scenario import load_scenario
from mpcshare.sweep.study import narrow
from mpcshare.sweep.trials import NO_FAULT, fault_trial


@pytest.fixture(scope="module")
def quick(run_quick, study_spec):
    """Both specs at three kinds (a latched, a braking and a stale one), one onset, one seed,
    with the no-fault baselines: {"rows": every trial's row, "reports": the sweeps'}."""
    keep = {"joystick_nan", "scan_empty", "joystick_stale"}
    rows, reports = [], []
    for name in ("faults_obstacles", "faults_doorway"):
        sweep = study_spec(name)
        onset = sorted({f[0]["start"] for f in sweep.grid["faults"] if f})[2]
        faults = [f for f in sweep.grid["faults"]
                  if not f or (f[0]["kind"] in keep and f[0]["start"] == onset)]
        r, rep = run_quick(narrow(sweep, {"faults": faults}, seeds=(0,)), fault_trial)
        rows += r
        reports.append(rep)
    return {"rows": rows, "reports": reports}


def test_no_collision_and_every_quick_fault_stops_the_platform(quick):
    res = quick
    assert all(r.failed == 0 for r in res["reports"])
    faulty = [r for r in res["rows"] if r["fault_kind"] != NO_FAULT]
    assert faulty and len(faulty) < len(res["rows"])  # the no-fault baselines are there too
    for r in faulty:
        assert r["fault_reached"], r
        assert not r["collided"] and not r["fell"], r
        assert r["termination"] == "stopped" and r["fault"], r
        assert r["stop_dist_m"] is not None and r["stop_time_s"] >= 0.0


def test_faults_seen_at_once_stop_within_the_braking_bound(quick):
    # A NaN stick or an empty scan is seen in the step it arrives: the platform then stops
    # within v^2 / (2 a_max) + v T of where it was (the loop's safety test, measured here).
    res = quick
    for r in res["rows"]:
        if r["fault_kind"] in ("joystick_nan", "scan_empty"):  # not the baseline ("none")
            assert r["detect_s"] == 0.0
            assert r["stop_dist_m"] <= r["stop_bound_m"] + 1e-9, r


def test_stale_faults_are_seen_one_period_after_the_timeout():
    sc = load_scenario("paper-doorway")
    sup = SafetySupervisor(sc.safety, sc.sim.T)
    assert sup.detection_delay("joystick_stale") == pytest.approx(0.3)
    assert sup.detection_delay("scan_stale") == pytest.approx(0.3)
    assert sup.detection_delay("joystick_nan") == 0.0


def test_stale_faults_stop_within_the_worst_case_bound(quick):
    # A stale input's last command may still accelerate the platform until the fault is
    # seen: the worst-case bound allows for that, and is never below the held-speed one.
    res = quick
    stale = [r for r in res["rows"] if r["fault_kind"] == "joystick_stale"]
    assert stale
    for r in stale:
        assert r["detect_s"] == pytest.approx(0.3)
        assert r["stop_bound_worst_m"] >= r["stop_bound_m"] - 1e-12
        assert r["stop_dist_m"] <= r["stop_bound_worst_m"] + 1e-9, r
