"""The protective stop (:mod:`mpcshare.safety.protective`): geometry, memory, and the loop.

Claims checked: the footprint's signed clearance equals the distance to the rectangle's
sides (analytic cases, and a brute-force distance to its four edges under hypothesis); a
stop from speed v covers v^2 / (2 a_max); a command is refused exactly when its period and
stop would come within the margin; the memory forgets after ``protective_memory``; and in the
closed loop, with the protective stop on, the platform never touches an obstacle the laser
sees, whatever the human does (the stick stuck forward included), while without it the same
runs do collide (so the property is not vacuous).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mpcshare.execution import ControllerParams, ExecutionLayer, PlatformParams, UnicycleState
from mpcshare.safety.protective import (
    MERGE_ABOVE,
    MERGE_CELL,
    ProtectiveField,
    footprint_clearance,
)

HL, HW = 0.325, 0.275  # the default platform's half length and half width [m]


# -- geometry --------------------------------------------------------------------------------


@pytest.mark.parametrize(("pose", "point", "expected"), [
    ((0, 0, 0), (1.0, 0.0), 1.0 - HL),                       # ahead of the front side
    ((0, 0, 0), (0.0, -1.0), 1.0 - HW),                      # beside
    ((0, 0, 0), (HL + 0.3, HW + 0.4), 0.5),                  # off a corner: 3-4-5
    ((0, 0, 0), (0.0, 0.0), -HW),                            # the centre: nearest side
    ((0, 0, 0), (HL, 0.1), 0.0),                             # on the boundary
    ((1, 2, math.pi / 2), (1.0, 3.0), 1.0 - HL),             # turned: ahead is +y
    ((1, 2, math.pi / 2), (2.0, 2.0), 1.0 - HW),
])
def test_footprint_clearance_analytic(pose, point, expected):
    d = footprint_clearance(np.array([pose], float), np.array([point], float), HL, HW)
    assert d.shape == (1,)
    assert d[0] == pytest.approx(expected, abs=1e-12)


def _edge_distance(pose, p):
    """Brute force: distance from p to the four edges of the footprint at pose."""
    x, y, th = pose
    c, s = math.cos(th), math.sin(th)
    corners = [(x + c * a - s * b, y + s * a + c * b)
               for a, b in ((HL, -HW), (HL, HW), (-HL, HW), (-HL, -HW))]
    best = math.inf
    for (ax, ay), (bx, by) in zip(corners, corners[1:] + corners[:1], strict=True):
        ex, ey = bx - ax, by - ay
        u = max(0.0, min(1.0, ((p[0] - ax) * ex + (p[1] - ay) * ey) / (ex * ex + ey * ey)))
        best = min(best, math.hypot(p[0] - ax - u * ex, p[1] - ay - u * ey))
    return best


@settings(max_examples=200, deadline=None)
@given(x=st.floats(-3, 3), y=st.floats(-3, 3), th=st.floats(-4, 4),
       px=st.floats(-4, 4), py=st.floats(-4, 4))
def test_footprint_clearance_is_the_distance_to_the_edges(x, y, th, px, py):
    d = float(footprint_clearance(np.array([[x, y, th]]), np.array([[px, py]]), HL, HW)[0])
    c, s = math.cos(th), math.sin(th)
    lx, ly = c * (px - x) + s * (py - y), -s * (px - x) + c * (py - y)
    inside = abs(lx) < HL and abs(ly) < HW
    assert abs(d) == pytest.approx(_edge_distance((x, y, th), (px, py)), abs=1e-9)
    assert (d < 0) == inside or abs(d) < 1e-9


def test_footprint_clearance_takes_the_nearest_point_per_pose():
    poses = np.array([[0, 0, 0], [2, 0, 0]], float)
    pts = np.array([[1.0, 0.0], [3.0, 0.0], [10.0, 10.0]])
    np.testing.assert_allclose(footprint_clearance(poses, pts, HL, HW), [1 - HL, 1 - HL])
    assert np.isposinf(footprint_clearance(poses, np.zeros((0, 2)), HL, HW)).all()


# -- the stop ---------------------------------------------------------------------------------


def _layer(**kw):
    return ExecutionLayer(PlatformParams(**kw), ControllerParams())


@pytest.mark.parametrize("v", [0.1, 0.3, 0.5])
def test_braking_path_covers_the_braking_distance_and_ends_at_rest(v):
    ex = _layer()
    path = ex.braking_path(UnicycleState(0.0, 0.0, 0.0, v, 0.0), 0.1)
    a = ex.platform.a_max
    # v^2 / (2 a), less at most one substep's travel at v (the discrete stop starts slower).
    assert v * v / (2 * a) - v * 0.01 - 1e-9 <= path[-1, 0] <= v * v / (2 * a) + 1e-9
    assert np.all(np.diff(path[:, 0]) >= -1e-12)  # never backwards
    assert np.max(np.hypot(*np.diff(path[:, :2], axis=0).T)) <= v * 0.02 + 1e-12  # sampling
    # Braking as the plant would: the same end as repeated brake() periods.
    st_ = UnicycleState(0.0, 0.0, 0.0, v, 0.0)
    for _ in range(10):
        st_ = ex.brake(st_, 0.1).state
    assert path[-1, 0] == pytest.approx(st_.x, abs=1e-12)
    assert ex.braking_path(UnicycleState(1.0, 2.0, 0.3, 0.0, 0.0), 0.1).shape == (0, 3)


@settings(max_examples=100, deadline=None)
@given(v=st.floats(-0.5, 0.5), w=st.floats(-1.2, 1.2), th=st.floats(-4, 4),
       every=st.integers(1, 5))
def test_braking_path_is_the_plants_own_stop_sampled(v, w, th, every):
    """The closed form equals the plant stepped substep by substep with (v, omega) = 0."""
    ex = _layer()
    st_ = UnicycleState(0.3, -0.2, th, v, w)
    dt = 0.1 / ex.controller.params.substeps
    ref = []
    for _ in range(200):
        st_ = ex.plant.step(st_, 0.0, 0.0, dt)
        ref.append((st_.x, st_.y, st_.theta))
        if st_.v == 0.0 and st_.omega == 0.0:
            break
    n = len(ref) if (v or w) else 0
    path = ex.braking_path(UnicycleState(0.3, -0.2, th, v, w), 0.1, every=every)
    want = [ref[i - 1] for i in range(1, n + 1) if i % every == 0 or i == n]
    assert path.shape == (len(want), 3)
    np.testing.assert_allclose(path, np.array(want).reshape(-1, 3), atol=1e-12)


def test_braking_path_of_a_turn_stops_turning():
    ex = _layer()
    path = ex.braking_path(UnicycleState(0.0, 0.0, 0.0, 0.0, 1.2), 0.1)
    a = ex.platform.alpha_max
    assert path[-1, 2] == pytest.approx(1.2 ** 2 / (2 * a), abs=1.2 * 0.01)
    np.testing.assert_allclose(path[:, :2], 0.0, atol=1e-12)


# -- the check ---------------------------------------------------------------------------------


def _field(margin=0.02, memory=3.0, reach=2.0):  # memory, reach [m]
    return ProtectiveField(HL, HW, margin, memory, reach)


def _wall(x, y0=-1.0, y1=1.0, n=81):
    return np.column_stack([np.full(n, x), np.linspace(y0, y1, n)])


def _forward_path(x0, v, ex=None):
    """The poses of one period at v and the stop that follows (what the loop checks)."""
    ex = ex or _layer()
    st_ = UnicycleState(x0 + v * 0.1, 0.0, 0.0, v, 0.0)
    period = np.array([[x0 + v * 0.1 * i / 5, 0.0, 0.0] for i in range(1, 6)])
    return np.concatenate([period, ex.braking_path(st_, 0.1)])


def test_a_command_whose_stop_reaches_the_wall_is_refused():
    f = _field()
    f.observe(np.zeros(3), None, points=_wall(1.0))
    pose = np.zeros(3)
    v = 0.5  # period 0.05 m + stop 0.125 m: the front side reaches 0.325 + 0.175 = 0.5 m
    free = 1.0 - HL  # 0.675 m between the front side and the wall
    assert f.allows(pose, _forward_path(0.0, v))
    f2 = _field()
    # 1 cm beyond the stop: within the margin
    f2.observe(np.zeros(3), None, points=_wall(HL + 0.175 + 0.01))
    assert not f2.allows(pose, _forward_path(0.0, v))
    f3 = _field()
    # 3 cm beyond: outside the margin
    f3.observe(np.zeros(3), None, points=_wall(HL + 0.175 + 0.03))
    assert f3.allows(pose, _forward_path(0.0, v))
    assert free > 0.175


def test_already_too_close_it_may_back_away_or_turn_but_not_come_closer():
    f = _field(margin=0.05)
    # 1 cm in front: inside the 5 cm margin
    f.observe(np.zeros(3), None, points=_wall(HL + 0.01))
    pose = np.zeros(3)
    closer = np.array([[0.005, 0.0, 0.0]])
    away = np.array([[-0.02, 0.0, 0.0], [-0.03, 0.0, 0.0]])
    parallel = np.array([[0.0, 0.05, 0.0]])
    assert not f.allows(pose, closer)
    assert f.allows(pose, away)
    assert f.allows(pose, parallel)  # the same clearance, no closer


def test_points_beyond_reach_are_not_checked_and_none_means_free():
    f = _field(reach=0.5)
    assert f.allows(np.zeros(3), np.array([[5.0, 0.0, 0.0]]))  # nothing seen yet
    f.observe(np.zeros(3), None, points=_wall(0.6))
    # Beyond reach (0.6 > 0.5): not checked, even by a path that would run into it.
    assert f.allows(np.zeros(3), np.array([[0.5, 0.0, 0.0]]))


def _scan_seeing(points, pose, n=361):
    """A 180-degree LMS200-like scan from ``pose`` whose beams return at ``points`` (the
    nearest per beam) and read no return (+inf) elsewhere."""
    from mpcshare.world.scan import LaserScan

    inc = math.radians(0.5)
    ranges = np.full(n, np.inf)
    for px, py in np.asarray(points, float).reshape(-1, 2):
        b = math.remainder(math.atan2(py - pose[1], px - pose[0]) - pose[2], math.tau)
        i = round((b + math.pi / 2) / inc)
        if 0 <= i < n:
            ranges[i] = min(ranges[i], math.hypot(px - pose[0], py - pose[1]))
    return LaserScan(angle_min=-math.pi / 2, angle_max=-math.pi / 2 + (n - 1) * inc,
                     angle_increment=inc, range_min=0.05, range_max=8.191, ranges=ranges,
                     pose=tuple(float(v) for v in pose), time=0.0)


def test_the_memory_keeps_what_left_the_view_until_seen_again_or_far_away():
    f = _field(memory=1.5, reach=1.0)
    wall = np.column_stack([np.linspace(0.2, 0.5, 31), np.full(31, -0.4)])  # ahead, right
    a = np.zeros(3)
    f.observe(a, _scan_seeing(wall, a))
    assert f.memory_points.shape == (0, 2)  # in view: checked, not remembered
    b = np.array([0.6, 0.0, 0.0])  # drove past it: the wall is behind, out of view
    turn = np.array([[0.6, 0.0, t] for t in np.linspace(0.05, 0.6, 12)])  # rear swings right
    for _ in range(50):  # standing there, the laser sees nothing at all
        f.observe(b, _scan_seeing([], b))
        assert f.memory_points.shape[0] == len(wall)  # kept, and no copies pile up
        assert not f.allows(b, turn)
    f.observe(b, None)  # a rejected scan adds nothing and forgets nothing
    assert f.memory_points.shape[0] == len(wall)
    back = np.array([0.6, 0.0, math.pi])  # turned round: the scan sees there is nothing
    f.observe(back, _scan_seeing([], back))
    assert f.memory_points.shape == (0, 2)
    f.observe(a, _scan_seeing(wall, a))
    f.observe(b, _scan_seeing([], b))
    assert f.memory_points.shape[0] == len(wall)
    f.observe(np.array([3.0, 0.0, 0.0]), None)  # 2.5 m or more from every point: forgotten
    assert f.memory_points.shape == (0, 2)


def test_a_remembered_point_hidden_behind_a_nearer_return_is_kept():
    f = _field(memory=1.5, reach=1.0)
    pose = np.zeros(3)
    p = np.array([[0.6, 0.0]])
    f.observe(pose, None, points=p)
    f.observe(pose, None, points=np.zeros((0, 2)))  # p is now remembered
    assert f.memory_points.tolist() == p.tolist()
    f.observe(pose, _scan_seeing([[0.3, 0.0]], pose))  # a nearer return on its beam
    assert [0.6, 0.0] in f.memory_points.tolist()
    f.observe(pose, _scan_seeing([[0.8, 0.0]], pose))  # the beam reaches past it: gone
    assert [0.6, 0.0] not in f.memory_points.tolist()


def test_a_grazed_corner_is_kept_and_a_measured_or_vanished_point_is_dropped():
    """The corner of a door post, once beside it: the beam nearest its bearing passes it and
    the next one hits the post's face a few cm farther. Neither measures the corner again nor
    shows free space, so it stays remembered (a version that dropped it hit the post)."""
    pose = np.zeros(3)
    corner = np.array([[0.6, 0.0]])  # bearing 0: beam 180 of the scan from pose

    def remembered(ranges_at):
        f = _field(memory=1.5, reach=1.0)
        f.observe(pose, None, points=corner)
        f.observe(pose, None, points=np.zeros((0, 2)))
        sc = _scan_seeing([], pose)
        for i, r in ranges_at.items():
            sc.ranges[i] = r
        f.observe(pose, sc)
        return [0.6, 0.0] in f.memory_points.tolist()

    assert remembered({180: 0.9, 181: 0.63})                 # grazed: kept
    assert not remembered({179: 0.605})                      # measured again: dropped
    assert not remembered({})                                # no return round it: gone
    assert remembered({179: 0.9, 180: 0.9, 181: np.nan})     # one beam invalid: kept


def test_the_memory_takes_only_finite_returns_within_reach_and_merges_repeats():
    f = _field(reach=1.0)
    f.observe(np.zeros(3), None,
              points=np.array([[np.nan, 0.5], [0.5, np.inf], [0.5, 0.5], [3.0, 3.0]]))
    assert f.points.tolist() == [[0.5, 0.5]]
    wall = _wall(0.6, -0.7, 0.7, n=141)  # 1 cm apart, all within reach
    for i in range(60):  # remembered again and again (no scan to say it is in view)
        f.observe(np.zeros(3), None, points=wall + 1e-4 * i)
        # Merged whenever it has doubled since the last merge (and passed MERGE_ABOVE):
        # about one copy of the wall per 5 mm cell, never the 60 copies.
        assert f.memory_points.shape[0] <= 2 * max(MERGE_ABOVE, 2 * wall.shape[0]) \
            + wall.shape[0]
    assert 60 * wall.shape[0] > 2 * max(MERGE_ABOVE, 2 * wall.shape[0])  # so it merged
    cells = np.unique(np.floor(f.memory_points / MERGE_CELL), axis=0).shape[0]
    assert cells >= wall.shape[0]  # nothing lost: every point of the wall is still there


def test_bad_parameters_are_value_errors_naming_them():
    for kw, name in (({"half_length": 0.0}, "half_length"), ({"margin": -0.1}, "margin"),
                     ({"memory": math.nan}, "memory"), ({"reach": -1.0}, "reach")):
        args = {"half_length": HL, "half_width": HW, "margin": 0.02, "memory": 1.0,
                "reach": 1.0, **kw}
        with pytest.raises(ValueError, match=name):
            ProtectiveField(**args)


# -- the closed loop ---------------------------------------------------------------------------


def _run(scenario, overrides, mode="collaborative", seed=0):
    from mpcshare.runner import simulate

    res, summary = simulate(scenario, mode, seed, overrides)
    return res, summary


def test_the_paper_runs_are_unchanged_while_it_is_off():
    """Off by default: no trace column set, no summary key, and fig. 6's outcomes stand."""
    res, summary = _run("paper-obstacles", [], mode="human")
    assert summary["termination"] == "collision" and summary["hit"] == "C"
    assert "protective_stops" not in summary
    assert not any(r.protective for r in res.records)


def test_the_human_alone_stops_short_of_C_instead_of_hitting_it():
    """Fig. 6's human-alone run hits C; with the protective stop it stops in front of it."""
    res, summary = _run("paper-obstacles", ["safety.protective_stop=true", "sim.t_max=20"],
                           mode="human")
    assert summary["termination"] == "timeout"
    assert summary["protective_stops"] == sum(r.protective for r in res.records) > 0
    assert summary["min_clearance_m"] > 0.0
    stopped = [r for r in res.records if r.protective]
    assert abs(stopped[0].x - 3.5) < 1.0  # where it stopped: in front of C at (3.5, 0)


STUCK = 'faults=[{{kind="joystick_deflected", start={t!r}, duration=inf}}]'


@pytest.mark.parametrize(("scenario", "mode", "seed", "extra", "hit"), [
    ("paper-obstacles", "human", 0, [], "C"),                                   # fig. 6
    ("paper-obstacles", "collaborative", 2, ["human.tremor_amplitude=0.08"], "C"),
    ("paper-obstacles", "collaborative", 1, ["human.tremor_amplitude=0.08",
                                             STUCK.format(t=15.0)], "D"),
    ("paper-doorway", "collaborative", 0, ["human.tremor_amplitude=0.08",
                                           STUCK.format(t=4.5)], "door"),
])
def test_runs_that_collide_without_the_stop_do_not_with_it(scenario, mode, seed, extra, hit):
    """The fault study's collisions (a stick stuck forward, and scenario 1's own collision
    with C under tremor), each run with and without the protective stop."""
    _, without = _run(scenario, extra, mode, seed)
    assert (without["termination"], without.get("hit")) == ("collision", hit)
    res, with_ = _run(scenario, extra + ["safety.protective_stop=true"], mode, seed)
    assert with_["termination"] in ("goal", "timeout"), with_["termination"]
    assert with_["protective_stops"] > 0
    # It stops short of contact by about the margin (the laser's noise and the path's
    # sampling may take a few mm off it).
    assert with_["min_clearance_m"] > 0.01


def test_a_platform_stopped_beside_C_does_not_forget_it():
    """Hypothesis found this with a memory that forgot after 3 s: the platform stood 3 s
    beside C (out of the laser's view), forgot it, and the next turn swung into it."""
    ov = ["human.tremor_amplitude=0.0", "human.speed=0.5", "human.lookahead=1.0",
          "platform.v_max=0.5", "sim.t_max=20", "start=[2.6, 0.0, 0.0]",
          "human.route=[[7.0, 0.0]]", STUCK.format(t=6.0), "safety.protective_stop=true"]
    res, summary = _run("paper-obstacles", ov, "collaborative", 1)
    assert summary["termination"] != "collision", summary.get("hit")
    assert summary["protective_stops"] > 30  # it did stand there, refusing the stick
    assert summary["min_clearance_m"] > 0.01


def test_a_door_post_grazed_from_beside_is_not_forgotten():
    """The fault study found this: a stick stuck forward at 12 s, seed 8, the platform
    squeezing through D; the post's corner was dropped as seen while only grazed."""
    ov = ["human.tremor_amplitude=0.08", STUCK.format(t=12.0), "safety.protective_stop=true"]
    _, summary = _run("paper-obstacles", ov, "collaborative", 8)
    assert summary["termination"] != "collision", summary.get("hit")
    assert summary["min_clearance_m"] > 0.01


# Runs that end against an obstacle without the stop: scenario 1 from past the hole B (C and
# the doorway D ahead), or scenario 2 (the doorway), a human who aims poorly or a stick
# stuck forward from some time on.
START = {"paper-obstacles": ["start=[2.6, 0.0, 0.0]", "human.route=[[7.0, 0.0]]"],
         "paper-doorway": []}


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenario=st.sampled_from(sorted(START)),
       mode=st.sampled_from(["collaborative", "human"]),
       onset=st.floats(0.5, 12.0), tremor=st.floats(0.0, 0.3), speed=st.floats(0.2, 0.5),
       lookahead=st.floats(0.4, 1.2), seed=st.integers(0, 2**31 - 1))
def test_with_the_protective_stop_nothing_the_laser_sees_is_touched(scenario, mode, onset,
                                                                    tremor, speed, lookahead,
                                                                    seed):
    """Whatever the human does, including a stick stuck fully forward from any time on, the
    run never ends in a collision and its footprint never touches an obstacle."""
    ov = [f"human.tremor_amplitude={tremor!r}", f"human.speed={speed!r}",
          f"human.lookahead={lookahead!r}", f"platform.v_max={max(0.5, speed)!r}",
          "sim.t_max=20", *START[scenario]]
    if onset < 10.0:
        ov.append(STUCK.format(t=onset))
    res, summary = _run(scenario, ov + ["safety.protective_stop=true"], mode, seed)
    assert summary["termination"] != "collision", (summary.get("hit"), summary["steps"])
    assert summary["min_clearance_m"] > 0.0
    _, without = _run(scenario, ov, mode, seed)
    WITHOUT["runs"] += 1
    WITHOUT["collisions"] += without["termination"] == "collision"


WITHOUT = {"runs": 0, "collisions": 0}


def test_the_protective_property_was_not_vacuous():
    # Runs after the property test (file order): some of the same runs without the stop
    # collide (about a third, in 30-example runs: 7 to 12).
    if WITHOUT["runs"] == 0:
        pytest.skip("run with the protective property test (this checks its runs collide "
                    "without the stop)")
    assert WITHOUT["collisions"] >= 1, WITHOUT
