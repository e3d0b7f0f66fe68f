"""``mpcshare ros2 node``: the shared-control node on ROS 2, a DDS peer of ROS 2's nodes.

The topics and their meaning are ``mpcshare ros node``'s: it reads ``scan``
(``sensor_msgs/msg/LaserScan``), ``joy`` (``sensor_msgs/msg/Joy``; or ``cmd_vel_human``, a
``geometry_msgs/msg/Twist``, with ``human_input: twist``), ``odom`` (``nav_msgs/msg/Odometry``)
and ``goal`` (``geometry_msgs/msg/PoseStamped``), and writes ``cmd_vel``
(``geometry_msgs/msg/Twist``) and ``shared_control/state`` (``std_msgs/msg/String``, JSON) at
every tick; with ``use_sim_time`` its clock is ``/clock`` (``rosgraph_msgs/msg/Clock``).
Names, types, QoS and discovery are ROS 2's (:mod:`mpcshare.ros2.dds`).

This module is only the transport: DDS readers and writers, the clock and the watchdog's
thread. Everything else is the :class:`mpcshare.node.adapter.NodeAdapter` that ``mpcshare
ros node`` shares. On SIGINT or SIGTERM, and if a tick fails, a zero twist is written
(reliably, and waited for until acknowledged, at most 1 s) before the node exits.
"""

from __future__ import annotations

import json
import signal
import sys
import threading
import time
from typing import Any

from mpcshare.errors import InputError
from mpcshare.node.adapter import NodeAdapter
from mpcshare.node.config import NodeConfig, config_from_params
from mpcshare.node.messages import twist_msg
from mpcshare.ros2 import msgs as M
from mpcshare.ros2.args import RosArgs
from mpcshare.ros2.dds import QOS, Participant, resolve
from mpcshare.ros2.msgs import seconds

__all__ = ["Ros2SharedControl", "main_node"]


class SimClock:
    """``/clock``'s latest time [s] (0 before the first, as ROS 2's), and a wake-up on each."""

    def __init__(self) -> None:
        self.cond = threading.Condition()
        self.t = 0.0

    def put(self, msg: M.Clock) -> None:
        with self.cond:
            self.t = max(self.t, seconds(msg.clock))
            self.cond.notify_all()

    def now(self) -> float:
        with self.cond:
            return self.t


class Ros2SharedControl:
    """The DDS wiring of one :class:`NodeAdapter` (see the module docstring).

    Parameters
    ----------
    cfg : NodeConfig
        The node's configuration.
    ros : RosArgs
        Node name, namespace and remaps.
    use_sim_time : bool
        Follow ``/clock`` instead of the wall clock.
    participant : Participant, optional
        The DDS participant (default: one on ``ROS_DOMAIN_ID``).
    """

    def __init__(self, cfg: NodeConfig, ros: RosArgs, use_sim_time: bool = False,
                 participant: Participant | None = None) -> None:
        self.cfg, self.ros = cfg, ros
        self.sim_clock = SimClock() if use_sim_time else None
        clock = self.sim_clock.now if self.sim_clock is not None else time.time
        self.shutdown = threading.Event()
        self.error: BaseException | None = None
        self.adapter = a = NodeAdapter(cfg, clock, self.publish, self._send_state, self._fatal)
        self.dds = dds = participant if participant is not None else Participant()
        self.names = {k: resolve(v, ros.namespace, ros.node_name, ros.remaps)
                      for k, v in cfg.topics.items()}
        self.names["clock"] = resolve("/clock", ros.namespace, ros.node_name, ros.remaps)
        nm = self.names
        self.w_cmd = dds.writer(nm["cmd_vel"], M.Twist, QOS["cmd_vel"])
        self.w_state = dds.writer(nm["state"], M.String, QOS["state"])

        def bad(topic: str) -> Any:
            return lambda: a.reject(f"{topic}_cdr")

        def stamped(handler: Any) -> Any:
            return lambda msg: handler(msg, seconds(msg.header.stamp))

        if self.sim_clock is not None:
            dds.read(nm["clock"], M.Clock, QOS["clock"], self.sim_clock.put, bad("clock"))
        dds.read(nm["odom"], M.Odometry, QOS["odom"], stamped(a.odom), bad("odom"))
        dds.read(nm["goal"], M.PoseStamped, QOS["goal"], a.goal, bad("goal"))
        if cfg.human_input == "joy":
            dds.read(nm["joy"], M.Joy, QOS["joy"], stamped(a.joy), bad("joy"))
        else:
            dds.read(nm["cmd_vel_human"], M.Twist, QOS["cmd_vel_human"], a.cmd, bad("cmd"))
        dds.read(nm["scan"], M.LaserScan, QOS["scan"], stamped(a.scan), bad("scan"))
        self.watchdog = threading.Thread(target=self._watchdog, name="watchdog", daemon=True)
        self.watchdog.start()

    def _watchdog(self) -> None:
        """Call the adapter's watchdog every period of the node's clock."""
        a, sc = self.adapter, self.sim_clock
        period = a.watchdog_period
        due = a.clock() + period
        while not self.shutdown.is_set():
            if sc is None:
                self.shutdown.wait(max(0.0, due - time.time()))
            else:  # simulated time moves when /clock does
                with sc.cond:
                    sc.cond.wait_for(lambda d=due: sc.t >= d or self.shutdown.is_set(), 0.1)
            now = a.clock()
            if self.shutdown.is_set() or now < due:
                continue
            due = max(due + period, now)
            try:
                a.watchdog()
            except Exception:  # noqa: BLE001 (the adapter has stopped the platform)
                return

    def _fatal(self, e: BaseException) -> None:
        self.error = e
        print(f"shared_control: tick failed, stopping: {e!r}", file=sys.stderr, flush=True)
        self.shutdown.set()

    def publish(self, v: float, w: float) -> None:
        """Write (v, omega) [m/s, rad/s] on cmd_vel."""
        self.w_cmd.write(twist_msg(M.TYPES, v, w))

    def _send_state(self, text: str) -> None:
        self.w_state.write(M.String(data=text))

    def stop(self) -> None:
        """Shutdown: the readers stop, then a zero twist (twice) waited for, the trace."""
        self.shutdown.set()
        self.dds.stopping.set()
        self.adapter.stop()
        try:
            self.w_cmd.wait_for_acks(int(1e9))
        except Exception:  # noqa: BLE001 (no reader: nothing to wait for)
            pass
        self.dds.close()


def node_config(ros: RosArgs, scenario: str | None, mode: str | None,
                overrides: tuple[str, ...], scheme: str | None) -> tuple[NodeConfig, bool]:
    """The node's configuration and ``use_sim_time`` from ROS 2's parameters."""
    params = dict(ros.params)
    sim = params.pop("use_sim_time", False)
    if not isinstance(sim, bool):
        raise InputError("--ros-args", "use_sim_time", f"must be true or false, got {sim!r}")
    return config_from_params(params, scenario, mode, overrides, scheme,
                              source="--ros-args"), sim


def main_node(ros: RosArgs, scenario: str | None, mode: str | None,
              overrides: tuple[str, ...], scheme: str | None = None) -> int:
    """Run the node until SIGINT or SIGTERM; returns the exit code."""
    cfg, sim = node_config(ros, scenario, mode, overrides, scheme)
    # A reader thread woken by DDS waits for the GIL at most this long [s] (default 5 ms).
    sys.setswitchinterval(0.001)
    node = Ros2SharedControl(cfg, ros, use_sim_time=sim)
    print(node.adapter.describe() + f", domain {node.dds.domain_id}, "
          f"{'/clock' if sim else 'wall'} time", file=sys.stderr, flush=True)
    stop = node.shutdown

    def on_signal(_sig: int, _frame: Any) -> None:
        stop.set()

    old = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        while not stop.wait(0.5):
            pass
    finally:
        node.stop()
        for s, h in old.items():
            signal.signal(s, h)
    print(json.dumps(node.adapter.summary()), file=sys.stderr, flush=True)
    return 1 if node.error is not None else 0

