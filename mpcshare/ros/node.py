"""``mpcshare ros node``: the shared-control node on ROS 1 (rospy).

Subscribes the laser (``sensor_msgs/LaserScan``), the human (``sensor_msgs/Joy``, or a
``geometry_msgs/Twist`` with ``~human_input: twist``), the odometry (``nav_msgs/Odometry``)
and a goal (``geometry_msgs/PoseStamped``); publishes ``geometry_msgs/Twist`` on
``cmd_vel`` and a ``std_msgs/String`` of JSON on ``shared_control/state`` (alpha, phase,
p_h, p_c, fault, protective, rejected, the scan's stamp) at every tick. Everything the
layers do is :class:`mpcshare.node.SharedControlNode`'s.

Ticks: with ``~tick: scan`` (the default) a scan triggers the tick (at most one per half
period), so that a command follows its scan without waiting for a timer; a watchdog ticks
when no scan has come for 1.5 periods (the supervisor then sees the scan age and brakes).
ROS 1 keeps no order between topics: with ``~sync_wait`` > 0 [s of wall time] the tick
first waits, at most that long, for odometry and a stick sample stamped no earlier than
the scan (``mpcshare ros sim`` publishes them together, so that its runs do not depend on
which connection the machine served first; on a robot the default 0 keeps the latency).
With ``~tick: timer`` a timer ticks every period. Time is the ROS clock (wall time, or
``/clock`` when ``use_sim_time`` is set).

On shutdown, and on any error in a tick, a zero twist is published before the node exits.
"""

from __future__ import annotations

import json
import math
import sys
import threading
from typing import Any

import numpy as np

from mpcshare.errors import InputError
from mpcshare.node import SharedControlNode
from mpcshare.ros.params import RosNodeConfig, config_from_params
from mpcshare.runspec import RunSpec
from mpcshare.world.scan import LaserScan

__all__ = ["RosSharedControl", "main_node", "yaw_of"]


def yaw_of(q: Any) -> float:
    """The yaw [rad] of a quaternion message (rotation about z of a planar pose)."""
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def _stamp(msg: Any, rospy: Any) -> float:
    """A header's stamp [s]; an unstamped message (stamp 0) is stamped on receipt."""
    t = msg.header.stamp.to_sec()
    return t if t > 0.0 else rospy.get_time()


class RosSharedControl:
    """The ROS wiring of one :class:`SharedControlNode` (see the module docstring)."""

    def __init__(self, cfg: RosNodeConfig, rospy: Any) -> None:
        from geometry_msgs.msg import PoseStamped, Twist
        from nav_msgs.msg import Odometry
        from sensor_msgs.msg import Joy
        from sensor_msgs.msg import LaserScan as LaserScanMsg
        from std_msgs.msg import String

        self.rospy = rospy
        self.cfg = cfg
        self.Twist, self.String = Twist, String
        spec = RunSpec(cfg.scenario, mode=cfg.mode, overrides=cfg.overrides)
        self.core = SharedControlNode.from_spec(spec, cfg.scheme, params=cfg.node, t0=0.0)
        self.T = self.core.T
        self.lock = threading.Lock()
        self.arrived = threading.Condition(self.lock)  # odometry or a stick sample came
        self.last_tick = -math.inf
        self.ticks = 0
        self.records: list[Any] = []
        self._started = False
        tp = cfg.topics
        self.pub_cmd = rospy.Publisher(tp["cmd_vel"], Twist, queue_size=1, tcp_nodelay=True)
        self.pub_state = rospy.Publisher(tp["state"], String, queue_size=10)
        opts = {"queue_size": 1, "tcp_nodelay": True}
        self.subs = [
            rospy.Subscriber(tp["scan"], LaserScanMsg, self._on_scan, **opts),
            rospy.Subscriber(tp["odom"], Odometry, self._on_odom, queue_size=10,
                             tcp_nodelay=True),
            rospy.Subscriber(tp["goal"], PoseStamped, self._on_goal, queue_size=1),
        ]
        if cfg.human_input == "joy":
            self.subs.append(rospy.Subscriber(tp["joy"], Joy, self._on_joy, **opts))
        else:
            self.subs.append(rospy.Subscriber(tp["cmd_vel_human"], Twist, self._on_cmd, **opts))
        period = self.T if cfg.tick == "timer" else 0.5 * self.T
        self.timer = rospy.Timer(rospy.Duration.from_sec(period), self._on_timer)
        rospy.on_shutdown(self.stop)

    # -- inputs ------------------------------------------------------------------------------
    def _on_scan(self, msg: Any) -> None:
        scan = LaserScan(msg.angle_min, msg.angle_max, msg.angle_increment, msg.range_min,
                         msg.range_max, np.asarray(msg.ranges, dtype=float),
                         time=_stamp(msg, self.rospy))
        with self.lock:
            ok = self.core.on_scan(scan)
        if ok and self.cfg.tick == "scan":
            if self.cfg.sync_wait > 0.0:
                self._sync(scan.time)
            now = max(self.rospy.get_time(), scan.time)
            if now - self.last_tick >= 0.5 * self.T - 1e-9:
                self._tick(now)

    def _sync(self, stamp: float) -> None:
        """Wait (wall time, at most ``~sync_wait``) for odometry and stick of the scan's time."""
        core = self.core

        def caught_up() -> bool:
            od = core._odom_t[-1] if core._odom_t else -math.inf
            joy = core._joy.t if core._joy is not None else -math.inf
            return od >= stamp - 1e-9 and (self.cfg.human_input != "joy" or
                                            joy >= stamp - 1e-9)

        with self.arrived:
            self.arrived.wait_for(caught_up, self.cfg.sync_wait)

    def _on_joy(self, msg: Any) -> None:
        with self.lock:
            self.core.on_joy(msg.axes, _stamp(msg, self.rospy))
            self.arrived.notify_all()

    def _on_cmd(self, msg: Any) -> None:
        with self.lock:
            self.core.on_cmd(msg.linear.x, msg.angular.z, self.rospy.get_time())

    def _on_odom(self, msg: Any) -> None:
        p, tw = msg.pose.pose, msg.twist.twist
        with self.lock:
            self.core.on_odom((p.position.x, p.position.y, yaw_of(p.orientation)),
                              (tw.linear.x, tw.angular.z), _stamp(msg, self.rospy))
            self.arrived.notify_all()

    def _on_goal(self, msg: Any) -> None:
        p = msg.pose
        with self.lock:
            self.core.on_goal((p.position.x, p.position.y, yaw_of(p.orientation)))

    def _on_timer(self, _event: Any) -> None:
        now = self.rospy.get_time()
        if self.cfg.tick == "timer" or now - self.last_tick >= 1.5 * self.T - 1e-9:
            self._tick(now)

    # -- output ------------------------------------------------------------------------------
    def _tick(self, now: float) -> None:
        with self.lock:
            if now <= self.last_tick:
                return
            self.last_tick = now
            try:
                v, w = self.core.tick(now)
            except Exception as e:  # a bug must not leave the last command running
                self.publish(0.0, 0.0)
                self.rospy.logfatal(f"shared_control: tick failed, stopping: {e!r}")
                self.rospy.signal_shutdown(f"tick failed: {e!r}")
                raise
            st = self.core.status
            scan = self.core._scan
            joy = self.core._joy
            odom_t = self.core._odom_t[-1] if self.core._odom_t else None
            self.ticks += 1
            if self.cfg.trace and self.core.record is not None:
                self.records.append(self.core.record)
        self.publish(v, w)
        if st is not None:
            d = {k: getattr(st, k) for k in ("t", "v", "omega", "alpha", "phase", "p_h",
                                             "p_c", "fault", "protective", "rejected")}
            d["scan_stamp"] = None if scan is None else scan.time
            d["joy_stamp"] = None if joy is None else joy.t
            d["odom_stamp"] = odom_t
            d["tick"] = self.ticks
            self.pub_state.publish(self.String(json.dumps(d, allow_nan=True)))

    def publish(self, v: float, w: float) -> None:
        """Send (v, omega) [m/s, rad/s] on cmd_vel."""
        msg = self.Twist()
        msg.linear.x, msg.angular.z = float(v), float(w)
        self.pub_cmd.publish(msg)

    def stop(self) -> None:
        """Shutdown: zero twist (twice, a lost first message must not leave it moving)."""
        try:
            self.timer.shutdown()
        except Exception:  # noqa: BLE001 (shutting down anyway)
            pass
        for _ in range(2):
            try:
                self.publish(0.0, 0.0)
            except Exception:  # noqa: BLE001
                pass
        if self.cfg.trace:
            self.write_trace(self.cfg.trace)

    def write_trace(self, path: str) -> None:
        """The ticks' records as trace.csv (written whole: a temporary file, renamed)."""
        import csv
        import os
        from dataclasses import astuple

        from mpcshare.loop import TRACE_COLUMNS

        tmp = f"{path}.tmp"
        with open(tmp, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(TRACE_COLUMNS)
            for r in list(self.records):
                w.writerow(astuple(r))
        os.replace(tmp, path)


def import_rospy() -> Any:
    """rospy, or an :class:`InputError` that says what to install."""
    try:
        import rospy
    except ImportError:
        raise InputError("rospy", "(import)",
                         "ROS 1 is not installed: apt-get install python3-rospy ros-core "
                         "python3-sensor-msgs python3-geometry-msgs python3-nav-msgs "
                         "python3-std-msgs python3-rosgraph-msgs (and use a venv made with "
                         "/usr/bin/python3 -m venv --system-site-packages)") from None
    return rospy


def main_node(scenario: str | None, mode: str | None, overrides: tuple[str, ...],
              scheme: str | None = None, name: str = "shared_control") -> int:
    """Run the node until shutdown; returns the exit code."""
    rospy = import_rospy()
    rospy.init_node(name, anonymous=False)
    cfg = config_from_params(rospy.get_param("~", {}), scenario, mode, overrides, scheme)
    node = RosSharedControl(cfg, rospy)
    rospy.loginfo(f"shared_control: scenario {cfg.scenario}, mode {cfg.mode}, "
                  f"scheme {cfg.scheme}, "
                  f"T = {node.T} s, tick on {cfg.tick}")
    rospy.spin()
    print(json.dumps({"ticks": node.ticks, "rejected": dict(node.core.rejected)}),
          file=sys.stderr)
    return 0
