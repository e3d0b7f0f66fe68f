"""``mpcshare ros latency``: from a ``/scan`` message to the ``/cmd_vel`` it causes.

Self-contained: a private ``roscore`` on a free loopback port, ``mpcshare ros node`` on it
(wall time, paper-doorway's parameters), and the probe of :mod:`mpcshare.node.probe` in this
process on rospy, playing the robot at the paper's 10 Hz. The latency is the wall time from
handing the scan to rospy to receiving the twist: serialisation, two TCPROS hops through the
loopback, the node's callback and its whole tick. Every process started here is ended by its
id.
"""

from __future__ import annotations

import sys
import tempfile
import time
from typing import Any

from mpcshare.node import probe
from mpcshare.node.lockstep import CmdInbox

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
    from mpcshare.ros.msgs import ros1_types
    from mpcshare.ros.node import import_rospy

    rospy = import_rospy()
    rospy.init_node("mpcshare_latency_probe", anonymous=True, disable_signals=True)
    t = ros1_types()
    inbox = CmdInbox()
    opts = {"queue_size": 1, "tcp_nodelay": True}
    pubs = {"odom": rospy.Publisher("odom", t.Odometry, **opts),
            "joy": rospy.Publisher("joy", t.Joy, **opts),
            "scan": rospy.Publisher("scan", t.LaserScan, **opts)}
    sub = rospy.Subscriber("cmd_vel", t.Twist, inbox.put, queue_size=10, tcp_nodelay=True)
    t_end = time.monotonic() + 60.0
    while sub.get_num_connections() < 1 or any(p.get_num_connections() < 1
                                                for p in pubs.values()):
        if time.monotonic() > t_end or node.poll() is not None:
            raise RuntimeError("the node did not connect (see its log)")
        time.sleep(0.05)
    time.sleep(0.5)
    return probe.probe_latency(t, {k: p.publish for k, p in pubs.items()}, rospy.Time.now,
                               inbox, count, rate, scenario)


def _can_start() -> None:
    """Check for rospy and roscore before roscore is started.

    Without them: one error line at once, rather than a master started for nothing (or a
    traceback from spawning it).
    """
    import shutil

    from mpcshare.errors import InputError
    from mpcshare.ros.node import import_rospy

    import_rospy()
    if shutil.which("roscore") is None:
        raise InputError("roscore", "(PATH)", "ROS 1's roscore is not on PATH: apt-get "
                         "install ros-core")


def main_latency(count: int, json_path: str | None, scheme: str = "paper") -> int:
    """Print (and optionally write) the statistics: :func:`mpcshare.node.probe.main_latency`."""
    return probe.main_latency(measure_latency, count, json_path, scheme, ready=_can_start)
