"""A* routes on occupancy grids: optimal for their cost, clear of walls and unknown space."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from mpcshare.world.gridroute import GridPlanner, GridRouteParams, route_length, sample_pairs
from mpcshare.world.maps import OccupancyGrid

RES = 0.05


def two_rooms() -> OccupancyGrid:
    """Two 3 m x 3 m rooms joined by a 1 m doorway; unknown space outside."""
    occ = np.zeros((64, 124), dtype=bool)
    unknown = np.ones_like(occ)
    unknown[2:-2, 2:-2] = False
    occ[1, 1:-1] = occ[-2, 1:-1] = True
    occ[1:-1, 1] = occ[1:-1, -2] = True
    occ[1:-1, 61:63] = True  # the dividing wall at x = 3.05-3.15 m
    occ[22:42, 61:63] = False  # its 1 m doorway, y = 1.1-2.1 m
    return OccupancyGrid.from_occupied(occ, RES, (0.0, 0.0, 0.0), unknown=unknown)


def dijkstra_cost(planner: GridPlanner, start, goal) -> float:
    """The same graph and costs as the planner's A*, solved by scipy's Dijkstra."""
    p = planner.params
    trav, clear = planner.traversable, planner.clear
    rows, cols = trav.shape
    pen = 1.0 + p.weight * np.clip((p.r_pref - clear) / (p.r_pref - p.r_min), 0.0, 1.0)
    src, dst, w = [], [], []
    for r in range(rows):
        for c in range(cols):
            if not trav[r, c]:
                continue
            for dr in (-1, 0, 1):
                for dc in (-1, 0, 1):
                    nr, nc = r + dr, c + dc
                    if (dr or dc) and 0 <= nr < rows and 0 <= nc < cols and trav[nr, nc]:
                        if dr and dc and not (trav[r, nc] and trav[nr, c]):
                            continue
                        src.append(r * cols + c)
                        dst.append(nr * cols + nc)
                        w.append(math.hypot(dr, dc) * pen[nr, nc])
    g = coo_matrix((w, (src, dst)), shape=(rows * cols, rows * cols)).tocsr()
    d = dijkstra(g, indices=start[0] * cols + start[1])
    return float(d[goal[0] * cols + goal[1]])


def path_cost(planner: GridPlanner, path) -> float:
    p = planner.params
    pen = 1.0 + p.weight * np.clip((p.r_pref - planner.clear) / (p.r_pref - p.r_min), 0, 1)
    return float(sum(math.hypot(b[0] - a[0], b[1] - a[1]) * pen[b]
                     for a, b in zip(path[:-1], path[1:], strict=True)))


@pytest.mark.parametrize("coarsen", [1, 2])
def test_astar_is_optimal_for_its_cost_as_dijkstra_says(coarsen):
    pl = GridPlanner(two_rooms(), GridRouteParams(r_min=0.3, r_pref=0.6, coarsen=coarsen))
    start, goal = pl.cell((0.8, 0.8)), pl.cell((5.3, 2.4))
    path = pl.astar(start, goal)
    assert path is not None and path[0] == start and path[-1] == goal
    assert path_cost(pl, path) == pytest.approx(dijkstra_cost(pl, start, goal), rel=1e-9)


def test_routes_keep_their_clearance_and_pass_the_doorway():
    grid = two_rooms()
    pl = GridPlanner(grid, GridRouteParams(r_min=0.3, r_pref=0.6, coarsen=1))
    path = pl.astar(pl.cell((0.8, 0.8)), pl.cell((5.3, 2.4)))
    assert all(pl.clear[rc] >= 0.3 for rc in path)
    xs = [pl.centre(rc) for rc in path]
    crossing = [y for x, y in xs if 3.0 <= x <= 3.2]
    assert crossing and all(1.1 < y < 2.1 for y in crossing)  # through the doorway
    route = pl.route((0.8, 0.8), (5.3, 2.4))
    assert route[-1] == (5.3, 2.4)
    assert route_length((0.8, 0.8), route) >= math.hypot(4.5, 1.6)


def test_no_route_through_a_gap_narrower_than_twice_r_min():
    pl = GridPlanner(two_rooms(), GridRouteParams(r_min=0.55, r_pref=0.8, coarsen=1))
    assert pl.route((0.8, 0.8), (5.3, 2.4)) is None  # the 1 m doorway is too narrow


def test_sample_pairs_are_seeded_and_on_free_space():
    pl = GridPlanner(two_rooms(), GridRouteParams(r_min=0.3, r_pref=0.6))
    a = sample_pairs(pl, np.random.default_rng(5), 4, r_start=0.4, min_distance=2.0,
                     max_distance=6.0)
    b = sample_pairs(pl, np.random.default_rng(5), 4, r_start=0.4, min_distance=2.0,
                     max_distance=6.0)
    assert a == b and len(a) == 4
    for start, goal, route in a:
        assert route[-1] == goal
        assert 2.0 <= math.hypot(goal[0] - start[0], goal[1] - start[1]) <= 6.0
        for xy in (start, goal):
            assert pl.clear[pl.cell(xy)] >= 0.4
