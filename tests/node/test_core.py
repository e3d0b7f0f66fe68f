"""The node core is the loop: same layers, same supervisor, same protective stop.

Checked by driving a :class:`SharedControlNode` with the simulator's own scans, odometry
and stick (:class:`SimulatedRobot`) and comparing with :class:`Loop` on the same seeds.
"""

from __future__ import annotations

import ast
import dataclasses
import math
from dataclasses import fields
from pathlib import Path

import numpy as np
import pytest

from mpcshare.loop import Loop, StepRecord
from mpcshare.node import NodeParams, SharedControlNode, SimulatedRobot, feed, run_node
from mpcshare.scenario import load_scenario
from mpcshare.world.scan import LaserScan

_COMPARED = [f.name for f in fields(StepRecord) if f.name not in ("clearance", "solve_us")]

# The predictive sequencer falls back when a solve takes longer than its wall-clock deadline
# (50 ms): on a busy machine the loop and the node would then differ by the machine's load.
_NO_DEADLINE = ["predictive.deadline=0"]

# The loop's pieces in use: a fault, the protective stop with the speed limit, each mode,
# and the predictive scheme ("predictive": collaborative through Loop(predictive=True)).
CASES = {
    "paper-doorway": ("paper-doorway", "collaborative", []),
    "doorway-anm": ("paper-doorway", "anm", []),
    "doorway-human": ("paper-doorway", "human", []),
    "doorway-protective": ("paper-doorway", "collaborative",
                           ["safety.protective_stop=true",
                            "safety.speed_limit_near_obstacles=0.15"]),
    "doorway-stale-stick": ("paper-doorway", "collaborative",
                            ['faults=[{kind="joystick_stale", start=3.0, duration=1.0}]']),
    "obstacles": ("paper-obstacles", "collaborative", []),
    "doorway-predictive": ("paper-doorway", "predictive", _NO_DEADLINE),
    "obstacles-predictive": ("paper-obstacles", "predictive", _NO_DEADLINE),
}


@pytest.mark.parametrize("case", list(CASES))
def test_node_on_an_ideal_base_reproduces_the_loop_record_for_record(case):
    """With the plant ending each period where the execution layer predicts (the loop's
    own execution), the node's records are the loop's, exactly, and the run ends alike."""
    name, mode, over = CASES[case]
    predictive = mode == "predictive"
    mode = "collaborative" if predictive else mode
    sc = load_scenario(name, over)
    ref = Loop(sc, mode=mode, seed=3, predictive=predictive).run()
    got = run_node(SharedControlNode(sc, mode, predictive=predictive),
                   SimulatedRobot(sc, seed=3, mode=mode), "ideal")
    assert (got.termination, got.hit) == (ref.termination, ref.hit)
    assert len(got.records) == len(ref.records)
    for a, b in zip(got.records, ref.records, strict=True):
        assert a is not None
        for key in _COMPARED:
            assert getattr(a, key) == getattr(b, key), (a.k, key)


@pytest.mark.parametrize("predictive", [False, True])
def test_paper_doorway_through_a_twist_base_keeps_the_outcome_and_the_path_within_1cm(
        predictive):
    """A robot's base holds each cmd_vel for the period (no inner-loop profile): paper-
    doorway still reaches the goal in the same number of steps and the path stays within
    1 cm of `mpcshare run`'s (measured: 2.8 mm with the paper's scheme, 0.9 mm with the
    predictive one)."""
    sc = load_scenario("paper-doorway", _NO_DEADLINE)
    ref = Loop(sc, predictive=predictive).run()
    got = run_node(SharedControlNode(sc, predictive=predictive), SimulatedRobot(sc), "twist")
    assert got.termination == ref.termination == "goal"
    assert abs(len(got.records) - len(ref.records)) <= 2
    n = min(len(got.records), len(ref.records))
    d = [math.hypot(a.x - b.x, a.y - b.y)
         for a, b in zip(got.records[:n], ref.records[:n], strict=True)]
    assert max(d) < 0.01


def _started(sc, mode="collaborative", **kw):
    """A node and a robot after one second of normal driving (the stick out of neutral)."""
    node, rob = SharedControlNode(sc, mode, **kw), SimulatedRobot(sc)
    for _ in range(10):
        s = rob.sense()
        feed(node, s)
        rob.drive(*node.tick(s.t))
    return node, rob


@pytest.fixture(scope="module")
def doorway():
    return load_scenario("paper-doorway")


def test_a_stale_stick_gives_a_zero_command_once_past_the_timeout(doorway):
    node, rob = _started(doorway)
    assert node.status.v > 0.05
    last = rob.t - doorway.sim.T
    timeout = doorway.safety.joystick_timeout
    for _ in range(6):
        s = rob.sense()
        feed(node, s, joy=False)  # the stick's messages stop
        v, w = node.tick(s.t)
        if s.t - last > timeout + 1e-9:
            assert (v, w) == (0.0, 0.0)
            assert "joystick_stale" in node.status.fault
        rob.drive(v, w)
    assert (v, w) == (0.0, 0.0)


def test_the_platform_stops_within_the_braking_bound_when_the_scans_stop(doorway):
    """Scans stop: after scan_timeout_periods the command is zero and the platform, from
    speed v, stops within v T_timeout + v^2 / (2 a_max) (+ one period's rounding)."""
    node, rob = _started(doorway)
    v0 = rob.state.v
    assert v0 > 0.05
    x0, y0 = rob.state.x, rob.state.y
    T = doorway.sim.T
    wait = doorway.safety.scan_timeout_periods * T
    for _ in range(30):
        s = rob.sense()
        feed(node, s, scan=False)
        rob.drive(*node.tick(s.t))
    assert "scan_stale" in node.status.fault
    assert abs(rob.state.v) < 1e-9 and abs(rob.state.omega) < 1e-9
    travelled = math.hypot(rob.state.x - x0, rob.state.y - y0)
    bound = v0 * (wait + T) + v0 * v0 / (2 * doorway.platform.a_max) + 0.5 * T * T
    assert travelled <= bound


def test_switch_on_with_the_stick_deflected_gives_no_motion_until_neutral(doorway):
    node, rob = SharedControlNode(doorway), SimulatedRobot(doorway)
    for _ in range(5):
        s = rob.sense()
        node.on_odom(s.pose, s.twist, s.t)
        node.on_scan(s.scan)
        node.on_joy([0.0, 1.0], s.t)  # full forward from the first sample
        assert node.tick(s.t) == (0.0, 0.0)
        assert "switch_on_deflected" in node.status.fault
        rob.drive(0.0, 0.0)
    s = rob.sense()
    feed(node, s)
    node.on_joy([0.0, 0.0], s.t)
    node.tick(s.t)
    assert node.status.fault == ""


def test_a_faulty_sample_between_two_ticks_latches_even_if_a_good_one_follows(doorway):
    node, rob = _started(doorway)
    s = rob.sense()
    feed(node, s, joy=False)
    node.on_joy([0.0, math.inf], s.t - 0.05)
    node.on_joy([0.0, 0.5], s.t)
    node.tick(s.t)
    assert "joystick_inf" in node.status.fault
    assert node.record.uh_x == 0.0


def test_nan_axes_are_counted_and_zeroed_and_latch_until_neutral(doorway):
    node, rob = _started(doorway)
    s = rob.sense()
    feed(node, s, joy=False)
    assert node.on_joy([math.nan, 0.5], s.t) is False
    assert node.rejected["joy_nan"] == 1
    node.tick(s.t)
    assert "joystick_nan" in node.status.fault
    r = node.record
    assert (r.uh_x, r.uh_y, r.uh_theta) == (0.0, 0.0, 0.0)  # the human's step is zeroed
    rob.drive(node.status.v, node.status.omega)
    s = rob.sense()
    feed(node, s)  # a fresh, valid sample, but deflected: still latched
    node.tick(s.t)
    assert "joystick_nan" in node.status.fault
    assert (node.record.uh_x, node.record.uh_y) == (0.0, 0.0)


@pytest.mark.parametrize("ranges", [0, 1, 360, 362])
def test_a_scan_whose_ranges_do_not_match_its_angles_is_rejected_and_counted(doorway, ranges):
    """A rejected scan is neither stored nor used: the node steps as its twin, which never
    got it (0 ranges, 1, and one short of or past the 361 its angles ask).

    The bad scan reads 0.3 m everywhere, an obstacle all round: used, it would change the
    step, and its later stamp would keep the node from going stale. Break tried:
    ``on_scan`` storing the scan before rejecting it: this fails for 0, 1, 360 and 362
    ranges (it checked only the count and the fault, and passed for 1, 360 and 362).
    """
    node, rob = _started(doorway)
    twin, _ = _started(doorway)
    s = rob.sense()
    bad = LaserScan(s.scan.angle_min, s.scan.angle_max, s.scan.angle_increment,
                    s.scan.range_min, s.scan.range_max, np.full(ranges, 0.3), time=s.t)
    assert s.scan.ranges.size == 361
    assert node.on_scan(bad) is False
    assert node.rejected["scan_ranges"] == 1 and sum(node.rejected.values()) == 1
    for n in (node, twin):
        n.on_odom(s.pose, s.twist, s.t)
    assert node.tick(s.t) == twin.tick(s.t)  # the previous scan is still used, and ages
    assert node.status.fault == ""
    got, want = dataclasses.asdict(node.record), dataclasses.asdict(twin.record)
    assert got.keys() == want.keys()
    for k in got.keys() - {"solve_us"}:  # the step's wall time aside
        assert got[k] == want[k] or (got[k] != got[k] and want[k] != want[k]), k
    # ... and ages from its own stamp: past the timeout both go stale at the same tick
    # (the rejected scan, stamped later, would have kept the node fresh a period longer).
    for dt in (doorway.sim.T, 1.5 * doorway.sim.T, 2.5 * doorway.sim.T):
        for n in (node, twin):
            n.on_odom(s.pose, s.twist, s.t + dt)
            n.on_joy([0.0, 0.0], s.t + dt)
        assert node.tick(s.t + dt) == twin.tick(s.t + dt)
        assert node.status.fault == twin.status.fault, dt
    assert "scan_stale" in node.status.fault


def test_without_odometry_or_scan_the_command_is_zero(doorway):
    node = SharedControlNode(doorway)
    assert node.tick(0.0) == (0.0, 0.0) and node.status.fault == "odom_missing"
    node.on_odom((0.0, 0.0, 0.0), (0.0, 0.0), 0.0)
    node.on_joy([0.0, 0.0], 0.0)
    assert node.tick(0.0) == (0.0, 0.0)
    assert "scan_empty" in node.status.fault
    node.on_joy([0.0, 0.0], 1.0)
    assert node.tick(1.0) == (0.0, 0.0) and node.status.fault == "odom_stale"


def test_a_scan_is_placed_at_the_odometry_of_its_stamp_with_the_laser_offset(doorway):
    """Odometry at t = 0 and 0.2 s, scan at 0.1 s: the laser is at the midpoint pose, its
    offset (0.3, -0.1, pi/2) in the base frame rotated by the heading."""
    node = SharedControlNode(doorway, params=NodeParams(laser_x=0.3, laser_y=-0.1,
                                                        laser_yaw=math.pi / 2))
    node.on_odom((1.0, 2.0, 0.0), (0.0, 0.0), 0.0)
    node.on_odom((1.2, 2.0, 0.2), (0.0, 0.0), 0.2)
    node.on_scan(LaserScan(-1.0, 1.0, 1.0, 0.01, 10.0, np.array([1.0, 1.0, 1.0]), time=0.1))
    x, y, th = node._placed_scan(0.2).pose
    c, s = math.cos(0.1), math.sin(0.1)
    assert (x, y, th) == pytest.approx((1.1 + 0.3 * c + 0.1 * s, 2.0 + 0.3 * s - 0.1 * c,
                                        0.1 + math.pi / 2), abs=1e-12)


def test_a_reversed_scan_is_turned_round(doorway):
    node = SharedControlNode(doorway)
    assert node.on_scan(LaserScan(1.0, -1.0, -1.0, 0.01, 10.0, np.array([1.0, 2.0, 3.0])))
    assert node._scan.angle_min == -1.0 and list(node._scan.ranges) == [3.0, 2.0, 1.0]


def test_joy_axes_signs_and_deadzone_are_parameters(doorway):
    p = NodeParams(joy_linear_axis=3, joy_angular_axis=2, joy_angular_scale=-1.0,
                   joy_deadzone=0.2)
    node = SharedControlNode(doorway, params=p)
    assert node.on_joy([0.0, 0.0, 0.6, 1.0], 5.0)
    assert (node._joy.v_axis, node._joy.omega_axis, node._joy.t) == pytest.approx(
        (1.0, -0.5, 5.0))
    assert node.on_joy([0.0, 0.0, 0.1, -0.2], 5.1)
    assert (node._joy.v_axis, node._joy.omega_axis) == (0.0, 0.0)
    assert node.on_joy([0.0, 1.0], 5.2) is False  # axis 3 missing
    assert node.rejected["joy_axes"] == 1


def test_a_twist_from_the_human_is_read_as_the_deflection(doorway):
    node = SharedControlNode(doorway)
    pl = doorway.platform
    assert node.on_cmd(0.5 * pl.v_max, -0.25 * pl.omega_max, 1.0)
    assert (node._joy.v_axis, node._joy.omega_axis) == pytest.approx((0.5, -0.25))


def test_odometry_is_unwrapped_and_bad_samples_rejected(doorway):
    node = SharedControlNode(doorway)
    node.on_odom((0.0, 0.0, 3.1), (0.0, 0.0), 0.0)
    node.on_odom((0.0, 0.0, -3.1), (0.0, 0.0), 0.1)
    assert node._odom[-1].theta == pytest.approx(2 * math.pi - 3.1)
    assert node.on_odom((math.nan, 0.0, 0.0), (0.0, 0.0), 0.2) is False
    assert node.on_odom((0.0, 0.0, 0.0), (0.0, 0.0), 0.05) is False
    assert node.rejected == {"odom_nan": 1, "odom_order": 1}


def test_the_core_imports_no_transport():
    root = Path(__file__).resolve().parents[2] / "mpcshare" / "node"
    for f in root.glob("*.py"):
        for n in ast.walk(ast.parse(f.read_text())):
            names = ([a.name for a in n.names] if isinstance(n, ast.Import)
                     else [n.module or ""] if isinstance(n, ast.ImportFrom) else [])
            for m in names:
                assert m.split(".")[0] not in ("rospy", "rclpy", "mpcshare.ros"), (f, m)
                assert not m.startswith(("mpcshare.ros", "sensor_msgs", "geometry_msgs"))


def test_the_bench_replays_recorded_messages_to_the_same_commands(doorway):
    """`mpcshare bench --only node` replays one run's messages to a reset node: valid only
    if the replay gives the recorded run's commands again."""
    from mpcshare.bench.node import _recorded

    msgs = _recorded(doorway)
    node = SharedControlNode(doorway)
    first = []
    for s in msgs:
        feed(node, s)
        first.append(node.tick(s.t))
    node.reset()
    again = []
    for s in msgs:
        feed(node, s)
        again.append(node.tick(s.t))
    assert first == again and len(first) > 100


def test_the_node_runs_the_scheme_its_spec_names():
    from mpcshare.runspec import RunSpec

    spec = RunSpec("paper-doorway")
    assert SharedControlNode.from_spec(spec, "paper").predictive is None
    assert SharedControlNode.from_spec(spec, "predictive").predictive is not None
    loop = spec.make_loop()  # the scenario's own scheme, as the loop takes it
    assert (SharedControlNode.from_spec(spec).predictive is None) == (loop.predictive is None)
