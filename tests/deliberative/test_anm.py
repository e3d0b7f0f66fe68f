"""The ANM's U_c (paper sec. 3.1.1) and the deliberative layer's modes."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mpcshare.deliberative import (
    ANMParams,
    AutonomousNavigationModule,
    DeliberativeLayer,
    MediatorParams,
    VFHParams,
    arbitration_weight,
)
from mpcshare.execution.params import PlatformParams
from mpcshare.world.scan import LaserScan

T = 0.1
HALF = (-math.pi / 2, math.pi / 2)


def empty_scan(pose):
    return LaserScan(-math.pi / 2, math.pi / 2, math.radians(0.5), 0.05, 8.191,
                     np.full(361, math.inf), pose=tuple(pose))


def scanner(pose):
    return (pose[0] + 0.2 * math.cos(pose[2]), pose[1] + 0.2 * math.sin(pose[2]), pose[2])


@pytest.mark.parametrize("method", ["vfh", "vfh+"])
@settings(max_examples=40, deadline=None)
@given(ux=st.floats(-0.05, 0.05), uy=st.floats(-0.05, 0.05), ut=st.floats(-0.3, 0.3),
       th=st.floats(-math.pi, math.pi), wall=st.floats(0.6, 1.5))
def test_u_c_has_the_humans_step_length(scenes, method, ux, uy, ut, th, wall):
    anm = AutonomousNavigationModule(ANMParams(vfh=VFHParams(method=method)),
                                     PlatformParams(), T)
    pose = (0.31, -0.12, th)
    c, s = math.cos(th), math.sin(th)
    seg = [((0.31 + wall * c - 2 * s, -0.12 + wall * s + 2 * c),
            (0.31 + wall * c + 2 * s, -0.12 + wall * s - 2 * c))]  # a wall across the way
    scan = scenes.cast(scanner(pose), seg)
    u_h = np.array([ux, uy, ut])
    out = anm.step(scan, pose, math.atan2(uy, ux), u_h=u_h)
    if out.blocked:
        np.testing.assert_array_equal(out.u_c, 0.0)
        assert math.isnan(out.theta_c)
    else:
        assert math.hypot(*out.u_c[:2]) == pytest.approx(math.hypot(ux, uy), abs=1e-15)
        # The same angle: +pi and -pi both are the heading change of a half turn.
        assert math.remainder(out.u_c[2] - (out.theta_c - th), 2 * math.pi) == \
            pytest.approx(0.0, abs=1e-9)
        if math.hypot(ux, uy) > 1e-9:
            assert math.atan2(out.u_c[1], out.u_c[0]) == pytest.approx(out.theta_c)


def test_alone_the_anm_steps_at_the_nominal_speed():
    anm = AutonomousNavigationModule(ANMParams(v_nominal=0.25), PlatformParams(), T)
    pose = (1.0, 2.0, 0.3)
    out = anm.step(empty_scan(scanner(pose)), pose, 1.0)
    assert math.hypot(*out.u_c[:2]) == pytest.approx(0.025)
    assert out.theta_c == pytest.approx(1.0)  # free space: the target itself
    assert out.u_c[2] == pytest.approx(0.7)
    assert out.turning_radius == pytest.approx(0.25 / PlatformParams().omega_max)


def test_a_stopped_human_gets_no_translation_from_the_anm():
    anm = AutonomousNavigationModule(ANMParams(), PlatformParams(), T)
    out = anm.step(empty_scan((0.2, 0, 0)), (0, 0, 0), 0.5, u_h=np.zeros(3))
    np.testing.assert_array_equal(out.u_c[:2], 0.0)


def layer(**anm_kw):
    return DeliberativeLayer(ANMParams(**anm_kw), MediatorParams(), PlatformParams(), T)


def test_with_no_danger_u_c_is_u_h_and_the_human_drives():
    # Paper sec. 2.3: in the absence of danger the ANM generates U_c close to U_h.
    dl = layer()
    pose = np.array([0.0, 0.0, 0.2])
    u_h = np.array([0.029, 0.006, 0.01])
    out = dl.step(empty_scan(scanner(pose)), pose, u_h, (7.0, 0.0, 0.0))
    np.testing.assert_allclose(out.u_c[:2], u_h[:2], atol=1e-15)
    assert out.phase == "supervision" and out.alpha == 0.0
    np.testing.assert_array_equal(out.u_m, u_h)


def test_target_destination_aims_the_anm_at_the_goal():
    dl = layer(target="destination")
    pose = np.array([0.0, 0.0, 0.0])
    out = dl.step(empty_scan(scanner(pose)), pose, np.array([0.03, 0.0, 0.0]), (1.0, 1.0))
    assert out.theta_c == pytest.approx(math.pi / 4)
    assert math.hypot(*out.u_c[:2]) == pytest.approx(0.03)


def box_ahead(scenes, pose):
    box = scenes.polygon([(0.9, -0.2), (1.3, -0.2), (1.3, 0.2), (0.9, 0.2)])
    return scenes.cast(scanner(pose), box)


def test_the_modes_apply_their_own_alpha(scenes):
    pose = np.array([0.0, 0.0, 0.0])
    u_h = np.array([0.03, 0.0, 0.0])
    goal = (7.0, 0.0, 0.0)
    scan = box_ahead(scenes, pose)
    collab = layer().step(scan, pose, u_h, goal, mode="collaborative")
    human = layer().step(scan, pose, u_h, goal, mode="human")
    alone = layer().step(scan, pose, None, goal, mode="anm")
    # Collaborative: eq. 5 from the indices, and the blend.
    assert collab.phase == "correction"  # the box is 0.575 m ahead of the front
    assert collab.alpha == pytest.approx(arbitration_weight(collab.p_h, collab.p_c, 0.6))
    assert 0.5 < collab.alpha < 1.0
    np.testing.assert_allclose(collab.u_m, (1 - collab.alpha) * u_h
                               + collab.alpha * collab.u_c)
    # Human: alpha = 0, U_m = U_h, the indices still recorded (the same as collaborative).
    assert human.alpha == 0.0 and human.mode == "human"
    np.testing.assert_array_equal(human.u_m, u_h)
    assert (human.p_h, human.p_c, human.phase) == (collab.p_h, collab.p_c, collab.phase)
    # ANM alone: U_m = U_c at the nominal speed, aiming round the box.
    assert alone.alpha == 1.0 and alone.phase == "correction"
    np.testing.assert_array_equal(alone.u_m, alone.u_c)
    assert math.hypot(*alone.u_c[:2]) == pytest.approx(0.3 * T)
    assert abs(alone.theta_c) > math.radians(15)


def test_layer_rejects_bad_calls():
    dl = layer()
    pose = np.zeros(3)
    scan = empty_scan(scanner(pose))
    with pytest.raises(ValueError, match="^mode:"):
        dl.step(scan, pose, np.zeros(3), (1, 0), mode="robot")
    with pytest.raises(ValueError, match="^u_h:"):
        dl.step(scan, pose, None, (1, 0))
    with pytest.raises(ValueError, match="^u_h:"):
        dl.step(scan, pose, np.array([np.nan, 0, 0]), (1, 0))


def test_reset_forgets_the_map(scenes):
    dl = layer()
    pose = np.zeros(3)
    dl.step(box_ahead(scenes, pose), pose, np.array([0.03, 0, 0]), (7, 0))
    assert dl.anm.vfh.grid.values.sum() > 0
    dl.reset()
    assert dl.anm.vfh.grid.values.sum() == 0
    out = dl.step(empty_scan(scanner(pose)), pose, np.array([0.03, 0, 0]), (7, 0))
    assert out.theta_c == pytest.approx(0.0)
