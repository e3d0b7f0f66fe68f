"""World queries: footprint collision per obstacle type, holes, clearance, perception views."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mpcshare.scenario import load_scenario
from mpcshare.world import (
    Circle,
    Doorway,
    GridMap,
    Hole,
    OccupancyGrid,
    Polygon,
    Wall,
    World,
)

CM = 0.01


def box(cx, cy, w=0.5, h=0.5, th=0.0):
    """Counter-clockwise corners of a w x h rectangle centred at (cx, cy), rotated by th."""
    c, s = math.cos(th), math.sin(th)
    loc = np.array([[w, h], [-w, h], [-w, -h], [w, -h]]) / 2
    return np.column_stack((cx + c * loc[:, 0] - s * loc[:, 1], cy + s * loc[:, 0] + c * loc[:, 1]))


def grid_world(obstacle_id="g"):
    # One occupied cell block: x in [2.0, 2.5], y in [-0.5, 0.5] (0.1 m cells, origin (0, -1)).
    occ = np.zeros((20, 40), bool)
    occ[5:15, 20:25] = True
    grid = OccupancyGrid.from_occupied(occ, 0.1, (0.0, -1.0, 0.0))
    return World([GridMap(id=obstacle_id, yaml="-")], grids={obstacle_id: grid})


# Each case: a world whose obstacle has a face at x = 2.0 facing -x, spanning y in [-0.5, 0.5].
FACE_WORLDS = {
    "circle": lambda: World([Circle(id="o", center=(2.5, 0.0), radius=0.5)]),
    "polygon": lambda: World(
        [Polygon(id="o", vertices=[(2, -0.5), (3, -0.5), (3, 0.5), (2, 0.5)])]
    ),
    "wall": lambda: World([Wall(id="o", start=(2.0, -0.5), end=(2.0, 0.5))]),
    "doorway": lambda: World([Doorway(id="o", pose=(2.0, 0.8, 0.0), width=0.6, wall_length=1.0)]),
    "doorway-thick": lambda: World(
        [Doorway(id="o", pose=(2.05, 0.8, 0.0), width=0.6, wall_length=1.0, thickness=0.1)]
    ),
    "grid": lambda: grid_world("o"),
}


@pytest.mark.parametrize("kind", sorted(FACE_WORLDS))
def test_footprint_touching_collides_and_one_cm_apart_does_not(kind):
    world = FACE_WORLDS[kind]()
    # A 0.5 m square whose right side is at x = 2.0 (touching), or 1 cm short of it.
    touching = box(1.75, 0.0)
    apart = box(1.75 - CM, 0.0)
    assert world.collides(touching) == "o"
    assert world.clearance(touching) == 0.0
    assert world.collides(apart) is None
    assert world.clearance(apart) == pytest.approx(CM, abs=1e-9)
    # Orientation of the corners does not matter.
    assert world.collides(touching[::-1]) == "o"
    assert world.collides(apart[::-1]) is None


@pytest.mark.parametrize("kind", ["circle", "polygon", "grid"])
def test_footprint_deep_inside_a_solid_obstacle_collides(kind):
    world = {
        "circle": lambda: World([Circle(id="o", center=(0.0, 0.0), radius=3.0)]),
        "polygon": lambda: World([Polygon(id="o", vertices=[(-3, -3), (3, -3), (3, 3), (-3, 3)])]),
        "grid": lambda: World(
            [GridMap(id="o", yaml="-")],
            grids={"o": OccupancyGrid.from_occupied(np.ones((60, 60), bool), 0.1, (-3, -3, 0))},
        ),
    }[kind]()
    fp = box(0.3, -0.2, th=0.4)
    assert world.collides(fp) == "o"
    assert world.clearance(fp) == 0.0


def test_obstacle_inside_the_footprint_collides():
    big = box(0.0, 0.0, 4.0, 4.0)
    for ob in [Circle(id="o", center=(0.5, 0.5), radius=0.2),
               Polygon(id="o", vertices=[(0, 0), (0.3, 0), (0.3, 0.3)]),
               Wall(id="o", start=(-1, -1), end=(1, 0.5))]:
        assert World([ob]).collides(big) == "o"


def test_a_segment_crossing_the_footprint_collides():
    w = World([Wall(id="o", start=(-5.0, -5.0), end=(5.0, 5.0))])
    assert w.collides(box(0.0, 0.0, 0.2, 0.2)) == "o"
    assert w.clearance(box(0.0, 0.0, 0.2, 0.2)) == 0.0


def test_first_obstacle_in_declaration_order_is_reported():
    obs = [Circle(id="a", center=(5, 5), radius=0.1), Wall(id="b", start=(0, -1), end=(0, 1)),
           Circle(id="c", center=(0, 0), radius=0.1)]
    assert World(obs).collides(box(0, 0)) == "b"
    assert World(obs[::-1]).collides(box(0, 0)) == "c"


def test_low_obstacles_still_collide_but_holes_do_not():
    low = Polygon(id="curb", vertices=[(1, -1), (1.2, -1), (1.2, 1), (1, 1)], height=0.05)
    hole = Hole(id="h", vertices=[(-1, -1), (0, -1), (0, 1), (-1, 1)])
    w = World([low, hole])
    assert w.collides(box(1.0, 0.0)) == "curb"
    assert w.collides(box(-0.5, 0.0)) is None


def test_hole_at_reports_the_hole_under_any_point():
    holes = [Hole(id="B", vertices=[(1.25, -0.25), (1.75, -0.25), (1.75, 0.25), (1.25, 0.25)]),
             Hole(id="L", vertices=[(3, 0), (5, 0), (5, 2), (4, 1), (3, 2)])]  # non-convex
    w = World(holes)
    assert w.hole_at(np.array([[1.5, 0.0]])) == "B"
    assert w.hole_at(np.array([[0.0, 0.0], [1.7, 0.2]])) == "B"
    assert w.hole_at(np.array([[1.5, 0.26], [1.24, 0.0]])) is None
    assert w.hole_at(np.array([[4.0, 0.5]])) == "L"
    assert w.hole_at(np.array([[4.0, 1.5]])) is None  # in the notch of the non-convex hole
    assert w.hole_at(np.array([[3.2, 1.5]])) == "L"
    assert World([]).hole_at(np.array([[0.0, 0.0]])) is None


def test_clearance_is_analytic():
    # Square footprint of side 0.5 at the origin; a circle of radius 0.3 at (2, 0).
    w = World([Circle(id="c", center=(2.0, 0.0), radius=0.3)])
    assert w.clearance(box(0, 0)) == pytest.approx(2.0 - 0.25 - 0.3, abs=1e-12)
    # Circle off the diagonal: nearest footprint point is the corner (0.25, 0.25).
    w = World([Circle(id="c", center=(1.0, 1.0), radius=0.2)])
    assert w.clearance(box(0, 0)) == pytest.approx(math.hypot(0.75, 0.75) - 0.2, abs=1e-12)
    # A wall x + y = 2: the corner (0.25, 0.25) is |0.5 - 2| / sqrt(2) away.
    w = World([Wall(id="w", start=(2.0, 0.0), end=(0.0, 2.0))])
    assert w.clearance(box(0, 0)) == pytest.approx(1.5 / math.sqrt(2), abs=1e-12)
    # A rotated footprint (45 deg) facing a wall x = 1: its corner reaches 0.25 sqrt(2).
    w = World([Wall(id="w", start=(1.0, -5.0), end=(1.0, 5.0))])
    assert w.clearance(box(0, 0, th=math.pi / 4)) == pytest.approx(1 - 0.25 * math.sqrt(2))
    assert World([]).clearance(box(0, 0)) == math.inf


def test_doorway_passes_a_narrower_footprint_and_stops_a_wider_one():
    door = World([Doorway(id="D", pose=(6.2, 0.0, 0.0), width=0.65, wall_length=1.5)])
    assert door.collides(box(6.2, 0.0, 0.65, 0.63)) is None
    assert door.clearance(box(6.2, 0.0, 0.65, 0.63)) == pytest.approx(0.01, abs=1e-9)
    assert door.collides(box(6.2, 0.0, 0.65, 0.67)) == "D"


def test_views_of_the_paper_world():
    sc = load_scenario("paper-obstacles")
    w = sc.build_world()
    assert w.ids == ("B", "C", "D")
    assert w.human_view().ids == ("B", "D")  # C is declared unseen by the human
    assert w.visible_to_laser(sc.laser.height).ids == ("C", "D")  # the hole B never is
    assert w.visible_to_laser(1.0).ids == ("D",)  # C is 0.6 m tall
    assert w.obstacle("C").height == 0.6
    # The human's world has no C: a footprint on C collides only in the real world.
    on_c = box(3.5, 0.0)
    assert w.collides(on_c) == "C" and w.human_view().collides(on_c) is None
    assert w.hole_at(np.array([[1.5, 0.0]])) == "B"


def test_duplicate_ids_are_rejected():
    with pytest.raises(ValueError):
        World([Circle(id="a", center=(0, 0), radius=1), Circle(id="a", center=(3, 0), radius=1)])


def _sample_boundary(poly, n=400):
    nxt = np.roll(poly, -1, axis=0)
    t = np.linspace(0, 1, n, endpoint=False)[:, None, None]
    return (poly + t * (nxt - poly)).reshape(-1, 2)


world_st = st.lists(
    st.one_of(
        st.tuples(st.just("c"), st.floats(-3, 3), st.floats(-3, 3), st.floats(0.05, 0.8)),
        st.tuples(st.just("w"), st.floats(-3, 3), st.floats(-3, 3), st.floats(-3, 3),
                  st.floats(-3, 3)),
    ),
    min_size=1, max_size=6,
)


def _build(items):
    obs = []
    for i, it in enumerate(items):
        if it[0] == "c":
            obs.append(Circle(id=f"o{i}", center=(it[1], it[2]), radius=it[3]))
        else:
            obs.append(Wall(id=f"o{i}", start=(it[1], it[2]), end=(it[3], it[4])))
    return World(obs)


@settings(max_examples=60, deadline=None)
@given(world_st, st.floats(-2, 2), st.floats(-2, 2), st.floats(-math.pi, math.pi))
def test_collides_iff_zero_clearance_and_clearance_matches_sampled_boundaries(items, x, y, th):
    world = _build(items)
    fp = box(x, y, 0.65, 0.55, th)
    hit = world.collides(fp)
    clr = world.clearance(fp)
    assert (hit is not None) == (clr == 0.0)
    if hit is None:
        # Sampled distance from the footprint's boundary is an upper bound, within the
        # sampling step of the true minimum (obstacle-to-footprint distance is attained on
        # the footprint's boundary when they do not overlap).
        pts = _sample_boundary(fp)
        sampled = float(world.distance(pts).min())
        step = 0.65 / 400
        assert clr <= sampled + 1e-9
        assert clr >= sampled - step


@pytest.mark.parametrize("reverse", [False, True])
def test_diagonal_wall_near_a_corner_is_separated_by_its_own_normal(reverse):
    # The wall x + y = 0.5 + 0.01 sqrt(2) is 1 cm from the corner (0.25, 0.25) of the square
    # footprint: only the wall's normal separates them (both footprint axes overlap it).
    c = 0.5 + CM * math.sqrt(2)
    a, b = (c + 2.0, -2.0), (-2.0, c + 2.0)
    w = World([Wall(id="w", start=b if reverse else a, end=a if reverse else b)])
    assert w.collides(box(0, 0)) is None
    assert w.clearance(box(0, 0)) == pytest.approx(CM, abs=1e-9)
    w2 = World([Wall(id="w", start=(2.5, -2.0), end=(-2.0, 2.5))])  # x + y = 0.5: touches
    assert w2.collides(box(0, 0)) == "w"
