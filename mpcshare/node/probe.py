"""The latency probe of ``mpcshare ros latency`` and ``mpcshare ros2 latency``.

The probe plays the robot at the paper's 10 Hz: each period it sends the odometry, the stick
(neutral for the first second, then half forward) and a scan of the simulator's laser at the
start pose of the scenario, stamped now, and waits for the next ``cmd_vel``. The latency is
the wall time from handing the scan to the middleware to receiving the twist: serialisation,
two hops through the loopback, the node's callback and its whole tick. The middleware is the
caller's: its send functions, its clock, and a :class:`~mpcshare.node.lockstep.CmdInbox`
fed by its cmd_vel subscription.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from mpcshare.node.lockstep import CmdInbox
from mpcshare.node.messages import MessageTypes, joy_msg, odom_msg, scan_msg
from mpcshare.node.robot import SimulatedRobot
from mpcshare.scenario import load_scenario

__all__ = ["main_latency", "probe_latency"]


def probe_latency(m: MessageTypes, send: Mapping[str, Callable[[Any], None]],
                  stamp_now: Callable[[], Any], inbox: CmdInbox, count: int,
                  rate: float = 10.0, scenario: str = "paper-doorway") -> dict[str, Any]:
    """Run the probe ``count`` periods after a second's warm-up; statistics in [ms].

    ``send`` maps ``odom``, ``joy``, ``scan`` to the middleware's publish functions;
    ``stamp_now()`` is its time message for now.
    """
    sensed = SimulatedRobot(load_scenario(scenario)).sense()
    x, y, th = sensed.pose
    lat: list[float] = []
    missed = 0
    period = 1.0 / rate
    warm = int(rate)  # the first second: stick neutral (switch-on), not measured
    t_next = time.perf_counter()
    for i in range(count + warm):
        now = stamp_now()
        send["odom"](odom_msg(m, now, (x, y, th, 0.0, 0.0)))
        send["joy"](joy_msg(m, now, (0.0, 0.0 if i < warm else 0.5)))
        time.sleep(0.002)  # odometry and stick ahead of the scan, as a driver's rates give
        scan = scan_msg(m, stamp_now(), sensed.scan)
        with inbox.cond:
            before = inbox.count
        t0 = time.perf_counter()
        send["scan"](scan)
        ok = inbox.wait_after(before, 10.0 * period)
        with inbox.cond:
            t1 = inbox.t
        if i >= warm:
            if ok:
                lat.append(t1 - t0)
            else:
                missed += 1
        t_next += period
        time.sleep(max(0.0, t_next - time.perf_counter()))
    a = np.array(lat) * 1e3
    if a.size == 0:
        raise RuntimeError(f"no cmd_vel came back for any of {count} scans")
    return {"count": int(a.size), "missed": missed, "rate_hz": rate,
            "median_ms": float(np.median(a)), "p99_ms": float(np.percentile(a, 99)),
            "max_ms": float(a.max())}


def main_latency(measure: Callable[..., dict[str, Any]], count: int, json_path: str | None,
                 scheme: str = "paper", ready: Callable[[], None] | None = None) -> int:
    """``mpcshare ros latency`` and ``mpcshare ros2 latency``: one JSON line of statistics.

    Checks the arguments, then ``ready()`` (the middleware's own checks, which raise an
    :class:`~mpcshare.errors.InputError`), runs ``measure(count, extra=...)`` (its
    ``measure_latency``) with the node on ``scheme``, prints the statistics and writes them
    to ``json_path`` (atomically) if given.
    """
    from mpcshare.atomic import atomic_write_text
    from mpcshare.errors import InputError
    from mpcshare.node import SCHEMES

    if count < 10:
        raise InputError("argument", "--count", "must be >= 10")
    if scheme not in SCHEMES:
        raise InputError("argument", "--scheme",
                         f"unknown scheme {scheme!r} (available: {', '.join(SCHEMES)})")
    if ready is not None:
        ready()
    res = measure(count, extra=("--scheme", scheme))
    res["scheme"] = scheme
    text = json.dumps(res)
    print(text)
    if json_path:
        atomic_write_text(json_path, text + "\n")
    return 0
