"""Benchmark of the recordings' paths: reading a bag, building a map, assessing, per scan.

On a synthetic recording (a 6 m x 4 m room with a pillar, the LMS200 driven round it), so
that no real recording is needed. The issue's targets, per scan: the Intel log's 910 scans
mapped in 10 s (about 11 ms a scan at its 180 beams), and assess at least 50x faster than
a recording's own pace (4 ms a scan at 5 Hz, 2 ms at 10 Hz).
"""

from __future__ import annotations

import math
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from mpcshare.bench import measure, row


def synthetic_recording(n: int = 60):
    """(scans, base poses) of the LMS200 (5 mm noise) driven round a pillar in a room."""
    from mpcshare.world import Laser, World, lms200
    from mpcshare.world.obstacles import Polygon, Wall

    o, x1, y1 = 0.125, 6.125, 4.125
    world = World([
        Wall(id="s", start=(o, o), end=(x1, o)), Wall(id="e", start=(x1, o), end=(x1, y1)),
        Wall(id="n", start=(x1, y1), end=(o, y1)), Wall(id="w", start=(o, y1), end=(o, o)),
        Polygon(id="pillar", vertices=[(2.0, 1.5), (2.5, 1.5), (2.5, 2.0), (2.0, 2.0)]),
    ])
    laser = Laser(lms200(mount_x=0.2), world)
    rng = np.random.default_rng(0)
    s = np.linspace(0.0, 2 * math.pi, n, endpoint=False)
    poses = np.column_stack([3.0 + 1.9 * np.cos(s), 2.0 + 1.3 * np.sin(s), s + math.pi / 2])
    return [laser.scan(p, rng, t=0.2 * i) for i, p in enumerate(poses)], poses


def run(quick: bool) -> list[dict[str, Any]]:
    """Per-scan medians of read_recording (ROS 1 bag), build_map and assess."""
    from mpcshare.assess import assess
    from mpcshare.runspec import RunSpec
    from mpcshare.world.mapping import MapParams, build_map
    from mpcshare.world.recordings import Recording, read_recording, write_bag

    n = 60
    repeat = 3 if quick else 15
    scans, poses = synthetic_recording(n)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        bag = write_bag(Path(tmp) / "room.bag", scans, poses)
        med, p99 = measure(lambda: read_recording(bag), repeat, warmup=1)
        rows.append(row(f"recordings: read a ROS 1 bag, per scan ({n} scans, 361 beams)",
                        med / n, p99 / n))
    med, p99 = measure(lambda: build_map(scans, MapParams(resolution=0.05)), repeat, warmup=1)
    rows.append(row(f"recordings: build_map, per scan ({n} scans, 361 beams, 5 cm cells)",
                    med / n, p99 / n))
    rec = Recording(source="bench", format="memory", scans=scans, poses=poses,
                    pose_source="simulation")
    loop = RunSpec("paper-doorway").make_loop()
    med, p99 = measure(lambda: assess(rec, loop), repeat, warmup=1)
    rows.append(row(f"recordings: assess, paper scheme, per scan ({n} scans)", med / n,
                    p99 / n))
    return rows
