"""The node through a real ROS master: the closed loop, the supervisor, malformed messages.

Each test starts its own processes (the node, the simulated robot, a relay) on the
session's private roscore (loopback, a free port) and ends them by their ids.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys

import _transport as transport
import pytest
import rospy
from _transport import PATIENCE, Inbox, wait_for
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
from sensor_msgs.msg import Joy
from sensor_msgs.msg import LaserScan as LaserScanMsg
from std_msgs.msg import String

from mpcshare.loop import Loop
from mpcshare.node import SimulatedRobot
from mpcshare.scenario import load_scenario


def mpcshare_cmd(*args: str) -> list[str]:
    """The command line of ``mpcshare ARGS`` in this interpreter."""
    return [sys.executable, "-m", "mpcshare", *args]


def _env(master, ns):
    env = master.env()
    env["ROS_NAMESPACE"] = ns
    return env


def _run_sim(master, ns, tmp_path, *extra, scan_topic="scan", node_args=()):
    """Start node and sim in sim time; return (node, sim) processes."""
    master.set_param("/use_sim_time", True)
    node = master.spawn(mpcshare_cmd("ros", "node", *node_args,
                                     f"_trace:={tmp_path / 'trace.csv'}", "_sync_wait:=1.0"),
                        f"node{ns.replace('/', '_')}", env=_env(master, ns))
    sim = master.spawn(mpcshare_cmd("ros", "sim", "paper-doorway", "--out",
                                    str(tmp_path / "out"), "--scan-topic", scan_topic, *extra),
                       f"sim{ns.replace('/', '_')}", env=_env(master, ns))
    return node, sim


@pytest.mark.parametrize("scheme", ["paper", "predictive"])
def test_paper_doorway_through_ros_reaches_the_goal_on_the_path_of_mpcshare_run(
        master, ns, tmp_path, scheme):
    """Node and simulated robot, every message through the master, in simulated time:
    the goal is reached as by the loop, in the same number of periods (+/- 3), and the path
    stays within 1 cm of the loop's (measured: 2.8 mm with the paper's scheme, 0.9 mm with
    the predictive one, as the core on a twist base: the twist is held for the period;
    ~sync_wait keeps the stick and odometry ahead of the scan)."""
    # Without the predictive sequencer's wall-clock deadline (a solve later than 50 ms falls
    # back): the reference and the node must not depend on how busy the machine is.
    over = ("predictive.deadline=0",)
    node, sim = _run_sim(master, ns, tmp_path,
                         node_args=("--scheme", scheme, *(f"--set={o}" for o in over)))
    try:
        transport.wait_for_the_run(master, sim, node)
    finally:
        master.set_param("/use_sim_time", False)
    ref = Loop(load_scenario("paper-doorway", over), predictive=scheme == "predictive").run()
    assert ref.termination == "goal"
    transport.assert_on_the_path_of_the_loop(tmp_path / "out", ref, periods=3)


class Probe:
    """The test process as the robot, on wall time: odometry, stick and scan in a namespace."""

    def __init__(self, ns):
        sc = load_scenario("paper-doorway")
        self.sc = sc
        self.sensed = SimulatedRobot(sc).sense()
        self.pub_odom = rospy.Publisher(f"{ns}/odom", Odometry, queue_size=10)
        self.pub_joy = rospy.Publisher(f"{ns}/joy", Joy, queue_size=10)
        self.pub_scan = rospy.Publisher(f"{ns}/scan", LaserScanMsg, queue_size=10)
        self.cmd = Inbox()
        self.state = Inbox()
        self.subs = [rospy.Subscriber(f"{ns}/cmd_vel", Twist, self.cmd),
                     rospy.Subscriber(f"{ns}/shared_control/state", String, self.state)]

    def connected(self):
        return all(p.get_num_connections() > 0 for p in (self.pub_odom, self.pub_joy,
                                                          self.pub_scan)) and all(
            s.get_num_connections() > 0 for s in self.subs)

    def scan_msg(self, n=None):
        """The simulated laser's scan; with ``n``: ``n`` ranges of 0.3 m under its angles."""
        s = self.sensed.scan
        m = LaserScanMsg()
        m.header.stamp = rospy.Time.now()
        m.angle_min, m.angle_max, m.angle_increment = s.angle_min, s.angle_max, \
            s.angle_increment
        m.range_min, m.range_max = s.range_min, s.range_max
        m.ranges = s.ranges.tolist() if n is None else [0.3] * n
        if n is None:
            self.good_stamp = m.header.stamp.to_sec()  # the node's time of it (t0 = 0)
        return m

    def period(self, joy=(0.0, 0.0), scan=True, joy_on=True, n_ranges=None):
        now = rospy.Time.now()
        od = Odometry()
        od.header.stamp = now
        od.pose.pose.orientation.w = 1.0
        self.pub_odom.publish(od)
        if joy_on:
            j = Joy()
            j.header.stamp = now
            j.axes = list(joy)
            self.pub_joy.publish(j)
        if scan:
            self.pub_scan.publish(self.scan_msg(n_ranges))
        rospy.sleep(0.1)

    def states(self):
        return [json.loads(m.data) for m in self.state.snapshot()]

    def close(self):
        for p in (self.pub_odom, self.pub_joy, self.pub_scan):
            p.unregister()
        for s in self.subs:
            s.unregister()


@pytest.fixture
def wall_node(request, master, ns):
    """The node on wall time in the test's namespace, and the probe that plays the robot.

    Indirectly parametrized, the parameter is the node's extra arguments.
    """
    master.set_param("/use_sim_time", False)
    node = master.spawn(mpcshare_cmd("ros", "node", *getattr(request, "param", ())),
                        f"node{ns.replace('/', '_')}", env=_env(master, ns))
    probe = Probe(ns)
    wait_for(probe.connected, "node connected", proc=node)
    for _ in range(10):  # switch-on: the stick in neutral
        probe.period()
    yield node, probe
    probe.close()
    if node.poll() is None:
        master.stop(node)


def test_a_stale_joy_gives_a_zero_cmd_vel_within_the_timeout(wall_node):
    """The stick's publisher goes silent: every tick later than the joystick timeout after
    its last sample is joystick_stale with a zero twist (as through DDS)."""
    transport.assert_a_silent_stick_stops_the_platform(wall_node[1])


#: A scan goes stale after 10 periods here (2 by default): ticks of the watchdog come
#: between the rejected scan and the stale one however late the machine runs them.
_SCAN_TIMEOUT = "safety.scan_timeout_periods=10"


@pytest.mark.parametrize("wall_node", [(f"--set={_SCAN_TIMEOUT}",)], indirect=True)
@pytest.mark.parametrize("ranges", [0, 1, 360, 362])
def test_a_scan_whose_ranges_do_not_match_its_angles_is_neither_stored_nor_used(
        wall_node, ranges):
    """A scan of 0.3 m everywhere (an obstacle all round), with 0 ranges, 1, or one short
    of or past the 361 its angles ask, comes after the good ones and then no scan at all:
    it is counted once, and the node ticks on as if it had never come (its twin): every
    later tick still holds the last good scan's stamp and the human's index of before,
    and the scan goes stale at the first tick past the timeout after the good one (the
    rejected scan, stamped later, would have kept it fresh longer). Break tried: ``on_scan``
    storing the scan before rejecting it: this fails for 0, 1, 360 and 362 ranges (the
    count alone, as the next test checks it, passes that break)."""
    node, probe = wall_node
    timeout = load_scenario("paper-doorway", (_SCAN_TIMEOUT,)).safety.scan_timeout_periods \
        * probe.sc.sim.T
    for _ in range(5):
        probe.period(joy=(0.0, 0.5))
    good = probe.good_stamp
    n = len(probe.state)
    probe.period(joy=(0.0, 0.5), n_ranges=ranges)
    for _ in range(100):  # 10 s of periods without a scan: stale after 1 s
        if any("scan_stale" in s["fault"] for s in probe.states()[n:]):
            break
        probe.period(joy=(0.0, 0.5), scan=False)
    st = probe.states()
    assert "scan_stale" in st[-1]["fault"], st[-3:]
    before = [s for s in st if s["rejected"] == 0][-3:]
    after = [s for s in st if s["rejected"] != 0]  # every tick once the scan is rejected
    assert len(before) == 3 and all(s["fault"] == "" for s in before), before
    assert len({s["p_h"] for s in before}) == 1, before  # steady: the same scan and stick
    fresh = [s for s in after if s["t"] - good <= timeout]
    assert fresh, "a tick between the rejected scan and the timeout"
    for s in after:
        assert s["rejected"] == 1 and s["scan_stamp"] == good, (good, s)
        assert ("scan_stale" in s["fault"]) == (s["t"] - good > timeout), (good, s)
    assert all(s["p_h"] == before[-1]["p_h"] and s["fault"] == "" for s in fresh), fresh
    assert node.poll() is None


def test_malformed_messages_are_rejected_and_counted_and_the_node_keeps_running(wall_node):
    node, probe = wall_node
    probe.period(n_ranges=100)  # wrong number of ranges
    probe.period(joy=(math.nan, 0.5))  # NaN axis
    for _ in range(3):
        probe.period(joy=(0.0, 0.5))  # deflected again: still latched
    st = probe.states()
    assert st[-1]["rejected"] == 2
    assert "joystick_nan" in st[-1]["fault"], st[-6:]
    assert node.poll() is None
    n = len(probe.state)
    probe.period()
    wait_for(lambda: len(probe.state) > n, "a tick after the malformed messages", proc=node)


def test_shutdown_publishes_a_zero_twist(master, wall_node):
    node, probe = wall_node
    for _ in range(10):
        probe.period(joy=(0.0, 0.8))
    assert probe.cmd.snapshot()[-1].linear.x > 0.02
    n = len(probe.cmd)
    assert master.stop(node) == 0
    wait_for(lambda: len(probe.cmd) > n, "a twist at shutdown")
    last = probe.cmd.snapshot()[-1]
    assert (last.linear.x, last.angular.z) == (0.0, 0.0)


def test_killing_the_scan_publisher_stops_the_platform_within_the_braking_bound(
        master, ns, tmp_path):
    """The simulator's scans reach the node through a relay; the relay is killed while
    the platform drives: the node's scan goes stale and it sends zero; the platform stops
    within v (t_stale + a watchdog period + T) + v^2 / (2 a_max) of where the last scan
    was taken."""
    sc = load_scenario("paper-doorway")
    odom, state = Inbox(), Inbox()
    subs = [rospy.Subscriber(f"{ns}/odom", Odometry, odom),
            rospy.Subscriber(f"{ns}/shared_control/state", String, state)]
    relay = master.spawn(["/usr/lib/topic_tools/relay", "scan_raw", "scan"],
                         f"relay{ns.replace('/', '_')}", env=_env(master, ns))
    node, sim = _run_sim(master, ns, tmp_path, "--set", "sim.t_max=5.0",
                         scan_topic="scan_raw")
    try:
        transport.cut_the_scans_while_driving(master, relay, node, sim, odom)
    finally:
        for s in subs:
            s.unregister()
        master.set_param("/use_sim_time", False)
    states = [json.loads(m.data) for m in state.snapshot()]
    transport.assert_stopped_within_the_braking_bound(states, odom.snapshot(),
                                                      lambda s: s.to_sec(), sc)


@pytest.mark.parametrize("arg", ["--set=safety.nope=1", "_safety/joystick_timeout:=-1.0",
                                 "_safety/joystick_timeout:=abc",
                                 "_joy/deadzone:=1.5"])
def test_a_bad_parameter_is_one_error_line_and_exit_2(master, ns, arg):
    proc = subprocess.run(mpcshare_cmd("ros", "node", arg), env=_env(master, ns),
                          capture_output=True, text=True, timeout=PATIENCE)
    assert proc.returncode == 2, proc.stderr
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert lines[-1].startswith("error: ") and "Traceback" not in proc.stderr


def test_the_launch_file_runs_the_node_on_the_simulated_robot_to_the_goal(master, tmp_path):
    """`roslaunch mpcshare_ros shared_control.launch sim:=true`: the package is found on
    ROS_PACKAGE_PATH, the parameters reach the node, the run reaches the goal and the
    launch ends with the simulator (a required node)."""
    import os
    from pathlib import Path

    repo = Path(__file__).resolve().parents[1]
    env = master.env()
    env["ROS_PACKAGE_PATH"] = str(repo / "ros")
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env.get('PATH', '')}"
    env["ROS_NAMESPACE"] = "/launch_test"
    out = tmp_path / "out"
    proc = master.spawn(["roslaunch", "mpcshare_ros", "shared_control.launch", "sim:=true",
                         f"sim_args:=--out {out}"], "roslaunch", env=env)
    try:
        proc.wait(PATIENCE * 5)
    except subprocess.TimeoutExpired:
        pytest.fail("the launched run did not end")
    finally:
        if proc.poll() is None:
            master.stop(proc)
        master.set_param("/use_sim_time", False)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["termination"] == "goal" and summary["missed"] == 0
