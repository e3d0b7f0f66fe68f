"""``mpcshare ros sim``: the simulator as a robot on ROS 1, in simulated time.

Publishes what a chair would: ``/clock`` (``rosgraph_msgs/Clock``: set ``use_sim_time`` for
the node), ``odom`` (``nav_msgs/Odometry``, frame ``odom``, child ``base_link``), ``scan``
(``sensor_msgs/LaserScan``, frame ``laser``) and the human model's stick on ``joy``
(``sensor_msgs/Joy``: axes[0] turn, axes[1] forward, the gamepad convention); and drives
the plant from ``cmd_vel`` (``geometry_msgs/Twist``), each twist held for one period within
the plant's limits (:meth:`mpcshare.node.SimulatedRobot.drive`).

This module is rospy's side only; the lock-step run (the clock moves on when a cmd_vel has
come back, or after ``--wait`` seconds), ``--rate``, the summary and ``--out`` are
:mod:`mpcshare.node.lockstep`'s, which ``mpcshare ros2 sim`` shares.
"""

from __future__ import annotations

from typing import Any

from mpcshare.node import SimulatedRobot
from mpcshare.node.lockstep import CmdInbox, SimLink, publish_period, run_sim
from mpcshare.ros.msgs import ros1_types
from mpcshare.ros.node import import_rospy
from mpcshare.runspec import RunSpec

__all__ = ["main_sim"]


def main_sim(scenario: str, overrides: tuple[str, ...], seed: int = 0, wait: float = 1.0,
             rate: float | None = None, out: str | None = None,
             connect_timeout: float = 60.0, scan_topic: str = "scan",
             master_wait: float | None = None) -> int:
    """Run one scenario's robot on ROS until the run ends; returns the exit code.

    The arguments are checked first, then the master asked for ``master_wait`` seconds
    (:func:`~mpcshare.ros.master.require_master`).
    """
    from mpcshare.ros.master import MASTER_WAIT, require_master

    sc = RunSpec(scenario, seed=seed, overrides=overrides).load()
    rospy = import_rospy()
    require_master(MASTER_WAIT if master_wait is None else master_wait)
    m = ros1_types()
    rospy.init_node("mpcshare_sim", anonymous=False, disable_rostime=True)
    robot = SimulatedRobot(sc, seed=seed)
    inbox = CmdInbox()
    pubs = {"clock": rospy.Publisher("/clock", m.Clock, queue_size=10, tcp_nodelay=True),
            "odom": rospy.Publisher("odom", m.Odometry, queue_size=10, tcp_nodelay=True),
            "joy": rospy.Publisher("joy", m.Joy, queue_size=10, tcp_nodelay=True),
            "scan": rospy.Publisher(scan_topic, m.LaserScan, queue_size=10,
                                    tcp_nodelay=True)}
    sub = rospy.Subscriber("cmd_vel", m.Twist, inbox.put, queue_size=10, tcp_nodelay=True)
    send = {k: p.publish for k, p in pubs.items()}

    def stamp(t: float) -> Any:
        # A zero stamp reads as "unstamped" (stamped on receipt): start 1 ns after zero.
        return rospy.Time.from_sec(t if t > 0.0 else 1e-9)

    link = SimLink(
        publish=lambda t, with_scan: publish_period(m, send, stamp, robot, t, with_scan),
        connected=lambda: (pubs["scan"].get_num_connections() >= 1
                           and sub.get_num_connections() >= 1),
        shutdown=rospy.is_shutdown)
    return run_sim(robot, sc.name, link, inbox, wait=wait, rate=rate, out=out,
                   connect_timeout=connect_timeout)
