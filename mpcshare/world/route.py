"""Routes through free space for the platform's rectangular footprint.

Two questions a scene generator and a study ask of a world: *is there a way from here to
there for this platform?* (:func:`plan_route`) and *is this route passable?*
(:func:`route_clearance`). Both count every obstacle of the world they are given as solid,
holes included (a wheel over a hole is as bad as a bumper on a box): pass
``world.human_view()`` to plan as the person sees the world, the whole world to know
whether any way exists.

The plan is a shortest path on a grid of ``resolution`` cells (8-connected, Dijkstra via
``scipy.sparse.csgraph``), over the cells whose centre is at least the footprint's half
width plus ``clearance`` from every obstacle, with a cost that prefers cells further away
(up to the footprint's half diagonal plus ``clearance`` plus ``prefer``); the cell path is
then shortened to a few waypoints by line of sight, never passing closer to an obstacle
than the cell path did. The answer is checked exactly (:func:`route_clearance`, the world's
own footprint-to-obstacle distance) and the search repeated with a wider inflation if the
check fails, so a route returned is one the footprint can follow with ``clearance`` to
spare: driving each leg along its heading and turning on the spot at each waypoint.

Why :mod:`mpcshare.world.gridroute` is a second planner, not this one: it plans on an
occupancy grid built from a recording (free, occupied and *unknown* cells, no obstacle
geometry to measure a footprint against), over maps of a whole building, so it takes the
clearance from a distance transform of the blocked cells, coarsens the grid and searches
goal-directed (A*) instead of Dijkstra over every cell, and it has no exact check to fall
back on. Both share only the form of the clearance cost (``1 + weight`` at the least
clearance, falling linearly to 1 at the preferred one); the edge costs (this module: the
mean of both ends' factors; there: the target cell's), the corner rule (there: no corner
cutting) and the tie-breaking differ, so one search in place of both would change either
the generated scenes or the buildings study's routes.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from pydantic import ConfigDict
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from mpcshare.execution.params import PlatformParams
from mpcshare.execution.plant import Unicycle
from mpcshare.param_types import NonNeg, Pos
from mpcshare.world._geometry import points_in_polygon, polygon_edges
from mpcshare.world.obstacles import Circle, Doorway, GridMap, Hole, Polygon
from mpcshare.world.world import World

__all__ = ["RouteParams", "plan_route", "route_clearance", "route_poses", "solid_world"]

Point = tuple[float, float]


@dataclass(frozen=True)
class RouteParams:
    """How routes are searched and checked.

    Attributes
    ----------
    clearance : float
        Least gap in [m] between the footprint and any obstacle along the route.
    resolution : float
        Grid cell side in [m] of the search.
    prefer : float
        Extra distance in [m] beyond the half diagonal plus ``clearance`` that the search
        still prefers to keep from obstacles (a cost, not a constraint: a narrow doorway is
        still passed).
    weight : float
        How much the search pays for closeness: a cell at the minimum distance costs
        ``1 + weight`` times its length, one beyond the preferred distance 1 times.
    border : float
        Margin in [m] of the search area beyond the start, the goal and the obstacles.
    step : float
        Spacing in [m] of the footprints checked along each leg.
    turn_step : float
        Heading step in [rad] of the footprints checked while turning at a waypoint.
    """

    __pydantic_config__ = ConfigDict(extra="forbid")
    clearance: NonNeg = 0.10
    resolution: Pos = 0.05
    prefer: NonNeg = 0.2
    weight: NonNeg = 2.0
    border: Pos = 1.0
    step: Pos = 0.05
    turn_step: Pos = math.radians(5.0)


def solid_world(world: World) -> World:
    """The same obstacles with every hole made a solid prism (for footprint checks).

    A hole never crosses the laser's plane, so :meth:`World.clearance` ignores it; a route
    must keep the wheels off it all the same.
    """
    obs = [Polygon(id=ob.id, vertices=list(ob.vertices), height=1.0,
                   perceived_by_human=ob.perceived_by_human) if isinstance(ob, Hole) else ob
           for ob in world.obstacles]
    return World(obs, grids=world.grids)


def route_poses(start: Sequence[float], route: Sequence[Point], params: RouteParams) -> np.ndarray:
    """(n, 3) poses [m, m, rad] of the footprint driven along ``route`` from ``start``.

    At ``start`` and at each waypoint the platform turns on the spot (by the shorter way,
    every ``turn_step``) to the next leg's heading, then drives the leg every ``step``.
    """
    x, y, th = (float(v) for v in start)
    out = [(x, y, th)]
    for wx, wy in route:
        dx, dy = float(wx) - x, float(wy) - y
        d = math.hypot(dx, dy)
        if d < 1e-9:
            continue
        head = th + math.remainder(math.atan2(dy, dx) - th, 2 * math.pi)
        n_turn = math.ceil(abs(head - th) / params.turn_step)
        out += [(x, y, th + (head - th) * i / n_turn) for i in range(1, n_turn + 1)]
        n = max(1, math.ceil(d / params.step))
        out += [(x + dx * i / n, y + dy * i / n, head) for i in range(1, n + 1)]
        x, y, th = float(wx), float(wy), head
    return np.array(out, dtype=float)


def route_clearance(world: World, platform: PlatformParams, start: Sequence[float],
                    route: Sequence[Point], params: RouteParams = RouteParams()) -> float:
    """Least distance in [m] from the footprint to an obstacle, driven along ``route``.

    The footprint follows :func:`route_poses`; holes count as solids (:func:`solid_world`).
    0 on contact, ``inf`` in an empty world.
    """
    solid = solid_world(world)
    plant = Unicycle(platform)
    best = math.inf
    for pose in route_poses(start, route, params):
        best = min(best, solid.clearance(plant.footprint(pose)))
        if best == 0.0:
            break
    return best


def _inside_any(world: World, pts: np.ndarray) -> np.ndarray:
    """(n,) mask: the point is inside a solid obstacle (a hole counts)."""
    inside = np.zeros(len(pts), dtype=bool)
    for ob in world.obstacles:
        if isinstance(ob, Circle):
            cx, cy = ob.center
            inside |= np.hypot(pts[:, 0] - cx, pts[:, 1] - cy) <= ob.radius
        elif isinstance(ob, Polygon | Hole):
            e = polygon_edges(np.asarray(ob.vertices, dtype=float))
            inside |= points_in_polygon(e, pts[:, 0], pts[:, 1])
        elif isinstance(ob, Doorway) and ob.thickness > 0:
            for quad in ob.wall_polygons():
                e = polygon_edges(np.asarray(quad, dtype=float))
                inside |= points_in_polygon(e, pts[:, 0], pts[:, 1])
        elif isinstance(ob, GridMap):
            inside |= world.grids[ob.id].occupied_at(pts)
    return inside


class _Grid:
    """The search grid: cell centres, each one's distance [m] to the nearest obstacle."""

    def __init__(self, world: World, lo: np.ndarray, hi: np.ndarray, res: float) -> None:
        self.res = res
        self.lo = lo
        self.nx = int(math.ceil((hi[0] - lo[0]) / res)) + 1
        self.ny = int(math.ceil((hi[1] - lo[1]) / res)) + 1
        gx = lo[0] + res * np.arange(self.nx)
        gy = lo[1] + res * np.arange(self.ny)
        xx, yy = np.meshgrid(gx, gy, indexing="ij")
        pts = np.column_stack((xx.ravel(), yy.ravel()))
        solid = solid_world(world)
        dist = np.full(len(pts), np.inf)
        for i in range(0, len(pts), 4096):  # bounded memory: (chunk, segments) arrays
            dist[i:i + 4096] = solid.distance(pts[i:i + 4096])
        dist[_inside_any(world, pts)] = 0.0
        self.dist = dist.reshape(self.nx, self.ny)

    def cell(self, p: Sequence[float]) -> tuple[int, int]:
        i = int(round((float(p[0]) - self.lo[0]) / self.res))
        j = int(round((float(p[1]) - self.lo[1]) / self.res))
        return min(max(i, 0), self.nx - 1), min(max(j, 0), self.ny - 1)

    def centre(self, i: int, j: int) -> Point:
        return float(self.lo[0] + self.res * i), float(self.lo[1] + self.res * j)

    def min_dist_on_segment(self, a: Point, b: Point) -> float:
        """Least cell distance along the segment a-b (sampled every half cell)."""
        n = max(1, math.ceil(math.hypot(b[0] - a[0], b[1] - a[1]) / (0.5 * self.res)))
        t = np.linspace(0.0, 1.0, n + 1)
        xs = a[0] + t * (b[0] - a[0])
        ys = a[1] + t * (b[1] - a[1])
        i = np.clip(np.rint((xs - self.lo[0]) / self.res).astype(int), 0, self.nx - 1)
        j = np.clip(np.rint((ys - self.lo[1]) / self.res).astype(int), 0, self.ny - 1)
        return float(self.dist[i, j].min())


def _search(grid: _Grid, start: Point, goal: Point, r_min: float, r_pref: float,
            weight: float) -> list[tuple[int, int]] | None:
    """Cell path from start to goal over cells at least ``r_min`` from obstacles."""
    nx, ny = grid.nx, grid.ny
    free = grid.dist >= r_min
    s, g = grid.cell(start), grid.cell(goal)
    if not (free[s] and free[g]):
        return None
    # Cost factor per cell: 1 beyond r_pref, 1 + weight at r_min.
    span = max(r_pref - r_min, 1e-9)
    fac = 1.0 + weight * np.clip((r_pref - grid.dist) / span, 0.0, 1.0)
    idx = np.arange(nx * ny).reshape(nx, ny)
    rows, cols, vals = [], [], []
    for di, dj in ((1, 0), (0, 1), (1, 1), (1, -1)):
        j0, j1 = max(0, -dj), ny - max(0, dj)
        a = idx[0:nx - di, j0:j1]
        b = idx[di:nx, j0 + dj:j1 + dj]
        ok = free.ravel()[a.ravel()] & free.ravel()[b.ravel()]
        a, b = a.ravel()[ok], b.ravel()[ok]
        w = grid.res * math.hypot(di, dj) * 0.5 * (fac.ravel()[a] + fac.ravel()[b])
        rows += [a, b]
        cols += [b, a]
        vals += [w, w]
    n = nx * ny
    graph = coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                       shape=(n, n)).tocsr()
    src, dst = idx[s], idx[g]
    _, pred = dijkstra(graph, indices=src, return_predecessors=True)
    if pred[dst] < 0 and dst != src:
        return None
    path = [int(dst)]
    while path[-1] != src:
        path.append(int(pred[path[-1]]))
    path.reverse()
    return [(p // ny, p % ny) for p in path]


def _shorten(grid: _Grid, pts: list[Point]) -> list[Point]:
    """Greedy line-of-sight shortening that never comes closer to obstacles than ``pts``."""
    dists = [grid.min_dist_on_segment(pts[i], pts[i + 1]) for i in range(len(pts) - 1)]
    out = [pts[0]]
    i = 0
    while i < len(pts) - 1:
        j = len(pts) - 1
        while j > i + 1:
            floor = min(dists[i:j])
            if grid.min_dist_on_segment(pts[i], pts[j]) >= floor - 1e-12:
                break
            j -= 1
        out.append(pts[j])
        i = j
    return out


def plan_route(world: World, platform: PlatformParams, start: Sequence[float],
               goal: Sequence[float], params: RouteParams = RouteParams()) -> list[Point] | None:
    """A passable route for the footprint from ``start`` to ``goal``, or None if none is found.

    Parameters
    ----------
    world : World
        The obstacles to keep off (all of them solid, holes included).
    platform : PlatformParams
        The footprint (``width`` x ``length``).
    start : (x, y, theta)
        Start pose [m, m, rad].
    goal : (x, y[, theta])
        Goal position [m] (a heading is ignored).
    params : RouteParams
        Clearance and search settings.

    Returns
    -------
    list of (x, y) or None
        Waypoints in [m] after the start, the last one the goal, such that
        :func:`route_clearance` is at least ``params.clearance``; None if the search finds
        no such route (the way is blocked for this footprint, or too tight for the grid).
    """
    hw = 0.5 * platform.width
    half_diag = 0.5 * math.hypot(platform.width, platform.length)
    c = params.clearance
    s_xy = (float(start[0]), float(start[1]))
    g_xy = (float(goal[0]), float(goal[1]))
    pts = [s_xy, g_xy]
    for ob in world.obstacles:
        pts += _outline(ob, world)
    arr = np.asarray(pts, dtype=float)
    lo = arr.min(axis=0) - params.border
    hi = arr.max(axis=0) + params.border
    grid = _Grid(world, lo, hi, params.resolution)
    r_pref = half_diag + c + params.prefer
    # Inflate by the half width first (a doorway is passed straight); widen on a failed check.
    for r_min in np.linspace(hw + c + 0.5 * params.resolution, half_diag + c, 4):
        cells = _search(grid, s_xy, g_xy, float(r_min), r_pref, params.weight)
        if cells is None:
            continue
        centres = [s_xy] + [grid.centre(i, j) for i, j in cells[1:-1]] + [g_xy]
        route = _shorten(grid, centres)[1:]
        if route_clearance(world, platform, start, route, params) >= c:
            return route
    return None


def _outline(ob: Any, world: World) -> list[Point]:
    """A few points spanning an obstacle (for the search area)."""
    if isinstance(ob, Circle):
        (cx, cy), r = ob.center, ob.radius
        return [(cx - r, cy - r), (cx + r, cy + r)]
    if isinstance(ob, Polygon | Hole):
        return [tuple(v) for v in ob.vertices]
    if isinstance(ob, Doorway):
        return [p for wall in ob.walls() for p in wall]
    if isinstance(ob, GridMap):
        seg = world.grids[ob.id].boundary_segments()
        if seg.size:
            xy = np.vstack((seg[:, :2], seg[:, 2:]))
            return [tuple(xy.min(axis=0)), tuple(xy.max(axis=0))]
        return []
    return [tuple(ob.start), tuple(ob.end)]  # a wall
