"""Benchmark of the world layer's per-step calls: one LMS200 scan, collision, holes, clearance.

The issue's target: one LMS200 scan of paper-obstacles, median <= 200 us (aim: 100 us).
"""

from __future__ import annotations

from functools import partial
from typing import Any

import numpy as np

from mpcshare.bench import measure, row
from mpcshare.execution.plant import footprint_corners

POSE = (2.5, 0.1, 0.05)  # [m, m, rad]: facing C, the doorway D behind it


def run(quick: bool) -> list[dict[str, Any]]:
    """Medians and p99 of the world's hot paths on paper-obstacles (and a grid map scan)."""
    from mpcshare.scenario import load_scenario
    from mpcshare.world import GridMap, Laser, World

    n = 500 if quick else 5000
    sc = load_scenario("paper-obstacles")
    world = sc.build_world()
    laser = Laser(sc.laser, world)
    rng = np.random.default_rng(0)
    fp = footprint_corners(POSE, sc.platform.length, sc.platform.width)
    near_d = footprint_corners((5.9, 0.1, 0.05), sc.platform.length, sc.platform.width)
    wheels = fp * 0.9 + fp.mean(axis=0) * 0.1
    rows = []
    med, p99 = measure(lambda: laser.scan(POSE, rng, 0.0), n)
    rows.append(row(f"world: LMS200 scan, paper-obstacles ({laser.n_beams} beams, noise, "
                    f"{laser.method})", med, p99))
    med, p99 = measure(lambda: world.collides(fp), n)
    rows.append(row("world: collides(footprint), obstacles far", med, p99))
    med, p99 = measure(lambda: world.collides(near_d), n)
    rows.append(row("world: collides(footprint), doorway within the box", med, p99))
    med, p99 = measure(lambda: world.hole_at(wheels), n)
    rows.append(row("world: hole_at(4 wheel points)", med, p99))
    med, p99 = measure(lambda: world.clearance(fp), n)
    rows.append(row("world: clearance(footprint)", med, p99))

    corridor = World([GridMap(id="corridor", yaml="corridor")])
    for method in ("dense", "span"):
        lz = Laser(sc.laser, corridor, method=method)  # type: ignore[arg-type]
        m, p = measure(partial(lz.scan, (1.0, 0.2, 0.1), rng, 0.0), max(n // 5, 100))
        rows.append(row(f"world: LMS200 scan, corridor map "
                        f"({len(corridor.segments)} cell-edge segments, {method})", m, p))
    return rows
