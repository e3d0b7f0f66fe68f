"""What every kind of generated scene shares: its parameters, the draft, the draw loop.

A kind (:mod:`.field`, :mod:`.corridor`) draws a :class:`Draft` (start, goal, obstacles as
scenario dicts); :func:`draw_scene` draws until one passes the checks of
:func:`finish_scene` (the footprint fits at both ends, the person's route keeps its
clearance, some way exists through the whole world) and returns it validated.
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
from mpcshare.param_types import NonNeg, Pos
from mpcshare.scenario import Scenario, scenario_from_dict
from mpcshare.world.obstacles import Hole
from mpcshare.world.params import LaserParams
from mpcshare.world.route import RouteParams, plan_route, route_clearance, solid_world
from mpcshare.world.world import World

Range = tuple[float, float]


Perception = Literal["laser", "human", "both"]


TALL = (0.6, 1.2)  # [m] heights of obstacles that cross the scan plane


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
    speed: Pos = 0.3
    lookahead: Pos = 1.0
    tremor_amplitude: NonNeg = 0.0
    clearance: NonNeg = 0.10
    time_factor: Annotated[float, Field(ge=1)] = 3.0
    t_min: Pos = 30.0
    goal_tolerance: Pos = 0.25
    max_tries: Annotated[int, Field(ge=1)] = 50


def check_ranges(p: Any) -> None:
    """Raise ValueError unless every (low, high) range of ``p`` is ordered and >= 0."""
    for name in ("length", "size", "width", "leg", "door_width", "n_obstacles", "doorways"):
        r = getattr(p, name, None)
        if isinstance(r, tuple) and not 0 <= r[0] <= r[1]:
            raise ValueError(f"{name}: need 0 <= low <= high, got {r}")
    if p.p_laser + p.p_human > 1.0 + 1e-12:
        raise ValueError("p_human: p_laser + p_human must not exceed 1")


@dataclass
class Draft:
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
        """Add an obstacle, its id ``{perception}_{kind}{count}``."""
        key = f"{perception}_{kind}"
        self.counts[key] = self.counts.get(key, 0) + 1
        self.obstacles.append({"id": f"{key}{self.counts[key]}", **body})

    def add_door(self, body: dict[str, Any]) -> None:
        """Add a doorway, its id ``door{count}``."""
        self.counts["door"] = self.counts.get("door", 0) + 1
        self.obstacles.append({"id": f"door{self.counts['door']}", **body})

    def near_ends(self, x: float, y: float) -> float:
        """Distance [m] from (x, y) to the nearer of the start and the goal."""
        return min(math.hypot(x - self.start[0], y - self.start[1]),
                   math.hypot(x - self.goal[0], y - self.goal[1]))

    def line_dist(self, x: float, y: float) -> float:
        """Distance [m] from (x, y) to the straight driver's line."""
        return min(segment_distance(x, y, a, b) for a, b in pairwise(self.line))


def draw_perception(rng: np.random.Generator, p_laser: float, p_human: float) -> Perception:
    """Who perceives an obstacle: the laser only, the human only, or both."""
    u = rng.uniform()
    return "laser" if u < p_laser else "human" if u < p_laser + p_human else "both"


def box_vertices(cx: float, cy: float, sx: float, sy: float, yaw: float) -> list[list[float]]:
    """Corners [m] of a box of sides (sx, sy) centred at (cx, cy), turned by yaw [rad]."""
    c, s = math.cos(yaw), math.sin(yaw)
    out = []
    for bx, by in ((sx, sy), (-sx, sy), (-sx, -sy), (sx, -sy)):
        out.append([cx + 0.5 * (c * bx - s * by), cy + 0.5 * (s * bx + c * by)])
    return out


def draw_height(rng: np.random.Generator, perception: Perception, laser: LaserParams) -> float:
    """A low box's height (half the scan plane's) or a tall one's (above it) in [m]."""
    if perception == "human":
        return 0.5 * laser.height
    return max(float(rng.uniform(*TALL)), laser.height + 0.1)


def draw_obstacle(rng: np.random.Generator, perception: Perception, cx: float, cy: float,
              size: Range, p_circle: float, p_hole: float, laser: LaserParams,
              yaw: float | None = None) -> tuple[str, dict[str, Any], float]:
    """(kind, scenario dict without id, bounding radius [m]) of one obstacle at (cx, cy)."""
    sx, sy = rng.uniform(*size, size=2)
    yaw = float(rng.uniform(0.0, math.pi)) if yaw is None else yaw
    seen_by_human = perception != "laser"
    if perception == "human" and rng.uniform() < p_hole:
        verts = box_vertices(cx, cy, sx, sy, yaw)
        return "hole", {"type": "hole", "vertices": verts, "perceived_by_human": True}, \
            0.5 * math.hypot(sx, sy)
    height = draw_height(rng, perception, laser)
    if rng.uniform() < p_circle:
        r = 0.5 * float(sx)
        return "circle", {"type": "circle", "center": [cx, cy], "radius": r, "height": height,
                          "perceived_by_human": seen_by_human}, r
    return "box", {"type": "polygon", "vertices": box_vertices(cx, cy, sx, sy, yaw),
                   "height": height, "perceived_by_human": seen_by_human}, \
        0.5 * math.hypot(sx, sy)


def draft_world(obstacles: list[dict[str, Any]]) -> World:
    """A world of draft obstacles (validated through the scenario model)."""
    sc = scenario_from_dict({"name": "draft", "goal": [0.0, 0.0, 0.0], "obstacles": obstacles})
    return sc.build_world()


def _route_length(start: Sequence[float], route: Sequence[Sequence[float]]) -> float:
    pts = np.array([start[:2], *route], dtype=float)
    return float(np.sum(np.hypot(*np.diff(pts, axis=0).T)))


def finish_scene(name: str, description: str, start: Sequence[float], goal: Sequence[float],
            obstacles: list[dict[str, Any]], route: list[Sequence[float]],
            sp: SceneParams) -> Scenario | None:
    """The validated scenario, or None if its routes fail the checks."""
    doc_obstacles = [dict(ob) for ob in obstacles]
    world = draft_world(doc_obstacles)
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


def segment_distance(px: float, py: float, a: Sequence[float], b: Sequence[float]) -> float:
    """Distance [m] from (px, py) to the segment from a to b."""
    ax, ay, bx, by = float(a[0]), float(a[1]), float(b[0]), float(b[1])
    ex, ey = bx - ax, by - ay
    t = min(1.0, max(0.0, ((px - ax) * ex + (py - ay) * ey) / max(ex * ex + ey * ey, 1e-12)))
    return math.hypot(px - ax - t * ex, py - ay - t * ey)


def draw_scene(rng: np.random.Generator, p: Any, name: str, kind: str, draw: Any) -> Scenario:
    """Draw until a draft passes the checks; the driver's route is planned here."""
    sp = p.scene
    for attempt in range(sp.max_tries):
        d = draw(rng, p)
        if p.driver == "straight":
            route: list[Sequence[float]] | None = d.line[1:]
        else:
            human = draft_world([ob for ob in d.obstacles if ob["perceived_by_human"]])
            route = plan_route(human, sp.platform, d.start, d.goal, RouteParams(sp.clearance))
        if route is None:
            continue
        if d.jitter is not None:  # the person starts facing (about) along their first leg
            (x, y, _), (wx, wy) = d.start, route[0]
            d.start = (x, y, math.atan2(wy - y, wx - x) + d.jitter)
        # The module's name before it moved up (mpcshare.generate): kept, since the text
        # is in every scene file written, and a sweep keys its trials by the file's hash.
        desc = (f"{d.what} (mpcshare.world.generate, {p.driver} driver): "
                f"{count_text(d.counts)}; drawn at attempt {attempt + 1}")
        sc = finish_scene(name, desc, d.start, d.goal, d.obstacles, list(route), sp)
        if sc is not None:
            return sc
    raise GenerationError(
        f"no valid {kind} in {sp.max_tries} draws: the parameters leave no room")


def half_diagonal(sp: SceneParams) -> float:
    """Half the platform's diagonal [m]: the radius its footprint can turn in."""
    return 0.5 * math.hypot(sp.platform.width, sp.platform.length)


def count_text(counts: dict[str, int]) -> str:
    """The obstacles' counts as the scene's description says them."""
    if not counts:
        return "no obstacles"
    return ", ".join(f"{v} {k.replace('_', ' ')}" for k, v in sorted(counts.items()))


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
