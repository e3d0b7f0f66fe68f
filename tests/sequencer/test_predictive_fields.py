"""The predictive sequencer on 200 random seeded obstacle fields (issue 14, item 6).

A straight-driving person who does not see the laser-only boxes put on their line: the
platform must never touch anything the laser sees. The sequencer alone is tested here (its
plan's first stage applied exactly, alpha = 0: the person's command is the reference, so
only the constraints keep it off); the whole loop on random scenes is
``experiments/study_schemes.py``'s.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from mpcshare.execution.plant import Unicycle
from mpcshare.generate import FieldParams, generate_scenes
from mpcshare.sequencer.predictive import PredictiveParams
from mpcshare.sequencer.predictive.problem import unicycle_step
from mpcshare.sequencer.predictive.sequencer import PredictiveSequencer
from mpcshare.world import Laser

N_FIELDS = 200
STEPS = 60  # 6 s: 1.8 m at the person's 0.3 m/s, into the boxes on the line


_SEQUENCERS: dict = {}


def sequencer(sc) -> PredictiveSequencer:
    """The predictive sequencer for the scene's platform and period, as new.

    One per (platform, T), ``reset()`` before each field: building one (its CasADi rollout
    and Jacobian) costs as much as a tenth of a field's run, and a reset one plans exactly
    as a new one does (the test of that is below).
    """
    key = (sc.platform, sc.sim.T)
    if key not in _SEQUENCERS:
        _SEQUENCERS[key] = PredictiveSequencer(PredictiveParams(), sc.platform, sc.sim.T)
    seq = _SEQUENCERS[key]
    seq.reset()
    return seq


def run_field(sc, seed: int, seq: PredictiveSequencer | None = None
              ) -> tuple[float, float, float]:
    """(least clearance to a positive obstacle, progress toward the goal [m], final clearance).

    ``seq``: the sequencer to drive (default: :func:`sequencer`'s, reset).
    """
    full = sc.build_world()
    laser = Laser(sc.laser, full)
    world = full.visible_to_laser(sc.laser.height)  # only what the laser sees counts
    plant = Unicycle(sc.platform)
    T = sc.sim.T
    rng = np.random.default_rng(seed)
    seq = sequencer(sc) if seq is None else seq
    x = np.array(sc.start, dtype=float)
    vel = np.zeros(2)
    gx, gy = sc.goal[0], sc.goal[1]
    least = world.clearance(plant.footprint(x))
    d0 = math.hypot(gx - x[0], gy - x[1])
    for k in range(STEPS):
        if math.hypot(gx - x[0], gy - x[1]) <= sc.sim.goal_tolerance:
            break
        err = math.remainder(math.atan2(gy - x[1], gx - x[0]) - x[2], math.tau)
        human = (0.3 * max(0.0, math.cos(err)), max(-1.2, min(1.2, 2.0 * err)))
        out = seq.step(x, vel, human, scan=laser.scan(x, rng, k * T))
        vel = out.plan[0]
        x = unicycle_step(x, vel[0], vel[1], T)
        least = min(least, world.clearance(plant.footprint(x)))
    return least, d0 - math.hypot(gx - x[0], gy - x[1]), world.clearance(plant.footprint(x))


@pytest.mark.slow  # a third of the suite's CPU: conftest.py runs its file first
def test_200_random_fields_straight_driver_zero_collisions():
    scenes = generate_scenes("field", N_FIELDS, seed=14,
                             params=FieldParams(driver="straight", length=(2.5, 3.5)))
    results = [run_field(sc, i) for i, sc in enumerate(scenes)]
    least = np.array([r[0] for r in results])
    assert least.min() > 0.0, f"contact in fields {np.flatnonzero(least <= 0.0).tolist()}"
    # The claim is safety, but it must not be bought by standing still: the platform gets
    # on toward the goal (at most 1.8 m in the time given) or stops close in front of what
    # blocks the person's straight line (alpha = 0 here: nobody steers round it).
    progress = np.array([r[1] for r in results])
    final = np.array([r[2] for r in results])
    moved_or_blocked = (progress >= 1.0) | (final <= 0.15)
    assert np.mean(moved_or_blocked) >= 0.95, np.flatnonzero(~moved_or_blocked).tolist()


def test_a_reset_sequencer_drives_a_field_as_a_new_one():
    """The shared sequencer of the 200 fields forgets everything between them: after a
    field it holds no plan and no remembered point, and the next field runs on it as on a
    new sequencer, to the bit. (Break: drop ``self.memory.reset()`` or ``self.plan = None``
    from ``PredictiveSequencer.reset``, or the ``reset()`` in :func:`sequencer`.)"""
    scenes = generate_scenes("field", 2, seed=14,
                             params=FieldParams(driver="straight", length=(2.5, 3.5)))
    run_field(scenes[0], 0)  # leaves a plan, a memory and statuses behind
    seq = sequencer(scenes[1])
    assert seq.plan is None and seq.memory.points.shape == (0, 2) and not seq.statuses
    fresh = PredictiveSequencer(PredictiveParams(), scenes[1].platform, scenes[1].sim.T)
    assert run_field(scenes[1], 1, seq) == run_field(scenes[1], 1, fresh)
