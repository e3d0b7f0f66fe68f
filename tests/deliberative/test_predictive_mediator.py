"""The predictive mediator (issue 14): indices along predicted paths, alpha continuous."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from mpcshare.deliberative.params import MediatorParams
from mpcshare.deliberative.predictive import (
    PredictiveMediator,
    arc_path,
    heading_path,
    swept_free_distance,
)
from mpcshare.execution.params import PlatformParams
from mpcshare.sequencer.predictive import PredictiveParams

PL = PlatformParams()
HL, HW = 0.5 * PL.length, 0.5 * PL.width
T = 0.1


def test_arc_path_is_the_unicycle_arc():
    p = arc_path((1.0, 2.0, 0.3), 0.4, 0.8, 2.0, 0.05)
    R = 0.4 / 0.8  # radius [m]; every pose on the circle, heading turned by s / R
    cx, cy = 1.0 - R * math.sin(0.3), 2.0 + R * math.cos(0.3)
    np.testing.assert_allclose(np.hypot(p[:, 0] - cx, p[:, 1] - cy), R, atol=1e-12)
    s = 0.05 * np.arange(1, p.shape[0] + 1)
    np.testing.assert_allclose(p[:, 2], 0.3 + s / R, atol=1e-12)


def test_straight_path_free_distance_is_the_gap_to_the_point():
    pts = np.array([[2.0, 0.0]])
    path = arc_path((0.0, 0.0, 0.0), 0.3, 0.0, 3.0, 0.01)
    d = swept_free_distance(path, pts, 0.01, HL, HW, 0.0, 3.0, (0, 0, 0))
    assert d == pytest.approx(2.0 - HL, abs=0.011)


def test_a_turning_path_misses_the_point_a_straight_corridor_would_hit():
    # The paper's corridor looks straight down the step's direction; the arc turns away.
    pts = np.array([[1.6, 0.0]])
    straight = arc_path((0.0, 0.0, 0.0), 0.3, 0.0, 3.0, 0.05)
    turning = arc_path((0.0, 0.0, 0.0), 0.3, 0.6, 3.0, 0.05)  # radius 0.5 m
    assert swept_free_distance(straight, pts, 0.05, HL, HW, 0.02, 3.0) < 1.3
    assert swept_free_distance(turning, pts, 0.05, HL, HW, 0.02, 3.0) == 3.0


def test_heading_path_turns_toward_the_direction_and_holds_it():
    p = heading_path((0.0, 0.0, 0.0), 1.0, 3.0, 2.4, 3.0, 0.05)
    assert abs(p[-1, 2] - 1.0) < 1e-3
    assert np.all(np.diff(p[:, 2]) >= -1e-12) and np.all(np.diff(p[:, 2]) <= 2.4 * 0.05 + 1e-12)


def mediator(**kw) -> PredictiveMediator:
    return PredictiveMediator(MediatorParams(), PredictiveParams(**kw), PL, T)


@given(st.lists(st.tuples(st.floats(-0.5, 0.5), st.floats(-1.2, 1.2),
                          st.floats(-0.5, 0.5), st.floats(0.3, 4.0)), min_size=1,
                max_size=30))
def test_alpha_stays_in_unit_interval_and_moves_within_its_slew_rates(steps):
    # Whatever the commands and the point ahead, alpha in [0, 1] and no jump: it rises at
    # most alpha_rate T and falls at most alpha_release T per step.
    m = mediator()
    q = m.predictive
    prev = m.alpha
    for v, w, tc, dist in steps:
        out = m.step((0.0, 0.0, 0.0), (v, w), tc, np.array([[dist, 0.0]]))
        assert 0.0 <= out.alpha <= 1.0
        assert -q.alpha_release * T - 1e-12 <= out.alpha - prev <= q.alpha_rate * T + 1e-12
        prev = out.alpha


def test_alpha_rises_near_a_danger_and_is_zero_in_free_space():
    m = mediator()
    box = np.array([[0.8, y] for y in np.linspace(-0.2, 0.2, 9)])
    free = [m.step((0, 0, 0), (0.3, 0.0), 1.2, np.zeros((0, 2))).alpha for _ in range(10)]
    assert max(free) == 0.0
    out = [m.step((0, 0, 0), (0.3, 0.0), 1.2, box) for _ in range(10)]
    assert out[-1].phase == "correction" and out[-1].alpha > 0.7
    assert out[-1].p_c > out[-1].p_h


def test_alpha_is_held_then_released_after_the_danger_is_gone():
    m = mediator()
    box = np.array([[0.8, y] for y in np.linspace(-0.2, 0.2, 9)])
    for _ in range(10):
        m.step((0, 0, 0), (0.3, 0.0), 1.2, box)
    high = m.alpha
    hold = PredictiveParams().alpha_hold
    n_hold = int(round(hold / T))
    after = [m.step((0, 0, 0), (0.3, 0.0), 1.2, np.zeros((0, 2))).alpha
             for _ in range(n_hold + 5)]
    assert after[n_hold - 2] == high  # held for alpha_hold
    assert after[-1] < high  # then released, gently
    assert high - after[-1] <= 6 * PredictiveParams().alpha_release * T + 1e-12
