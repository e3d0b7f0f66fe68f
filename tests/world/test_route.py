"""Routes for the footprint: the exact clearance check, and the search that uses it."""

from __future__ import annotations

import math

import pytest

from mpcshare.execution.params import PlatformParams
from mpcshare.scenario import load_scenario
from mpcshare.world import Circle, Hole, Polygon, Wall, World
from mpcshare.world.route import RouteParams, plan_route, route_clearance, route_poses

PL = PlatformParams(width=0.55, length=0.65)


def test_clearance_beside_a_parallel_wall_is_the_gap_to_the_footprint_side():
    # A wall along y = 1 from x = -1 to 5; driving (0, 0) -> (4, 0) along +x: the footprint's
    # left side is at y = 0.275, so the least gap is 1 - 0.275 = 0.725 m.
    w = World([Wall(id="w", start=(-1.0, 1.0), end=(5.0, 1.0))])
    assert route_clearance(w, PL, (0.0, 0.0, 0.0), [(4.0, 0.0)]) == pytest.approx(0.725)


def test_turning_on_the_spot_sweeps_the_corners():
    # A wall 0.4 m ahead of the centre (0.075 m in front of the bumper): driving away
    # backwards is not what route_poses does; it turns to face (0, -3) first, and the
    # turning footprint's corners (0.426 m from the centre) reach the wall.
    w = World([Wall(id="w", start=(0.4, -2.0), end=(0.4, 2.0))])
    assert route_clearance(w, PL, (0.0, 0.0, 0.0), [(0.0, 0.0)]) == pytest.approx(0.075)
    assert route_clearance(w, PL, (0.0, 0.0, 0.0), [(0.0, -3.0)]) == 0.0


def test_route_poses_turn_by_the_shorter_way_then_drive():
    poses = route_poses((0.0, 0.0, 0.0), [(0.0, 1.0)], RouteParams(turn_step=math.radians(45)))
    assert poses[:3, 2] == pytest.approx([0.0, math.pi / 4, math.pi / 2])
    assert poses[-1] == pytest.approx([0.0, 1.0, math.pi / 2])


def test_a_hole_counts_as_solid_for_the_route():
    hole = Hole(id="h", vertices=[(1.8, -0.5), (2.2, -0.5), (2.2, 0.5), (1.8, 0.5)])
    w = World([hole])
    assert w.clearance([[1.9, -0.1], [2.1, -0.1], [2.1, 0.1], [1.9, 0.1]]) == math.inf  # not solid
    assert route_clearance(w, PL, (0.0, 0.0, 0.0), [(4.0, 0.0)]) == 0.0
    route = plan_route(w, PL, (0.0, 0.0, 0.0), (4.0, 0.0))
    assert route is not None
    assert route_clearance(w, PL, (0.0, 0.0, 0.0), route) >= RouteParams().clearance


def test_plan_goes_round_what_blocks_the_line():
    w = World([Circle(id="c", center=(2.0, 0.0), radius=0.4),
               Polygon(id="p", vertices=[(3.5, 0.3), (4.0, 0.3), (4.0, 2.0), (3.5, 2.0)])])
    route = plan_route(w, PL, (0.0, 0.0, 0.0), (6.0, 0.0))
    assert route is not None and route[-1] == (6.0, 0.0)
    assert route_clearance(w, PL, (0.0, 0.0, 0.0), route) >= 0.1
    assert route_clearance(w, PL, (0.0, 0.0, 0.0), [(6.0, 0.0)]) == 0.0  # straight: hits


def test_no_route_out_of_a_closed_room():
    walls = [Wall(id=f"w{i}", start=a, end=b) for i, (a, b) in enumerate([
        ((-1, -1), (1, -1)), ((1, -1), (1, 1)), ((1, 1), (-1, 1)), ((-1, 1), (-1, -1))])]
    assert plan_route(World(walls), PL, (0.0, 0.0, 0.0), (3.0, 0.0)) is None


def test_a_doorway_is_passed_when_it_leaves_the_clearance_and_not_otherwise():
    # paper-doorway's 0.65 m gap leaves 0.05 m a side to the 0.55 m platform: with 0.1 m
    # clearance asked and the doorway's wall closed off by a room, there is no route; at
    # 0.9 m (0.175 m a side) the route goes through the gap.
    corners = [(-1.0, -1.0), (3.0, -1.0), (3.0, 4.0), (-1.0, 4.0)]
    room = [Wall(id=f"room{i}", start=corners[i], end=corners[(i + 1) % 4]) for i in range(4)]
    for width, passes in ((0.65, False), (0.9, True)):
        sc = load_scenario("paper-doorway", [f"obstacles.door.width={width}"])
        closed = World([*sc.build_world().obstacles, *room])
        route = plan_route(closed, PL, sc.start, sc.goal)
        assert (route is not None) == passes
        if passes:
            assert route_clearance(closed, PL, sc.start, route) >= 0.1
