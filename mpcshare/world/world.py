"""The world: a scenario's obstacles as numpy arrays, with the queries the loop asks each step.

Everything is precomputed at construction (all lengths in [m]):

* **segments** ``(ns, 4)`` rows ``(x0, y0, x1, y1)``: wall segments, polygon edges, doorway
  walls and the boundaries of occupied grid cells (merged into straight runs);
* **circles** ``(nc, 3)`` rows ``(cx, cy, r)``;
* **solids**: the areas whose inside is an obstacle too (polygons, thick doorway walls,
  occupied grid cells), used to tell a footprint entirely inside one;
* **holes**: polygon edges of the negative obstacles.

Doorway walls are segments of zero thickness by default (the gap is exactly the doorway's
width, and the laser reads the wall's line); a doorway with ``thickness > 0`` gets two
rectangles instead (:meth:`~mpcshare.world.obstacles.Doorway.wall_polygons`).

A contact counts as a collision: shapes at most ``CONTACT_TOL`` = 1e-9 m apart collide.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from mpcshare.world._geometry import (
    CONTACT_TOL,
    inv_sq_length,
    point_segment_dist2,
    points_in_polygon,
    polygon_edges,
)
from mpcshare.world.maps import OccupancyGrid, load_map
from mpcshare.world.obstacles import Circle, Doorway, GridMap, Hole, Polygon, Wall

_PRUNE_MIN = 64  # clearance: prune by bounding boxes only beyond this many primitives


def package_map(name: str) -> Path | None:
    """The YAML file of a map shipped in ``mpcshare/scenarios/maps/`` (NAME or NAME.yaml)."""
    root = resources.files("mpcshare") / "scenarios" / "maps"
    for cand in (name, f"{name}.yaml"):
        entry = root / cand
        if entry.is_file():
            return Path(str(entry))
    return None


def resolve_map_path(yaml: str, base_dir: Path) -> Path:
    """Resolve a :class:`GridMap`'s ``yaml``: relative to ``base_dir``, else a shipped map.

    A path that exists neither way is returned as given relative to ``base_dir`` (so that
    :func:`~mpcshare.world.maps.load_map` names it in its error).
    """
    p = Path(yaml)
    if p.is_absolute():
        return p
    local = base_dir / p
    if local.exists():
        return local
    if len(p.parts) == 1:
        shipped = package_map(yaml)
        if shipped is not None:
            return shipped
    return local


class _Solid:
    """An area whose inside is an obstacle: a polygon (even-odd test) or a grid's cells."""

    __slots__ = ("owner", "lo", "hi", "edges", "grid")

    def __init__(self, owner: int, lo: np.ndarray, hi: np.ndarray, edges=None, grid=None):
        self.owner = owner
        self.lo = (float(lo[0]), float(lo[1]))
        self.hi = (float(hi[0]), float(hi[1]))
        self.edges: np.ndarray | None = edges
        self.grid: OccupancyGrid | None = grid

    def contains(self, px: np.ndarray, py: np.ndarray) -> np.ndarray:
        if self.grid is not None:
            return self.grid.occupied_at(np.column_stack((px, py)))
        assert self.edges is not None
        return points_in_polygon(self.edges, px, py)


class World:
    """Obstacles of one scenario, with fast geometric queries.

    Parameters
    ----------
    obstacles : iterable of Circle, Polygon, Wall, Doorway, Hole, GridMap
        The obstacles (ids must be unique).
    base_dir : Path
        Folder that :class:`GridMap` paths are relative to (a scenario's folder).
    grids : mapping of str to OccupancyGrid, optional
        Already loaded grids by obstacle id (skips loading those :class:`GridMap` files).

    Raises
    ------
    InputError
        If a :class:`GridMap`'s file is missing or bad (naming the map's YAML file).
    ValueError
        If two obstacles share an id.
    """

    def __init__(
        self,
        obstacles: Iterable[Any],
        base_dir: Path | str = Path("."),
        *,
        grids: Mapping[str, OccupancyGrid] | None = None,
    ) -> None:
        self._obstacles = tuple(obstacles)
        self._ids = tuple(ob.id for ob in self._obstacles)
        if len(set(self._ids)) != len(self._ids):
            raise ValueError(f"obstacle ids must be unique, got {self._ids}")
        self._base_dir = Path(base_dir)
        self._views: dict[tuple[Any, ...], World] = {}
        self._grids: dict[str, OccupancyGrid] = {}
        for ob in self._obstacles:
            if isinstance(ob, GridMap):
                if grids is not None and ob.id in grids:
                    self._grids[ob.id] = grids[ob.id]
                else:
                    self._grids[ob.id] = load_map(resolve_map_path(ob.yaml, self._base_dir))
        self._build()

    # -- construction ------------------------------------------------------------------------
    def _build(self) -> None:
        segs: list[np.ndarray] = []
        seg_owner: list[np.ndarray] = []
        circles: list[tuple[float, float, float]] = []
        circ_owner: list[int] = []
        solids: list[_Solid] = []
        holes: list[tuple[int, np.ndarray]] = []

        def add_polygon(i: int, verts: Any) -> None:
            v = np.asarray(verts, dtype=float)
            e = polygon_edges(v)
            segs.append(e)
            seg_owner.append(np.full(len(e), i))
            solids.append(_Solid(i, v.min(axis=0), v.max(axis=0), edges=e))

        for i, ob in enumerate(self._obstacles):
            if isinstance(ob, Circle):
                circles.append((float(ob.center[0]), float(ob.center[1]), float(ob.radius)))
                circ_owner.append(i)
            elif isinstance(ob, Polygon):
                add_polygon(i, ob.vertices)
            elif isinstance(ob, Wall):
                segs.append(np.array([[*ob.start, *ob.end]], dtype=float))
                seg_owner.append(np.array([i]))
            elif isinstance(ob, Doorway):
                if ob.thickness > 0:
                    for quad in ob.wall_polygons():
                        add_polygon(i, quad)
                else:
                    segs.append(np.array([[*a, *b] for a, b in ob.walls()], dtype=float))
                    seg_owner.append(np.array([i, i]))
            elif isinstance(ob, Hole):
                holes.append((i, polygon_edges(np.asarray(ob.vertices, dtype=float))))
            elif isinstance(ob, GridMap):
                g = self._grids[ob.id]
                b = g.boundary_segments()
                segs.append(b)
                seg_owner.append(np.full(len(b), i))
                if b.size:
                    pts = np.vstack((b[:, :2], b[:, 2:]))
                    solids.append(_Solid(i, pts.min(axis=0), pts.max(axis=0), grid=g))
            else:  # pragma: no cover - the scenario schema admits no other type
                raise TypeError(f"unknown obstacle type {type(ob).__name__}")

        self._seg = np.vstack(segs) if segs else np.zeros((0, 4))
        self._seg_owner = np.concatenate(seg_owner).astype(np.intp) if segs else np.zeros(0, int)
        self._circ = np.array(circles, dtype=float).reshape(-1, 3)
        self._circ_owner = np.array(circ_owner, dtype=np.intp)
        self._solids = solids
        self._holes = holes
        for a in (self._seg, self._circ):
            a.setflags(write=False)

        # Per-segment vectors for distances, and both endpoints of every segment.
        self._sx0, self._sy0 = self._seg[:, 0].copy(), self._seg[:, 1].copy()
        self._sex = self._seg[:, 2] - self._seg[:, 0]
        self._sey = self._seg[:, 3] - self._seg[:, 1]
        self._sinv = inv_sq_length(self._sex, self._sey)
        self._stol = CONTACT_TOL * np.hypot(self._sex, self._sey)
        self._sx0c, self._sy0c = self._sx0[:, None], self._sy0[:, None]  # column views
        self._sexc, self._seyc = self._sex[:, None], self._sey[:, None]
        self._ends_x = np.concatenate((self._seg[:, 0], self._seg[:, 2]))[:, None]
        self._ends_y = np.concatenate((self._seg[:, 1], self._seg[:, 3]))[:, None]
        self._cx, self._cy = self._circ[:, 0].copy(), self._circ[:, 1].copy()
        self._cr = self._circ[:, 2].copy()

        # Bounding boxes of every primitive (segments, then circles) for cheap pruning, as
        # rows (lo_x, lo_y, -hi_x, -hi_y): a box meets a query box q = (hi_x, hi_y, -lo_x,
        # -lo_y) iff every entry is <= q's.
        sg, c = self._seg, self._circ
        lo = np.vstack((np.minimum(sg[:, :2], sg[:, 2:]), c[:, :2] - c[:, 2:3]))
        hi = np.vstack((np.maximum(sg[:, :2], sg[:, 2:]), c[:, :2] + c[:, 2:3]))
        self._bb = np.column_stack((lo, -hi)) - CONTACT_TOL
        self._bb_diag = np.hypot(*(hi - lo).T)
        self._ns = len(sg)
        self._prim_owner = np.concatenate((self._seg_owner, self._circ_owner))
        # Every segment and every circle, as _gaps2 indexes them when nothing is pruned.
        self._all_si = np.arange(self._ns)
        self._all_ci = np.arange(len(self._circ))
        self._hole_box = None
        if holes:
            he = np.vstack([e for _, e in holes])
            hlo = np.minimum(he[:, :2], he[:, 2:]).min(axis=0)
            hhi = np.maximum(he[:, :2], he[:, 2:]).max(axis=0)
            self._hole_box = (float(hlo[0]), float(hlo[1]), float(hhi[0]), float(hhi[1]))

    # -- accessors ---------------------------------------------------------------------------
    @property
    def obstacles(self) -> tuple[Any, ...]:
        """The obstacles, in declaration order."""
        return self._obstacles

    @property
    def ids(self) -> tuple[str, ...]:
        """The obstacles' ids, in declaration order."""
        return self._ids

    @property
    def grids(self) -> dict[str, OccupancyGrid]:
        """The loaded occupancy grids by :class:`GridMap` id."""
        return dict(self._grids)

    @property
    def segments(self) -> np.ndarray:
        """(ns, 4) read-only segments ``(x0, y0, x1, y1)`` in [m] of every positive obstacle."""
        return self._seg

    @property
    def segment_ids(self) -> tuple[str, ...]:
        """The obstacle id of each row of :attr:`segments`."""
        return tuple(self._ids[i] for i in self._seg_owner)

    @property
    def circles(self) -> np.ndarray:
        """(nc, 3) read-only circles ``(cx, cy, r)`` in [m]."""
        return self._circ

    def obstacle(self, obstacle_id: str) -> Any:
        """The obstacle with this id (KeyError if none)."""
        try:
            return self._obstacles[self._ids.index(obstacle_id)]
        except ValueError:
            raise KeyError(obstacle_id) from None

    def subset(self, keep: Callable[[Any], bool]) -> World:
        """A world of the obstacles for which ``keep(obstacle)`` is true (grids not reloaded)."""
        return World([ob for ob in self._obstacles if keep(ob)], self._base_dir, grids=self._grids)

    def human_view(self) -> World:
        """The world the human perceives: the obstacles with ``perceived_by_human`` set.

        Built once and cached (a world never changes).
        """
        key = ("human",)
        if key not in self._views:
            self._views[key] = self.subset(lambda ob: bool(ob.perceived_by_human))
        return self._views[key]

    def visible_to_laser(self, height: float) -> World:
        """The obstacles that cross a scan plane ``height`` [m] above the ground.

        A positive obstacle is seen when it is taller than the plane (``height > plane``);
        a hole never is (nothing of it rises above the ground). Cached per height.
        """
        key = ("laser", float(height))
        if key not in self._views:
            self._views[key] = self.subset(
                lambda ob: not isinstance(ob, Hole) and ob.height > height
            )
        return self._views[key]

    # -- queries -----------------------------------------------------------------------------
    def _first(self, owners: Iterable[int]) -> str | None:
        best = min(owners, default=None)
        return None if best is None else self._ids[best]

    def collides(self, corners: np.ndarray) -> str | None:
        """The first positive obstacle a convex footprint touches or overlaps.

        Parameters
        ----------
        corners : numpy.ndarray
            (k, 2) vertices of a convex polygon in [m] (the footprint), either orientation.

        Returns
        -------
        str or None
            The id of the obstacle, first in declaration order among those hit, that the
            footprint intersects, overlaps, contains or lies inside (any height: a low
            obstacle the laser misses still stops the platform); None if there is none.
        """
        return self._collides(_Footprint(corners))

    def _collides(self, fp: _Footprint) -> str | None:
        """:meth:`collides` for a footprint already built (its edges are reused)."""
        owners: list[int] = []
        near = np.flatnonzero(np.logical_and.reduce(self._bb <= fp.box, axis=1))  # .all(1)
        if near.size:
            owners.extend(self._prim_owner[near[self._touches(fp, near)]].tolist())
        owners.extend(self._solids_under(fp))
        return self._first(owners)

    def _touches(self, fp: _Footprint, prim: np.ndarray) -> np.ndarray:
        """Mask over ``prim``: the footprint touches or overlaps the primitive.

        Segments by the separating-axis theorem (axes: the footprint's edge normals and the
        segment's normal; a gap must exceed CONTACT_TOL to separate); circles by the
        distance from the centre to the footprint.
        """
        xs, ys, ex, ey, inv, tol = fp.edges()
        ns = self._ns
        is_seg = prim < ns
        out = np.zeros(len(prim), dtype=bool)
        si = prim[is_seg]
        if si.size:
            if si.size == ns:  # every segment: no gather
                x0, y0, sex, sey = self._sx0c, self._sy0c, self._sexc, self._seyc
            else:
                x0, y0 = self._sx0c[si], self._sy0c[si]
                sex, sey = self._sexc[si], self._seyc[si]
            dx0, dy0 = x0 - xs, y0 - ys  # (m, k): segment start relative to each vertex
            o1 = ex * dy0 - ey * dx0  # > 0: the start is inside edge j's half-plane
            o2 = o1 + (ex * sey - ey * sex)  # the same for the segment's end
            apart = (np.maximum(o1, o2) < -tol).any(axis=1)
            o3 = sey * dx0 - sex * dy0  # footprint vertices on each side of the segment
            stol = self._stol[si]
            apart |= (o3.min(axis=1) > stol) | (o3.max(axis=1) < -stol)
            out[is_seg] = ~apart
        if not is_seg.all():
            ci = prim[~is_seg] - ns
            cx, cy, r = self._cx[ci], self._cy[ci], self._cr[ci]
            d2 = point_segment_dist2(cx[:, None], cy[:, None], xs, ys, ex, ey, inv).min(axis=1)
            o = ex * (cy[:, None] - ys) - ey * (cx[:, None] - xs)
            inside = o.min(axis=1) >= 0.0
            out[~is_seg] = inside | (np.sqrt(d2) <= r + CONTACT_TOL)
        return out

    def _solids_under(self, fp: _Footprint) -> list[int]:
        """Owners of the solids containing the footprint's first vertex."""
        out = []
        x, y = fp.x0, fp.y0
        for s in self._solids:
            if s.lo[0] <= x <= s.hi[0] and s.lo[1] <= y <= s.hi[1]:
                if s.contains(np.array([x]), np.array([y]))[0]:
                    out.append(s.owner)
        return out

    def _gaps2(self, fp: _Footprint, prim: np.ndarray | None) -> np.ndarray:
        """Squared distances in [m^2] from a footprint to primitives it does not overlap.

        For a segment: the least of the footprint's vertices to the segment and the
        segment's ends to the footprint's edges; for a circle: centre to edges, minus r.
        ``prim`` None stands for every primitive.
        """
        xs, ys, ex, ey, inv, _ = fp.edges()
        ns = self._ns
        if prim is None:
            # Every primitive (no pruning): skip splitting an arange into segments and
            # circles, four array operations per call for the same index sets.
            si, ci = self._all_si, self._all_ci
        else:
            si, ci = prim[prim < ns], prim[prim >= ns] - ns
        best = np.inf
        if si.size:
            if si.size == ns:
                x0, y0, sex, sey, sinv = self._sx0, self._sy0, self._sex, self._sey, self._sinv
                ends_x, ends_y = self._ends_x, self._ends_y
            else:
                x0, y0, sex, sey = self._sx0[si], self._sy0[si], self._sex[si], self._sey[si]
                sinv = self._sinv[si]
                ends_x = np.concatenate((x0, x0 + sex))[:, None]
                ends_y = np.concatenate((y0, y0 + sey))[:, None]
            d2 = point_segment_dist2(xs[:, None], ys[:, None], x0, y0, sex, sey, sinv)
            e2 = point_segment_dist2(ends_x, ends_y, xs, ys, ex, ey, inv)
            mn = np.minimum.reduce  # as .min(), without the method's wrapper
            best = min(float(mn(d2, axis=None)), float(mn(e2, axis=None)))
        if ci.size:
            cx, cy, r = self._cx[ci], self._cy[ci], self._cr[ci]
            d2 = point_segment_dist2(cx[:, None], cy[:, None], xs, ys, ex, ey, inv).min(axis=1)
            g = np.maximum(np.sqrt(d2) - r, 0.0)
            best = min(best, float((g * g).min()))
        return np.asarray(best)

    def clearance(self, corners: np.ndarray) -> float:
        """Least distance in [m] from a convex footprint to any positive obstacle.

        Parameters
        ----------
        corners : numpy.ndarray
            (k, 2) vertices of a convex polygon in [m].

        Returns
        -------
        float
            0 if the footprint touches, overlaps or lies inside an obstacle; ``inf`` in a
            world without positive obstacles.
        """
        n = len(self._prim_owner)
        if n == 0:
            return float("inf")
        fp = _Footprint(corners)
        if n > _PRUNE_MIN:
            # Box gaps bound each primitive's distance below (L) and, with the diagonals,
            # above (L + diag + footprint diag): only those with L <= min upper can win.
            g = np.maximum(self._bb - fp.box, 0.0)
            low = np.hypot(np.maximum(g[:, 0], g[:, 2]), np.maximum(g[:, 1], g[:, 3]))
            up = float((low + self._bb_diag).min()) + fp.diag
            prim = np.flatnonzero(low <= up)
        else:
            prim = None  # every primitive
        best = float(self._gaps2(fp, prim))
        # The gaps are exact unless the footprint overlaps: a crossing segment or a circle
        # inside the footprint has a gap below the footprint's diagonal, so only then does
        # the overlap test run; a footprint deep inside a solid is caught by the solids.
        if self._solids_under(fp):
            return 0.0
        # The same footprint as the gaps': its edges, computed once, serve both.
        if best <= fp.diag * fp.diag and self._collides(fp) is not None:
            return 0.0
        return math.sqrt(best)

    def distance(self, points: np.ndarray) -> np.ndarray:
        """(n,) distance in [m] from each point (n, 2) to the nearest positive obstacle surface.

        Unsigned: a point inside an obstacle gets the distance to its boundary. ``inf`` in a
        world without positive obstacles.
        """
        p = np.asarray(points, dtype=float).reshape(-1, 2)
        best = np.full(len(p), np.inf)
        px, py = p[:, 0:1], p[:, 1:2]
        if self._ns:
            d2 = point_segment_dist2(
                px, py, self._sx0, self._sy0, self._sex, self._sey, self._sinv
            )
            best = np.sqrt(d2.min(axis=1))
        if len(self._cx):
            d = np.abs(np.hypot(px - self._cx, py - self._cy) - self._cr)
            best = np.minimum(best, d.min(axis=1))
        return best

    def hole_at(self, points: np.ndarray) -> str | None:
        """The first hole (in declaration order) containing any of the points.

        Parameters
        ----------
        points : numpy.ndarray
            (n, 2) points in [m] (a footprint's centre or its wheels' contact points).

        Returns
        -------
        str or None
            The hole's id, or None if no point is over a hole.
        """
        if not self._holes:
            return None
        p = np.asarray(points, dtype=float).reshape(-1, 2)
        x0, y0, x1, y1 = self._hole_box  # type: ignore[misc]
        near = (p[:, 0] >= x0) & (p[:, 0] <= x1) & (p[:, 1] >= y0) & (p[:, 1] <= y1)
        if not np.count_nonzero(near):  # as near.any(), minus the wrapper's overhead
            return None
        p = p[near]
        for owner, edges in self._holes:
            if points_in_polygon(edges, p[:, 0], p[:, 1]).any():
                return self._ids[owner]
        return None

    def __repr__(self) -> str:
        return f"World(ids={list(self._ids)}, segments={self._ns}, circles={len(self._circ)})"


class _Footprint:
    """A convex query polygon, made counter-clockwise, with its box; edges on demand."""

    __slots__ = ("c", "box", "diag", "x0", "y0", "_edges")

    def __init__(self, corners: np.ndarray) -> None:
        c = np.asarray(corners, dtype=float)
        # The ufuncs' reduce directly: what ndarray.min/max call, minus their wrappers
        # (this runs for every clearance query, i.e. every step).
        lo, hi = np.minimum.reduce(c, axis=0), np.maximum.reduce(c, axis=0)
        self.c = c
        self.box = np.array((hi[0], hi[1], -lo[0], -lo[1]))
        self.diag = math.hypot(hi[0] - lo[0], hi[1] - lo[1])
        self.x0, self.y0 = float(c[0, 0]), float(c[0, 1])
        self._edges: tuple[np.ndarray, ...] | None = None

    def edges(self) -> tuple[np.ndarray, ...]:
        """(xs, ys, ex, ey, inv, tol): vertices, edge vectors, 1/|e|^2, CONTACT_TOL |e|."""
        if self._edges is None:
            c = self.c
            nxt = np.concatenate((c[1:], c[:1]))
            xs, ys = c[:, 0], c[:, 1]
            if float(np.dot(xs, nxt[:, 1]) - np.dot(nxt[:, 0], ys)) < 0.0:  # clockwise
                c = c[::-1]
                nxt = np.concatenate((c[1:], c[:1]))
                xs, ys = c[:, 0], c[:, 1]
            ex, ey = nxt[:, 0] - xs, nxt[:, 1] - ys
            le2 = ex * ex + ey * ey
            inv = 1.0 / le2 if np.minimum.reduce(le2) > 0.0 else inv_sq_length(ex, ey)
            self._edges = (xs, ys, ex, ey, inv, CONTACT_TOL * np.sqrt(le2))
        return self._edges
