"""The rectangular footprint's exact distance to points: geometry below the layers.

The predictive mediator (:mod:`mpcshare.deliberative.predictive`) sweeps the footprint
along a signal's predicted path with it, and the predictive sequencer
(:mod:`mpcshare.sequencer.predictive`) checks its plans with it: it lives below both, so
that neither layer imports the other. :func:`body_frame` (the points in each pose's frame)
is where the clearance, the protective stop's and the sequencer's face rows start.
"""

from __future__ import annotations

import numpy as np


def body_frame(poses: np.ndarray, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(P, n) coordinates (forward, left) in [m] of every point in every pose's frame.

    ``poses`` (P, 3) as (x, y, theta) [m, m, rad], ``points`` (n, 2) [m]: the point's offset
    from the pose, rotated by -theta.
    """
    c = np.cos(poses[:, 2])[:, None]
    s = np.sin(poses[:, 2])[:, None]
    dx = points[None, :, 0] - poses[:, 0:1]
    dy = points[None, :, 1] - poses[:, 1:2]
    return c * dx + s * dy, c * dy - s * dx


def box_clearances(poses: np.ndarray, points: np.ndarray, half_length: float,
                   half_width: float) -> np.ndarray:
    """(P, n) exact signed distance of every point to every pose's footprint in [m].

    Positive outside (the Euclidean distance to the rectangle), negative inside (minus the
    distance to the nearest side). The protective stop's
    :func:`mpcshare.safety.protective.point_clearances` is this distance.
    """
    bx, by = body_frame(poses, points)
    ex = np.abs(bx) - half_length
    ey = np.abs(by) - half_width
    m = np.maximum(ex, ey)
    ox = np.maximum(ex, 0.0)
    oy = np.maximum(ey, 0.0)
    return np.where(m > 0.0, np.sqrt(ox * ox + oy * oy), m)
