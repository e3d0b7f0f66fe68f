"""``mpcshare ros2 latency``: from a ``/scan`` sample to the ``/cmd_vel`` it causes, over DDS.

Self-contained: ``mpcshare ros2 node`` (wall time, paper-doorway's parameters) in a process
of its own on a free domain, loopback only, and the probe of :mod:`mpcshare.node.probe` in
this process as a second DDS participant, playing the robot at the paper's 10 Hz. The
latency is the wall time from handing the scan to Cyclone DDS to receiving the twist: CDR
serialisation, two hops through the loopback, the node's reader thread and its whole tick.
The node process is ended by its id.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from mpcshare.node import probe
from mpcshare.node.lockstep import CmdInbox
from mpcshare.node.procs import spawn, stop_process
from mpcshare.ros2 import msgs as M
from mpcshare.ros2.dds import QOS, Participant, free_domain, loopback_env

__all__ = ["main_latency", "measure_latency"]


def measure_latency(count: int = 300, rate: float = 10.0, scenario: str = "paper-doorway",
                    extra: tuple[str, ...] = ()) -> dict[str, Any]:
    """Run the probe ``count`` periods; return the latencies' statistics in [ms]."""
    domain = free_domain()
    env = loopback_env(domain)
    with tempfile.TemporaryDirectory(prefix="mpcshare-ros2-") as home:
        node = spawn([sys.executable, "-m", "mpcshare", "ros2", "node", scenario, *extra],
                     Path(home) / "node.log", env)
        try:
            res = _probe(domain, env, node, count, rate, scenario)
        finally:
            stop_process(node)
    res["domain"] = domain
    return res


def _probe(domain: int, env: dict[str, str], node: Any, count: int, rate: float,
           scenario: str) -> dict[str, Any]:
    dds = Participant(domain, env=env)
    try:
        inbox = CmdInbox()
        rel = QOS["reliable"]
        writers = {"odom": dds.writer("/odom", M.Odometry, rel),
                   "joy": dds.writer("/joy", M.Joy, rel),
                   "scan": dds.writer("/scan", M.LaserScan, rel)}
        reader = dds.read("/cmd_vel", M.Twist, QOS["cmd_vel"], inbox.put)
        t_end = time.monotonic() + 60.0
        while not reader.get_matched_publications() or any(
                not w.get_matched_subscriptions() for w in writers.values()):
            if time.monotonic() > t_end or node.poll() is not None:
                raise RuntimeError("the node did not connect (see its log)")
            time.sleep(0.05)
        time.sleep(0.5)
        return probe.probe_latency(M.TYPES, {k: w.write for k, w in writers.items()},
                                   lambda: M.stamp(time.time()), inbox, count, rate, scenario)
    finally:
        dds.close()


def main_latency(count: int, json_path: str | None, scheme: str = "paper") -> int:
    """Print (and optionally write) the statistics: :func:`mpcshare.node.probe.main_latency`."""
    return probe.main_latency(measure_latency, count, json_path, scheme)
