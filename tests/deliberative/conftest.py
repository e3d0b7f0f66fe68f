"""Synthetic laser scans for the deliberative tests (no dependence on the world simulator)."""

from __future__ import annotations

import math

import pytest

from mpcshare.world.scan import segment_scan

HALF_DEG = math.radians(0.5)


#: Exact ranges from a scanner pose to line segments ((x0, y0), (x1, y1)); +inf: no return.
cast = segment_scan


def wall_with_gap(x_wall, gap_lo, gap_hi, half_length=3.0):
    """A wall x = x_wall from y = -half_length to half_length, open on [gap_lo, gap_hi]."""
    return [((x_wall, -half_length), (x_wall, gap_lo)), ((x_wall, gap_hi), (x_wall, half_length))]


def polygon(vertices):
    v = list(vertices)
    return [(v[i], v[(i + 1) % len(v)]) for i in range(len(v))]


@pytest.fixture(scope="session")
def scenes():
    class S:
        pass

    s = S()
    s.cast = cast
    s.wall_with_gap = wall_with_gap
    s.polygon = polygon
    return s
