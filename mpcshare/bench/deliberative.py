"""Benchmark of the deliberative layer's hot path (VFH / VFH+, free distances, the mediator).

The scene is the paper's scenario 1 seen from x = 2.4 m: box C 0.9 m ahead, the doorway's
walls at x = 6.2 m, plus a side wall, through a 361-beam, 180 deg scan (the LMS200). The
grid is warmed up first, so each timed call is a steady-state step.
"""

from __future__ import annotations

import math

import numpy as np

from mpcshare.bench import measure, row
from mpcshare.deliberative import (
    VFH,
    ANMParams,
    DeliberativeLayer,
    Mediator,
    MediatorParams,
    VFHParams,
    arbitration_weight,
    free_distance,
    non_collision_index,
)
from mpcshare.execution.params import PlatformParams
from mpcshare.world.scan import LaserScan, segment_scan

POSE = (2.4, 0.05, 0.0)
SEGMENTS = [
    # Box C at (3.5, 0), 0.4 m.
    ((3.3, -0.2), (3.7, -0.2)), ((3.7, -0.2), (3.7, 0.2)),
    ((3.7, 0.2), (3.3, 0.2)), ((3.3, 0.2), (3.3, -0.2)),
    # Doorway D at x = 6.2, 0.65 m wide.
    ((6.2, -1.8), (6.2, -0.325)), ((6.2, 0.325), (6.2, 1.8)),
    # A side wall 1.2 m to the left.
    ((0.0, 1.25), (6.0, 1.25)),
]


def _scan(pose=POSE, mount=0.2) -> LaserScan:
    """A noiseless 361-beam scan of SEGMENTS from a scanner ``mount`` ahead of ``pose``."""
    sx = pose[0] + mount * math.cos(pose[2])
    sy = pose[1] + mount * math.sin(pose[2])
    return segment_scan((sx, sy, pose[2]), SEGMENTS)


def run(quick: bool) -> list[dict]:
    """Median and p99 in [us] of each stage; ``quick`` takes fewer repetitions."""
    rep = 300 if quick else 3000
    platform = PlatformParams()
    scan = _scan()
    pose = np.array(POSE)
    u_h = np.array([0.03, 0.0, 0.0])
    goal = np.array([7.0, 0.0, 0.0])
    rows = []

    for method in ("vfh+", "vfh"):
        v = VFH(VFHParams(method=method))
        for _ in range(5):
            v.step(scan, pose, 0.0, None, 0.25)
        med, p99 = measure(lambda v=v: v.update(scan, pose), rep)
        rows.append(row(f"deliberative: {method} HIMM grid update (361 beams)", med, p99))
        med, p99 = measure(lambda v=v: v.direction(pose, 0.0, None, 0.25), rep)
        rows.append(row(f"deliberative: {method} direction from the grid", med, p99))
        med, p99 = measure(lambda v=v: v.step(scan, pose, 0.0, None, 0.25), rep)
        rows.append(row(f"deliberative: {method} direction from one scan (update + choose)",
                        med, p99))

    pts = scan.hit_points()
    mp = MediatorParams()
    med, p99 = measure(
        lambda: free_distance(pts, pose, 0.0, platform.width, platform.length, mp.margin,
                              mp.lookahead),
        rep,
    )
    rows.append(row(f"deliberative: free_distance ({len(pts)} points)", med, p99))
    med, p99 = measure(lambda: arbitration_weight(non_collision_index(0.8, mp.C),
                                                  non_collision_index(3.0, mp.C), mp.P0), rep)
    rows.append(row("deliberative: non_collision_index x2 + arbitration_weight", med, p99))
    mediator = Mediator(mp, platform)
    u_c = np.array([0.02, 0.02, 0.8])
    med, p99 = measure(lambda: mediator.step(pose, u_h, u_c, pts), rep)
    rows.append(row("deliberative: mediator step (both free distances, alpha, U_m)", med, p99))

    for method in ("vfh+", "vfh"):
        layer = DeliberativeLayer(ANMParams(vfh=VFHParams(method=method)), mp, platform, 0.1)
        for _ in range(5):
            layer.step(scan, pose, u_h, goal)
        med, p99 = measure(lambda layer=layer: layer.step(scan, pose, u_h, goal), rep)
        rows.append(row(f"deliberative: layer step, {method} (grid, U_c, both d, alpha, U_m)",
                        med, p99))
    return rows
