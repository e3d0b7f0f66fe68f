"""Benchmark through a real ROS master: from a ``/scan`` to the ``/cmd_vel`` it causes.

Needs ROS 1 (rospy, roscore); without it the section is reported unavailable. A private
roscore on a free loopback port, ``mpcshare ros node`` in its own process, and a probe at
the paper's 10 Hz (:mod:`mpcshare.ros.latency`).
"""

from __future__ import annotations

from typing import Any

import rospy  # noqa: F401 (the section is unavailable without ROS 1)

from mpcshare.bench import row


def run(quick: bool) -> list[dict[str, Any]]:
    """Median and p99 of the scan-to-cmd_vel latency, in [us] like every row."""
    from mpcshare.ros.latency import measure_latency

    rows = []
    for scheme in ("paper", "predictive"):
        r = measure_latency(100 if quick else 600, extra=("--scheme", scheme))
        rows.append(row(f"ros: /scan -> /cmd_vel through roscore at 10 Hz, paper-doorway, "
                        f"{scheme} scheme ({r['count']} scans, {r['missed']} unanswered, "
                        f"max {r['max_ms']:.1f} ms)", r["median_ms"] * 1e3, r["p99_ms"] * 1e3,
                        backend="predictive" if scheme == "predictive" else "riccati"))
    return rows
