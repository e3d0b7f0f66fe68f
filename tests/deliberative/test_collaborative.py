"""The collaborative scheme's reading of the person (issue 21): side memory and the ANM's way.

The claims: a person's reaction (the stick leaving their course) refuses the side they
steer away from, a course correction does not; the ANM's direction is never on a refused
side, and where the side it would otherwise take is refused it takes the allowed one or
none; with the reaction's side refused, the sequencer's command never turns further toward
it than the safety filter alone (the same plan with no ANM signal) does.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mpcshare.collaborative import CollaborativeLayer
from mpcshare.deliberative.collaborative import PersonSide, yielding_direction
from mpcshare.execution.params import PlatformParams
from mpcshare.scenario import load_scenario
from mpcshare.sequencer.predictive import PredictiveParams
from mpcshare.sequencer.predictive.sequencer import PredictiveSequencer

PL = PlatformParams()
HL, HW = 0.5 * PL.length, 0.5 * PL.width
T = 0.1
Q = PredictiveParams()


def side(**state) -> PersonSide:
    s = PersonSide(0.25, 2.0, PL.omega_max, T, PL.v_max)
    for k, v in state.items():
        setattr(s, k, v)
    return s


def box(cx, cy, sx, sy, n=12) -> np.ndarray:
    """Points every few cm round a box's outline (what a laser sees of it)."""
    t = np.linspace(0.0, 1.0, n, endpoint=False)
    hx, hy = 0.5 * sx, 0.5 * sy
    edges = [np.column_stack([cx - hx + sx * t, np.full(n, cy - hy)]),
             np.column_stack([np.full(n, cx + hx), cy - hy + sy * t]),
             np.column_stack([cx + hx - sx * t, np.full(n, cy + hy)]),
             np.column_stack([np.full(n, cx - hx), cy + hy - sy * t])]
    return np.vstack(edges)


def direction(pose, person, memory, pts, v=0.3):
    kmax = PL.omega_max / max(v, 0.05)
    return yielding_direction(pose, person, memory, pts, fan=90.0, need=0.6,
                              gain=Q.anm_gain, kappa_max=kmax, lookahead=3.0,
                              step=Q.path_step, half_length=HL, half_width=HW, margin=0.02)


def drive(memory: PersonSide, turns, v=0.3, heading=0.0):
    """Feed the memory a stick's turn deflections, the platform going straight."""
    for i, t in enumerate(turns):
        memory.step((0.03 * i, 0.0, heading), (v, t * PL.omega_max))
    return memory


def test_a_sudden_turn_away_from_the_course_is_a_reaction_a_gradual_one_is_not():
    # Broken on purpose (`now` set on |away| alone, no course direction): the gradual
    # turn back onto a line is taken for a reaction and the second assertion fails.
    quick = drive(side(), [0.0] * 20 + [-0.6])
    assert quick.side == -1 and quick.turning == -1
    slow = drive(side(), [0.0] * 20 + list(np.linspace(0.0, 0.5, 30)))
    assert slow.side == 0


def test_the_first_side_is_kept_while_remembered_and_forgotten_after_the_distance():
    # Broken on purpose (a later reaction allowed to replace the side remembered): the
    # turn back left refuses the right instead, and the assertion fails.
    m = drive(side(), [0.0] * 20 + [-0.6] * 3 + [0.0] * 5 + [0.6] * 3)
    assert m.side == -1
    for i in range(80):  # 2.4 m straight on: forgotten
        m.step((1.0 + 0.03 * i, 0.0, 0.0), (0.3, 0.0))
    assert m.side == 0


@settings(max_examples=60)
@given(st.sampled_from([-1, 1]), st.floats(1.0, 1.8), st.floats(0.0, 0.15),
       st.floats(0.2, 0.5), st.floats(-0.3, 0.3), st.booleans())
def test_the_anms_direction_is_never_on_a_refused_side(s, dist, lean, size, person, now):
    # The box ahead leans toward the side s the person steers to, so that the nearest free
    # way round is on -s, the refused side: the claim is tight. Broken on purpose (the
    # `allowed` check in yielding_direction skipped): the nearest free way, on -s, is
    # returned and the assertion fails.
    pts = box(dist + 0.5 * size, s * lean, size, size)
    m = side(side=s, heading=0.0, turning=s if now else 0)
    d, free = direction(np.zeros(3), person, m, pts)
    if math.isfinite(d):
        assert s * math.remainder(d, math.tau) >= -1e-9
        if now:
            assert s * math.remainder(d - person, math.tau) >= -1e-9
        assert free > 0.0
    free_way, _ = direction(np.zeros(3), person, side(), pts)  # nothing refused
    assert math.isfinite(free_way)


def test_with_nothing_refused_the_anm_takes_the_nearest_free_way():
    pts = box(1.0, 0.1, 0.4, 0.4)  # a box just left of straight ahead: round its right
    d, _ = direction(np.zeros(3), 0.0, side(), pts)
    assert -math.radians(60) <= d < 0.0


@pytest.fixture(scope="module")
def layer():
    sc = load_scenario("paper-obstacles", ["scheme=collaborative"])
    return CollaborativeLayer(sc, sc.sim.T)


@settings(max_examples=25)
@given(st.sampled_from([-1, 1]), st.floats(0.3, 0.8), st.floats(0.9, 1.6),
       st.floats(-0.35, 0.35), st.floats(0.25, 0.5))
def test_the_command_turns_no_further_to_the_refused_side_than_the_filter(layer, s, turn,
                                                                         dist, lateral,
                                                                         size):
    # The person reacts toward s at `turn` of full deflection, a box the laser sees ahead.
    # Where their own way is free, whatever the layer's ANM signal, at alpha = 1 (the
    # strongest push) the plan's first turn rate is at least as far toward s as the safety
    # filter's alone (the same plan with no ANM signal): the laser's points may force a
    # turn toward -s, the ANM never adds one. Where their way is blocked, the ANM's
    # direction is beyond their stick's, toward s. Broken on purpose (`signal` returning
    # the direction while the person reacts): an ANM path toward s that turns less sharply
    # than the stick pulls the command back toward -s, and the assertion fails.
    human = (0.3, s * turn * PL.omega_max)
    pose = np.array([0.6, 0.0, 0.0])
    pts = box(dist, lateral, size, size) + pose[:2]
    layer.reset()
    drive(layer.side, [0.0] * 20)
    d = layer.signal(pose, human, pts)  # the reaction's first period
    assert layer.side.turning == s
    person = math.atan2(s * turn, 0.3 / PL.v_max)
    if not layer._own_way_free(pose, human, pts):  # their way blocked: the ANM's is beyond
        assert not math.isfinite(d) or s * math.remainder(d - person, math.tau) >= -1e-9
        return
    filt = PredictiveSequencer(Q, PL, T).step(pose, (0.3, 0.0), human, None, 0.0,
                                              points=pts)
    anm = (0.3, d) if math.isfinite(d) else None
    out = PredictiveSequencer(Q, PL, T).step(pose, (0.3, 0.0), human, anm, 1.0, points=pts)
    assert s * out.command[1] >= s * filt.command[1] - 1e-6, (out.command, filt.command, d)


def test_after_the_reaction_the_anm_helps_on_the_side_the_person_took():
    # The reaction over (the stick back on the course), the box still ahead: the ANM's
    # signal is back, on the side the person steered to. Broken on purpose (the memory
    # not kept: PersonSide.side reset at the reaction's end): the nearest way, left, is
    # taken and the assertion fails.
    layer_ = CollaborativeLayer(load_scenario("paper-obstacles", ["scheme=collaborative"]),
                                T)
    drive(layer_.side, [0.0] * 20 + [-0.6] * 3 + [0.0] * 3)
    assert layer_.side.side == -1 and layer_.side.turning == 0
    pts = box(1.0, -0.05, 0.4, 0.4) + [0.6, 0.0]  # centred a hair right: left is nearer
    d = layer_.signal(np.array([0.6, 0.0, 0.0]), (0.3, 0.0), pts)
    assert math.isfinite(d) and d < 0.0
    layer_.reset()
    nearest = layer_.signal(np.array([0.6, 0.0, 0.0]), (0.3, 0.0), pts)
    assert nearest > 0.0
