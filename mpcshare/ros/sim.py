"""``mpcshare ros sim``: the simulator as a robot on ROS 1, in simulated time.

Publishes what a chair would: ``/clock`` (``rosgraph_msgs/Clock``: set ``use_sim_time`` for
the node), ``odom`` (``nav_msgs/Odometry``, frame ``odom``, child ``base_link``), ``scan``
(``sensor_msgs/LaserScan``, frame ``laser``) and the human model's stick on ``joy``
(``sensor_msgs/Joy``: axes[0] turn, axes[1] forward, the gamepad convention); and drives
the plant from ``cmd_vel`` (``geometry_msgs/Twist``), each twist held for one period within
the plant's limits (:meth:`mpcshare.node.SimulatedRobot.drive`).

Lock-step by default: each period's messages go out, and the clock moves on when a cmd_vel
has come back (or after ``--wait`` seconds of wall time without one, holding the last
twist: a base without a fresh command keeps the old one until its own timeout). So the run
goes as fast as the node answers, faster than real time, and no period is lost to a busy
machine. ``--rate F`` instead runs F times faster than real time without waiting.

The run ends as the simulator's do (goal, collision, fall, timeout); the summary is one line
of JSON on stdout and, with ``--out DIR``, ``DIR/trajectory.csv`` (t, x, y, theta, v, omega
and the twist received).
"""

from __future__ import annotations

import csv
import json
import math
import os
import threading
import time
from pathlib import Path
from typing import Any

from mpcshare.node import SimulatedRobot
from mpcshare.ros.node import import_rospy
from mpcshare.runspec import RunSpec

__all__ = ["main_sim"]

TRAJECTORY_COLUMNS = ("t", "x", "y", "theta", "v", "omega", "cmd_v", "cmd_omega", "waited")


class _CmdInbox:
    """The latest cmd_vel and a count of them, for the lock-step wait."""

    def __init__(self) -> None:
        self.cond = threading.Condition()
        self.count = 0
        self.v = 0.0
        self.w = 0.0

    def put(self, msg: Any) -> None:
        with self.cond:
            self.v, self.w = float(msg.linear.x), float(msg.angular.z)
            self.count += 1
            self.cond.notify_all()

    def wait_after(self, count: int, timeout: float) -> bool:
        with self.cond:
            return self.cond.wait_for(lambda: self.count > count, timeout)


def main_sim(scenario: str, overrides: tuple[str, ...], seed: int = 0, wait: float = 1.0,
             rate: float | None = None, out: str | None = None,
             connect_timeout: float = 60.0, scan_topic: str = "scan") -> int:
    """Run one scenario's robot on ROS until the run ends; returns the exit code."""
    sc = RunSpec(scenario, seed=seed, overrides=overrides).load()
    rospy = import_rospy()
    from geometry_msgs.msg import Twist
    from nav_msgs.msg import Odometry
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import Joy
    from sensor_msgs.msg import LaserScan as LaserScanMsg

    rospy.init_node("mpcshare_sim", anonymous=False, disable_rostime=True)
    robot = SimulatedRobot(sc, seed=seed)
    T = robot.T
    inbox = _CmdInbox()
    pub_clock = rospy.Publisher("/clock", Clock, queue_size=10, tcp_nodelay=True)
    pub_odom = rospy.Publisher("odom", Odometry, queue_size=10, tcp_nodelay=True)
    pub_joy = rospy.Publisher("joy", Joy, queue_size=10, tcp_nodelay=True)
    pub_scan = rospy.Publisher(scan_topic, LaserScanMsg, queue_size=10, tcp_nodelay=True)
    sub = rospy.Subscriber("cmd_vel", Twist, inbox.put, queue_size=10, tcp_nodelay=True)

    def stamp(t: float) -> Any:
        # A zero stamp reads as "unstamped" (stamped on receipt): start 1 ns after zero.
        return rospy.Time.from_sec(t if t > 0.0 else 1e-9)

    def publish(t: float, with_scan: bool = True) -> None:
        s = robot.sense() if with_scan else None
        st = robot.state
        ts = stamp(t)
        pub_clock.publish(Clock(clock=ts))
        od = Odometry()
        od.header.stamp, od.header.frame_id, od.child_frame_id = ts, "odom", "base_link"
        od.pose.pose.position.x, od.pose.pose.position.y = st.x, st.y
        od.pose.pose.orientation.z = math.sin(0.5 * st.theta)
        od.pose.pose.orientation.w = math.cos(0.5 * st.theta)
        od.twist.twist.linear.x, od.twist.twist.angular.z = st.v, st.omega
        pub_odom.publish(od)
        if s is None:
            return
        joy = Joy()
        joy.header.stamp = stamp(s.joy.t)
        joy.axes = [float(s.joy.omega_axis), float(s.joy.v_axis)]
        pub_joy.publish(joy)
        m = LaserScanMsg()
        m.header.stamp, m.header.frame_id = ts, "laser"
        sc_ = s.scan
        m.angle_min, m.angle_max = sc_.angle_min, sc_.angle_max
        m.angle_increment, m.range_min, m.range_max = (sc_.angle_increment, sc_.range_min,
                                                       sc_.range_max)
        m.scan_time = T
        m.ranges = sc_.ranges.tolist()
        pub_scan.publish(m)

    # Wait for the node: someone reads the scan and someone publishes cmd_vel.
    t_end = time.monotonic() + connect_timeout
    while not rospy.is_shutdown() and (pub_scan.get_num_connections() < 1
                                       or sub.get_num_connections() < 1):
        if time.monotonic() > t_end:
            print(json.dumps({"error": "no node on scan/cmd_vel"}), flush=True)
            return 1
        publish(0.0, with_scan=False)
        time.sleep(0.05)
    time.sleep(0.2)  # let the other connections (odom, joy, clock) settle too
    publish(0.0, with_scan=False)
    time.sleep(0.05)

    rows: list[tuple[float, ...]] = []
    missed = 0
    t_wall = time.monotonic()
    while not rospy.is_shutdown() and (end := robot.outcome()) is None:
        t = robot.t
        before = inbox.count
        st = robot.state
        publish(t)
        got = True
        if rate is None:
            got = inbox.wait_after(before, wait)
            missed += not got
        else:
            time.sleep(max(0.0, t_wall + (robot.loop.k + 1) * T / rate - time.monotonic()))
        v, w = inbox.v, inbox.w
        rows.append((t, st.x, st.y, st.theta, st.v, st.omega, v, w, float(not got)))
        robot.drive(v, w)
    end = robot.outcome() or ("interrupted", None)
    publish(robot.t, with_scan=False)
    summary = {"scenario": sc.name, "termination": end[0], "hit": end[1],
               "steps": len(rows), "t": robot.t, "missed": missed,
               "wall_s": round(time.monotonic() - t_wall, 3)}
    if out is not None:
        d = Path(out)
        d.mkdir(parents=True, exist_ok=True)
        tmp = d / "trajectory.csv.tmp"
        with open(tmp, "w", newline="") as f:
            wr = csv.writer(f)
            wr.writerow(TRAJECTORY_COLUMNS)
            wr.writerows(rows)
        os.replace(tmp, d / "trajectory.csv")
        (d / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
    print(json.dumps(summary), flush=True)
    return 0
