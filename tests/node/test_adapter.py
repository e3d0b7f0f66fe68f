"""The adapter both ROS transports share: ticks on scans and the watchdog, on a fake clock.

Messages are plain namespaces with ROS's field names (what the adapter reads by name), so
no middleware is needed.
"""

from __future__ import annotations

import json
from types import SimpleNamespace as NS

from mpcshare.node import SimulatedRobot
from mpcshare.node.adapter import NodeAdapter
from mpcshare.node.config import config_from_params
from mpcshare.node.messages import joy_msg, odom_msg, scan_msg
from mpcshare.scenario import load_scenario

TYPES = NS(**{k: NS for k in ("Header", "Odometry", "PoseWithCovariance",
                              "TwistWithCovariance", "Pose", "Point", "Quaternion", "Twist",
                              "Vector3", "Joy", "LaserScan", "Clock")})


def make(params=None):
    clock = [1.0]
    cmds, states = [], []
    a = NodeAdapter(config_from_params(params or {}), lambda: clock[0],
                    lambda v, w: cmds.append((v, w)), lambda s: states.append(json.loads(s)))
    sensed = SimulatedRobot(load_scenario("paper-doorway")).sense()
    return a, clock, cmds, states, sensed


def feed(a, clock, sensed, t):
    clock[0] = t
    a.odom(odom_msg(TYPES, None, (0.0, 0.0, 0.0, 0.0, 0.0)), t)
    a.joy(joy_msg(TYPES, None, (0.0, 0.0)), t)
    a.scan(scan_msg(TYPES, None, sensed.scan), t)


def test_a_scan_right_after_a_watchdog_tick_still_ticks():
    """A late scan that comes 10 ms after the watchdog's tick gets its own tick at once.
    (Break: guard scan ticks by the last tick of any kind, as before: it is skipped, and a
    robot that answers each twist with its next scan locks onto the watchdog's 1.5 T.)"""
    a, clock, cmds, states, sensed = make()
    feed(a, clock, sensed, 1.0)
    assert a.ticks == 1
    clock[0] = 1.0 + 1.5 * a.T
    a.watchdog()
    assert a.ticks == 2
    feed(a, clock, sensed, clock[0] + 0.01)
    assert a.ticks == 3 and states[-1]["scan_stamp"] == clock[0]


def test_scans_faster_than_half_a_period_tick_once_and_the_watchdog_waits_1_5_periods():
    a, clock, cmds, states, sensed = make()
    feed(a, clock, sensed, 1.0)
    feed(a, clock, sensed, 1.0 + 0.4 * a.T)  # a second laser, or a burst: no second tick
    assert a.ticks == 1
    clock[0] = 1.0 + 1.4 * a.T
    a.watchdog()
    assert a.ticks == 1
    clock[0] = 1.0 + 1.5 * a.T
    a.watchdog()
    assert a.ticks == 2 and len(cmds) == 2


def test_stop_sends_the_zero_twist_twice():
    a, clock, cmds, states, sensed = make()
    a.stop()
    assert cmds == [(0.0, 0.0), (0.0, 0.0)]
