"""The simulated robot on a middleware, in lock-step with the node: ROS 1 and ROS 2 alike.

What ``mpcshare ros sim`` and ``mpcshare ros2 sim`` share: each period the clock, the
odometry, the human model's stick and the laser's scan go out (:func:`publish_period`,
through the transport's send functions), and the clock moves on when a ``cmd_vel`` has come
back (:class:`CmdInbox`), or after ``wait`` seconds of wall time without one, holding the
last twist: a base without a fresh command keeps the old one until its own timeout. So the
run goes as fast as the node answers, faster than real time, and no period is lost to a busy
machine. With ``rate`` F it runs F times faster than real time without waiting.

The run ends as the simulator's do (goal, collision, fall, timeout); the summary is one line
of JSON on stdout and, with ``out``, ``OUT/trajectory.csv`` (t, x, y, theta, v, omega and the
twist received) and ``OUT/summary.json``, each written whole.
"""

from __future__ import annotations

import csv
import io
import json
import threading
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mpcshare.atomic import atomic_write_text
from mpcshare.node.messages import MessageTypes, clock_msg, joy_msg, odom_msg, scan_msg
from mpcshare.node.robot import SimulatedRobot

__all__ = ["TRAJECTORY_COLUMNS", "CmdInbox", "SimLink", "publish_period", "run_sim"]

TRAJECTORY_COLUMNS = ("t", "x", "y", "theta", "v", "omega", "cmd_v", "cmd_omega", "waited")


class CmdInbox:
    """The latest cmd_vel, a count of them and when the last came, for the lock-step wait."""

    def __init__(self) -> None:
        self.cond = threading.Condition()
        self.count = 0
        self.v = 0.0
        self.w = 0.0
        self.t = 0.0  # time.perf_counter() at the last one [s]

    def put(self, msg: Any) -> None:
        """A ``geometry_msgs/Twist`` came."""
        t = time.perf_counter()
        with self.cond:
            self.v, self.w = float(msg.linear.x), float(msg.angular.z)
            self.t = t
            self.count += 1
            self.cond.notify_all()

    def wait_after(self, count: int, timeout: float) -> bool:
        """Wait (wall time, at most ``timeout``) for more than ``count`` twists."""
        with self.cond:
            return self.cond.wait_for(lambda: self.count > count, timeout)


def publish_period(m: MessageTypes, send: Mapping[str, Callable[[Any], None]],
                   stamp: Callable[[float], Any], robot: SimulatedRobot, t: float,
                   with_scan: bool = True) -> None:
    """Send one period's messages: clock and odometry, then (``with_scan``) stick and scan.

    ``send`` maps ``clock``, ``odom``, ``joy``, ``scan`` to the transport's publish
    functions; ``stamp(t)`` makes its time message.
    """
    s = robot.sense() if with_scan else None
    ts = stamp(t)
    send["clock"](clock_msg(m, ts))
    send["odom"](odom_msg(m, ts, robot.state))
    if s is None:
        return
    send["joy"](joy_msg(m, stamp(s.joy.t), s.joy))
    send["scan"](scan_msg(m, ts, s.scan, scan_time=robot.T))


@dataclass(frozen=True)
class SimLink:
    """What a transport gives the lock-step run.

    ``publish(t, with_scan)`` sends a period (:func:`publish_period`); ``connected()``: a
    node reads the scan and writes cmd_vel; ``shutdown()``: the transport is going down.
    """

    publish: Callable[[float, bool], None]
    connected: Callable[[], bool]
    shutdown: Callable[[], bool] = lambda: False


def _connect(link: SimLink, timeout: float) -> bool:
    """Wait for the node (announcing time 0 meanwhile); False after ``timeout`` [s]."""
    t_end = time.monotonic() + timeout
    while not link.shutdown() and not link.connected():
        if time.monotonic() > t_end:
            return False
        link.publish(0.0, False)
        time.sleep(0.05)
    time.sleep(0.2)  # let the other connections (odom, joy, clock) settle too
    link.publish(0.0, False)
    time.sleep(0.05)
    return True


def _write(out: str, rows: list[tuple[float, ...]], summary: dict[str, Any]) -> None:
    d = Path(out)
    d.mkdir(parents=True, exist_ok=True)
    buf = io.StringIO(newline="")
    wr = csv.writer(buf)
    wr.writerow(TRAJECTORY_COLUMNS)
    wr.writerows(rows)
    atomic_write_text(d / "trajectory.csv", buf.getvalue())
    atomic_write_text(d / "summary.json", json.dumps(summary, indent=1) + "\n")


def run_sim(robot: SimulatedRobot, name: str, link: SimLink, inbox: CmdInbox,
            wait: float = 1.0, rate: float | None = None, out: str | None = None,
            connect_timeout: float = 60.0) -> int:
    """Run the robot until the run ends (see the module docstring); returns the exit code."""
    if not _connect(link, connect_timeout):
        print(json.dumps({"error": "no node on scan/cmd_vel"}), flush=True)
        return 1
    T = robot.T
    rows: list[tuple[float, ...]] = []
    missed = 0
    t_wall = time.monotonic()
    while not link.shutdown() and robot.outcome() is None:
        t = robot.t
        before = inbox.count
        st = robot.state
        link.publish(t, True)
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
    link.publish(robot.t, False)
    summary = {"scenario": name, "termination": end[0], "hit": end[1],
               "steps": len(rows), "t": robot.t, "missed": missed,
               "wall_s": round(time.monotonic() - t_wall, 3)}
    if out is not None:
        _write(out, rows, summary)
    print(json.dumps(summary), flush=True)
    return 0
