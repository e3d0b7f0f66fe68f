"""Random corridors: straight or L-shaped, of walls, with doorways and obstacles inside."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from pydantic import ConfigDict

from mpcshare.generate.scene import (
    Draft,
    Range,
    SceneParams,
    box_vertices,
    check_ranges,
    draw_height,
    draw_perception,
    draw_scene,
    half_diagonal,
)
from mpcshare.param_types import Frac, Pos
from mpcshare.scenario import Scenario

WALL = 0.1  # [m] thickness of corridor walls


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
    p_laser: Frac = 0.5
    p_human: Frac = 0.25
    p_hole: Frac = 0.5
    p_block: Frac = 0.7
    end_room: Pos = 1.5
    driver: Literal["route", "straight"] = "route"
    scene: SceneParams = SceneParams()

    def __post_init__(self) -> None:
        check_ranges(self)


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
    return draw_scene(rng, params, name, "corridor", _draw_corridor)


def _wall(a: Sequence[float], b: Sequence[float], outward: Sequence[float]) -> dict[str, Any]:
    """A wall polygon from a to b [m], ``WALL`` thick on the ``outward`` side."""
    ox, oy = outward[0] * WALL, outward[1] * WALL
    verts = [[a[0], a[1]], [b[0], b[1]], [b[0] + ox, b[1] + oy], [a[0] + ox, a[1] + oy]]
    return {"type": "polygon", "vertices": verts, "height": 2.0, "perceived_by_human": True}


_Leg = tuple[tuple[float, float], tuple[float, float], float]


def _corridor_layout(rng: np.random.Generator,
                     p: CorridorParams) -> tuple[float, Draft, list[_Leg]]:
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
    d = Draft(start=(0.0, 0.0, 0.0), goal=goal, line=centre,
               what=f"Random {shape} corridor {w:.2f} m wide")
    for i, (a, b, out) in enumerate(walls):
        d.obstacles.append({"id": f"wall{i + 1}", **_wall(a, b, out)})
    return w, d, legs


def _draw_corridor(rng: np.random.Generator, p: CorridorParams) -> Draft:
    sp = p.scene
    half_diag = half_diagonal(sp)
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
                    "wall_length": h - 0.5 * dw + WALL, "height": 2.0,
                    "perceived_by_human": True, "thickness": WALL})
    # Obstacles inside, against a wall, away from the start, the goal and the doorways.
    n = int(rng.integers(p.n_obstacles[0], p.n_obstacles[1] + 1))
    for _ in range(n):
        perception = draw_perception(rng, p.p_laser, p.p_human)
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
            verts = box_vertices(cx, cy, sx, sy, th)
            if perception == "human" and rng.uniform() < p.p_hole:
                d.add("hole", perception, {"type": "hole", "perceived_by_human": True,
                                           "vertices": verts})
            else:
                d.add("box", perception, {"type": "polygon", "vertices": verts,
                                          "height": draw_height(rng, perception, sp.laser),
                                          "perceived_by_human": perception != "laser"})
            taken.append((cx, cy))
            break
    return d
