"""The predictive scheme does not freeze with its nose at an obstacle (issue 14, freezes).

The scene is cut from a random field that froze (the schemes study's field-route-8): the
person follows their route, whose first waypoint lies just past a post only the laser sees;
they push on into it. Before the ANM could back out, the chair stood with its front 1 cm
from the post for the rest of the run (every forward plan blocked, each plan ending at
rest, so the plan stayed at rest: 242 fallbacks in 300 steps). Two changes each undo it:
the ANM's direction searched for the footprint (it then never gets pinned), and the ANM
backing out once pinned (the search off).
"""

from __future__ import annotations

import numpy as np

from mpcshare.deliberative.params import MediatorParams
from mpcshare.deliberative.predictive import Escape, PredictiveMediator
from mpcshare.execution.params import PlatformParams
from mpcshare.loop import Loop
from mpcshare.scenario import scenario_from_dict
from mpcshare.sequencer.predictive import PredictiveParams

POST_SCENE = {
    "name": "nose-at-a-laser-only-post",
    "scheme": "predictive",
    "start": [0.0, 0.0, -0.0775],
    "goal": [3.2, -0.45, 0.0],
    "sim": {"t_max": 30.0},
    "obstacles": [
        {"id": "laser_post", "type": "circle", "center": [1.854, -0.733], "radius": 0.114,
         "height": 0.61, "perceived_by_human": False},
        {"id": "both_box", "type": "polygon", "height": 0.99, "perceived_by_human": True,
         "vertices": [[1.6125, 0.2679], [1.8938, 0.1181], [2.1359, 0.5726],
                      [1.8546, 0.7224]]},
    ],
    "human": {"route": [[1.7, -0.596], [3.2, -0.45]], "lookahead": 1.0},
}


def test_nose_at_a_laser_only_post_reaches_the_goal():
    sc = scenario_from_dict(POST_SCENE)
    res = Loop(sc, "collaborative", seed=0).run()
    assert res.termination == "goal", (res.termination, res.hit)
    assert min(r.clearance for r in res.records) > 0.0  # never touched anything


def test_nose_at_the_post_without_the_direction_search_backs_out_and_reaches_the_goal():
    """The search off, the chair reaches the post (as before) and backs out of it."""
    doc = {**POST_SCENE, "predictive": {"anm_search": 0.0}}
    res = Loop(scenario_from_dict(doc), "collaborative", seed=0).run()
    assert res.termination == "goal", (res.termination, res.hit)
    assert min(r.clearance for r in res.records) > 0.0
    assert min(r.v for r in res.records) < -0.1  # it did back out


def test_the_post_scene_without_backing_out_freezes():
    """The same scene with the escape off: the chair stands at the post (the mechanism).

    (12 s: it reaches the post in about 6 s; with the escape the goal takes 13 s.)
    """
    doc = {**POST_SCENE, "sim": {"t_max": 12.0},
           "predictive": {"escape_speed": 0.0, "anm_search": 0.0}}
    res = Loop(scenario_from_dict(doc), "collaborative", seed=0).run()
    assert res.termination == "timeout"
    last = res.records[-30:]  # its last 3 s: standing at the post
    assert max(abs(r.v) for r in last) < 0.03
    assert max(r.x for r in res.records) < 1.7


def test_escape_backs_out_only_when_asked_and_blocked_and_ends_when_free():
    q = PredictiveParams()
    e = Escape(q, 0.1)
    pose = np.array([0.0, 0.0, 0.0])
    assert not e.step(pose, (0.0, 0.0), 0.0, False, asked=False)  # stick at rest
    assert not e.step(pose, (0.0, 0.0), 1.0, False, asked=True)  # forward path free
    assert e.step(pose, (0.0, 0.0), 0.0, False, asked=True)  # blocked at once
    assert e.floor == 1.0
    back = pose.copy()
    for _ in range(4):  # backing: stays on while the forward path is short
        back = back - np.array([0.03, 0.0, 0.0])
        assert e.step(back, (-0.15, 0.0), 0.1, False, asked=True)
    assert e.backed > 0.08
    assert not e.step(back, (-0.15, 0.0), q.escape_release, False, asked=True)
    assert e.floor == 1.0  # committed to going forward after it
    ahead = back + np.array([q.escape_max + 0.01, 0.0, 0.0])
    e.step(ahead, (0.3, 0.0), 3.0, False, asked=True)
    assert e.floor == 0.0


def test_escape_is_capped_and_rearms_only_after_going_forward():
    q = PredictiveParams()
    e = Escape(q, 0.1)
    x = np.array([0.0, 0.0, 0.0])
    assert e.step(x, (0.0, 0.0), 0.0, True, asked=True)  # VFH blocked
    while e.active:
        x = x - np.array([0.05, 0.0, 0.0])
        e.step(x, (-0.15, 0.0), 0.0, True, asked=True)
    assert e.backed >= q.escape_max - 1e-9 and not e.armed
    assert not e.step(x, (0.0, 0.0), 0.0, True, asked=True)  # not again at once


def test_mediator_takes_a_freer_direction_where_vfhs_is_blocked_for_the_footprint():
    """A wall 0.17 m off the platform's right side; VFH's direction turns right into it.

    The footprint swept toward that direction meets the wall within 0.3 m (a disc of VFH+'s
    0.2 m radius would not); straight on is free: the mediator takes a direction off the
    wall, whose path is free longer, and the ANM's weight follows its freer path.
    """
    pl = PlatformParams()
    q = PredictiveParams()
    wall = np.column_stack([np.linspace(-0.5, 3.0, 120), np.full(120, -0.45)])
    pose = np.array([0.0, 0.0, 0.0])
    into = -0.6
    out = PredictiveMediator(MediatorParams(), q, pl, 0.1).step(pose, (0.3, 0.0), into, wall)
    plain = PredictiveMediator(MediatorParams(), PredictiveParams(anm_search=0.0), pl, 0.1)
    ref = plain.step(pose, (0.3, 0.0), into, wall)
    assert ref.d_c < q.escape_release  # VFH's way: the footprint meets the wall
    assert out.d_c > ref.d_c + q.path_step
    assert out.direction > into  # off the wall
    assert out.p_c > ref.p_c
