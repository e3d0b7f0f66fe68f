r"""Two-perception scenes: a hazard only the person sees beside the laser's detour (issue 21).

The reason for shared control is that the person and the laser each see what the other
misses. Each scene puts the two blind spots next to each other:

* an obstacle only the **laser** sees (``laser_box1``: tall, not perceived by the person)
  stands on the person's way, its centre ``obstacle_offset`` off the person's line *away*
  from the hazard, so the gap on the hazard's side is the nearer one: the side a VFH-type
  detour prefers (as in ``paper-limitation``, where C stands 1 cm right of the path);
* a **hazard** only the person sees, on that side (``side``: left or right): a ``hole``, a
  ``drop-off`` (a long strip with no floor, along the way), a ``stairwell`` (a large deep
  hole) or a ``kerb`` (a low box under the laser's scan plane). ``placement = "beside"``
  puts it alongside the detour (its near edge ``edge`` from the line, long along the way);
  ``"across"`` puts it in the detour's lane (near edge ``edge_across``, short, centred by the
  obstacle). Nothing of it crosses the scan plane: the laser never sees it.

Layouts (``layout``): ``open`` floor; a straight ``corridor``; a ``doorway`` across a
corridor, the obstacle just before or just after it; an ``L`` corridor (one quarter turn,
left or right), the pair on the second leg past the corner or on the first before it. In
an L, with probability ``p_corner_cut`` the person **cuts the inside corner**: their route
passes ``corner_margin`` beyond the half width plus the clearance from the inner corner's
two walls, and their pure pursuit cuts it further.

The **person** drives their own plan in the world as they perceive it: the line through
the layout (the laser-only obstacle is not in their world, so the line runs through it),
with pure pursuit at ``lookahead``, and they watch for the hazard (``human.dangers`` is its
outline, ``avoid_distance`` > 0): when the platform's path as they see it going meets it,
they steer away with ``avoid_turn`` of full deflection (:mod:`mpcshare.human.model`). The
strength and look-ahead of that reaction, the pursuit's look-ahead and the margin are drawn
per scene.

Checks, as the other kinds (:func:`~mpcshare.generate.scene.finish_scene`): the person's route keeps
``scene.clearance`` from what they perceive, and some route with that clearance exists
through the whole world (the laser-only obstacle and the hazard included: a collaboration
that keeps off both exists). With ``check_passable`` (the default) a draw is kept only if the
person alone, in their own world (without the laser-only obstacle), reaches the goal on seed
0 (with the scene's tremor): the study's denominator, checked again there. A draw that fails
is drawn again (up to ``scene.max_tries``).

Randomness only from the :class:`numpy.random.Generator` passed in: the same state gives the
same scene; :func:`mpcshare.sweep.scenes.write_scenes` names scene ``i`` of seed ``S``
``two-perception-S-i``, drawn from ``default_rng(S).spawn(n)[i]``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from pydantic import ConfigDict

from mpcshare.generate.scene import (
    GenerationError,
    SceneParams,
    box_vertices,
    finish_scene,
    human_world,
)
from mpcshare.param_types import Frac
from mpcshare.runspec import RunSpec
from mpcshare.scenario import Scenario, scenario_from_dict

__all__ = ["HAZARDS", "LAYOUTS", "Leg", "Pair", "TwoPerceptionParams", "draw_choices",
           "draw_pair", "generate_two_perception", "passable_alone", "scene_tags"]

Range = tuple[float, float]
LAYOUTS = ("open", "corridor", "doorway", "L")
HAZARDS = ("hole", "drop-off", "stairwell", "kerb")
_WALL = 0.1  # [m] wall thickness
_TALL = 0.8  # [m] the laser-only obstacle's height (the scan plane is lower)
_DEPTH = {"hole": 0.3, "drop-off": 0.5, "stairwell": 3.0}  # [m], informative only


@dataclass(frozen=True)
class TwoPerceptionParams:
    """What a two-perception scene is drawn from (every range uniform, in [m] unless said).

    Attributes
    ----------
    layout : {"open", "corridor", "doorway", "L", "any"}
        The floor (see the module docstring); ``any``: each with even odds.
    hazard : {"hole", "drop-off", "stairwell", "kerb", "any"}
        What only the person sees.
    placement : {"beside", "across", "any"}
        The hazard alongside the detour, or in its lane.
    side : {"left", "right", "any"}
        The hazard's side of the person's line (the laser-only obstacle is offset the other
        way).
    approach : (float, float)
        Route distance from the start (or from the corner, in an L's second leg) to the
        laser-only obstacle.
    beyond : (float, float)
        Distance from the obstacle to the goal along the line.
    obstacle_size : (float, float)
        Sides of the laser-only box.
    obstacle_offset : (float, float)
        Its centre's offset from the line, away from the hazard.
    edge : (float, float)
        A ``beside`` hazard's near edge from the line.
    edge_across : (float, float)
        An ``across`` hazard's near edge from the line.
    corridor_width : (float, float)
        Clear width of corridors (wall face to wall face).
    door_width : (float, float)
        Gap of a doorway.
    kerb_height : (float, float)
        Height of a kerb (below the scan plane's 0.35 m).
    lookahead : (float, float)
        The person's pure-pursuit look-ahead.
    avoid_turn : (float, float)
        The reaction's turn deflection (fraction of full, the strength).
    avoid_distance : (float, float)
        How far along the platform's path the person watches for the hazard.
    avoid_margin : (float, float)
        Margin the person adds each side of the footprint when judging the path.
    p_corner_cut : float
        In an L: probability that the person cuts the inside corner.
    corner_margin : (float, float)
        A corner-cutter's route passes this far beyond half width plus clearance from the
        inner corner's walls.
    check_passable : bool
        Keep only scenes the person alone passes in their own world (seed 0).
    scene : SceneParams
        Platform, laser, speed, tremor, clearance, timing, tries.
    """

    __pydantic_config__ = ConfigDict(extra="forbid")
    layout: Literal["open", "corridor", "doorway", "L", "any"] = "any"
    hazard: Literal["hole", "drop-off", "stairwell", "kerb", "any"] = "any"
    placement: Literal["beside", "across", "any"] = "any"
    side: Literal["left", "right", "any"] = "any"
    approach: Range = (2.0, 3.0)
    beyond: Range = (1.8, 2.6)
    obstacle_size: Range = (0.25, 0.45)
    obstacle_offset: Range = (0.01, 0.10)
    edge: Range = (0.42, 0.70)
    edge_across: Range = (0.38, 0.46)
    corridor_width: Range = (2.2, 2.8)
    door_width: Range = (0.85, 1.0)
    kerb_height: Range = (0.08, 0.2)
    lookahead: Range = (0.6, 1.4)
    avoid_turn: Range = (0.3, 1.0)
    avoid_distance: Range = (0.5, 1.5)
    avoid_margin: Range = (0.02, 0.10)
    p_corner_cut: Frac = 0.5
    corner_margin: Range = (0.0, 0.15)
    check_passable: bool = True
    scene: SceneParams = SceneParams(max_tries=40)

    def __post_init__(self) -> None:
        for name, value in vars(self).items():
            if isinstance(value, tuple) and not 0 <= value[0] <= value[1]:
                raise ValueError(f"{name}: need 0 <= low <= high, got {value}")


class Leg:
    """A straight stretch of the way: origin (x, y) [m], heading [rad]; (s, l) -> world.

    ``s`` runs along the heading, ``l`` to its left.
    """

    def __init__(self, x: float, y: float, heading: float) -> None:
        self.x, self.y, self.h = x, y, heading
        self.c, self.s = math.cos(heading), math.sin(heading)

    def at(self, s: float, lat: float) -> tuple[float, float]:
        """The world point (x, y) [m] at ``s`` along and ``lat`` left."""
        return (self.x + s * self.c - lat * self.s, self.y + s * self.s + lat * self.c)

    def box(self, s0: float, s1: float, l0: float, l1: float) -> list[list[float]]:
        """The rectangle s in [s0, s1], l in [l0, l1] as world vertices."""
        (cx, cy) = self.at(0.5 * (s0 + s1), 0.5 * (l0 + l1))
        return box_vertices(cx, cy, abs(s1 - s0), abs(l1 - l0), self.h)


def _pick(rng: np.random.Generator, value: str, options: tuple[str, ...]) -> str:
    return options[int(rng.integers(len(options)))] if value == "any" else value


def _u(rng: np.random.Generator, r: Range) -> float:
    return float(rng.uniform(*r))


@dataclass
class _Layout:
    """A drawn floor: walls, the person's line, the leg the pair stands on, and text."""

    start: tuple[float, float, float]
    goal: tuple[float, float, float]
    route: list[tuple[float, float]]
    leg: Leg
    s_obstacle: float  # along ``leg``
    half_width: float  # the corridor's (inf on open floor)
    obstacles: list[dict[str, Any]]
    what: str
    driver: str = "line"  # or "corner-cut"


def _walls(leg: Leg, s0: float, s1: float, half: float, prefix: str,
           sides: tuple[int, ...] = (1, -1)) -> list[dict[str, Any]]:
    """Corridor walls along ``leg`` from s0 to s1, faces ``half`` from the line."""
    out = []
    for i, sgn in enumerate(sides):
        lo, hi = sorted((sgn * half, sgn * (half + _WALL)))
        out.append({"id": f"{prefix}{i + 1}", "type": "polygon", "height": 2.0,
                    "perceived_by_human": True, "vertices": leg.box(s0, s1, lo, hi)})
    return out


def _end_wall(leg: Leg, s: float, half: float, name: str) -> dict[str, Any]:
    return {"id": name, "type": "polygon", "height": 2.0, "perceived_by_human": True,
            "vertices": leg.box(s, s + _WALL, -half - _WALL, half + _WALL)}


def _straight(rng: np.random.Generator, p: TwoPerceptionParams, layout: str) -> _Layout:
    leg = Leg(0.0, 0.0, 0.0)
    s_ob = _u(rng, p.approach)
    length = s_ob + _u(rng, p.beyond)
    obstacles: list[dict[str, Any]] = []
    half = math.inf
    what = "open floor"
    if layout in ("corridor", "doorway"):
        half = 0.5 * _u(rng, p.corridor_width)
        end = length + 1.2
        obstacles += _walls(leg, -0.8, end, half, "wall")
        obstacles += [_end_wall(leg, end, half, "wall_end"),
                      _end_wall(leg, -0.8 - _WALL, half, "wall_back")]
        what = f"straight corridor {2 * half:.2f} m wide"
    if layout == "doorway":
        # The doorway 1.6-2.4 m before or after the obstacle, across the corridor.
        gap = min(_u(rng, p.door_width), 2 * half - 0.2)
        s_door = s_ob + (1.0 if rng.uniform() < 0.5 else -1.0) * float(rng.uniform(1.6, 2.4))
        obstacles.append({"id": "door1", "type": "doorway", "pose": [s_door, 0.0, 0.0],
                          "width": gap, "wall_length": half - 0.5 * gap + _WALL,
                          "height": 2.0, "perceived_by_human": True, "thickness": _WALL})
        what += f", a {gap:.2f} m doorway at x = {s_door:.2f} m"
    return _Layout((0.0, 0.0, 0.0), (length, 0.0, 0.0), [(length, 0.0)], leg, s_ob, half,
                   obstacles, what)


def _corner(rng: np.random.Generator, p: TwoPerceptionParams) -> _Layout:
    """An L corridor: leg 1 along +x to the corner, leg 2 to the left (+y) or right (-y)."""
    half = 0.5 * _u(rng, p.corridor_width)
    turn = 1.0 if rng.uniform() < 0.5 else -1.0
    on_second = rng.uniform() < 0.5
    l1 = (_u(rng, p.approach) + 1.2 + half) if not on_second else float(rng.uniform(2.0, 3.0))
    l2 = (_u(rng, p.approach) + _u(rng, p.beyond)) if on_second else float(rng.uniform(2.0, 3.0))
    cx = l1
    leg1, leg2 = Leg(0.0, 0.0, 0.0), Leg(cx, 0.0, turn * 0.5 * math.pi)
    # Walls: leg 1's outer wall runs past the corner, its inner one stops at leg 2's face.
    obstacles = [
        {"id": "wall1", "type": "polygon", "height": 2.0, "perceived_by_human": True,
         "vertices": leg1.box(-0.8, cx + half + _WALL, *sorted((-turn * half,
                                                                -turn * (half + _WALL))))},
        {"id": "wall2", "type": "polygon", "height": 2.0, "perceived_by_human": True,
         "vertices": leg1.box(-0.8, cx - half, *sorted((turn * half, turn * (half + _WALL))))},
    ]
    end = l2 + 1.2
    # Leg 2's walls: the inner one (on the turn's side, l = turn * half) from leg 1's inner
    # wall on, the outer one from leg 1's outer wall.
    obstacles += _walls(leg2, half, end, half, "wall_inner", (int(turn),))
    obstacles += _walls(leg2, -half - _WALL, end, half, "wall_outer", (-int(turn),))
    obstacles += [_end_wall(leg2, end, half, "wall_end"),
                  _end_wall(leg1, -0.8 - _WALL, half, "wall_back")]
    goal_xy = leg2.at(l2, 0.0)
    route: list[tuple[float, float]] = [(cx, 0.0), goal_xy]
    what = f"L corridor {2 * half:.2f} m wide, turning {'left' if turn > 0 else 'right'}"
    driver = "line"
    if rng.uniform() < p.p_corner_cut:
        sp = p.scene
        m = 0.5 * sp.platform.width + sp.clearance + _u(rng, p.corner_margin)
        # The inner corner is at (cx - half, turn * half); the waypoint m from both walls.
        route = [(cx - half + m, turn * (half - m)), goal_xy]
        what += f", the person cutting the inside corner ({m:.2f} m from its walls)"
        driver = "corner-cut"
    # The pair stands on a leg of the person's route (a corner-cutter's legs are slanted).
    (ax, ay), (bx, by) = ((0.0, 0.0), route[0]) if not on_second else (route[0], route[1])
    leg = Leg(ax, ay, math.atan2(by - ay, bx - ax))
    span = math.hypot(bx - ax, by - ay)
    s_ob = span - _u(rng, p.beyond) if on_second else span - 1.2 - half
    return _Layout((0.0, 0.0, 0.0), (goal_xy[0], goal_xy[1], turn * 0.5 * math.pi), route,
                   leg, s_ob, half, obstacles,
                   what + (", the pair past the corner" if on_second else
                           ", the pair before the corner"), driver)


def _hazard(rng: np.random.Generator, p: TwoPerceptionParams, leg: Leg, s: float,
            wall: float, kind: str, placement: str, side: float,
            ob_half: float) -> dict[str, Any] | None:
    """The person-only hazard's scenario dict (no id), or None if it does not fit.

    ``s`` is the obstacle's place along ``leg``; ``wall`` the corridor's half width (the
    hazard stops at the wall face; inf on open floor).
    """
    e = _u(rng, p.edge if placement == "beside" else p.edge_across)
    if kind == "drop-off":
        s0, s1 = s - float(rng.uniform(1.0, 2.0)), s + float(rng.uniform(0.8, 1.8))
        width = float(rng.uniform(0.6, 1.2))
    elif kind == "stairwell":
        s0 = s - float(rng.uniform(0.3, 0.8))
        s1 = s0 + float(rng.uniform(1.2, 2.0))
        width = float(rng.uniform(0.9, 1.4))
    elif kind == "hole":
        a = float(rng.uniform(0.4, 0.9))
        c = s + float(rng.uniform(-0.1, 0.4))
        s0, s1 = c - 0.5 * a, c + 0.5 * a
        width = float(rng.uniform(0.4, 0.8))
    else:  # kerb: a low box along the way
        s0 = s - float(rng.uniform(0.5, 1.5))
        s1 = s + float(rng.uniform(0.5, 1.5))
        width = float(rng.uniform(0.15, 0.4))
    if placement == "across" and kind != "kerb":
        # In the detour's lane: short along the way, centred by the obstacle.
        mid, half_len = 0.5 * (s0 + s1), min(0.5 * (s1 - s0), max(ob_half + 0.3, 0.35))
        s0, s1 = mid - half_len, mid + half_len
    far = min(e + width, wall - 0.02)
    if far - e < 0.1:
        return None
    verts = leg.box(s0, s1, *sorted((side * e, side * far)))
    if kind == "kerb":
        return {"type": "polygon", "vertices": verts, "perceived_by_human": True,
                "height": _u(rng, p.kerb_height)}
    return {"type": "hole", "vertices": verts, "perceived_by_human": True,
            "depth": _DEPTH[kind]}


@dataclass(frozen=True)
class Pair:
    """A laser-only box and a person-only hazard beside its nearer detour, and the person.

    Attributes
    ----------
    obstacles : list of dict
        ``laser_box1`` and ``human_<kind>1`` as scenario obstacles.
    human : dict
        The person's ``lookahead``, ``avoid_turn``, ``avoid_distance``, ``avoid_margin``
        (their ``dangers`` are the hazard's outline, set when the scene is finished).
    text : str
        What was drawn, for a description.
    """

    obstacles: list[dict[str, Any]]
    human: dict[str, float]
    text: str


def draw_pair(rng: np.random.Generator, p: TwoPerceptionParams, leg: Leg, s: float,
              wall: float, kind: str, placement: str, side: float) -> Pair | None:
    """The box at ``s`` along ``leg`` leaning away from ``side``, the hazard on ``side``.

    ``side`` is +1 (the hazard left of the leg) or -1; ``wall`` the corridor's half width
    (inf on open floor). None if the hazard does not fit between the line and the wall.
    """
    a, b = (float(v) for v in rng.uniform(*p.obstacle_size, size=2))
    off = _u(rng, p.obstacle_offset)
    box = leg.box(s - 0.5 * a, s + 0.5 * a, -side * off - 0.5 * b, -side * off + 0.5 * b)
    hazard = _hazard(rng, p, leg, s, wall, kind, placement, side, 0.5 * a)
    if hazard is None:
        return None
    obstacles = [{"id": "laser_box1", "type": "polygon", "vertices": box, "height": _TALL,
                  "perceived_by_human": False},
                 {"id": f"human_{kind.replace('-', '')}1", **hazard}]
    human = {"lookahead": _u(rng, p.lookahead), "avoid_turn": _u(rng, p.avoid_turn),
             "avoid_distance": _u(rng, p.avoid_distance),
             "avoid_margin": _u(rng, p.avoid_margin)}
    text = (f"a laser-only box {a:.2f} x {b:.2f} m {off:.2f} m "
            f"{'right' if side > 0 else 'left'} of the person's line, a {kind} only the "
            f"person sees {placement} the detour on the {'left' if side > 0 else 'right'}; "
            f"the person reacts with {human['avoid_turn']:.2f} of full turn, watching "
            f"{human['avoid_distance']:.2f} m ahead (pursuit look-ahead "
            f"{human['lookahead']:.2f} m)")
    return Pair(obstacles, human, text)


def draw_choices(rng: np.random.Generator, p: TwoPerceptionParams) -> tuple[str, str, float]:
    """(hazard kind, placement, side +1 left / -1 right), each drawn where ``any``."""
    kind = _pick(rng, p.hazard, HAZARDS)
    placement = _pick(rng, p.placement, ("beside", "across"))
    side = {"left": 1.0, "right": -1.0}.get(_pick(rng, p.side, ("left", "right")), 1.0)
    return kind, placement, side


def _draw(rng: np.random.Generator, p: TwoPerceptionParams) -> tuple[dict[str, Any], str] | None:
    """One draft: (the parts of the scenario document, its description), or None."""
    layout = _pick(rng, p.layout, LAYOUTS)
    kind, placement, side = draw_choices(rng, p)
    lay = _corner(rng, p) if layout == "L" else _straight(rng, p, layout)
    pair = draw_pair(rng, p, lay.leg, lay.s_obstacle, lay.half_width, kind, placement, side)
    if pair is None:
        return None
    tags = f"[{layout} {kind} {placement} {'left' if side > 0 else 'right'} {lay.driver}]"
    desc = f"Two perceptions {tags}, {lay.what}: {pair.text}"
    return {"start": lay.start, "goal": lay.goal, "route": lay.route,
            "obstacles": [*lay.obstacles, *pair.obstacles], "human": pair.human,
            "layout": layout}, desc


def scene_tags(scenario: Scenario) -> dict[str, str]:
    """What a two-perception scene was drawn as, from its description's ``[...]`` tags.

    Returns ``layout``, ``hazard``, ``placement``, ``side`` and ``driver`` (``line`` or
    ``corner-cut``); empty for a scenario that is not one.
    """
    text = scenario.description or ""
    if not text.startswith("Two perceptions [") or "]" not in text:
        return {}
    words = text[len("Two perceptions ["):text.index("]")].split()
    keys = ("layout", "hazard", "placement", "side", "driver")
    return dict(zip(keys, words, strict=True)) if len(words) == len(keys) else {}


def passable_alone(scenario: Scenario, seed: int = 0) -> bool:
    """Whether the person alone, in their own world (:func:`human_world`), reaches the goal."""
    res = RunSpec(human_world(scenario), mode="human", seed=seed).make_loop().run()
    return res.termination == "goal"


def generate_two_perception(rng: np.random.Generator,
                            params: TwoPerceptionParams = TwoPerceptionParams(),
                            name: str = "two-perception") -> Scenario:
    """A two-perception scene (see the module docstring), as a validated scenario.

    Raises
    ------
    GenerationError
        If no draw passes the checks in ``params.scene.max_tries`` attempts.
    """
    sp = params.scene
    for attempt in range(sp.max_tries):
        draft = _draw(rng, params)
        if draft is None:
            continue
        parts, desc = draft
        sc = finish_scene(name, f"{desc}; drawn at attempt {attempt + 1}", parts["start"],
                     parts["goal"], parts["obstacles"], parts["route"], sp)
        if sc is None:
            continue
        doc = sc.model_dump(mode="json")
        doc["human"].update(parts["human"])
        sc = scenario_from_dict(doc)
        if params.check_passable and not passable_alone(sc):
            continue
        return sc
    raise GenerationError(
        f"no valid two-perception scene in {sp.max_tries} draws: the parameters leave no room")
