"""The deliberative layer on the simulated laser in the paper's scenario 1 world."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mpcshare.deliberative import DeliberativeLayer
from mpcshare.scenario import load_scenario
from mpcshare.world import laser as laser_mod


@pytest.fixture(scope="module")
def setup():
    sc = load_scenario("paper-obstacles")
    world = sc.build_world()
    laser = laser_mod.Laser(sc.laser, world)
    return sc, laser


def step(setup, pose, u_h, mode="collaborative"):
    sc, laser = setup
    layer = DeliberativeLayer(sc.anm, sc.mediator, sc.platform, sc.sim.T)
    pose = np.asarray(pose, dtype=float)
    for _ in range(3):  # a few scans to build certainty
        out = layer.step(laser.scan(pose), pose, u_h, np.asarray(sc.goal), mode=mode)
    return out


def test_the_hole_is_invisible_the_free_distance_reaches_the_box(setup):
    # Heading for hole B from x = 0.6: the laser's plane crosses nothing of B, so the free
    # distance runs to box C's face at x = 3.3 (from the front at 0.6 + 0.325).
    out = step(setup, (0.6, 0.0, 0.0), np.array([0.03, 0.0, 0.0]))
    assert out.d_h == pytest.approx(3.3 - 0.6 - 0.325, abs=0.03)
    assert out.phase == "supervision" and out.alpha == 0.0


def test_heading_into_the_box_is_corrected_round_it(setup):
    out = step(setup, (2.6, 0.0, 0.0), np.array([0.03, 0.0, 0.0]))
    assert out.d_h == pytest.approx(3.3 - 2.6 - 0.325, abs=0.03)
    assert out.phase == "correction" and out.alpha > 0.5
    assert not out.blocked and abs(out.theta_c) > math.radians(20)
    assert out.d_c > out.d_h
