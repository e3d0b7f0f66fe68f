"""The simulated LMS200: analytic ranges, what the laser can and cannot see, noise, methods."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, example, given, settings
from hypothesis import strategies as st

from mpcshare.scenario import load_scenario
from mpcshare.world import (
    Circle,
    Doorway,
    GridMap,
    Hole,
    Laser,
    OccupancyGrid,
    Polygon,
    Wall,
    World,
    lms200,
)

EXACT = lms200(noise_std=0.0, mount_x=0.0)


def scan_of(obstacles, pose=(0.0, 0.0, 0.0), params=EXACT, **kw):
    return Laser(params, World(obstacles, **kw)).scan(pose)


def test_lms200_preset_has_361_beams_from_minus_to_plus_90_degrees():
    p = lms200()
    laser = Laser(p, World([]))
    s = laser.scan((0.0, 0.0, 0.0))
    assert laser.n_beams == 361 and len(s.ranges) == 361
    assert s.angles[0] == pytest.approx(-math.pi / 2, abs=1e-12)
    assert s.angles[-1] == pytest.approx(math.pi / 2, abs=1e-12)
    assert s.angle_max == pytest.approx(math.pi / 2, abs=1e-12)
    assert s.angle_increment == pytest.approx(math.radians(0.5))
    assert s.range_max == 8.191
    assert np.allclose(np.diff(s.angles), math.radians(0.5))


def test_lms200_overrides_are_validated():
    assert lms200(noise_std=0.02).noise_std == 0.02
    with pytest.raises(ValueError):
        lms200(range_max=-1.0)


def test_empty_world_gives_no_return_inf():
    s = scan_of([])
    assert np.all(np.isposinf(s.ranges))
    assert not s.valid().any()


@pytest.mark.parametrize("phi", [0.0, 0.3, -0.7, 1.2])
@pytest.mark.parametrize("d", [1.0, 2.5])
def test_wall_reads_d_over_cos_of_beam_angle(phi, d):
    # The wall's line is {p : p . n = d}, n = (cos phi, sin phi); 40 m long, centred on the
    # foot of the perpendicular from the scanner.
    n = np.array([math.cos(phi), math.sin(phi)])
    t = np.array([-n[1], n[0]])
    foot = d * n
    wall = Wall(id="w", start=tuple(foot - 20 * t), end=tuple(foot + 20 * t))
    s = scan_of([wall])
    rel = s.angles - phi
    expect = d / np.cos(rel)
    hits = (np.cos(rel) > 0) & (expect <= s.range_max)
    assert hits.sum() > 50
    assert np.allclose(s.ranges[hits], expect[hits], rtol=0, atol=1e-9)
    # Beams that would meet the line beyond range_max (or never) read +inf.
    assert np.all(np.isposinf(s.ranges[~hits & (np.abs(expect - s.range_max) > 1e-6)]))


@pytest.mark.parametrize(("cx", "cy", "r"), [(3.0, 0.0, 0.5), (2.0, 1.5, 0.3), (1.0, -4.0, 1.0)])
def test_circle_centre_beam_reads_d_minus_r_and_chords_are_analytic(cx, cy, r):
    D = math.hypot(cx, cy)
    bearing = math.atan2(cy, cx)
    s = scan_of([Circle(id="c", center=(cx, cy), radius=r)])
    beta = s.angles - bearing
    sin_b = np.sin(beta)
    meets = (np.abs(D * sin_b) < r - 1e-9) & (np.cos(beta) > 0)
    expect = D * np.cos(beta) - np.sqrt(np.maximum(r * r - (D * sin_b) ** 2, 0.0))
    assert meets.sum() >= 3
    assert np.allclose(s.ranges[meets], expect[meets], atol=1e-9)
    assert np.all(np.isposinf(s.ranges[~meets & (np.abs(np.abs(D * sin_b) - r) > 1e-6)]))
    # A beam pointing exactly at the centre reads D - r.
    laser = Laser(EXACT, World([Circle(id="c", center=(cx, cy), radius=r)]))
    s2 = laser.scan((0.0, 0.0, bearing))
    assert s2.ranges[180] == pytest.approx(D - r, abs=1e-12)


def test_hole_is_invisible_to_the_laser():
    hole = Hole(id="B", vertices=[(1, -1), (2, -1), (2, 1), (1, 1)])
    s = scan_of([hole])
    assert np.all(np.isposinf(s.ranges))
    assert Laser(EXACT, World([hole])).world.ids == ()


def test_obstacle_below_the_scan_plane_is_invisible_and_a_taller_one_is_seen():
    low = Polygon(id="low", vertices=[(1, -1), (1.5, -1), (1.5, 1), (1, 1)], height=0.2)
    tall = Polygon(id="tall", vertices=[(3, -1), (3.5, -1), (3.5, 1), (3, 1)], height=0.5)
    s = scan_of([low, tall], params=lms200(noise_std=0.0, mount_x=0.0, height=0.35))
    assert s.ranges[180] == pytest.approx(3.0)  # through the low box to the tall one
    # Exactly at the plane's height does not cross it.
    at = Polygon(id="at", vertices=[(1, -1), (1.5, -1), (1.5, 1), (1, 1)], height=0.35)
    assert np.all(np.isposinf(scan_of([at]).ranges))


def test_mount_offset_moves_the_scanner_ahead_along_the_heading():
    th = 0.6
    wall_d = 3.0  # wall perpendicular to the heading, 3 m ahead of the platform's centre
    n = np.array([math.cos(th), math.sin(th)])
    t = np.array([-n[1], n[0]])
    x0 = np.array([1.0, 2.0])
    foot = x0 + wall_d * n
    wall = Wall(id="w", start=tuple(foot - 10 * t), end=tuple(foot + 10 * t))
    laser = Laser(lms200(noise_std=0.0, mount_x=0.25), World([wall]))
    s = laser.scan((x0[0], x0[1], th))
    assert s.pose == pytest.approx((1.0 + 0.25 * n[0], 2.0 + 0.25 * n[1], th))
    assert s.ranges[180] == pytest.approx(wall_d - 0.25, abs=1e-12)


def test_a_return_below_range_min_is_minus_inf():
    wall = Wall(id="w", start=(0.03, -1.0), end=(0.03, 1.0))
    s = scan_of([wall])
    assert np.isneginf(s.ranges[180])
    assert not s.valid()[180]


def test_noise_is_reproducible_with_a_seed_and_has_the_stated_std():
    wall = Wall(id="w", start=(2.0, -10.0), end=(2.0, 10.0))
    laser = Laser(lms200(noise_std=0.01, mount_x=0.0), World([wall]))
    exact = laser.scan((0.0, 0.0, 0.0)).ranges  # no rng: no noise
    a = laser.scan((0.0, 0.0, 0.0), np.random.default_rng(7)).ranges
    b = laser.scan((0.0, 0.0, 0.0), np.random.default_rng(7)).ranges
    c = laser.scan((0.0, 0.0, 0.0), np.random.default_rng(8)).ranges
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    rng = np.random.default_rng(0)
    fin = np.isfinite(exact)
    err = np.concatenate([laser.scan((0, 0, 0), rng).ranges[fin] - exact[fin] for _ in range(60)])
    assert len(err) > 10_000
    assert abs(err.mean()) < 3 * 0.01 / math.sqrt(len(err))
    assert err.std() == pytest.approx(0.01, rel=0.03)


def test_paper_obstacles_laser_sees_c_and_d_but_not_the_hole_b():
    sc = load_scenario("paper-obstacles")
    laser = Laser(sc.laser, sc.build_world())
    assert laser.world.ids == ("C", "D")
    # From just before B facing +x the first return is C's face at x = 3.3.
    s = laser.scan((1.0, 0.0, 0.0))
    assert s.ranges[180] == pytest.approx(3.3 - 1.0 - sc.laser.mount_x, abs=1e-9)


def test_doorway_walls_are_seen_and_the_gap_is_open():
    door = Doorway(id="D", pose=(3.0, 0.0, 0.0), width=0.8, wall_length=2.0)
    s = scan_of([door])
    assert np.isposinf(s.ranges[180])  # straight through the gap
    off = np.abs(np.tan(s.angles)) * 3.0  # lateral offset where a beam meets x = 3
    wall = (np.cos(s.angles) > 0) & (off > 0.4 + 1e-6) & (off < 2.4 - 1e-6)
    assert np.allclose(s.ranges[wall], 3.0 / np.cos(s.angles[wall]), atol=1e-9)


def test_thick_doorway_walls_show_their_front_face():
    door = Doorway(id="D", pose=(3.0, 0.0, 0.0), width=0.8, wall_length=2.0, thickness=0.1)
    s = scan_of([door])
    off = np.abs(np.tan(s.angles)) * 2.95
    wall = (np.cos(s.angles) > 0) & (off > 0.4 + 1e-6) & (off < 2.4 - 1e-6)
    assert np.allclose(s.ranges[wall], 2.95 / np.cos(s.angles[wall]), atol=1e-9)


def _grid_block(lo, hi, res=0.1, origin=(0.0, 0.0, 0.0), shape=(60, 60)):
    """A grid whose occupied cells fill the world rectangle lo..hi exactly."""
    occ = np.zeros(shape, bool)
    c0, r0 = round((lo[0] - origin[0]) / res), round((lo[1] - origin[1]) / res)
    c1, r1 = round((hi[0] - origin[0]) / res), round((hi[1] - origin[1]) / res)
    occ[r0:r1, c0:c1] = True
    return OccupancyGrid.from_occupied(occ, res, origin)


def test_grid_wall_is_read_at_the_analytic_distance():
    # Occupied cells x in [3.0, 3.2], y in [-2, 2]: a wall whose face is at x = 3.
    grid = _grid_block((3.0, -2.0), (3.2, 2.0), origin=(0.0, -3.0, 0.0))
    ob = GridMap(id="g", yaml="(in memory)")
    s = scan_of([ob], grids={"g": grid})
    a = s.angles
    face = (np.cos(a) > 0) & (np.abs(3.0 * np.tan(a)) < 2.0 - 1e-6)
    assert face.sum() > 50
    assert np.allclose(s.ranges[face], 3.0 / np.cos(a[face]), atol=1e-9)


@pytest.mark.parametrize("yaw", [0.0, 0.4])
def test_grid_block_reads_like_the_same_polygon(yaw):
    # The block spans grid-frame (2.0, 1.5)..(2.7, 2.3) m from the grid's origin corner.
    grid = _grid_block((1.0, 0.5), (1.7, 1.3), origin=(-1.0, -1.0, yaw))
    c, s_ = math.cos(yaw), math.sin(yaw)
    local = np.array([[2.0, 1.5], [2.7, 1.5], [2.7, 2.3], [2.0, 2.3]])
    verts = np.column_stack((-1 + c * local[:, 0] - s_ * local[:, 1],
                             -1 + s_ * local[:, 0] + c * local[:, 1]))
    poly = Polygon(id="p", vertices=[tuple(v) for v in verts])
    for pose in [(0.0, 0.0, 0.5), (3.0, 3.0, -2.4), (0.9, -0.4, 1.6)]:
        a = scan_of([GridMap(id="g", yaml="-")], pose, grids={"g": grid}).ranges
        b = scan_of([poly], pose).ranges
        assert np.array_equal(np.isinf(a), np.isinf(b))
        fin = np.isfinite(a)
        assert fin.any()
        assert np.allclose(a[fin], b[fin], atol=1e-9)


def _random_world(rng, n_seg=60, n_circ=5):
    obs = []
    for i in range(n_seg):
        p = rng.uniform(-6, 6, 2)
        q = p + rng.uniform(-1.5, 1.5, 2)
        obs.append(Wall(id=f"w{i}", start=tuple(p), end=tuple(q)))
    for i in range(n_circ):
        obs.append(Circle(id=f"c{i}", center=tuple(rng.uniform(-6, 6, 2)),
                          radius=float(rng.uniform(0.1, 0.8))))
    occ = rng.random((40, 40)) < 0.05
    obs.append(GridMap(id="g", yaml="-"))
    return World(obs, grids={"g": OccupancyGrid.from_occupied(occ, 0.1, (-2.0, -2.0, 0.3))})


def test_dense_and_span_raycasting_agree():
    rng = np.random.default_rng(3)
    world = _random_world(rng)
    dense = Laser(EXACT, world, method="dense")
    span = Laser(EXACT, world, method="span")
    full = Laser(lms200(noise_std=0.0, mount_x=0.0, angle_min=-math.pi,
                        angle_max=math.pi - math.radians(0.5)), world, method="span")
    full_dense = Laser(full.params, world, method="dense")
    for _ in range(20):
        pose = (*rng.uniform(-4, 4, 2), rng.uniform(-4, 4))
        a, b = dense.scan(pose).ranges, span.scan(pose).ranges
        assert np.array_equal(a, b) or np.allclose(a, b, atol=1e-12, rtol=0)
        c, d = full.scan(pose).ranges, full_dense.scan(pose).ranges
        assert np.allclose(c, d, atol=1e-12, rtol=0)


def _world_of_circles(data):
    return [Circle(id=f"c{i}", center=(x, y), radius=r) for i, (x, y, r) in enumerate(data)]


circles_st = st.lists(
    st.tuples(st.floats(-6, 6), st.floats(-6, 6), st.floats(0.05, 1.0)), min_size=1, max_size=6
)


#: Below this distance in [m] between a beam's line and tangency to a circle, the beam grazes
#: it: the discriminant b^2 - (|w|^2 - r^2) ~ 2 r margin is then within rounding (~1e-13 for
#: coordinates of a few metres) of 0, so the two frames may disagree on hit or miss, and a
#: miss shows whatever lies behind. Beyond 1e-9 m rounding moves a range by < 1e-8 m.
GRAZE = 1e-9


def _ambiguous_beams(circles, pose, params=EXACT):
    """(n,) mask: the beam grazes a circle ahead, or its exact range is at a range limit."""
    ox, oy, th = pose
    laser = Laser(params, World(_world_of_circles(circles)))
    a = th + laser.angles
    dx, dy = np.cos(a), np.sin(a)
    out = np.zeros(len(a), dtype=bool)
    for cx, cy, r in circles:
        wx, wy = cx - ox, cy - oy
        ahead = dx * wx + dy * wy > 0.0
        out |= ahead & (np.abs(np.abs(dx * wy - dy * wx) - r) < GRAZE)
    true = laser.true_ranges(pose)
    for limit in (params.range_min, params.range_max):
        out |= np.abs(true - limit) < GRAZE
    return out


@settings(max_examples=40, deadline=None)
@given(circles_st, st.floats(-math.pi, math.pi), st.floats(-3, 3), st.floats(-3, 3),
       st.floats(-math.pi, math.pi))
# Beam 12 grazes the first circle and meets the second behind it: one frame reads the first
# (1.129 m), the other misses it and reads the second (1.964 m). Both are finite, so the
# claim as first stated ("at most 2 beams flip between hit and miss") failed here.
@example([(-0.04911917910240507, -1.1405411487726407, 0.16806911267458574),
          (0.2748219282890681, -2.614755985754418, 0.6648300359955376)],
         -0.7308754819569288, 0.0, 0.0, 0.0)
def test_rotating_a_circle_world_and_the_scanner_together_leaves_ranges_unchanged(
    circles, phi, x, y, th
):
    # A scanner on (or in) a circle is ill-posed: rounding decides inside or outside.
    assume(all(math.hypot(cx - x, cy - y) > r + 1e-6 for cx, cy, r in circles))
    c, s = math.cos(phi), math.sin(phi)
    rot = [(c * cx - s * cy, s * cx + c * cy, r) for cx, cy, r in circles]
    pose_b = (c * x - s * y, s * x + c * y, th + phi)
    a = scan_of(_world_of_circles(circles), (x, y, th)).ranges
    b = scan_of(_world_of_circles(rot), pose_b).ranges
    # Every beam that neither grazes a circle nor ends at a range limit reads the same in
    # both frames: the same kind (hit, +inf, -inf) and the same range to rounding.
    clear = ~(_ambiguous_beams(circles, (x, y, th)) | _ambiguous_beams(rot, pose_b))
    assert np.array_equal(np.isfinite(a[clear]), np.isfinite(b[clear]))
    assert np.array_equal(a[clear & ~np.isfinite(a)], b[clear & ~np.isfinite(a)])
    both = clear & np.isfinite(a)
    assert np.allclose(a[both], b[both], rtol=0, atol=1e-7)


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1), st.floats(0.0, 0.02))
def test_no_range_below_the_distance_to_the_nearest_obstacle_and_hits_lie_on_surfaces(seed, std):
    rng = np.random.default_rng(seed)
    world = _random_world(rng, n_seg=15, n_circ=4)
    laser = Laser(lms200(noise_std=std, mount_x=0.1), world)
    pose = (*rng.uniform(-5, 5, 2), rng.uniform(-4, 4))
    sp = laser.scanner_pose(pose)
    nearest = float(world.visible_to_laser(laser.params.height).distance(np.array([sp[:2]]))[0])
    s = laser.scan(pose, rng)
    r = s.ranges[np.isfinite(s.ranges)]
    assert np.all(r >= nearest - 6 * std - 1e-9)
    if std == 0.0:
        hits = s.hit_points()
        if len(hits):
            assert world.distance(hits).max() < 1e-8
