"""The predictive scheme never creeps into what it is already close to (issue 14).

Before: the exact check let a point already inside the margin come 1 mm closer than it was
at the step's start, and the position controller put the platform up to 4.5 mm beyond the
checked pose while braking. A platform wedged at the jamb of the 0.60 m door (the doorway
study's layout, start offset 0.15 m, seed 1) came a fraction of a millimetre closer every
step, for 130 steps, into the door at t = 18.9 s.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

from mpcshare.execution.params import PlatformParams
from mpcshare.footprint import box_clearances
from mpcshare.runspec import RunSpec
from mpcshare.sequencer.predictive import PredictiveProblem

PL = PlatformParams()
T = 0.1
HL, HW = 0.5 * PL.length, 0.5 * PL.width


def wall_problem(gap: float) -> PredictiveProblem:
    """At rest at the origin, a wall across the way ``gap`` [m] in front of the footprint."""
    wall = np.column_stack([np.full(201, HL + gap), np.linspace(-1.0, 1.0, 201)])
    N = 25
    return PredictiveProblem(np.zeros(3), np.zeros(2), np.zeros((N, 3)), np.zeros((N, 2)),
                             wall, T, PL)


def creep(pr: PredictiveProblem, v: float) -> np.ndarray:
    plan = np.zeros((pr.N, 2))
    plan[0, 0] = v  # one stage at v, then rest
    return plan


def test_inside_the_margin_a_plan_may_hold_or_back_off_but_never_come_closer():
    pr = wall_problem(0.005)  # 5 mm: inside the check's 10 mm margin
    assert pr.clear0.min() < pr.verify_margin
    assert pr.verify(np.zeros((pr.N, 2)))  # standing still keeps the distance
    assert pr.verify(creep(pr, -0.05))  # backing off
    for v in (0.002, 0.005, 0.01):  # 0.2 mm, 0.5 mm, 1 mm closer: all refused
        assert pr.clearance(creep(pr, v)) < pr.clear0.min()
        assert not pr.verify(creep(pr, v)), v
    # outside the margin, the same creep is allowed down to the margin
    far = wall_problem(0.02)
    assert far.verify(creep(far, 0.005))


def _door_loop(t_max: float):
    sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "experiments"))
    from study_predictive import DOOR_SET

    over = tuple(o for o in DOOR_SET if not o.startswith("sim.t_max")) + (
        f"sim.t_max={t_max}", "obstacles.door.width=0.6",
        f"start=[1.15, 0.5, {math.pi / 2}]")
    return RunSpec("paper-doorway", "collaborative", 1, over, scheme="predictive").make_loop()


def test_wedged_in_the_060_door_it_does_not_creep_into_the_jamb():
    loop = _door_loop(22.0)
    seq = loop.predictive.sequencer
    least_perceived = math.inf
    while (end := loop.outcome()) is None:
        loop.step()
        step, pr = seq.last, seq.last_problem
        # what the plant drove is what was checked, to rounding
        np.testing.assert_allclose(loop.pose, step.x[1], atol=1e-9)
        if pr.near.shape[0]:
            least_perceived = min(least_perceived, float(
                box_clearances(loop.pose[None], pr.near, HL, HW).min()))
    assert end[0] != "collision", end
    assert least_perceived > 0.0  # no perceived point ever inside the footprint
