"""Benchmark through DDS: from a ``/scan`` sample to the ``/cmd_vel`` it causes, on loopback.

Needs the ``cyclonedds`` extra; without it the section is reported unavailable.
``mpcshare ros2 node`` in its own process on a free domain (loopback only), a probe at the
paper's 10 Hz (:mod:`mpcshare.ros2.latency`), for the paper's and the predictive scheme;
then the node core's tick beside the loop's step for the same two schemes (the tick must be
no slower than the step: the ratio is in the row's name). Targets: p99 < 10 ms (paper),
< 20 ms (predictive). The row names carry the 1-minute load average at the end of each
latency run: on a shared machine it says more than the numbers alone.
"""

from __future__ import annotations

import os
from typing import Any

import cyclonedds  # noqa: F401 (the section is unavailable without the ros2 extra)

from mpcshare.bench import row


def run(quick: bool) -> list[dict[str, Any]]:
    """Median and p99 of the scan-to-cmd_vel latency in [us], and tick against step."""
    from mpcshare.bench import node
    from mpcshare.ros2.latency import measure_latency

    rows = []
    for scheme in ("paper", "predictive"):
        r = measure_latency(100 if quick else 600, extra=("--scheme", scheme))
        load = os.getloadavg()[0]
        rows.append(row(f"ros2: /scan -> /cmd_vel through DDS on loopback at 10 Hz, "
                        f"paper-doorway, {scheme} scheme ({r['count']} scans, {r['missed']} "
                        f"unanswered, max {r['max_ms']:.1f} ms, load {load:.1f})",
                        r["median_ms"] * 1e3, r["p99_ms"] * 1e3,
                        backend="predictive" if scheme == "predictive" else "riccati"))
    cases = tuple(c for c in node.CASES if c[0] in ("paper scheme, riccati M=1",
                                                     "predictive scheme"))
    rows.extend(node.run(quick, cases))
    return rows
