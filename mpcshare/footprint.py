"""The rectangular footprint's exact distance to points: geometry below the layers.

The predictive mediator (:mod:`mpcshare.deliberative.predictive`) sweeps the footprint
along a signal's predicted path with it, and the predictive sequencer
(:mod:`mpcshare.sequencer.predictive`) checks its plans with it: it lives below both, so
that neither layer imports the other.
"""

from __future__ import annotations

import numpy as np


def box_clearances(poses: np.ndarray, points: np.ndarray, half_length: float,
                   half_width: float) -> np.ndarray:
    """(P, n) exact signed distance of every point to every pose's footprint in [m].

    Positive outside (the Euclidean distance to the rectangle), negative inside; the same
    as :func:`mpcshare.safety.protective.point_clearances`, with fewer temporaries.
    """
    c = np.cos(poses[:, 2])[:, None]
    s = np.sin(poses[:, 2])[:, None]
    dx = points[None, :, 0] - poses[:, 0:1]
    dy = points[None, :, 1] - poses[:, 1:2]
    ex = np.abs(c * dx + s * dy) - half_length
    ey = np.abs(c * dy - s * dx) - half_width
    m = np.maximum(ex, ey)
    ox = np.maximum(ex, 0.0)
    oy = np.maximum(ey, 0.0)
    return np.where(m > 0.0, np.sqrt(ox * ox + oy * oy), m)
