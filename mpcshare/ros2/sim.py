"""``mpcshare ros2 sim``: the simulator as a robot on ROS 2 (DDS), in simulated time.

Writes what a chair's drivers would: ``/clock`` (``rosgraph_msgs/msg/Clock``: run the node
with ``use_sim_time:=true``), ``odom`` (``nav_msgs/msg/Odometry``, frame ``odom``, child
``base_link``), ``scan`` (``sensor_msgs/msg/LaserScan``, frame ``laser``) and the human
model's stick on ``joy`` (``sensor_msgs/msg/Joy``: axes[0] turn, axes[1] forward); and
drives the plant from ``cmd_vel`` (``geometry_msgs/msg/Twist``), each twist held for one
period within the plant's limits. Every writer is reliable, keep-last 10 (the node's
best-effort readers match it).

This module is DDS's side only; the lock-step run, ``--rate``, the summary and ``--out``
are :mod:`mpcshare.node.lockstep`'s, shared with ``mpcshare ros sim``.
"""

from __future__ import annotations

from typing import Any

from mpcshare.node import SimulatedRobot
from mpcshare.node.lockstep import CmdInbox, SimLink, publish_period, run_sim
from mpcshare.ros2 import msgs as M
from mpcshare.ros2.args import RosArgs
from mpcshare.ros2.dds import QOS, Participant, resolve
from mpcshare.runspec import RunSpec

__all__ = ["main_sim"]


def main_sim(ros: RosArgs, scenario: str, overrides: tuple[str, ...], seed: int = 0,
             wait: float = 1.0, rate: float | None = None, out: str | None = None,
             connect_timeout: float = 60.0, scan_topic: str = "scan") -> int:
    """Run one scenario's robot on DDS until the run ends; returns the exit code."""
    sc = RunSpec(scenario, seed=seed, overrides=overrides).load()
    robot = SimulatedRobot(sc, seed=seed)
    inbox = CmdInbox()
    dds = Participant()

    def name(topic: str) -> str:
        return resolve(topic, ros.namespace, ros.node_name, ros.remaps)

    rel = QOS["reliable"]
    writers = {"clock": dds.writer(name("/clock"), M.Clock, rel),
               "odom": dds.writer(name("odom"), M.Odometry, rel),
               "joy": dds.writer(name("joy"), M.Joy, rel),
               "scan": dds.writer(name(scan_topic), M.LaserScan, rel)}
    reader = dds.read(name("cmd_vel"), M.Twist, QOS["cmd_vel"], inbox.put)
    send = {k: w.write for k, w in writers.items()}

    def stamp(t: float) -> Any:
        # A zero stamp reads as "unstamped" (stamped on receipt): start 1 ns after zero.
        return M.stamp(t if t > 0.0 else 1e-9)

    def connected() -> bool:
        return (all(len(w.get_matched_subscriptions()) > 0 for k, w in writers.items()
                    if k != "clock")
                and len(reader.get_matched_publications()) > 0)

    link = SimLink(
        publish=lambda t, with_scan: publish_period(M.TYPES, send, stamp, robot, t, with_scan),
        connected=connected)
    try:
        return run_sim(robot, sc.name, link, inbox, wait=wait, rate=rate, out=out,
                       connect_timeout=connect_timeout)
    finally:
        for w in writers.values():
            try:
                w.wait_for_acks(int(1e9))
            except Exception:  # noqa: BLE001 (no reader left)
                pass
        dds.close()
