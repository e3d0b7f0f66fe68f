"""Every layer reads a real scan's readings as REP 117 means them (issue 22, item 3).

A return is a finite range within [range_min, range_max]; ``+inf`` is no return within
``range_max`` (free space up to it); NaN, ``-inf`` and any other value (a driver's no-return
code: 81.83 m from a SICK in 80 m mode, 0 from a Hokuyo) are no measurement: never a point,
never free space. Checked where a scan becomes obstacles or free space: the VFH certainty
grid (HIMM), the protective field's and the predictive sequencer's memory of points, the
scan's own points and the supervisor's verdict.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from mpcshare.deliberative import CertaintyGrid
from mpcshare.safety.params import SafetyParams
from mpcshare.safety.protective import ProtectiveField
from mpcshare.safety.supervisor import SafetySupervisor
from mpcshare.world.scan import LaserScan

HL, HW = 0.325, 0.275
#: What a beam may read that is not a return (the code 81.83 m is beyond range_max 8.191 m).
NOT_A_RETURN = (math.nan, -math.inf, 81.83, 0.0, 0.01)


HALF_DEG = math.radians(0.5)


def _scan(ranges, inc=HALF_DEG, angle_min=-math.pi / 2, pose=(0.0, 0.0, 0.0),
          angles=None):
    r = np.asarray(ranges, dtype=float)
    return LaserScan(angle_min, angle_min + inc * (len(r) - 1), inc, 0.05, 8.191, r,
                     pose=pose, _angles=None if angles is None else np.asarray(angles))


@pytest.mark.parametrize("reading", NOT_A_RETURN)
def test_himm_neither_hits_nor_clears_on_a_reading_that_is_no_measurement(reading):
    """A wall cell seen at 1 m stays as certain when the next scans read NaN, -inf or a
    code along the same beam; +inf (REP 117's no return) clears it.
    (Break: clear on ``rr > range_max`` as before, and the code 81.83 m erases the wall.)"""
    g = CertaintyGrid(0.1, 41)
    g.recentre(0.05, 0.05)
    one = lambda r: _scan([r], inc=1e-6, pose=(0.05, 0.05, 0.0))  # noqa: E731
    for _ in range(3):
        g.update(one(1.0))
    before = g.values.copy()
    for _ in range(3):
        g.update(one(reading))
    np.testing.assert_array_equal(g.values, before)
    for _ in range(3):
        g.update(one(math.inf))
    assert g.values.sum() < before.sum()  # +inf is free space: the ray clears


def _remembered_after(reading) -> bool:
    """A point 0.6 m ahead is remembered, then a scan reads ``reading`` on all three beams
    round its bearing: is it still remembered?"""
    f = ProtectiveField(HL, HW, 0.02, 1.5, 1.0)
    pose = np.zeros(3)
    f.observe(pose, None, points=np.array([[0.6, 0.0]]))
    f.observe(pose, None, points=np.zeros((0, 2)))
    r = np.full(361, np.inf)
    r[179:182] = reading
    f.observe(pose, _scan(r))
    return [0.6, 0.0] in f.memory_points.tolist()


@pytest.mark.parametrize("reading", NOT_A_RETURN)
def test_the_memory_keeps_a_point_where_the_beams_give_no_measurement(reading):
    """NaN, -inf and codes round a remembered point keep it; +inf and a return beyond it
    drop it. (Break: ``free = r >= d + tol`` on any value, as before, and the code 81.83 m
    'frees' the point, which the platform may then drive into.)"""
    assert _remembered_after(reading)
    assert not _remembered_after(math.inf)
    assert not _remembered_after(2.0)


def test_a_point_in_a_sector_without_beams_is_out_of_view():
    """An explicit beam list with a 30-degree gap (a scanner's view blocked by the chair):
    a remembered point in the gap is kept although the beams either side read free.
    (Break: bearing / mean increment as for an even layout: it lands on a free beam.)"""
    ang = np.r_[np.linspace(-math.pi / 2, -math.radians(15), 151),
                np.linspace(math.radians(15), math.pi / 2, 151)]
    f = ProtectiveField(HL, HW, 0.02, 1.5, 1.0)
    f.observe(np.zeros(3), None, points=np.array([[0.6, 0.0]]))
    f.observe(np.zeros(3), None, points=np.zeros((0, 2)))
    inc = float(ang[-1] - ang[0]) / (len(ang) - 1)
    f.observe(np.zeros(3), _scan(np.full(len(ang), np.inf), inc=inc, angle_min=ang[0],
                                 angles=ang))
    assert [0.6, 0.0] in f.memory_points.tolist()
    f2 = ProtectiveField(HL, HW, 0.02, 1.5, 1.0)  # and a point in view is still dropped
    f2.observe(np.zeros(3), None, points=np.array([[0.0, 0.6]]))
    f2.observe(np.zeros(3), None, points=np.zeros((0, 2)))
    f2.observe(np.zeros(3), _scan(np.full(len(ang), np.inf), inc=inc, angle_min=ang[0],
                                  angles=ang))
    assert [0.0, 0.6] not in f2.memory_points.tolist()


def test_no_reading_but_a_return_becomes_a_point():
    r = np.array([1.0, math.nan, math.inf, -math.inf, 81.83, 0.0, 0.01, 8.191, 0.05])
    sc = _scan(r, inc=0.01)
    pts = sc.hit_points()
    np.testing.assert_allclose(np.hypot(pts[:, 0], pts[:, 1]), [1.0, 8.191, 0.05])


def test_a_scan_of_codes_is_invalid_and_brakes_while_inf_is_open_space():
    """Every beam a no-return code: no measurement at all, so the supervisor takes the scan
    as invalid (blocked, brake); every beam +inf is open space (no fault by default)."""
    sup = SafetySupervisor(SafetyParams(), 0.1)
    assert sup._scan_faults(0.0, _scan(np.full(361, 81.83)))[1]
    assert sup._scan_faults(0.0, _scan(np.full(361, math.nan)))[1]
    assert not sup._scan_faults(0.0, _scan(np.full(361, math.inf)))[1]


def test_open_space_with_a_few_invalid_beams_is_not_an_invalid_scan():
    """A Hokuyo in open space: every beam +inf but 2 % NaN, no return at all. By REP 117
    the +inf beams are valid readings (free to range_max): the scan is judged by its
    invalid fraction, not refused. (Break: the old rule, any scan without a return that
    is not all +inf is invalid; the supervisor then braked on it and the predictive
    scheme remembered the blocked scan's points: a fitted Hokuyo froze in open space.)"""
    r = np.full(361, math.inf)
    r[::50] = math.nan
    sup = SafetySupervisor(SafetyParams(), 0.1)
    assert sup._scan_faults(0.0, _scan(r)) == ([], False)
    strict = SafetySupervisor(SafetyParams(max_invalid_fraction=0.01), 0.1)
    assert strict._scan_faults(0.0, _scan(r))[1]  # above the scenario's bound: invalid


def _lone_and_wall(field, pose):
    """A wall of returns 3 cm off the footprint's front and one lone return beside it."""
    wall = np.column_stack([np.full(41, HL + 0.03), np.linspace(-0.2, 0.2, 41)])
    lone = np.array([[0.2, HW + 0.02]])
    field.observe(pose, None, points=np.concatenate([wall, lone]))
    field.observe(pose, None, points=np.zeros((0, 2)))  # both now out of view: memory
    return field.memory_points.tolist(), lone[0].tolist(), wall


def test_with_support_a_lone_return_is_checked_but_not_remembered():
    """A mixed pixel or a tail outlier near the footprint is a lone return: with the
    support rule it is checked in its step, never kept; a wall of returns is kept as
    before; without the rule (the default) both are kept. (Break: skip the rule, and the
    lone point stays remembered for as long as the platform stands.)"""
    pose = np.zeros(3)
    kept, lone, wall = _lone_and_wall(ProtectiveField(HL, HW, 0.02, 1.5, 1.0), pose)
    assert lone in kept and len(kept) == 42
    f = ProtectiveField(HL, HW, 0.02, 1.5, 1.0, support=0.03)
    f.observe(pose, None, points=np.concatenate([wall, [lone]]))
    assert lone in f.points.tolist()  # checked in its own step
    f.observe(pose, None, points=np.zeros((0, 2)))
    assert lone not in f.memory_points.tolist() and len(f.memory_points) == 41


def test_with_support_a_thin_pole_seen_twice_is_remembered():
    """One beam on a thin pole, the same place in two consecutive scans: supported by the
    previous scan, so remembered once out of view."""
    f = ProtectiveField(HL, HW, 0.02, 1.5, 1.0, support=0.03)
    pole = np.array([[0.2, HW + 0.02]])
    f.observe(np.zeros(3), None, points=pole)
    f.observe(np.zeros(3), None, points=pole + 0.005)
    f.observe(np.zeros(3), None, points=np.zeros((0, 2)))
    assert len(f.memory_points) >= 1



def test_with_lone_drop_a_lone_return_is_not_even_checked_and_a_pole_seen_twice_is():
    """``lone = "drop"`` (a speckle filter): the lone return is left out of the step's
    check too, the wall is checked and kept; a thin pole hit by one beam in two scans is
    checked from the second on (supported by the first). (Break: ignore ``lone``, and the
    lone point is in the checked points.)"""
    pose = np.zeros(3)
    f = ProtectiveField(HL, HW, 0.02, 1.5, 1.0, support=0.03, lone="drop")
    wall = np.column_stack([np.full(41, HL + 0.03), np.linspace(-0.2, 0.2, 41)])
    lone = [0.2, HW + 0.02]
    f.observe(pose, None, points=np.concatenate([wall, [lone]]))
    assert lone not in f.points.tolist() and len(f.points) == 41
    pole = np.array([[0.2, -HW - 0.02]])
    g = ProtectiveField(HL, HW, 0.02, 1.5, 1.0, support=0.03, lone="drop")
    g.observe(pose, None, points=pole)
    assert len(g.points) == 0
    g.observe(pose, None, points=pole + 0.005)
    assert len(g.points) == 1


def _beam_ahead(r_ahead: float, r_around: float):
    """A scan from the reference point: the beam straight ahead reads ``r_ahead`` [m],
    both its neighbours ``r_around`` [m], every other beam no return (+inf)."""
    r = np.full(361, math.inf)
    r[179], r[180], r[181] = r_around, r_ahead, r_around
    return _scan(r)


@pytest.mark.parametrize("clear_close", [False, True])
def test_a_close_outlier_goes_once_the_beams_read_past_it_but_a_close_return_stays(
        clear_close):
    """A return 2 cm off the footprint's front (within KEEP_WITHIN), the surface 12 cm
    off. ``clear_close``: the next scan reading the surface on its bearing and both
    neighbours (free space 10 cm beyond it) forgets it; a scan re-measuring it 5 mm
    farther keeps it (the worst sample stands: no creep). Without ``clear_close`` (the
    default) it stays in both cases. (Break: apply ``free_only`` to every point, or drop
    ``free_only`` from the close ones: one of the two cases fails.)"""
    pose = np.zeros(3)
    near, surface = HL + 0.02, HL + 0.12
    for second, gone in (((surface, surface), clear_close), ((near + 0.005, surface), False)):
        f = ProtectiveField(HL, HW, 0.02, 1.5, 1.0, clear_close=clear_close)
        f.observe(pose, _beam_ahead(near, surface))
        f.observe(pose, _beam_ahead(*second))
        kept = any(abs(x - near) < 1e-6 and abs(y) < 1e-6 for x, y in f.points.tolist())
        assert kept is not gone, (second, clear_close)

# -- a substitute scan is not a measurement ------------------------------------------------
#: Standing 0.6 m before box C of paper-obstacles (its face at x = 3.3 m, |y| <= 0.2 m),
#: the stick at rest, one invalid scan (every beam NaN) at t = 0.5 s: the supervisor hands
#: the layers its blocked substitute scan for that step.
_BEFORE_C = ("scheme=predictive", "start=[2.7, 0.0, 0.0]",
             'faults=[{kind="scan_invalid", start=0.5, duration=0.1}]')
_FAULT_STEP = 5


def _on_box_c(points: np.ndarray) -> np.ndarray:
    """Which points lie on box C's outline (within 3 cm: the laser's noise is 5 mm)."""
    x, y = points[:, 0], points[:, 1]
    inside = (x >= 3.27) & (x <= 3.73) & (np.abs(y) <= 0.23)
    core = (x > 3.33) & (x < 3.67) & (np.abs(y) < 0.17)
    return inside & ~core


def _memories_of_the_loop(steps):
    from mpcshare.human.sources import ScriptedSource
    from mpcshare.runspec import RunSpec

    loop = RunSpec("paper-obstacles", seed=0, overrides=_BEFORE_C).make_loop(
        human=ScriptedSource([(0.0, 0.0, 0.0)]))
    out = []
    for _ in range(steps):
        loop.step()
        out.append(loop.predictive.sequencer.memory.points.copy())
    return out


def _memories_of_the_node(steps):
    from mpcshare.node import SharedControlNode, SimulatedRobot
    from mpcshare.scenario import load_scenario

    sc = load_scenario("paper-obstacles", list(_BEFORE_C))
    node, rob = SharedControlNode(sc, predictive=True), SimulatedRobot(sc)
    out = []
    for _ in range(steps):
        s = rob.sense()
        node.on_odom(s.pose, s.twist, s.t)
        node.on_joy([0.0, 0.0], s.t)  # the stick at rest
        node.on_scan(s.scan)
        rob.drive(*node.tick(s.t))
        out.append(node.predictive.sequencer.memory.points.copy())
    return out


@pytest.mark.parametrize("memories", [_memories_of_the_loop, _memories_of_the_node],
                         ids=["loop", "node"])
def test_a_substitute_scan_neither_adds_to_nor_clears_the_predictive_memory(memories):
    """The supervisor's blocked scan (rings round the scanner, so that the ANM sees no free
    direction) is no measurement: the predictive sequencer's memory keeps what the laser
    saw (box C, every point of it) and gains none of the substitute's points, in the fault's
    step and after it, in the loop and at the node. (Break: hand ``verdict.scan`` to the
    predictive step, as before issue 22's fix: 250 points 15 cm from the platform stay in
    memory while it stands, and 7 of box C's points are taken as seen free.)"""
    mem = memories(_FAULT_STEP + 4)
    before = int(_on_box_c(mem[_FAULT_STEP - 1]).sum())
    assert before > 50  # the laser sees C's face
    for k in range(_FAULT_STEP, len(mem)):
        pts = mem[k]
        assert _on_box_c(pts).all(), (k, pts[~_on_box_c(pts)][:3])
        assert int(_on_box_c(pts).sum()) >= before - 1, k  # the step's own draws differ


#: The memories robust to a heavy-tailed laser (issue 22): the support rule at 3 cm, lone
#: returns dropped, close outliers forgotten once the beams read past them.
ROBUST = ("predictive.memory_support=0.03", "predictive.memory_lone=drop",
          "predictive.memory_clear_close=true")


@pytest.mark.slow
def test_the_predictive_scheme_passes_the_box_it_froze_beside_on_the_leg_tracker(tmp_path):
    """Random field 1 of seed 1402 (straight driver, as in the real-lasers study): on the
    leg-tracker preset the predictive scheme stood beside a laser box until the timeout
    (tail outliers 6 cm short of its face remembered within 5 cm of the footprint, and
    those of each new scan refusing its plans); the ideal laser passes. With the robust
    memories it reaches the goal. (Break: leave out ``predictive.memory_lone=drop`` or
    ``predictive.memory_clear_close=true``: it times out.)"""
    from mpcshare.generate import FieldParams, SceneParams
    from mpcshare.runspec import RunSpec
    from mpcshare.sweep.scenes import write_scenes

    scene = write_scenes(tmp_path, "field", 2, 1402, FieldParams(
        driver="straight", scene=SceneParams(tremor_amplitude=0.08)),
        prefix="field-straight")[1]
    spec = RunSpec(str(scene.path), "collaborative", 0,
                   ("laser.preset=leg-tracker", *ROBUST), scheme="predictive")
    assert spec.make_loop().run().termination == "goal"
