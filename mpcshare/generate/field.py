"""Random obstacle fields: boxes and cylinders scattered between a start and a goal."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Annotated, Literal

import numpy as np
from pydantic import ConfigDict, Field

from mpcshare.generate.scene import (
    Draft,
    Range,
    SceneParams,
    check_ranges,
    draw_obstacle,
    draw_perception,
    draw_scene,
    half_diagonal,
)
from mpcshare.param_types import Frac, NonNeg, Pos
from mpcshare.scenario import Scenario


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
    width: Pos = 4.0
    goal_offset: NonNeg = 0.5
    heading_jitter: Annotated[float, Field(ge=0, le=math.pi)] = 0.3
    n_obstacles: tuple[int, int] = (3, 8)
    size: Range = (0.2, 0.6)
    p_circle: Frac = 0.4
    p_laser: Frac = 0.4
    p_human: Frac = 0.25
    p_hole: Frac = 0.5
    on_line: Frac = 0.6
    line_spread: NonNeg = 0.3
    keep_out: NonNeg = 0.5
    gap: NonNeg = 0.05
    driver: Literal["route", "straight"] = "route"
    scene: SceneParams = SceneParams()

    def __post_init__(self) -> None:
        check_ranges(self)


def generate_field(rng: np.random.Generator, params: FieldParams = FieldParams(),
                   name: str = "field") -> Scenario:
    """A random obstacle field (see :class:`FieldParams`), as a validated scenario.

    Raises
    ------
    GenerationError
        If no draw passes the checks in ``params.scene.max_tries`` attempts.
    """
    return draw_scene(rng, params, name, "field", _draw_field)


def _draw_field(rng: np.random.Generator, p: FieldParams) -> Draft:
    sp = p.scene
    half_diag = half_diagonal(sp)
    length = float(rng.uniform(*p.length))
    gy = float(rng.uniform(-p.goal_offset, p.goal_offset))
    head = math.atan2(gy, length)
    jitter = float(rng.uniform(-p.heading_jitter, p.heading_jitter))
    start = (0.0, 0.0, head + jitter)
    goal = (length, gy, head)
    d = Draft(start=start, goal=goal, line=[start[:2], goal[:2]],
               what=f"Random field from (0, 0) to ({length:.2f}, {gy:.2f})", jitter=jitter)
    n = int(rng.integers(p.n_obstacles[0], p.n_obstacles[1] + 1))
    placed: list[tuple[float, float, float]] = []
    for _ in range(n):
        perception = draw_perception(rng, p.p_laser, p.p_human)
        for _try in range(20):
            if perception == "laser" and rng.uniform() < p.on_line:
                t = float(rng.uniform(0.25, 0.85))
                off = float(rng.uniform(-p.line_spread, p.line_spread))
                cx = t * length - off * math.sin(head)
                cy = t * gy + off * math.cos(head)
            else:
                cx = float(rng.uniform(0.0, length))
                cy = float(rng.uniform(-0.5 * p.width, 0.5 * p.width))
            kind, body, rad = draw_obstacle(rng, perception, cx, cy, p.size, p.p_circle,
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
