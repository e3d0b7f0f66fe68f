"""Vectorised planar geometry shared by the world and the laser (all lengths in [m]).

Segments are rows ``(x0, y0, x1, y1)``; polygons are ``(k, 2)`` vertex arrays (closed
implicitly, either orientation). Functions broadcast over many segments or points at once.
"""

from __future__ import annotations

import numpy as np

CONTACT_TOL = 1e-9
"""Distance in [m] at or below which two shapes touch (a contact counts as a collision)."""


def polygon_edges(vertices: np.ndarray) -> np.ndarray:
    """(k, 4) edges ``(x0, y0, x1, y1)`` of a closed polygon with (k, 2) vertices."""
    v = np.asarray(vertices, dtype=float)
    return np.column_stack((v, np.concatenate((v[1:], v[:1]))))


def inv_sq_length(ex: np.ndarray, ey: np.ndarray) -> np.ndarray:
    """1 / |e|^2 in [1/m^2] of segment vectors (ex, ey); 0 for a degenerate segment."""
    ee = ex * ex + ey * ey
    return np.divide(1.0, ee, out=np.zeros_like(ee), where=ee > 0.0)


def point_segment_dist2(
    px: np.ndarray,
    py: np.ndarray,
    x0: np.ndarray,
    y0: np.ndarray,
    ex: np.ndarray,
    ey: np.ndarray,
    inv: np.ndarray,
) -> np.ndarray:
    """Squared distance in [m^2] from points to segments ``(x0, y0) + s (ex, ey)``, s in [0, 1].

    Broadcast over all arguments; ``inv`` is :func:`inv_sq_length` of (ex, ey) (a degenerate
    segment, inv = 0, is its start point).
    """
    wx = px - x0
    wy = py - y0
    s = (wx * ex + wy * ey) * inv
    s = np.minimum(np.maximum(s, 0.0), 1.0)
    dx = wx - s * ex
    dy = wy - s * ey
    return dx * dx + dy * dy


def points_in_polygon(edges: np.ndarray, px: np.ndarray, py: np.ndarray) -> np.ndarray:
    """Even-odd (crossing-number) test of points against one simple polygon's edges.

    Parameters
    ----------
    edges : numpy.ndarray
        (k, 4) edges of the polygon.
    px, py : numpy.ndarray
        (n,) point coordinates in [m].

    Returns
    -------
    numpy.ndarray
        (n,) mask, True for points strictly inside (points on an edge may go either way).
    """
    x0, y0, x1, y1 = edges[:, 0], edges[:, 1], edges[:, 2], edges[:, 3]
    px = np.asarray(px, dtype=float)[:, None]
    py = np.asarray(py, dtype=float)[:, None]
    straddles = (y0 > py) != (y1 > py)
    dy = y1 - y0
    slope = np.divide(x1 - x0, dy, out=np.zeros_like(dy), where=dy != 0.0)
    xcross = x0 + (py - y0) * slope
    return (np.count_nonzero(straddles & (px < xcross), axis=1) % 2) == 1



def polygon_problem(vertices: np.ndarray) -> str | None:
    """Why (k, 2) vertices do not bound a simple polygon of positive area, or None.

    A polygon is refused when two consecutive vertices coincide, when its area is zero (all
    vertices on one line) or when two edges that do not share a vertex cross or touch (a
    bow-tie): the world's inside test and the laser need one closed, non-crossing boundary.
    """
    v = np.asarray(vertices, dtype=float)
    e = polygon_edges(v)
    ex, ey = e[:, 2] - e[:, 0], e[:, 3] - e[:, 1]
    if np.any(ex * ex + ey * ey == 0.0):
        i = int(np.flatnonzero(ex * ex + ey * ey == 0.0)[0])
        return f"vertices {i} and {(i + 1) % len(v)} coincide"
    k = len(v)
    if k >= 4 and (crossing := _crossing_edges(e, ex, ey)) is not None:
        return crossing
    x, y = v[:, 0], v[:, 1]
    area2 = float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))
    scale = float(np.max(np.abs(v))) or 1.0
    if abs(area2) <= 1e-12 * scale * scale:
        return "the polygon has zero area (its vertices are on one line)"
    return None


def _crossing_edges(e: np.ndarray, ex: np.ndarray, ey: np.ndarray) -> str | None:
    """The first two edges that share no vertex and cross or touch, said; or None."""
    k = len(e)
    i, j = np.triu_indices(k, 2)
    keep = ~((i == 0) & (j == k - 1))  # the last edge and the first share vertex 0
    i, j = i[keep], j[keep]

    def orient(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        # Side of edge a's line that edge b's start (0) and end (2) are on: sign of cross.
        cx = ex[a] * (e[b, 1] - e[a, 1]) - ey[a] * (e[b, 0] - e[a, 0])
        dx = ex[a] * (e[b, 3] - e[a, 1]) - ey[a] * (e[b, 2] - e[a, 0])
        return np.sign(cx) * np.sign(dx)

    crosses = (orient(i, j) <= 0) & (orient(j, i) <= 0)
    # Collinear edges (both products 0) touch only if their extents overlap.
    col = (orient(i, j) == 0) & (orient(j, i) == 0)
    if np.any(col):
        ci, cj = i[col], j[col]
        lo_i = np.minimum(e[ci, 0], e[ci, 2]), np.minimum(e[ci, 1], e[ci, 3])
        hi_i = np.maximum(e[ci, 0], e[ci, 2]), np.maximum(e[ci, 1], e[ci, 3])
        lo_j = np.minimum(e[cj, 0], e[cj, 2]), np.minimum(e[cj, 1], e[cj, 3])
        hi_j = np.maximum(e[cj, 0], e[cj, 2]), np.maximum(e[cj, 1], e[cj, 3])
        overlap = ((lo_i[0] <= hi_j[0]) & (lo_j[0] <= hi_i[0])
                   & (lo_i[1] <= hi_j[1]) & (lo_j[1] <= hi_i[1]))
        crosses[np.flatnonzero(col)] = overlap
    if np.any(crosses):
        n = int(np.flatnonzero(crosses)[0])
        return (f"edges {int(i[n])}-{(int(i[n]) + 1) % k} and {int(j[n])}-"
                f"{(int(j[n]) + 1) % k} cross: the polygon must not intersect itself")
    return None
