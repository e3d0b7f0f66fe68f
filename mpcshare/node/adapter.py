"""Everything of a middleware node but the middleware: one adapter, two thin transports.

:class:`NodeAdapter` sits between a transport (rospy for ROS 1, DDS for ROS 2) and the
:class:`~mpcshare.node.core.SharedControlNode`: it converts the messages
(:mod:`mpcshare.node.messages`), holds the configuration (:mod:`mpcshare.node.config`), the
lock the transports' callback threads share, the timing of the ticks and the watchdog, the
state message and the trace. A transport subscribes and publishes, and calls:

    scan(msg, stamp) / joy(msg, stamp) / cmd(msg) / odom(msg, stamp) / goal(msg)
    watchdog()        every :attr:`NodeAdapter.watchdog_period` of the node's clock
    stop()            at shutdown (a zero twist, twice; the trace)

with ``stamp`` the message header's time in [s] (0: unstamped, stamped on receipt). The
adapter answers through the three functions it was given: ``clock() -> now`` [s],
``send_cmd(v, omega)`` and ``send_state(json_text)``.

Ticks: with ``tick: scan`` (the default) a scan triggers the tick (at most one per half
period of scans, whatever the watchdog did meanwhile), so that a command follows its scan
without waiting for a timer; the watchdog ticks when no tick has come for 1.5 periods (the
supervisor then sees the scan age and brakes).
Neither ROS keeps an order between topics: with ``sync_wait`` > 0 [s of wall time] the tick
first waits, at most that long, for odometry and a stick sample stamped no earlier than the
scan (the simulated robots publish them together, so that their runs do not depend on which
message the machine delivered first; on a robot the default 0 keeps the latency). With
``tick: timer`` the watchdog ticks every period. On any error in a tick a zero twist is sent
first, then ``fatal(error)`` is called and the error raised.
"""

from __future__ import annotations

import csv
import json
import math
import os
import threading
from collections.abc import Callable
from dataclasses import astuple
from typing import Any

from mpcshare.loop import TRACE_COLUMNS, StepRecord
from mpcshare.node.config import NodeConfig
from mpcshare.node.core import SharedControlNode
from mpcshare.node.messages import scan_of
from mpcshare.runspec import RunSpec

__all__ = ["STATE_KEYS", "NodeAdapter"]

#: The state message's keys taken from :class:`~mpcshare.node.core.NodeStatus`.
STATE_KEYS = ("t", "v", "omega", "alpha", "phase", "p_h", "p_c", "fault", "protective",
              "rejected")


class NodeAdapter:
    """One :class:`SharedControlNode` behind a transport (see the module docstring).

    Parameters
    ----------
    cfg : NodeConfig
        Scenario, scheme, inputs, ticks.
    clock : callable
        ``clock() -> float``: the node's time now [s] (wall, or the simulated clock).
    send_cmd : callable
        ``send_cmd(v, omega)``: publish the twist [m/s, rad/s].
    send_state : callable
        ``send_state(text)``: publish the JSON state.
    fatal : callable, optional
        ``fatal(error)``: a tick failed (after the zero twist went out): shut down.
    """

    def __init__(self, cfg: NodeConfig, clock: Callable[[], float],
                 send_cmd: Callable[[float, float], None], send_state: Callable[[str], None],
                 fatal: Callable[[BaseException], None] | None = None) -> None:
        self.cfg = cfg
        self.clock = clock
        self.send_cmd, self.send_state = send_cmd, send_state
        self.fatal = fatal
        spec = RunSpec(cfg.scenario, mode=cfg.mode, overrides=cfg.overrides)
        self.core = SharedControlNode.from_spec(spec, cfg.scheme, params=cfg.node, t0=0.0)
        self.T = self.core.T
        self.lock = threading.Lock()
        self.arrived = threading.Condition(self.lock)  # odometry or a stick sample came
        self.last_tick = -math.inf
        self.last_scan_tick = -math.inf
        self.ticks = 0
        self.records: list[StepRecord] = []

    @property
    def watchdog_period(self) -> float:
        """How often the transport calls :meth:`watchdog` [s of the node's clock]."""
        return self.T if self.cfg.tick == "timer" else 0.5 * self.T

    def _stamp(self, stamp: float) -> float:
        """A header's stamp [s]; an unstamped message (stamp 0) is stamped on receipt."""
        return stamp if stamp > 0.0 else self.clock()

    # -- inputs ------------------------------------------------------------------------------
    def scan(self, msg: Any, stamp: float) -> None:
        """A ``sensor_msgs/LaserScan``: to the core, and (``tick: scan``) a tick."""
        scan = scan_of(msg, self._stamp(stamp))
        with self.lock:
            ok = self.core.on_scan(scan)
        if ok and self.cfg.tick == "scan":
            if self.cfg.sync_wait > 0.0:
                self._sync(scan.time)
            now = max(self.clock(), scan.time)
            # At most one tick per half period of scans; a watchdog tick just before does
            # not count, or a scan that comes late, right after it, would wait for the next
            # watchdog tick (and a robot answering each twist with its next scan would lock
            # onto the watchdog's 1.5 T).
            if now - self.last_scan_tick >= 0.5 * self.T - 1e-9:
                self.last_scan_tick = now
                self.tick(now)

    def _sync(self, stamp: float) -> None:
        """Wait (wall time, at most ``sync_wait``) for odometry and stick of the scan's time."""
        core = self.core

        def caught_up() -> bool:
            od = core._odom_t[-1] if core._odom_t else -math.inf
            joy = core._joy.t if core._joy is not None else -math.inf
            return od >= stamp - 1e-9 and (self.cfg.human_input != "joy" or
                                            joy >= stamp - 1e-9)

        with self.arrived:
            self.arrived.wait_for(caught_up, self.cfg.sync_wait)

    def joy(self, msg: Any, stamp: float) -> None:
        """A ``sensor_msgs/Joy``."""
        with self.lock:
            self.core.on_joy(msg.axes, self._stamp(stamp))
            self.arrived.notify_all()

    def cmd(self, msg: Any) -> None:
        """The human's ``geometry_msgs/Twist`` (``human_input: twist``), stamped on receipt."""
        with self.lock:
            self.core.on_cmd(msg.linear.x, msg.angular.z, self.clock())

    def odom(self, msg: Any, stamp: float) -> None:
        """A ``nav_msgs/Odometry``."""
        tw, p = msg.twist.twist, msg.pose.pose
        q = p.orientation
        with self.lock:  # the core reads the quaternion: one of norm 0 is rejected
            self.core.on_odometry((p.position.x, p.position.y), (q.x, q.y, q.z, q.w),
                                  (tw.linear.x, tw.angular.z), self._stamp(stamp))
            self.arrived.notify_all()

    def goal(self, msg: Any) -> None:
        """A ``geometry_msgs/PoseStamped``: the ANM's destination."""
        p = msg.pose
        q = p.orientation
        with self.lock:
            self.core.on_goal_pose((p.position.x, p.position.y), (q.x, q.y, q.z, q.w))

    def reject(self, reason: str) -> None:
        """Count a sample the transport could not decode (e.g. truncated CDR)."""
        with self.lock:
            self.core.rejected[reason] += 1

    def watchdog(self) -> None:
        """The transport's timer: a tick every T (``tick: timer``), or after 1.5 T of silence."""
        now = self.clock()
        if self.cfg.tick == "timer" or now - self.last_tick >= 1.5 * self.T - 1e-9:
            self.tick(now)

    # -- output ------------------------------------------------------------------------------
    def tick(self, now: float) -> None:
        """One tick of the core at ``now``: the twist and the state go out."""
        with self.lock:
            if now <= self.last_tick:
                return
            self.last_tick = now
            try:
                v, w = self.core.tick(now)
            except Exception as e:  # a bug must not leave the last command running
                self.send_cmd(0.0, 0.0)
                if self.fatal is not None:
                    self.fatal(e)
                raise
            st = self.core.status
            scan, joy = self.core._scan, self.core._joy
            odom_t = self.core._odom_t[-1] if self.core._odom_t else None
            self.ticks += 1
            if self.cfg.trace and self.core.record is not None:
                self.records.append(self.core.record)
        self.send_cmd(v, w)
        if st is not None:
            d = {k: getattr(st, k) for k in STATE_KEYS}
            d["scan_stamp"] = None if scan is None else scan.time
            d["joy_stamp"] = None if joy is None else joy.t
            d["odom_stamp"] = odom_t
            d["tick"] = self.ticks
            self.send_state(json.dumps(d, allow_nan=True))

    def stop(self) -> None:
        """Shutdown: zero twist (twice, a lost first message must not leave it moving)."""
        for _ in range(2):
            try:
                self.send_cmd(0.0, 0.0)
            except Exception:  # noqa: BLE001 (shutting down anyway)
                pass
        if self.cfg.trace:
            self.write_trace(self.cfg.trace)

    def write_trace(self, path: str) -> None:
        """The ticks' records as trace.csv (written whole: a temporary file, renamed)."""
        tmp = f"{path}.tmp"
        with open(tmp, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(TRACE_COLUMNS)
            for r in list(self.records):
                w.writerow(astuple(r))
        os.replace(tmp, path)

    def summary(self) -> dict[str, Any]:
        """The line a node prints at exit: ticks and rejected messages by reason."""
        return {"ticks": self.ticks, "rejected": dict(self.core.rejected)}

    def describe(self) -> str:
        """One log line: scenario, mode, scheme, period, tick."""
        c = self.cfg
        return (f"shared_control: scenario {c.scenario}, mode {c.mode}, scheme {c.scheme}, "
                f"T = {self.T} s, tick on {c.tick}")
