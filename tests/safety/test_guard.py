"""The safety guard (:class:`mpcshare.safety.SafetyGuard`), without a loop.

It executes the sequencer's set point, caps it near obstacles, brakes on the supervisor's
word, and refuses (braking instead) a command whose period and stop would come within the
protective margin of what the laser has seen.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from mpcshare.execution import ControllerParams, ExecutionLayer, PlatformParams, UnicycleState
from mpcshare.safety import SafetyGuard, SafetyParams
from mpcshare.world.scan import LaserScan

T = 0.1
PLATFORM = PlatformParams()
AHEAD = np.array([0.05, 0.0, 0.0])  # one period at 0.5 m/s straight ahead [m, m, rad]


def _guard(**safety) -> SafetyGuard:
    ex = ExecutionLayer(PLATFORM, ControllerParams())
    return SafetyGuard(replace(SafetyParams(), **safety), PLATFORM, T, ex)


def _wall_scan(x: float, pose=(0.0, 0.0, 0.0), n=361) -> LaserScan:
    """A 180-degree scan from ``pose`` of a wall across the heading at ``x`` [m] ahead."""
    inc = math.radians(0.5)
    b = -math.pi / 2 + inc * np.arange(n)
    with np.errstate(divide="ignore"):
        r = np.where(np.cos(b) > 1e-3, x / np.cos(b), np.inf)
    r = np.where(r <= 8.0, r, np.inf)
    return LaserScan(angle_min=-math.pi / 2, angle_max=-math.pi / 2 + (n - 1) * inc,
                     angle_increment=inc, range_min=0.05, range_max=8.191, ranges=r,
                     pose=tuple(pose), time=0.0)


def _moving(v=0.5) -> UnicycleState:
    return UnicycleState(0.0, 0.0, 0.0, v, 0.0)


def test_without_limit_or_protective_stop_it_is_the_execution_layer():
    g = _guard()
    st = _moving()
    assert g.obstacle_points(_wall_scan(1.0)) is None  # nobody needs points
    out = g.execute(st, AHEAD, None)
    ref = g.execution.step(st, st.pose + AHEAD, T)
    assert not out.braked and not out.refused
    np.testing.assert_array_equal(out.u, AHEAD)
    assert out.out.state == ref.state and out.out.v_cmd == ref.v_cmd


def test_the_supervisors_brake_brakes_whatever_the_set_point():
    g = _guard()
    st = _moving()
    out = g.execute(st, AHEAD, None, brake=True)
    assert out.braked and not out.refused
    assert out.out.state == g.execution.brake(st, T).state


def test_the_protective_stop_refuses_a_command_whose_stop_reaches_a_seen_wall():
    # At 0.5 m/s the period (5 cm) and the stop (v^2 / 2 a_max = 12.5 cm) bring the front
    # side 17.5 cm forward: a wall 10 cm beyond that is allowed, one 1 cm beyond refused.
    front = PLATFORM.length / 2
    for gap, refused in ((0.10, False), (0.01, True)):
        g = _guard(protective_stop=True)
        g.observe(np.zeros(3), _wall_scan(front + 0.175 + gap), accepted=True)
        out = g.execute(_moving(), AHEAD, None)
        assert out.refused is refused and out.braked is refused
        if refused:
            assert out.out.state == g.execution.brake(_moving(), T).state


def test_a_scan_the_supervisor_rejected_is_not_remembered():
    g = _guard(protective_stop=True)
    g.observe(np.zeros(3), _wall_scan(PLATFORM.length / 2 + 0.18), accepted=False)
    assert not g.execute(_moving(), AHEAD, None).refused


def test_the_speed_limit_near_obstacles_caps_the_increment():
    g = _guard(speed_limit_near_obstacles=0.2)
    scan = _wall_scan(0.8)
    points = g.obstacle_points(scan)
    np.testing.assert_array_equal(points, scan.hit_points())
    out = g.execute(_moving(), AHEAD, points)
    assert np.hypot(*out.u[:2]) / T == pytest.approx(0.2)  # capped from 0.5 m/s
    far = g.execute(_moving(), AHEAD, g.obstacle_points(_wall_scan(7.0)))
    np.testing.assert_array_equal(far.u, AHEAD)  # nothing near: unchanged


def test_points_for_the_sequencers_clearance_are_computed_without_a_limit():
    ex = ExecutionLayer(PLATFORM, ControllerParams())
    g = SafetyGuard(SafetyParams(), PLATFORM, T, ex, points_for_sequencer=True)
    assert g.needs_points and g.obstacle_points(_wall_scan(1.0)).shape[1] == 2
