"""The ROS 2 node through real DDS (Cyclone DDS on loopback): the closed loop, the supervisor,
malformed samples, shutdown, and the wire against an independent implementation (rosbags).

Each test runs on a domain of its own (conftest.py); the processes it starts are ended by
their ids. No wall-clock thresholds: every wait is for an event, with a generous bound.
"""

from __future__ import annotations

import json
import math
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import _transport as transport
import numpy as np
import pytest
from _transport import PATIENCE, Inbox, wait_for
from cyclonedds.builtin import (
    BuiltinDataReader,
    BuiltinTopicDcpsPublication,
    BuiltinTopicDcpsSubscription,
)
from cyclonedds.qos import Policy
from rosbags.typesys import Stores, get_typestore

from mpcshare.node import SimulatedRobot
from mpcshare.node.messages import joy_msg, odom_msg, scan_msg
from mpcshare.ros2 import msgs as M
from mpcshare.ros2.dds import QOS
from mpcshare.runspec import RunSpec
from mpcshare.scenario import load_scenario
from mpcshare.schemes import DEFAULT

TS = get_typestore(Stores.ROS2_HUMBLE)


def rosbags_cdr(msg: Any) -> bytes:
    """``msg`` (one of mpcshare.ros2.msgs) serialized by rosbags' ROS 2 CDR, field by field."""
    return bytes(TS.serialize_cdr(to_rosbags(msg), M.ROS_NAMES[type(msg)]))


_DTYPES = {"ranges": np.float32, "intensities": np.float32, "axes": np.float32,
           "buttons": np.int32, "covariance": np.float64}


def to_rosbags(obj: Any) -> Any:
    import dataclasses

    cls = TS.types[M.ROS_NAMES[type(obj)]]
    kw = {}
    for f in dataclasses.fields(obj):
        v = getattr(obj, f.name)
        if dataclasses.is_dataclass(v):
            v = to_rosbags(v)
        elif isinstance(v, list):
            v = np.array(v, dtype=_DTYPES[f.name])
        kw[f.name] = v
    return cls(**kw)


def padded(b: bytes) -> bytes:
    """Cyclone DDS pads a sample to a multiple of 4 bytes on the wire (zeros)."""
    return b + b"\0" * (-len(b) % 4)


# -- the closed loop in simulated time -------------------------------------------------------
def run_doorway(domain, tmp_path, *sim_args, scan_topic="scan", node_args=()):
    node = domain.spawn("node", "ros2", "node", *node_args, "--ros-args", "-p",
                        "use_sim_time:=true", "-p", "sync_wait:=1.0")
    sim = domain.spawn("sim", "ros2", "sim", "paper-doorway", "--out", str(tmp_path / "out"),
                       "--scan-topic", scan_topic, *sim_args)
    return node, sim


@pytest.mark.parametrize("scheme", sorted({"paper", DEFAULT}))
def test_paper_doorway_through_dds_reaches_the_goal_on_the_path_of_mpcshare_run(
        domain, tmp_path, scheme):
    """Node and simulated robot, every sample through DDS, in simulated time: the outcome
    of `mpcshare run`, in the same number of periods, and a path within 1 cm of the
    loop's. (Break: drop the sync_wait parameter, or hold the twist two periods in the
    sim, and the path or the periods differ.)
    """
    over = ("predictive.deadline=0",)  # no wall-clock deadline: load-independent plans
    node, sim = run_doorway(domain, tmp_path,
                            node_args=("--scheme", scheme, *(f"--set={o}" for o in over)))
    transport.wait_for_the_run(domain, sim, node)
    ref = RunSpec("paper-doorway", overrides=over, scheme=scheme).make_loop().run()
    transport.assert_on_the_path_of_the_loop(tmp_path / "out", ref)


# -- the node on wall time, the test as the robot ---------------------------------------------
class Probe:
    """The test process as the robot, on wall time: odometry, stick and scan."""

    def __init__(self, domain):
        dds = domain.dds
        rel = QOS["reliable"]
        self.sc = load_scenario("paper-doorway")
        self.sensed = SimulatedRobot(self.sc).sense()
        self.w = {"odom": dds.writer("/odom", M.Odometry, rel),
                  "joy": dds.writer("/joy", M.Joy, rel),
                  "scan": dds.writer("/scan", M.LaserScan, rel)}
        self.cmd, self.state = Inbox(), Inbox()
        self.readers = [dds.read("/cmd_vel", M.Twist, QOS["cmd_vel"], self.cmd),
                        dds.read("/shared_control/state", M.String, QOS["state"],
                                 lambda m: self.state(json.loads(m.data)))]
        self.dds = dds

    def connected(self):
        return all(w.get_matched_subscriptions() for w in self.w.values()) and all(
            r.get_matched_publications() for r in self.readers)

    def period(self, joy=(0.0, 0.0), scan=True, joy_on=True, n_ranges=None, joy_axes=None):
        """One period: odometry, stick, scan; wait for the node's tick of it, then T."""
        t = time.time()
        now = M.stamp(t)
        n = len(self.state)
        self.w["odom"].write(odom_msg(M.TYPES, now, (0.0, 0.0, 0.0, 0.0, 0.0)))
        if joy_on:
            j = joy_msg(M.TYPES, now, joy)
            if joy_axes is not None:
                j.axes = list(joy_axes)
            self.w["joy"].write(j)
        if scan:
            r = self.sensed.scan.ranges.tolist()
            self.w["scan"].write(scan_msg(M.TYPES, now, self.sensed.scan,
                                          ranges=None if n_ranges is None else (r * 2)[:n_ranges]))
        wait_for(lambda: len(self.state) > n, "a tick")  # the scan's, or the watchdog's
        time.sleep(max(0.0, t + 0.1 - time.time()))

    def states(self):
        return self.state.snapshot()


@pytest.fixture
def wall_node(domain):
    """The node on wall time, and the probe that plays the robot (stick neutral first)."""
    node = domain.spawn("node", "ros2", "node")
    probe = Probe(domain)
    wait_for(probe.connected, "node connected", proc=node)
    time.sleep(0.3)
    for _ in range(10):
        probe.period()
    yield node, probe


def test_a_silent_stick_gives_a_zero_cmd_vel_within_the_timeout(wall_node):
    """The stick's publisher goes silent: every tick later than the joystick timeout after
    its last sample is joystick_stale with a zero twist. (Break: a larger
    joystick_timeout in the supervisor's check, and ticks after it still move.)
    """
    transport.assert_a_silent_stick_stops_the_platform(wall_node[1])


def test_malformed_samples_are_rejected_and_counted_and_the_node_keeps_running(wall_node):
    """Ranges that do not match the angles, a NaN axis, a Joy without the forward axis:
    each counted once in `rejected`, the NaN latches the stick (joystick_nan) until it is
    back in neutral, the node keeps ticking. (Break: accept any number of ranges in
    SharedControlNode.on_scan and the count is one short.) A sample that is not CDR of its
    type cannot be sent: Cyclone DDS checks every sample against its type on writing (and
    on receipt) and refuses it.
    """
    node, probe = wall_node
    probe.period(n_ranges=100)
    probe.period(joy=(math.nan, 0.5))
    for _ in range(3):
        probe.period(joy=(0.0, 0.5))  # deflected again: still latched
    st = probe.states()
    assert st[-1]["rejected"] == 2
    assert "joystick_nan" in st[-1]["fault"], st[-6:]
    probe.period(joy_axes=[0.0])  # no axes[1]
    probe.period()  # topics keep no order: the Joy may come after that period's tick
    assert probe.states()[-1]["rejected"] == 3
    for _ in range(3):
        probe.period()
    assert probe.states()[-1]["rejected"] == 3
    assert "joystick_nan" not in probe.states()[-1]["fault"]  # neutral again: unlatched
    assert node.poll() is None


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_shutdown_writes_a_zero_twist(domain, wall_node, sig):
    """SIGINT or SIGTERM while driving: the last cmd_vel is zero and the exit code 0.
    (Break: skip adapter.stop() in Ros2SharedControl.stop and the last twist moves.)
    """
    node, probe = wall_node
    for _ in range(10):
        probe.period(joy=(0.0, 0.8))
    assert probe.cmd.snapshot()[-1].linear.x > 0.02
    n = len(probe.cmd)
    node.send_signal(sig)
    assert node.wait(PATIENCE) == 0
    wait_for(lambda: len(probe.cmd) > n, "a twist at shutdown")
    last = probe.cmd.snapshot()[-1]
    assert (last.linear.x, last.angular.z) == (0.0, 0.0)


def test_killing_the_scan_publisher_stops_the_platform_within_the_braking_bound(
        domain, tmp_path):
    """The simulator's scans reach the node through a relay process; the relay is killed
    while the platform drives: the node's scan goes stale and it sends zero; the platform
    stops within v (t_stale + a watchdog period + T) + v^2 / (2 a_max) of where the last
    scan was taken. (Break: a longer scan_timeout_periods and the stop overshoots.)
    """
    sc = load_scenario("paper-doorway")
    odom, state = Inbox(), Inbox()
    dds = domain.dds
    dds.read("/odom", M.Odometry, QOS["odom"], odom)
    dds.read("/shared_control/state", M.String, QOS["state"],
             lambda m: state(json.loads(m.data)))
    relay = domain.spawn_argv("relay", [sys.executable, str(Path(__file__).with_name(
        "relay.py")), "/scan_raw", "/scan"])
    node, sim = run_doorway(domain, tmp_path, "--set", "sim.t_max=5.0",
                            scan_topic="scan_raw")
    transport.cut_the_scans_while_driving(domain, relay, node, sim, odom)
    transport.assert_stopped_within_the_braking_bound(state.snapshot(), odom.snapshot(),
                                                      M.seconds, sc)


@pytest.mark.parametrize("argv,env", [
    (["--set=safety.nope=1"], {}),
    (["--ros-args", "-p", "safety.joystick_timeout:=-1.0"], {}),
    (["--ros-args", "-p", "joy.deadzone:=1.5"], {}),
    (["--ros-args", "-p", "use_sim_time:=maybe"], {}),
    (["--ros-args", "--nope"], {}),
    (["--ros-args", "--params-file", "PARAMS"], {}),
    ([], {"ROS_DOMAIN_ID": "999"}),
])
def test_a_bad_parameter_is_one_error_line_and_exit_2(domain, tmp_path, argv, env):
    params = tmp_path / "params.yaml"
    params.write_text("shared_control:\n  ros__parameters:\n    safety:\n      nope: 1\n")
    argv = [str(params) if a == "PARAMS" else a for a in argv]
    proc = subprocess.run([sys.executable, "-m", "mpcshare", "ros2", "node", *argv],
                          env={**domain.env, **env}, capture_output=True, text=True,
                          timeout=PATIENCE)
    assert proc.returncode == 2, proc.stderr
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), proc.stderr


def test_a_params_file_and_remaps_reach_the_node(domain, tmp_path):
    """ROS 2's habits: a --params-file (nested and dotted keys) sets the joystick timeout
    and the topics are remapped with -r: the state comes on the remapped name and shows the
    file's timeout in effect. (Break: ignore --params-file and the stick never goes stale.)
    """
    params = tmp_path / "params.yaml"
    params.write_text("/**:\n  ros__parameters:\n    safety:\n      joystick_timeout: 5.0\n"
                      "shared_control:\n  ros__parameters:\n    joy.deadzone: 0.1\n")
    node = domain.spawn("node", "ros2", "node", "--ros-args", "--params-file", str(params),
                        "-r", "shared_control/state:=/chair/state", "-r", "cmd_vel:=/base/cmd")
    state = Inbox()
    domain.dds.read("/chair/state", M.String, QOS["state"], lambda m: state(json.loads(m.data)))
    cmd = Inbox()
    domain.dds.read("/base/cmd", M.Twist, QOS["cmd_vel"], cmd)
    probe = Probe(domain)
    probe.readers = probe.readers[:0]
    wait_for(lambda: all(w.get_matched_subscriptions() for w in probe.w.values()),
             "node connected", proc=node)
    time.sleep(0.3)
    probe.state = state
    for _ in range(5):
        probe.period()
    for _ in range(5):
        probe.period(joy_on=False)  # 0.5 s without a stick: beyond 0.2 s, within 5 s
    assert len(cmd) > 0
    after = [s for s in state.snapshot() if s["joy_stamp"] is not None]  # a stick came
    assert after and not any("joystick_stale" in s["fault"] for s in after)


# -- the wire ----------------------------------------------------------------------------------
def test_every_sample_on_the_wire_is_rosbags_ros2_cdr_under_ros2_names(domain, tmp_path):
    """The node and the simulated robot, 1 s of paper-doorway: every sample of every topic
    (clock, odom, joy, scan in; cmd_vel, state out) taken off the wire raw equals rosbags'
    ROS 2 CDR of the message rosbags decodes from it, decodes to the values the run
    reports, and every endpoint's DDS topic and type name is ROS 2's. (Break: a float64
    LaserScan.ranges in mpcshare.ros2.msgs, or a topic without the rt/ prefix.)
    """
    raw: dict[str, Inbox] = {}
    topics = {"/clock": M.Clock, "/odom": M.Odometry, "/joy": M.Joy, "/scan": M.LaserScan,
              "/cmd_vel": M.Twist, "/shared_control/state": M.String}
    for name, cls in topics.items():
        raw[name] = Inbox()
        domain.dds.read(name, cls, QOS["reliable"] if name != "/clock" else QOS["clock"],
                        raw[name], raw=True)
    node, sim = run_doorway(domain, tmp_path, "--set", "sim.t_max=1.0")
    try:
        sim.wait(PATIENCE * 5)
        time.sleep(0.5)
        pubs = BuiltinDataReader(domain.dds.dp, BuiltinTopicDcpsPublication).take(N=200)
        subs = BuiltinDataReader(domain.dds.dp, BuiltinTopicDcpsSubscription).take(N=200)
    finally:
        domain.stop(node)
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["steps"] == 10
    for name, cls in topics.items():
        samples = raw[name].snapshot()
        assert samples, name
        ros_type = M.ROS_NAMES[cls]
        for b in samples:
            assert b[:4] == b"\x00\x01\x00\x00", name  # CDR_LE, as rmw_cyclonedds writes
            msg = TS.deserialize_cdr(b, ros_type)
            assert padded(bytes(TS.serialize_cdr(msg, ros_type))) == b, name
            ours = cls.deserialize(b)
            assert padded(rosbags_cdr(ours)) == b, name
    scans = [TS.deserialize_cdr(b, "sensor_msgs/msg/LaserScan") for b in raw["/scan"].snapshot()]
    assert all(s.ranges.size == round((s.angle_max - s.angle_min) / s.angle_increment) + 1
               for s in scans)
    states = [json.loads(TS.deserialize_cdr(b, "std_msgs/msg/String").data)
              for b in raw["/shared_control/state"].snapshot()]
    cmds = [TS.deserialize_cdr(b, "geometry_msgs/msg/Twist") for b in raw["/cmd_vel"].snapshot()]
    tick = {s["tick"]: s for s in states}
    assert {(c.linear.x, c.angular.z) for c in cmds} >= {(s["v"], s["omega"])
                                                         for s in tick.values()}
    endpoints = {(e.topic_name, e.type_name) for e in [*pubs, *subs]}
    expect = {("rt/" + n.lstrip("/"), M.dds_type_name(M.ROS_NAMES[c])) for n, c in topics.items()}
    expect |= {("rt/goal", "geometry_msgs::msg::dds_::PoseStamped_")}
    assert expect <= endpoints
    ours = domain.dds.dp.guid
    node_subs = [e for e in subs if e.participant_key != ours]
    node_pubs = [e for e in pubs if e.participant_key != ours]

    def qos_of(endpoints, topic):
        (e,) = [e for e in endpoints if e.topic_name == topic]  # the node's one endpoint
        return e.qos

    assert qos_of(node_subs, "rt/scan")[Policy.Reliability] == Policy.Reliability.BestEffort
    for topic in ("rt/cmd_vel", "rt/shared_control/state"):
        q = qos_of(node_pubs, topic)
        assert isinstance(q[Policy.Reliability], Policy.Reliability.Reliable), topic
        assert q[Policy.History] == Policy.History.KeepLast(10), topic


def test_the_node_reads_the_bytes_rosbags_writes(wall_node):
    """Odometry, stick and scan serialized by rosbags (not by mpcshare's structs) and put on
    the wire raw: the node ticks on them with their stamps and rejects none. (Break: swap
    two fields of mpcshare.ros2.msgs.LaserScan and the scan is rejected.)
    """
    node, probe = wall_node
    n = len(probe.state)
    t = time.time()
    now = M.stamp(t)
    s = probe.sensed
    probe.dds.write_raw(probe.w["odom"], rosbags_cdr(odom_msg(M.TYPES, now, (0, 0, 0, 0, 0))))
    probe.dds.write_raw(probe.w["joy"], rosbags_cdr(joy_msg(M.TYPES, now, (0.0, 0.4))))
    time.sleep(0.01)
    probe.dds.write_raw(probe.w["scan"], rosbags_cdr(scan_msg(M.TYPES, now, s.scan)))
    stamp = M.seconds(now)
    wait_for(lambda: any(x["scan_stamp"] == pytest.approx(stamp, abs=1e-6)
                         for x in probe.states()[n:]), "a tick on rosbags' scan")
    st = [x for x in probe.states()[n:] if x["scan_stamp"] == pytest.approx(stamp, abs=1e-6)][0]
    assert st["joy_stamp"] == pytest.approx(stamp, abs=1e-6)
    assert st["odom_stamp"] == pytest.approx(stamp, abs=1e-6)
    assert st["rejected"] == 0
