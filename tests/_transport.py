"""Helpers of the tests that run the node through a middleware (tests_ros, tests_ros2).

ROS 1 (rospy through a master) and ROS 2 (Cyclone DDS) deliver messages on their own
threads and name their stamps differently; what the tests wait for and what they check of
a run is the same on both. Import it as ``from _transport import wait_for`` (``tests/`` is
on pytest's path, see pyproject.toml).
"""

from __future__ import annotations

import csv
import json
import math
import subprocess
import threading
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import pytest

from mpcshare.scenario import Scenario

#: Generous bound for anything to happen [s] (a quiet machine needs well under a tenth).
PATIENCE = 60.0


def wait_for(cond: Callable[[], bool], what: str, timeout: float = PATIENCE,
             proc: Any = None) -> None:
    """Poll ``cond`` until it holds; fail after ``timeout`` or if ``proc`` has ended."""
    t_end = time.monotonic() + timeout
    while not cond():
        if proc is not None and proc.poll() is not None:
            pytest.fail(f"{what}: the process ended with code {proc.returncode}")
        if time.monotonic() > t_end:
            pytest.fail(f"{what}: not within {timeout} s")
        time.sleep(0.01)


class Inbox:
    """Every message received on a topic (a callback of the middleware's thread)."""

    def __init__(self) -> None:
        self.msgs: list[Any] = []
        self.lock = threading.Lock()

    def __call__(self, msg: Any) -> None:
        with self.lock:
            self.msgs.append(msg)

    def __len__(self) -> int:
        with self.lock:
            return len(self.msgs)

    def snapshot(self) -> list[Any]:
        with self.lock:
            return list(self.msgs)


def wait_for_the_run(procs: Any, sim: Any, node: Any) -> None:
    """Wait for the simulated run ``sim`` to end (fail after 5 ``PATIENCE``), then end the
    ``node`` by ``procs.stop`` (its id), pass or fail."""
    try:
        sim.wait(PATIENCE * 5)
    except subprocess.TimeoutExpired:
        pytest.fail("the simulated run did not end")
    finally:
        procs.stop(node)


def assert_a_silent_stick_stops_the_platform(probe: Any) -> None:
    """The stick's publisher goes silent while the platform drives: every tick later than
    the joystick timeout after the last sample the node got is joystick_stale with a zero
    twist, and so are the last three twists.

    ``probe`` plays the robot: ``period(joy=..., joy_on=...)``, ``cmd`` (an :class:`Inbox`
    of twists), ``states()`` (the node's decoded states) and ``sc`` (its scenario).
    """
    for _ in range(10):
        probe.period(joy=(0.0, 0.8))
    assert any(m.linear.x > 0.02 for m in probe.cmd.snapshot()[-5:])
    for _ in range(10):
        probe.period(joy_on=False)  # the stick's driver has died
    states = probe.states()
    last_joy = max(s["joy_stamp"] for s in states if s["joy_stamp"] is not None)
    timeout = probe.sc.safety.joystick_timeout
    later = [s for s in states if s["t"] > last_joy + timeout + 1e-6]
    assert later, "ticks after the timeout"
    assert all("joystick_stale" in s["fault"] and s["v"] == 0.0 and s["omega"] == 0.0
               for s in later), later
    tail = probe.cmd.snapshot()[-3:]
    assert all(m.linear.x == 0.0 and m.angular.z == 0.0 for m in tail)


def assert_on_the_path_of_the_loop(out: Path, ref: Any, periods: int = 0,
                                   within: float = 0.01) -> None:
    """The run written to ``out`` (summary.json, trajectory.csv) ended as the loop's result
    ``ref`` did, missed no period, took as many periods (+/- ``periods``) and kept within
    ``within`` [m] of the loop's path, period by period."""
    summary = json.loads((out / "summary.json").read_text())
    assert summary["termination"] == ref.termination
    assert summary["missed"] == 0
    with open(out / "trajectory.csv") as f:
        rows = list(csv.DictReader(f))
    assert abs(len(rows) - len(ref.records)) <= periods
    n = min(len(rows), len(ref.records))
    d = [math.hypot(float(a["x"]) - b.x, float(a["y"]) - b.y)
         for a, b in zip(rows[:n], ref.records[:n], strict=True)]
    assert max(d) < within


def cut_the_scans_while_driving(procs: Any, relay: Any, node: Any, sim: Any,
                                odom: Inbox) -> None:
    """Wait for the platform to drive (``odom``), end the ``relay`` that carries the scans
    to the node, and wait for the simulated run (``sim``) to end; whatever is left of the
    three is ended by ``procs.stop`` (its id) at the end, pass or fail."""
    try:
        wait_for(lambda: len(odom) and odom.snapshot()[-1].twist.twist.linear.x > 0.15,
                 "the platform moving", proc=sim)
        procs.stop(relay)
        sim.wait(PATIENCE * 5)
    finally:
        for p in (relay, node, sim):
            if p.poll() is None:
                procs.stop(p)


def assert_stopped_within_the_braking_bound(states: Sequence[dict[str, Any]],
                                            odom: Sequence[Any],
                                            seconds: Callable[[Any], float],
                                            sc: Scenario) -> None:
    """After its last scan the node went stale and the platform stopped within
    v (t_stale + a watchdog period + T) + v^2 / (2 a_max) (+ 1 cm) of where it was then.

    ``states`` are the node's state messages (decoded), ``odom`` the odometry messages,
    ``seconds`` a stamp's time in [s] (the middleware's own stamp type).
    """
    T = sc.sim.T
    last_scan = max(s["scan_stamp"] for s in states if s["scan_stamp"] is not None)
    assert "scan_stale" in states[-1]["fault"]
    at = min(odom, key=lambda m: abs(seconds(m.header.stamp) - last_scan))
    end = odom[-1]
    assert end.twist.twist.linear.x == 0.0 and end.twist.twist.angular.z == 0.0
    t_at = seconds(at.header.stamp)
    v0 = max(abs(m.twist.twist.linear.x) for m in odom if seconds(m.header.stamp) >= t_at)
    p0, p1 = at.pose.pose.position, end.pose.pose.position
    wait = sc.safety.scan_timeout_periods * T + 1.5 * T + T
    bound = v0 * wait + v0 * v0 / (2 * sc.platform.a_max) + 0.01
    assert math.hypot(p1.x - p0.x, p1.y - p0.y) <= bound
