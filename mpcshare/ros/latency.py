"""``mpcshare ros latency``: from a ``/scan`` message to the ``/cmd_vel`` it causes.

Self-contained: a private ``roscore`` on a free loopback port, ``mpcshare ros node`` on it
(wall time, paper-doorway's parameters), and a probe in this process that plays the robot
at the paper's 10 Hz: each period it publishes the odometry, the stick (neutral for the
first second, then half forward) and a scan of the simulator's laser at the start pose of
paper-doorway, stamped now, and waits for the next ``cmd_vel``. The latency is the wall
time from handing the scan to rospy to receiving the twist: serialisation, two TCPROS hops
through the loopback, the node's callback and its whole tick. Every process started here
is ended by its id.
"""

from __future__ import annotations

import json
import sys
import tempfile
import threading
import time
from typing import Any

import numpy as np

__all__ = ["main_latency", "measure_latency"]


def measure_latency(count: int = 300, rate: float = 10.0, scenario: str = "paper-doorway",
                    extra: tuple[str, ...] = ()) -> dict[str, Any]:
    """Run the probe ``count`` periods; return the latencies' statistics in [ms]."""
    from mpcshare.ros.master import RosMaster

    with tempfile.TemporaryDirectory(prefix="mpcshare-ros-") as home, RosMaster(home) as m:
        node = m.spawn([sys.executable, "-m", "mpcshare", "ros", "node", scenario, *extra],
                       "node")
        try:
            return _probe(m, node, count, rate, scenario)
        finally:
            m.stop(node)


def _probe(m: Any, node: Any, count: int, rate: float, scenario: str) -> dict[str, Any]:
    import os

    os.environ.update(m.env())
    from mpcshare.ros.node import import_rospy

    rospy = import_rospy()
    from geometry_msgs.msg import Twist
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import Joy
    from sensor_msgs.msg import LaserScan as LaserScanMsg

    from mpcshare.node import SimulatedRobot
    from mpcshare.scenario import load_scenario

    rospy.init_node("mpcshare_latency_probe", anonymous=True, disable_signals=True)
    sc = load_scenario(scenario)
    sensed = SimulatedRobot(sc).sense()
    cond = threading.Condition()
    got = {"n": 0, "t": 0.0}

    def on_cmd(_msg: Any) -> None:
        t = time.perf_counter()
        with cond:
            got["n"] += 1
            got["t"] = t
            cond.notify_all()

    pub_odom = rospy.Publisher("odom", Odometry, queue_size=1, tcp_nodelay=True)
    pub_joy = rospy.Publisher("joy", Joy, queue_size=1, tcp_nodelay=True)
    pub_scan = rospy.Publisher("scan", LaserScanMsg, queue_size=1, tcp_nodelay=True)
    sub = rospy.Subscriber("cmd_vel", Twist, on_cmd, queue_size=10, tcp_nodelay=True)
    t_end = time.monotonic() + 60.0
    while pub_scan.get_num_connections() < 1 or sub.get_num_connections() < 1 \
            or pub_odom.get_num_connections() < 1 or pub_joy.get_num_connections() < 1:
        if time.monotonic() > t_end or node.poll() is not None:
            raise RuntimeError("the node did not connect (see its log)")
        time.sleep(0.05)
    time.sleep(0.5)

    scan = LaserScanMsg()
    s = sensed.scan
    scan.angle_min, scan.angle_max, scan.angle_increment = (s.angle_min, s.angle_max,
                                                            s.angle_increment)
    scan.range_min, scan.range_max = s.range_min, s.range_max
    scan.ranges = s.ranges.tolist()
    od = Odometry()
    x, y, th = sensed.pose
    od.pose.pose.position.x, od.pose.pose.position.y = x, y
    od.pose.pose.orientation.z, od.pose.pose.orientation.w = np.sin(th / 2), np.cos(th / 2)
    lat: list[float] = []
    missed = 0
    period = 1.0 / rate
    warm = int(rate)  # the first second: stick neutral (switch-on), not measured
    t_next = time.perf_counter()
    for i in range(count + warm):
        now = rospy.Time.now()
        od.header.stamp = now
        pub_odom.publish(od)
        joy = Joy()
        joy.header.stamp = now
        joy.axes = [0.0, 0.0 if i < warm else 0.5]
        pub_joy.publish(joy)
        time.sleep(0.002)  # odometry and stick ahead of the scan, as a driver's rates give
        scan.header.stamp = rospy.Time.now()
        with cond:
            before = got["n"]
        t0 = time.perf_counter()
        pub_scan.publish(scan)
        with cond:
            ok = cond.wait_for(lambda b=before: got["n"] > b, 10.0 * period)
            t1 = got["t"]
        if i >= warm:
            if ok:
                lat.append(t1 - t0)
            else:
                missed += 1
        t_next += period
        time.sleep(max(0.0, t_next - time.perf_counter()))
    a = np.array(lat) * 1e3
    return {"count": int(a.size), "missed": missed, "rate_hz": rate,
            "median_ms": float(np.median(a)), "p99_ms": float(np.percentile(a, 99)),
            "max_ms": float(a.max())}


def main_latency(count: int, json_path: str | None, scheme: str = "paper") -> int:
    """Print (and optionally write) the latency statistics."""
    from mpcshare.errors import InputError
    from mpcshare.node import SCHEMES

    if count < 10:
        raise InputError("argument", "--count", "must be >= 10")
    if scheme not in SCHEMES:
        raise InputError("argument", "--scheme",
                         f"unknown scheme {scheme!r} (available: {', '.join(SCHEMES)})")
    res = measure_latency(count, extra=("--scheme", scheme))
    res["scheme"] = scheme
    text = json.dumps(res)
    print(text)
    if json_path:
        from mpcshare.atomic import atomic_write_text

        atomic_write_text(json_path, text + "\n")
    return 0
