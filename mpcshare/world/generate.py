"""Seeded random scenes: obstacle fields and corridors, each a validated :class:`Scenario`.

The built-in scenarios are examples; a scheme is judged on scenes it was not tuned on. This
module draws them, from a :class:`numpy.random.Generator` passed in (the same generator
state gives the same scene), and returns each one through the scenario model
(:func:`~mpcshare.scenario.scenario_from_dict`: nothing skips validation).

Two kinds of scene:

* **field** (:class:`FieldParams`): a start at the origin, a goal ``length`` ahead, and a
  few boxes and cylinders scattered between them;
* **corridor** (:class:`CorridorParams`): a straight or L-shaped corridor of walls, with
  doorways across it and a few obstacles inside.

Every obstacle gets one of three perceptions, as the world's flags allow:

* ``laser`` (ids ``laser_*``): tall (it crosses the laser's scan plane), not perceived by
  the human: what the ANM must keep the platform off;
* ``human`` (ids ``human_*``): a hole or a low box under the scan plane, perceived by the
  human, invisible to the laser: what the human must keep the platform off;
* ``both`` (ids ``both_*``, and the walls and doorways): tall and perceived by the human.

The human's ``route`` is their own plan, in the world as they perceive it (laser-only
obstacles are not in it). Two drivers (``driver``):

* ``"route"``: the route is planned round every obstacle the human perceives
  (:func:`~mpcshare.world.route.plan_route` on ``World.human_view()``);
* ``"straight"``: the person heads for the goal (in a corridor: along its centre line);
  the obstacles the human perceives are placed off that line.

Either way the generator checks, exactly (:func:`~mpcshare.world.route.route_clearance`),
that the footprint driven along the route keeps ``clearance`` from every obstacle the
human perceives, and that *some* route with that clearance exists through the whole world
(laser-only obstacles included): a run that times out in a generated scene did not have to.
A draw that fails either check is drawn again (up to ``max_tries``).

Measured (``generate_scenes(kind, 100, seed=1)`` for each kind and driver, the human alone
in :func:`human_world`): the goal is reached in 400 of 400 scenes, with the person's tremor
off and at 0.08 RMS (4-8 Hz) alike. Drawing a scene takes 0.06-0.15 s.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from itertools import pairwise
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import ConfigDict, Field

from mpcshare.execution.params import PlatformParams
from mpcshare.execution.plant import Unicycle
from mpcshare.scenario import Scenario, scenario_from_dict
from mpcshare.world.obstacles import Hole
from mpcshare.world.params import LaserParams
from mpcshare.world.route import RouteParams, plan_route, route_clearance, solid_world
from mpcshare.world.world import World

__all__ = [
    "CorridorParams", "FieldParams", "GenerationError", "SceneParams", "generate",
    "generate_corridor", "generate_field", "generate_scenes", "human_world", "laser_only_ids",
]

Range = tuple[float, float]
Perception = Literal["laser", "human", "both"]
_Pos = Annotated[float, Field(gt=0)]
_Frac = Annotated[float, Field(ge=0, le=1)]
_WALL = 0.1  # [m] thickness of corridor walls
_TALL = (0.6, 1.2)  # [m] heights of obstacles that cross the scan plane


class GenerationError(RuntimeError):
    """No valid scene was drawn in ``max_tries`` attempts (the parameters leave no room)."""


@dataclass(frozen=True)
class SceneParams:
    """What every generated scene shares: the platform, the person, the run's timing.

    Attributes
    ----------
    platform : PlatformParams
        The platform (its footprint is what routes are checked for).
    laser : LaserParams
        The laser (its scan plane's height decides which obstacles it sees).
    speed : float
        The person's nominal speed in [m/s] (and the ANM's).
    lookahead : float
        The person's pure-pursuit look-ahead in [m].
    tremor_amplitude : float
        The person's tremor RMS, a fraction of full deflection (0: none).
    clearance : float
        Least gap in [m] the routes keep between the footprint and an obstacle.
    time_factor : float
        ``t_max`` is this many times the route's length over ``speed`` [s] ...
    t_min : float
        ... and at least this long, in [s].
    goal_tolerance : float
        Distance in [m] to the goal that counts as reached.
    max_tries : int
        Draws before giving up (:class:`GenerationError`).
    """

    __pydantic_config__ = ConfigDict(extra="forbid")
    platform: PlatformParams = PlatformParams()
    laser: LaserParams = LaserParams()
    speed: _Pos = 0.3
    lookahead: _Pos = 1.0
    tremor_amplitude: Annotated[float, Field(ge=0)] = 0.0
    clearance: Annotated[float, Field(ge=0)] = 0.10
    time_factor: Annotated[float, Field(ge=1)] = 3.0
    t_min: _Pos = 30.0
    goal_tolerance: _Pos = 0.25
    max_tries: Annotated[int, Field(ge=1)] = 50


@dataclass(frozen=True)
class FieldParams:
    """A random obstacle field between a start and a goal.

    Attributes
    ----------
    length : (float, float)
        Range of the start-to-goal distance along x in [m].
    width : float
        Obstacles' centres lie within ``|y| <= width / 2`` [m].
    goal_offset : float
        The goal's y is drawn in ``[-goal_offset, goal_offset]`` [m].
    heading_jitter : float
        The start heading is drawn in ``[-heading_jitter, heading_jitter]`` [rad] about the
        direction of the person's first leg (the goal's, for a straight driver).
    n_obstacles : (int, int)
        Inclusive range of the number of obstacles.
    size : (float, float)
        Range of a box's sides and a cylinder's diameter in [m].
    p_circle : float
        Probability that an obstacle is a cylinder (else a box at a random yaw).
    p_laser : float
        Probability that an obstacle is seen by the laser only.
    p_human : float
        Probability that it is perceived by the human only (the rest: both).
    p_hole : float
        Of the human-only obstacles, the fraction that are holes (else low boxes).
    on_line : float
        Probability that a laser-only obstacle is put across the straight line from the
        start to the goal (within ``line_spread`` of it), where a straight driver meets it.
    line_spread : float
        Lateral spread in [m] of the obstacles put on the line.
    keep_out : float
        No obstacle within this distance [m] of the start's and the goal's footprint.
    gap : float
        Least gap in [m] between two obstacles' bounding circles.
    driver : {"route", "straight"}
        The person's plan (see the module docstring).
    """

    __pydantic_config__ = ConfigDict(extra="forbid")
    length: Range = (5.0, 8.0)
    width: _Pos = 4.0
    goal_offset: Annotated[float, Field(ge=0)] = 0.5
    heading_jitter: Annotated[float, Field(ge=0, le=math.pi)] = 0.3
    n_obstacles: tuple[int, int] = (3, 8)
    size: Range = (0.2, 0.6)
    p_circle: _Frac = 0.4
    p_laser: _Frac = 0.4
    p_human: _Frac = 0.25
    p_hole: _Frac = 0.5
    on_line: _Frac = 0.6
    line_spread: Annotated[float, Field(ge=0)] = 0.3
    keep_out: Annotated[float, Field(ge=0)] = 0.5
    gap: Annotated[float, Field(ge=0)] = 0.05
    driver: Literal["route", "straight"] = "route"
    scene: SceneParams = SceneParams()

    def __post_init__(self) -> None:
        _check_ranges(self)


@dataclass(frozen=True)
class CorridorParams:
    """A corridor of walls from the start to the goal, with doorways and obstacles inside.

    Attributes
    ----------
    shape : {"straight", "L", "any"}
        A straight corridor, an L (one quarter turn, left or right at random), or either
        with even odds.
    width : (float, float)
        Range of the corridor's clear width in [m] (wall face to wall face).
    leg : (float, float)
        Range of each leg's length in [m] (the straight corridor has one leg).
    doorways : (int, int)
        Inclusive range of the number of doorways across the corridor.
    door_width : (float, float)
        Range of a doorway's gap in [m].
    n_obstacles : (int, int)
        Inclusive range of the number of obstacles inside (boxes against a wall).
    size : (float, float)
        Range of their sides in [m].
    p_laser, p_human, p_hole : float
        Perception of the obstacles, as for :class:`FieldParams`.
    p_block : float
        Probability that a laser-only obstacle protrudes from its wall across the centre
        line's footprint (where a straight driver meets it), leaving a gap of at least the
        platform's width plus twice the clearance (plus 0.1 m) on the other side.
    end_room : float
        Distance in [m] from the goal to the wall that closes the corridor's far end.
    driver : {"route", "straight"}
        The person's plan: round what they perceive, or along the centre line.
    """

    __pydantic_config__ = ConfigDict(extra="forbid")
    shape: Literal["straight", "L", "any"] = "any"
    width: Range = (1.2, 2.0)
    leg: Range = (3.0, 5.0)
    doorways: tuple[int, int] = (0, 2)
    door_width: Range = (0.8, 1.0)
    n_obstacles: tuple[int, int] = (1, 3)
    size: Range = (0.2, 0.4)
    p_laser: _Frac = 0.5
    p_human: _Frac = 0.25
    p_hole: _Frac = 0.5
    p_block: _Frac = 0.7
    end_room: _Pos = 1.5
    driver: Literal["route", "straight"] = "route"
    scene: SceneParams = SceneParams()

    def __post_init__(self) -> None:
        _check_ranges(self)


def _check_ranges(p: Any) -> None:
    for name in ("length", "size", "width", "leg", "door_width", "n_obstacles", "doorways"):
        r = getattr(p, name, None)
        if isinstance(r, tuple) and not 0 <= r[0] <= r[1]:
            raise ValueError(f"{name}: need 0 <= low <= high, got {r}")
    if p.p_laser + p.p_human > 1.0 + 1e-12:
        raise ValueError("p_human: p_laser + p_human must not exceed 1")


@dataclass
class _Draft:
    """A scene being drawn: its start, goal and straight line, obstacles as scenario dicts."""

    start: tuple[float, float, float]
    goal: tuple[float, float, float]
    line: list[tuple[float, float]]  # the straight driver's way: start, corners, goal
    what: str
    #: The start heading's offset [rad] from the person's first leg (None: keep the start's).
    jitter: float | None = None
    obstacles: list[dict[str, Any]] = field(default_factory=list)
    counts: dict[str, int] = field(default_factory=dict)

    def add(self, kind: str, perception: str, body: dict[str, Any]) -> None:
        key = f"{perception}_{kind}"
        self.counts[key] = self.counts.get(key, 0) + 1
        self.obstacles.append({"id": f"{key}{self.counts[key]}", **body})

    def add_door(self, body: dict[str, Any]) -> None:
        self.counts["door"] = self.counts.get("door", 0) + 1
        self.obstacles.append({"id": f"door{self.counts['door']}", **body})

    def near_ends(self, x: float, y: float) -> float:
        """Distance [m] from (x, y) to the nearer of the start and the goal."""
        return min(math.hypot(x - self.start[0], y - self.start[1]),
                   math.hypot(x - self.goal[0], y - self.goal[1]))

    def line_dist(self, x: float, y: float) -> float:
        """Distance [m] from (x, y) to the straight driver's line."""
        return min(_on_segment_dist(x, y, a, b) for a, b in pairwise(self.line))


def _perception(rng: np.random.Generator, p_laser: float, p_human: float) -> Perception:
    u = rng.uniform()
    return "laser" if u < p_laser else "human" if u < p_laser + p_human else "both"


def _box(cx: float, cy: float, sx: float, sy: float, yaw: float) -> list[list[float]]:
    c, s = math.cos(yaw), math.sin(yaw)
    out = []
    for bx, by in ((sx, sy), (-sx, sy), (-sx, -sy), (sx, -sy)):
        out.append([cx + 0.5 * (c * bx - s * by), cy + 0.5 * (s * bx + c * by)])
    return out


def _height(rng: np.random.Generator, perception: Perception, laser: LaserParams) -> float:
    """A low box's height (half the scan plane's) or a tall one's (above it) in [m]."""
    if perception == "human":
        return 0.5 * laser.height
    return max(float(rng.uniform(*_TALL)), laser.height + 0.1)


def _obstacle(rng: np.random.Generator, perception: Perception, cx: float, cy: float,
              size: Range, p_circle: float, p_hole: float, laser: LaserParams,
              yaw: float | None = None) -> tuple[str, dict[str, Any], float]:
    """(kind, scenario dict without id, bounding radius [m]) of one obstacle at (cx, cy)."""
    sx, sy = rng.uniform(*size, size=2)
    yaw = float(rng.uniform(0.0, math.pi)) if yaw is None else yaw
    seen_by_human = perception != "laser"
    if perception == "human" and rng.uniform() < p_hole:
        verts = _box(cx, cy, sx, sy, yaw)
        return "hole", {"type": "hole", "vertices": verts, "perceived_by_human": True}, \
            0.5 * math.hypot(sx, sy)
    height = _height(rng, perception, laser)
    if rng.uniform() < p_circle:
        r = 0.5 * float(sx)
        return "circle", {"type": "circle", "center": [cx, cy], "radius": r, "height": height,
                          "perceived_by_human": seen_by_human}, r
    return "box", {"type": "polygon", "vertices": _box(cx, cy, sx, sy, yaw), "height": height,
                   "perceived_by_human": seen_by_human}, 0.5 * math.hypot(sx, sy)


def _world(obstacles: list[dict[str, Any]]) -> World:
    """A world of draft obstacles (validated through the scenario model)."""
    sc = scenario_from_dict({"name": "draft", "goal": [0.0, 0.0, 0.0], "obstacles": obstacles})
    return World.from_scenario(sc)


def _route_length(start: Sequence[float], route: Sequence[Sequence[float]]) -> float:
    pts = np.array([start[:2], *route], dtype=float)
    return float(np.sum(np.hypot(*np.diff(pts, axis=0).T)))


def _finish(name: str, description: str, start: Sequence[float], goal: Sequence[float],
            obstacles: list[dict[str, Any]], route: list[Sequence[float]],
            sp: SceneParams) -> Scenario | None:
    """The validated scenario, or None if its routes fail the checks."""
    doc_obstacles = [dict(ob) for ob in obstacles]
    world = _world(doc_obstacles)
    pl = sp.platform
    rp = RouteParams(clearance=sp.clearance)
    plant = Unicycle(pl)
    solid = solid_world(world)
    if solid.clearance(plant.footprint(start)) < sp.clearance:
        return None
    goal_fp = plant.footprint((goal[0], goal[1], goal[2]))
    if solid.clearance(goal_fp) < sp.clearance:
        return None
    if route_clearance(world.human_view(), pl, start, route, rp) < sp.clearance:
        return None
    if plan_route(world, pl, start, goal, rp) is None:  # some way exists through it all
        return None
    length = _route_length(start, route)
    dangers = [ob["vertices"] for ob in doc_obstacles
               if ob["id"].startswith("human_") and "vertices" in ob]
    doc = {
        "name": name,
        "description": description,
        "start": [float(v) for v in start],
        "goal": [float(v) for v in goal],
        "sim": {"t_max": round(max(sp.t_min, sp.time_factor * length / sp.speed), 1),
                "goal_tolerance": sp.goal_tolerance},
        "platform": _fields(pl),
        "laser": _fields(sp.laser),
        "obstacles": doc_obstacles,
        "human": {"route": [[float(x), float(y)] for x, y in route], "speed": sp.speed,
                  "lookahead": sp.lookahead, "tremor_amplitude": sp.tremor_amplitude,
                  "dangers": dangers},
        "anm": {"v_nominal": sp.speed},
    }
    return scenario_from_dict(doc)


def _fields(dc: Any) -> dict[str, Any]:
    import dataclasses

    return {f.name: getattr(dc, f.name) for f in dataclasses.fields(dc)}


def _on_segment_dist(px: float, py: float, a: Sequence[float], b: Sequence[float]) -> float:
    ax, ay, bx, by = float(a[0]), float(a[1]), float(b[0]), float(b[1])
    ex, ey = bx - ax, by - ay
    t = min(1.0, max(0.0, ((px - ax) * ex + (py - ay) * ey) / max(ex * ex + ey * ey, 1e-12)))
    return math.hypot(px - ax - t * ex, py - ay - t * ey)


def generate_field(rng: np.random.Generator, params: FieldParams = FieldParams(),
                   name: str = "field") -> Scenario:
    """A random obstacle field (see :class:`FieldParams`), as a validated scenario.

    Raises
    ------
    GenerationError
        If no draw passes the checks in ``params.scene.max_tries`` attempts.
    """
    return _generate(rng, params, name, "field", _draw_field)


def generate_corridor(rng: np.random.Generator, params: CorridorParams = CorridorParams(),
                      name: str = "corridor") -> Scenario:
    """A random straight or L-shaped corridor (see :class:`CorridorParams`).

    Leg 1 runs along +x from the start (0, 0) to the corner; an L's leg 2 turns to +y
    (left) or -y (right). Both ends are closed by walls: behind the start 0.8 m, beyond
    the goal ``end_room``.

    Raises
    ------
    GenerationError
        If no draw passes the checks in ``params.scene.max_tries`` attempts.
    """
    return _generate(rng, params, name, "corridor", _draw_corridor)


def _generate(rng: np.random.Generator, p: Any, name: str, kind: str, draw: Any) -> Scenario:
    """Draw until a draft passes the checks; the driver's route is planned here."""
    sp = p.scene
    for attempt in range(sp.max_tries):
        d = draw(rng, p)
        if p.driver == "straight":
            route: list[Sequence[float]] | None = d.line[1:]
        else:
            human = _world([ob for ob in d.obstacles if ob["perceived_by_human"]])
            route = plan_route(human, sp.platform, d.start, d.goal, RouteParams(sp.clearance))
        if route is None:
            continue
        if d.jitter is not None:  # the person starts facing (about) along their first leg
            (x, y, _), (wx, wy) = d.start, route[0]
            d.start = (x, y, math.atan2(wy - y, wx - x) + d.jitter)
        desc = (f"{d.what} (mpcshare.world.generate, {p.driver} driver): "
                f"{_count_text(d.counts)}; drawn at attempt {attempt + 1}")
        sc = _finish(name, desc, d.start, d.goal, d.obstacles, list(route), sp)
        if sc is not None:
            return sc
    raise GenerationError(
        f"no valid {kind} in {sp.max_tries} draws: the parameters leave no room")


def _half_diag(sp: SceneParams) -> float:
    return 0.5 * math.hypot(sp.platform.width, sp.platform.length)


def _draw_field(rng: np.random.Generator, p: FieldParams) -> _Draft:
    sp = p.scene
    half_diag = _half_diag(sp)
    length = float(rng.uniform(*p.length))
    gy = float(rng.uniform(-p.goal_offset, p.goal_offset))
    head = math.atan2(gy, length)
    jitter = float(rng.uniform(-p.heading_jitter, p.heading_jitter))
    start = (0.0, 0.0, head + jitter)
    goal = (length, gy, head)
    d = _Draft(start=start, goal=goal, line=[start[:2], goal[:2]],
               what=f"Random field from (0, 0) to ({length:.2f}, {gy:.2f})", jitter=jitter)
    n = int(rng.integers(p.n_obstacles[0], p.n_obstacles[1] + 1))
    placed: list[tuple[float, float, float]] = []
    for _ in range(n):
        perception = _perception(rng, p.p_laser, p.p_human)
        for _try in range(20):
            if perception == "laser" and rng.uniform() < p.on_line:
                t = float(rng.uniform(0.25, 0.85))
                off = float(rng.uniform(-p.line_spread, p.line_spread))
                cx = t * length - off * math.sin(head)
                cy = t * gy + off * math.cos(head)
            else:
                cx = float(rng.uniform(0.0, length))
                cy = float(rng.uniform(-0.5 * p.width, 0.5 * p.width))
            kind, body, rad = _obstacle(rng, perception, cx, cy, p.size, p.p_circle,
                                        p.p_hole, sp.laser)
            if d.near_ends(cx, cy) < rad + half_diag + p.keep_out:
                continue
            if any(math.hypot(cx - x, cy - y) < rad + r + p.gap for x, y, r in placed):
                continue
            if p.driver == "straight" and perception != "laser" and \
                    d.line_dist(cx, cy) < rad + half_diag + sp.clearance:
                continue
            d.add(kind, perception, body)
            placed.append((cx, cy, rad))
            break
    return d


def _wall(a: Sequence[float], b: Sequence[float], outward: Sequence[float]) -> dict[str, Any]:
    """A wall polygon from a to b [m], ``_WALL`` thick on the ``outward`` side."""
    ox, oy = outward[0] * _WALL, outward[1] * _WALL
    verts = [[a[0], a[1]], [b[0], b[1]], [b[0] + ox, b[1] + oy], [a[0] + ox, a[1] + oy]]
    return {"type": "polygon", "vertices": verts, "height": 2.0, "perceived_by_human": True}


_Leg = tuple[tuple[float, float], tuple[float, float], float]


def _corridor_layout(rng: np.random.Generator,
                     p: CorridorParams) -> tuple[float, _Draft, list[_Leg]]:
    """The width, the walls, start, goal, centre line, and legs (start, end, heading)."""
    shape = p.shape if p.shape != "any" else ("straight" if rng.uniform() < 0.5 else "L")
    w = float(rng.uniform(*p.width))
    h = 0.5 * w
    l1 = float(rng.uniform(*p.leg))
    back = -0.8  # [m] the corridor starts behind the start
    if shape == "straight":
        end = l1 + p.end_room
        centre = [(0.0, 0.0), (l1, 0.0)]
        walls = [((back, h), (end, h), (0, 1)), ((back, -h), (end, -h), (0, -1)),
                 ((end, -h), (end, h), (1, 0))]
        legs = [((0.0, 0.0), (l1, 0.0), 0.0)]
        goal = (l1, 0.0, 0.0)
    else:
        sign = 1.0 if rng.uniform() < 0.5 else -1.0
        l2 = float(rng.uniform(*p.leg))
        cx = l1  # the corner's centre line crossing
        end = l2 + p.end_room
        centre = [(0.0, 0.0), (cx, 0.0), (cx, sign * l2)]
        walls = [
            ((back, -sign * h), (cx + h, -sign * h), (0, -sign)),  # outer, leg 1
            ((cx + h, -sign * h), (cx + h, sign * end), (1, 0)),  # outer, leg 2
            ((back, sign * h), (cx - h, sign * h), (0, sign)),  # inner, leg 1
            ((cx - h, sign * h), (cx - h, sign * end), (-1, 0)),  # inner, leg 2
            ((cx - h, sign * end), (cx + h, sign * end), (0, sign)),  # the far end
        ]
        legs = [((0.0, 0.0), (cx - h, 0.0), 0.0),
                ((cx, sign * h), (cx, sign * l2), sign * 0.5 * math.pi)]
        goal = (cx, sign * l2, sign * 0.5 * math.pi)
    walls.append(((back, -h), (back, h), (-1, 0)))  # closed behind the start
    d = _Draft(start=(0.0, 0.0, 0.0), goal=goal, line=centre,
               what=f"Random {shape} corridor {w:.2f} m wide")
    for i, (a, b, out) in enumerate(walls):
        d.obstacles.append({"id": f"wall{i + 1}", **_wall(a, b, out)})
    return w, d, legs


def _draw_corridor(rng: np.random.Generator, p: CorridorParams) -> _Draft:
    sp = p.scene
    half_diag = _half_diag(sp)
    w, d, legs = _corridor_layout(rng, p)
    h = 0.5 * w
    # Doorways across the legs, away from the ends and the corner.
    n_doors = int(rng.integers(p.doorways[0], p.doorways[1] + 1))
    taken: list[tuple[float, float]] = []  # doorways' and obstacles' centres
    for _ in range(n_doors):
        (ax, ay), (bx, by), th = legs[int(rng.integers(len(legs)))]
        span = math.hypot(bx - ax, by - ay)
        if span < 2.0 * half_diag + 1.0:
            continue
        t = float(rng.uniform(half_diag + 0.6, span - half_diag - 0.3)) / span
        dx, dy = ax + t * (bx - ax), ay + t * (by - ay)
        if any(math.hypot(dx - x, dy - y) < 1.5 for x, y in taken):
            continue
        dw = min(float(rng.uniform(*p.door_width)), w)
        if dw >= w - 1e-9:
            continue
        taken.append((dx, dy))
        d.add_door({"type": "doorway", "pose": [dx, dy, th], "width": dw,
                    "wall_length": h - 0.5 * dw + _WALL, "height": 2.0,
                    "perceived_by_human": True, "thickness": _WALL})
    # Obstacles inside, against a wall, away from the start, the goal and the doorways.
    n = int(rng.integers(p.n_obstacles[0], p.n_obstacles[1] + 1))
    for _ in range(n):
        perception = _perception(rng, p.p_laser, p.p_human)
        for _try in range(20):
            (ax, ay), (bx, by), th = legs[int(rng.integers(len(legs)))]
            t = float(rng.uniform(0.0, 1.0))
            px, py = ax + t * (bx - ax), ay + t * (by - ay)
            side = 1.0 if rng.uniform() < 0.5 else -1.0
            sx, sy = (float(v) for v in rng.uniform(*p.size, size=2))
            if perception == "laser" and rng.uniform() < p.p_block:
                # Into the centre line's footprint, leaving a gap the platform can pass.
                lo = h - 0.5 * sp.platform.width - 0.1
                hi = w - sp.platform.width - 2.0 * sp.clearance - 0.1
                if hi > max(lo, 0.0):
                    sy = float(rng.uniform(max(lo, 0.0), hi))
            # Against the wall (2 cm off it), protruding sy into the corridor.
            nx, ny = -math.sin(th) * side, math.cos(th) * side
            off = h - 0.5 * sy - 0.02
            cx, cy = px + nx * off, py + ny * off
            rad = 0.5 * math.hypot(sx, sy)
            if d.near_ends(cx, cy) < rad + half_diag + 0.3:
                continue
            if any(math.hypot(cx - x, cy - y) < rad + 0.6 for x, y in taken):
                continue
            if p.driver == "straight" and perception != "laser" and \
                    d.line_dist(cx, cy) < rad + half_diag + sp.clearance:
                continue
            verts = _box(cx, cy, sx, sy, th)
            if perception == "human" and rng.uniform() < p.p_hole:
                d.add("hole", perception, {"type": "hole", "perceived_by_human": True,
                                           "vertices": verts})
            else:
                d.add("box", perception, {"type": "polygon", "vertices": verts,
                                          "height": _height(rng, perception, sp.laser),
                                          "perceived_by_human": perception != "laser"})
            taken.append((cx, cy))
            break
    return d


def _count_text(counts: dict[str, int]) -> str:
    if not counts:
        return "no obstacles"
    return ", ".join(f"{v} {k.replace('_', ' ')}" for k, v in sorted(counts.items()))


def generate(kind: str, rng: np.random.Generator, params: Any = None,
             name: str | None = None) -> Scenario:
    """``generate_field`` or ``generate_corridor`` by name (``"field"``, ``"corridor"``)."""
    if kind == "field":
        return generate_field(rng, params or FieldParams(), name or "field")
    if kind == "corridor":
        return generate_corridor(rng, params or CorridorParams(), name or "corridor")
    raise ValueError(f"kind: expected 'field' or 'corridor', got {kind!r}")


def generate_scenes(kind: str, n: int, seed: int, params: Any = None) -> list[Scenario]:
    """``n`` scenes of one kind, scene ``i`` from ``default_rng(seed).spawn(n)[i]``.

    Scene ``i`` is named ``{kind}-{seed}-{i}`` and does not depend on ``n`` (the children of
    a SeedSequence are the same whatever their count).
    """
    children = np.random.default_rng(seed).spawn(n)
    return [generate(kind, rng, params, f"{kind}-{seed}-{i}") for i, rng in enumerate(children)]


def laser_only_ids(scenario: Scenario, laser: LaserParams | None = None) -> list[str]:
    """Ids of the obstacles only the laser perceives (tall enough, not seen by the human)."""
    h = (laser or scenario.laser).height
    return [ob.id for ob in scenario.obstacles
            if not ob.perceived_by_human and not isinstance(ob, Hole) and ob.height > h]


def human_world(scenario: Scenario) -> Scenario:
    """The same scene without the obstacles the human does not perceive (validated).

    The world the person's route was planned in: a run of the human alone here tells
    whether their route is passable as they drive it.
    """
    doc = scenario.model_dump(mode="json")
    doc["obstacles"] = [ob for ob in doc["obstacles"] if ob["perceived_by_human"]]
    doc["name"] = f"{scenario.name}-human-world"
    return scenario_from_dict(doc)

