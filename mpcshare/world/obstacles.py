"""Obstacles of the world, as declared in a scenario file.

Positive obstacles (circles, polygons, wall segments, doorways) stand on the ground with a
height; negative obstacles (holes, drop-offs) are areas with no floor, and nothing of them
crosses the laser's scan plane. Physics decides what the laser sees (a surface crossing the
scan plane); the human's perception is declared per obstacle (``perceived_by_human``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Annotated, Any, Literal

from pydantic import ConfigDict, Field

from mpcshare.param_types import NonNeg, Pos
from mpcshare.world._geometry import polygon_problem

Point = tuple[float, float]

#: What a positive obstacle's surface does to the laser (``laser_return``): ``diffuse``
#: returns every beam (the default, the paper's); ``dark`` (low reflectance: black paint,
#: fabric) and ``glass`` (transparent or specular) lose beams with the probabilities of the
#: scenario's ``laser.dark_dropout`` and ``laser.glass_dropout``.
LaserReturn = Literal["diffuse", "dark", "glass"]

#: Most vertices of one polygon or hole (each is an edge the laser and the world test).
MAX_VERTICES = 1000


def id_problem(ob_id: str) -> str | None:
    """Why a string cannot be an obstacle id, or None.

    An id names an obstacle in a dotted key (``obstacles.door.width``), where a number
    means the obstacle's index: so an id is not empty, not a number, and has no dot, space
    or control character.
    """
    if not ob_id:
        return "an obstacle id must not be empty"
    if ob_id.isdigit():
        return (f"an obstacle id must not be a number ({ob_id!r}): obstacles.N addresses "
                "the N-th obstacle, so give it a name")
    if len(ob_id) > 64:
        return "an obstacle id is at most 64 characters"
    if any(ch == "." or ch.isspace() or not ch.isprintable() for ch in ob_id):
        return f"an obstacle id has no dot, space or control character, got {ob_id!r}"
    return None


def shape_problem(ob: Any) -> tuple[str, str] | None:
    """(field, why) an obstacle read from a file is not a sound shape, or None.

    A polygon or hole must be simple with a positive area
    (:func:`~mpcshare.world._geometry.polygon_problem`), a wall must have length. (Code may
    build degenerate shapes: the world handles them; a file that does is a mistake.)
    """
    if isinstance(ob, Polygon | Hole):
        problem = polygon_problem(ob.vertices)  # type: ignore[arg-type]
        if problem is not None:
            return "vertices", problem
    if isinstance(ob, Wall) and tuple(ob.start) == tuple(ob.end):
        return "end", "a wall needs two different end points (zero length)"
    return None

Vertices = Annotated[list[Point], Field(min_length=3, max_length=MAX_VERTICES)]


@dataclass(frozen=True)
class Circle:
    """A cylinder: centre (x, y) in [m], radius in [m], height in [m].

    Every positive obstacle also says who perceives it (``perceived_by_human``) and what
    its surface does to the laser (``laser_return``, :data:`LaserReturn`).
    """

    __pydantic_config__ = ConfigDict(extra="forbid")
    id: str
    center: Point
    radius: Pos
    type: Literal["circle"] = "circle"
    height: Pos = 1.0
    perceived_by_human: bool = True
    laser_return: LaserReturn = "diffuse"


@dataclass(frozen=True)
class Polygon:
    """A prism over a simple polygon (vertices in [m], either orientation), height in [m]."""

    __pydantic_config__ = ConfigDict(extra="forbid")
    id: str
    vertices: Vertices
    type: Literal["polygon"] = "polygon"
    height: Pos = 1.0
    perceived_by_human: bool = True
    laser_return: LaserReturn = "diffuse"


@dataclass(frozen=True)
class Wall:
    """A thin wall segment from ``start`` to ``end`` in [m], height in [m]."""

    __pydantic_config__ = ConfigDict(extra="forbid")
    id: str
    start: Point
    end: Point
    type: Literal["wall"] = "wall"
    height: Pos = 1.0
    perceived_by_human: bool = True
    laser_return: LaserReturn = "diffuse"


@dataclass(frozen=True)
class Doorway:
    """Two wall segments on one line leaving a gap of ``width`` [m].

    ``pose`` = (x, y, theta): the gap's centre and the direction of passage in [m, m, rad];
    the walls run perpendicular to theta, each ``wall_length`` [m] long from the gap's edge.
    ``thickness`` [m] is the walls' depth along the passage: 0 (the default) makes each wall a
    segment on the line through the gap's centre; a positive thickness makes it a rectangle
    centred on that line (the gap stays ``width`` wide).
    """

    __pydantic_config__ = ConfigDict(extra="forbid")
    id: str
    pose: tuple[float, float, float]
    width: Pos
    type: Literal["doorway"] = "doorway"
    wall_length: Pos = 1.0
    height: Pos = 2.0
    perceived_by_human: bool = True
    laser_return: LaserReturn = "diffuse"
    thickness: NonNeg = 0.0

    def walls(self) -> tuple[tuple[Point, Point], tuple[Point, Point]]:
        """The two walls' centre lines ((start, end), (start, end)) in [m].

        Each starts at the gap's edge and runs ``wall_length`` away from the gap; the first
        is on the left of the direction of passage.
        """
        x, y, th = self.pose
        nx, ny = -math.sin(th), math.cos(th)
        h, far = self.width / 2, self.width / 2 + self.wall_length
        left = ((x + nx * h, y + ny * h), (x + nx * far, y + ny * far))
        right = ((x - nx * h, y - ny * h), (x - nx * far, y - ny * far))
        return left, right

    def wall_polygons(self) -> list[list[Point]]:
        """The two walls as rectangles (4 vertices each, counter-clockwise) in [m].

        Only meaningful for ``thickness > 0``; with zero thickness the rectangles are flat.
        """
        _, _, th = self.pose
        tx, ty = 0.5 * self.thickness * math.cos(th), 0.5 * self.thickness * math.sin(th)
        out = []
        for (ax, ay), (bx, by) in self.walls():
            quad = [(ax - tx, ay - ty), (bx - tx, by - ty), (bx + tx, by + ty), (ax + tx, ay + ty)]
            # Make it counter-clockwise whichever way the wall runs.
            area2 = sum(
                quad[i][0] * quad[(i + 1) % 4][1] - quad[(i + 1) % 4][0] * quad[i][1]
                for i in range(4)
            )
            out.append(quad if area2 >= 0 else quad[::-1])
        return out


@dataclass(frozen=True)
class Hole:
    """A negative obstacle: a polygon with no floor (a hole, a drop-off), vertices in [m].

    ``depth`` [m] is informative only: a hole is below the ground, so it never crosses the
    laser's scan plane and the laser never sees it.
    """

    __pydantic_config__ = ConfigDict(extra="forbid")
    id: str
    vertices: Vertices
    type: Literal["hole"] = "hole"
    depth: Pos = 0.3
    perceived_by_human: bool = True


@dataclass(frozen=True)
class GridMap:
    """An occupancy grid in the ROS map_server convention (YAML + PGM), as positive obstacles.

    ``yaml`` is a path relative to the scenario file (or a name in the package's
    ``scenarios/maps/``); occupied cells become obstacles of ``height`` [m].
    """

    __pydantic_config__ = ConfigDict(extra="forbid")
    id: str
    yaml: str
    type: Literal["map"] = "map"
    height: Pos = 1.0
    perceived_by_human: bool = True
    laser_return: LaserReturn = "diffuse"


Obstacle = Annotated[
    Circle | Polygon | Wall | Doorway | Hole | GridMap, Field(discriminator="type")
]
