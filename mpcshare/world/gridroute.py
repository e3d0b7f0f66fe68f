"""Routes on an occupancy grid built from a recording: A* through the free cells, with clearance.

A map built from real scans has three kinds of cell: occupied, free and unknown (never seen).
A route for the human model keeps to the free cells: a cell is *traversable* when it is free
and its centre is at least ``r_min`` from every occupied or unknown cell (the Euclidean
distance transform of the blocked cells, ``scipy.ndimage.distance_transform_edt``). A* on
the traversable cells (8-connected, octile heuristic) minimises

    sum over steps of  length * (1 + weight * max(0, r_pref - d) / (r_pref - r_min)),

d the step's target cell's clearance: the shortest way that keeps ``r_pref`` from walls
where it can and passes narrower gaps (down to ``r_min``) where it must. The heuristic (the
octile distance) never overestimates, so the route is optimal for that cost. The cell path is
thinned to waypoints ``spacing`` apart for the human model's pursuit.

Start/goal pairs (:func:`sample_pairs`) are drawn from a passed-in
``numpy.random.Generator``: both traversable with ``r_start`` clearance, in the same
connected region, at least ``min_distance`` apart in a straight line.

Why :mod:`mpcshare.world.route` is a second planner, not this one: it plans for scenes made
of obstacle geometry (circles, polygons, holes, doorways), where each cell's clearance is
the exact distance to the obstacles and a route is then checked exactly, footprint by
footprint along the legs and turns, with a wider inflation on a failed check. A map from
scans has no such geometry and has unknown cells, and a building's map is far larger than a
scene, hence the distance transform, the coarse cells and A* here. The two share only the
form of the clearance cost; their edge costs, corner rules and tie-breaking differ, so one
search in place of both would change either the buildings study's routes or the generated
scenes.
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass
from typing import Annotated

import numpy as np
from pydantic import ConfigDict, Field
from scipy import ndimage

from mpcshare.param_types import NonNeg, Pos
from mpcshare.world.maps import OccupancyGrid

_SQRT2 = math.sqrt(2.0)
_MOVES = [(-1, -1, _SQRT2), (-1, 0, 1.0), (-1, 1, _SQRT2), (0, -1, 1.0), (0, 1, 1.0),
          (1, -1, _SQRT2), (1, 0, 1.0), (1, 1, _SQRT2)]


@dataclass(frozen=True)
class GridRouteParams:
    """How routes are found on a grid.

    Attributes
    ----------
    r_min : float
        Least clearance in [m] of a route's cells from occupied or unknown cells (the
        footprint's half width plus a margin).
    r_pref : float
        Clearance in [m] the cost prefers (> r_min).
    weight : float
        Extra cost per unit length at the least clearance (0: shortest path).
    spacing : float
        Distance in [m] between the waypoints the route is thinned to.
    coarsen : int
        Plan on cells this many times larger (a cell traversable when all its fine cells
        are), for speed; 1 plans on the map's own cells.
    """

    __pydantic_config__ = ConfigDict(extra="forbid")
    r_min: Pos = 0.4
    r_pref: Pos = 0.8
    weight: NonNeg = 3.0
    spacing: Pos = 0.5
    coarsen: Annotated[int, Field(ge=1, le=8)] = 2


class GridPlanner:
    """A* on one occupancy grid (its clearance field computed once).

    Parameters
    ----------
    grid : OccupancyGrid
        The map (yaw 0 origins only).
    params : GridRouteParams
    """

    def __init__(self, grid: OccupancyGrid, params: GridRouteParams = GridRouteParams()) -> None:
        if abs(grid.origin[2]) > 1e-12:
            raise ValueError("grid: only maps with a yaw-0 origin are supported")
        self.grid = grid
        self.params = params
        c = params.coarsen
        free = grid.free & ~grid.occupied
        h, w = (free.shape[0] // c) * c, (free.shape[1] // c) * c
        blocks = free[:h, :w].reshape(h // c, c, w // c, c)
        self.free = blocks.all(axis=(1, 3))
        self.res = grid.resolution * c
        # Clearance of each coarse cell's centre from the nearest blocked fine cell.
        fine = ndimage.distance_transform_edt(free) * grid.resolution
        self.clear = fine[:h, :w].reshape(h // c, c, w // c, c).min(axis=(1, 3))
        self.traversable = self.free & (self.clear >= params.r_min)
        self.labels, _ = ndimage.label(self.traversable, structure=np.ones((3, 3)))

    def cell(self, xy) -> tuple[int, int]:
        """(row, col) of the coarse cell holding a world point [m]."""
        ox, oy, _ = self.grid.origin
        return (int(math.floor((xy[1] - oy) / self.res)), int(math.floor((xy[0] - ox) / self.res)))

    def centre(self, rc) -> tuple[float, float]:
        """World centre [m] of a coarse cell (row, col)."""
        ox, oy, _ = self.grid.origin
        return (ox + (rc[1] + 0.5) * self.res, oy + (rc[0] + 0.5) * self.res)

    def astar(self, start: tuple[int, int], goal: tuple[int, int]) -> list[tuple[int, int]] | None:
        """The cheapest cell path from ``start`` to ``goal`` (coarse cells), or None."""
        p = self.params
        trav, clear = self.traversable, self.clear
        rows, cols = trav.shape
        if not (trav[start] and trav[goal]):
            return None
        span = max(p.r_pref - p.r_min, 1e-9)
        penalty = 1.0 + p.weight * np.clip((p.r_pref - clear) / span, 0.0, 1.0)
        gr, gc = goal

        def h(r: int, c: int) -> float:
            dr, dc = abs(r - gr), abs(c - gc)
            return (dr + dc) + (_SQRT2 - 2.0) * min(dr, dc)

        best = {start: 0.0}
        came: dict[tuple[int, int], tuple[int, int]] = {}
        heap = [(h(*start), 0.0, start)]
        done = set()
        while heap:
            _, g, node = heapq.heappop(heap)
            if node in done:
                continue
            if node == goal:
                path = [node]
                while node in came:
                    node = came[node]
                    path.append(node)
                return path[::-1]
            done.add(node)
            r, c = node
            for dr, dc, length in _MOVES:
                nr, nc = r + dr, c + dc
                if not (0 <= nr < rows and 0 <= nc < cols) or not trav[nr, nc]:
                    continue
                if dr and dc and not (trav[r, nc] and trav[nr, c]):
                    continue  # no corner cutting
                ng = g + length * penalty[nr, nc]
                nxt = (nr, nc)
                if ng < best.get(nxt, math.inf):
                    best[nxt] = ng
                    came[nxt] = node
                    heapq.heappush(heap, (ng + h(nr, nc), ng, nxt))
        return None

    def route(self, start_xy, goal_xy) -> list[tuple[float, float]] | None:
        """Waypoints [m] from a start to a goal point (the goal last), or None."""
        path = self.astar(self.cell(start_xy), self.cell(goal_xy))
        if path is None:
            return None
        pts = [self.centre(rc) for rc in path]
        every = max(1, int(round(self.params.spacing / self.res)))
        way = pts[every::every]
        if not way or way[-1] != pts[-1]:
            way.append(pts[-1])
        way[-1] = (float(goal_xy[0]), float(goal_xy[1]))
        return way


def route_length(start_xy, route) -> float:
    """Length in [m] of the polyline from ``start_xy`` through ``route``."""
    pts = np.vstack([np.asarray(start_xy, dtype=float)[:2], np.asarray(route, dtype=float)])
    return float(np.sum(np.hypot(*np.diff(pts, axis=0).T)))


def sample_pairs(
    planner: GridPlanner,
    rng: np.random.Generator,
    n: int,
    r_start: float = 0.7,
    min_distance: float = 5.0,
    max_distance: float = 20.0,
    max_tries: int = 2000,
) -> list[tuple[tuple[float, float], tuple[float, float], list[tuple[float, float]]]]:
    """``n`` (start, goal, route) triples on the planner's free space.

    Start and goal are cell centres with at least ``r_start`` [m] clearance, in the same
    connected traversable region, between ``min_distance`` and ``max_distance`` [m] apart
    in a straight line, with an A* route between them. Fewer than ``n`` come back if
    ``max_tries`` draws do not find them.
    """
    ok = planner.traversable & (planner.clear >= r_start)
    cells = np.argwhere(ok)
    out: list = []
    if not len(cells):
        return out
    for _ in range(max_tries):
        if len(out) >= n:
            break
        a, b = cells[rng.integers(len(cells), size=2)]
        if planner.labels[tuple(a)] != planner.labels[tuple(b)]:
            continue
        sa, sb = planner.centre(tuple(a)), planner.centre(tuple(b))
        d = math.hypot(sa[0] - sb[0], sa[1] - sb[1])
        if not min_distance <= d <= max_distance:
            continue
        route = planner.route(sa, sb)
        if route is not None:
            out.append((sa, sb, route))
    return out
