"""Trace analysis in the package (:mod:`mpcshare.analysis`): analytic answers and short runs."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mpcshare.analysis import (
    band_part,
    disagreement,
    door_pass_time,
    jackknife_gain_db,
    outcome_rate,
    stop_after_fault,
    wilson_interval,
)
from mpcshare.runner import simulate


def test_outcome_rate_counts_rows_or_takes_a_count():
    rows = [{"reached_goal": g, "collided": not g} for g in (True, True, False, True)]
    r = outcome_rate(rows)
    assert (r.k, r.n, r.rate) == (3, 4, 0.75)
    assert (r.lo, r.hi) == wilson_interval(3, 4)
    assert outcome_rate(rows, outcome="collided").k == 1
    assert outcome_rate(rows, outcome=lambda row: not row["reached_goal"]).k == 1
    assert outcome_rate(8, 10).text() == "8/10 = 0.80 [0.49, 0.94]"
    empty = outcome_rate([])
    assert math.isnan(empty.rate) and (empty.lo, empty.hi) == (0.0, 1.0)


def test_a_human_alone_is_not_corrected():
    # Human mode: alpha = 0, u_m = U_h, so U_a = 0 and U = U_h exactly.
    res, _ = simulate("paper-obstacles", "human", 0, ["sim.t_max=4"])
    d = disagreement(res)
    assert d["disagreement_mm"] == 0.0 and d["disagreement_mrad"] == 0.0
    assert d["disagreement_corr_mm"] is None and d["step_mm"] > 10.0  # about 0.3 m/s x 0.1 s


def test_the_door_is_passed_once_the_centre_is_beyond_its_line():
    res, s = simulate("paper-doorway", "collaborative", 0)
    assert s["termination"] == "goal"
    t = door_pass_time(res, "door")
    assert t is not None and 0.0 < t < s["sim_time_s"]
    door = next(o for o in res.scenario.obstacles if o.id == "door")
    x0, y0, phi = door.pose
    k = round(t / res.scenario.sim.T)
    side = [(r.x - x0) * math.cos(phi) + (r.y - y0) * math.sin(phi) for r in res.records]
    assert side[k] >= 0.0 > side[k - 1]


@pytest.mark.parametrize(("kind", "delay"), [("joystick_nan", 0.0), ("scan_stale", 0.3)])
def test_a_fault_stops_the_platform_within_its_bound(kind, delay):
    fault = f'faults=[{{kind="{kind}", start=2.0}}]'
    res, _ = simulate("paper-doorway", "collaborative", 0, [fault])
    stop = stop_after_fault(res)
    assert stop["fault_kind"] == kind and stop["fault_reached"]
    assert stop["detect_s"] == pytest.approx(delay)
    assert res.termination == "stopped" and stop["stop_dist_m"] is not None
    assert stop["stop_dist_m"] <= stop["stop_bound_worst_m"] + 1e-9
    assert stop["stop_bound_m"] <= stop["stop_bound_worst_m"] + 1e-12


def test_no_fault_no_stop():
    res, _ = simulate("paper-doorway", "collaborative", 0, ["sim.t_max=1"])
    assert stop_after_fault(res)["fault_kind"] is None


def test_the_band_filter_keeps_the_band_and_drops_the_drift():
    fs, n = 10.0, 400
    t = np.arange(n) / fs
    k = slice(40, n - 40)  # away from the ends
    inside = np.sin(2 * math.pi * 3.0 * t)
    drift = np.sin(2 * math.pi * 0.3 * t)
    assert np.std(band_part(inside, fs)[k]) == pytest.approx(np.std(inside[k]), rel=0.02)
    assert np.std(band_part(drift, fs)[k]) < 1e-3 * np.std(drift[k])
    assert band_part(inside[:20], fs) is None  # too short to filter


def test_jackknife_of_an_exact_gain_is_that_gain_with_no_spread():
    u = np.array([1.0, 2.0, 4.0, 3.0])
    g, se = jackknife_gain_db(0.5 * u, u)
    assert g == pytest.approx(20 * math.log10(0.5)) and se == pytest.approx(0.0, abs=1e-12)
    d, se = jackknife_gain_db(0.5 * u, u, 0.25 * u, u)  # the difference of two gains
    assert d == pytest.approx(20 * math.log10(2.0)) and se == pytest.approx(0.0, abs=1e-12)
