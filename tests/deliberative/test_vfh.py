"""VFH (Borenstein & Koren 1991) and VFH+ (Ulrich & Borenstein 1998) on synthetic scans."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from mpcshare.deliberative import VFH, CertaintyGrid, VFHParams
from mpcshare.deliberative._sectors import sector_of, valleys
from mpcshare.deliberative.vfh import smooth_histogram
from mpcshare.deliberative.vfhplus import (
    binary_histogram,
    candidate_directions,
    enlarged_histogram,
    masked_histogram,
)
from mpcshare.world.scan import LaserScan

METHODS = ["vfh", "vfh+"]
FULL = (-math.pi, math.pi - math.radians(0.5))  # a 360 deg synthetic scanner


def room(gap, side, front=1.2, half=1.2, back=-1.0):
    """A closed room round the origin; its front wall x = front has a door on one side."""
    g0, g1 = gap
    segs = [((back, -half), (front, -half)), ((back, half), (front, half)),
            ((back, -half), (back, half))]
    if side > 0:
        segs += [((front, -half), (front, g0)), ((front, g1), (front, half))]
    else:
        segs += [((front, -half), (front, -g1)), ((front, -g0), (front, half))]
    return segs


def decide(scenes, params, pose, segments, target=0.0, fov=FULL, steps=3, r_turn=0.25,
           human=None):
    v = VFH(params)
    scan = scenes.cast(pose, segments, *fov)
    for _ in range(steps):
        res = v.step(scan, pose, target, human, r_turn)
    return res


# -- the paper-level claims ---------------------------------------------------------------


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("side", [1, -1])
@pytest.mark.parametrize("gap", [(0.2, 0.9), (0.3, 1.1)])
def test_vfh_picks_the_door_of_a_closed_room(scenes, method, side, gap):
    res = decide(scenes, VFHParams(method=method), (0.0, 0.0, 0.0), room(gap, side))
    assert not res.blocked
    lo, hi = sorted(side * math.atan2(g, 1.2) for g in gap)
    assert lo < res.direction < hi, math.degrees(res.direction)


@pytest.mark.parametrize("method", METHODS)
def test_a_room_without_a_door_is_blocked(scenes, method):
    walls = scenes.polygon([(-1.0, -1.1), (1.2, -1.1), (1.2, 1.1), (-1.0, 1.1)])
    res = decide(scenes, VFHParams(method=method), (0.03, -0.02, 0.3), walls)
    assert res.blocked and math.isnan(res.direction)
    assert res.masked.all()


@pytest.mark.parametrize("side", [1, -1])
def test_vfhplus_takes_the_gap_in_a_wall_seen_by_the_180_deg_laser(scenes, side):
    # A wall 1.2 m ahead with a 1 m gap; behind the laser nothing is known (free).
    gap = (0.3, 1.3) if side > 0 else (-1.3, -0.3)
    res = decide(scenes, VFHParams(), (0.05, 0.05, 0.0), scenes.wall_with_gap(1.2, *gap),
                 fov=(-math.pi / 2, math.pi / 2))
    lo, hi = sorted(math.atan2(g - 0.05, 1.15) for g in gap)
    assert lo < res.direction < hi


@pytest.mark.parametrize("method", METHODS)
def test_free_space_heads_for_the_target(scenes, method):
    res = decide(scenes, VFHParams(method=method), (0.3, 0.2, 0.1), [], target=0.7)
    assert res.direction == pytest.approx(0.7, abs=1e-12)
    assert not res.masked.any()


@pytest.mark.parametrize("method", METHODS)
def test_an_obstacle_straight_ahead_is_avoided_not_entered(scenes, method):
    box = scenes.polygon([(0.9, -0.2), (1.3, -0.2), (1.3, 0.2), (0.9, 0.2)])
    res = decide(scenes, VFHParams(method=method), (0.0, 0.0, 0.0), box, target=0.0)
    # The box spans +-12.5 deg from the robot: the chosen direction leaves it aside.
    assert abs(res.direction) > math.radians(20)
    assert res.masked[sector_of(0.0, 72)]


def test_the_human_term_breaks_a_left_right_tie_toward_the_human(scenes):
    # Mirror-symmetric scene (the grid's cell lattice is symmetric about y = 0): VFH+
    # without the human term is tied between left and right and takes the tie rule's side
    # whatever the human does; with mu_h > 0 it follows the human's side.
    box = scenes.polygon([(0.9, -0.3), (1.3, -0.3), (1.3, 0.3), (0.9, 0.3)])
    pose = (0.05, 0.0, 0.0)
    plain = [decide(scenes, VFHParams(), pose, box, human=h).direction
             for h in (0.4, -0.4)]
    assert plain[0] == plain[1]
    assert abs(plain[0]) > math.radians(20)
    for h in (0.4, -0.4):
        res = decide(scenes, VFHParams(mu_human=1.0), pose, box, human=h)
        assert np.sign(res.direction) == np.sign(h)
        assert abs(res.direction) == pytest.approx(abs(plain[0]), abs=1e-9)  # mirror images


# -- properties over random scans ---------------------------------------------------------


def random_scan(rng_ranges, pose, fov):
    n = len(rng_ranges)
    inc = (fov[1] - fov[0]) / (n - 1)
    return LaserScan(fov[0], fov[1], inc, 0.05, 8.191, np.asarray(rng_ranges, dtype=float),
                     pose=pose)


ranges_st = st.lists(st.one_of(st.floats(0.15, 2.5), st.just(math.inf)), min_size=90,
                     max_size=90)
# Positions inside cells, not on their boundaries (equivariance is exact off boundaries).
coord_st = st.builds(lambda i, f: 0.1 * (i + f), st.integers(-30, 30), st.floats(0.1, 0.9))


@settings(max_examples=60, deadline=None)
@given(ranges=ranges_st, x=coord_st, y=coord_st, th=st.floats(-math.pi, math.pi),
       target=st.floats(-math.pi, math.pi), r_turn=st.floats(0.0, 1.0),
       steps=st.integers(1, 3))
def test_vfhplus_never_picks_what_its_masked_histogram_forbids(ranges, x, y, th, target,
                                                                 r_turn, steps):
    v = VFH(VFHParams())
    scan = random_scan(ranges, (x, y, th), FULL)
    for _ in range(steps):
        res = v.step(scan, (x, y, th), target, None, r_turn)
    n = res.masked.size
    if res.blocked:
        assert res.masked.all()
    else:
        assert not res.masked[sector_of(res.direction, n)]
        for c in res.candidates:
            assert not res.masked[sector_of(float(c), n)]
    # The mask only ever adds blocked sectors to the binary histogram.
    assert np.all(res.masked | ~res.binary)


def rotate(p, k):
    c, s = [(1, 0), (0, 1), (-1, 0), (0, -1)][k % 4]
    return (c * p[0] - s * p[1], s * p[0] + c * p[1], p[2] + k * math.pi / 2)


@pytest.mark.parametrize("method", METHODS)
@settings(max_examples=40, deadline=None)
@given(ranges=ranges_st, x=coord_st, y=coord_st, th=st.floats(-math.pi, math.pi),
       target=st.floats(-math.pi, math.pi), k=st.integers(1, 3))
def test_rotating_scan_pose_and_target_rotates_the_direction(method, ranges, x, y, th,
                                                              target, k):
    # A quarter turn about the world origin maps the grid's cell lattice onto itself and
    # shifts the 72 sectors by 18 k: the whole decision must rotate with the scene.
    # A cell whose centre is seen from the platform exactly along a sector boundary (a row,
    # a column or a diagonal of the lattice through the platform: 0, 45, 90 degrees) is put
    # in one sector or its neighbour by the last bit of atan2, before and after the turn
    # alike; equivariance is exact only off those lines.
    fx, fy = (x / 0.1) % 1.0, (y / 0.1) % 1.0
    assume(min(abs(fx - 0.5), abs(fy - 0.5), abs(fx - fy), abs(fx + fy - 1.0)) > 1e-6)
    pose = (x, y, th)
    scanner = (x + 0.2 * math.cos(th), y + 0.2 * math.sin(th), th)
    fov = (-math.pi / 2, math.pi / 2)
    a, b = VFH(VFHParams(method=method)), VFH(VFHParams(method=method))
    ra = a.step(random_scan(ranges, scanner, fov), pose, target, None, 0.25)
    rb = b.step(random_scan(ranges, rotate(scanner, k), fov), rotate(pose, k),
                target + k * math.pi / 2, None, 0.25)
    assert ra.blocked == rb.blocked
    np.testing.assert_array_equal(np.roll(ra.masked, 18 * k), rb.masked)
    if not ra.blocked:
        turn = math.remainder(rb.direction - ra.direction - k * math.pi / 2, 2 * math.pi)
        assert abs(turn) < 1e-9


# -- the stages, one by one ---------------------------------------------------------------


@settings(max_examples=100, deadline=None)
@given(free=st.lists(st.booleans(), min_size=8, max_size=80))
def test_valleys_cover_exactly_the_free_sectors(free):
    f = np.array(free)
    n = f.size
    covered = np.zeros(n, dtype=int)
    for k_r, w in valleys(f):
        covered[(k_r + np.arange(w)) % n] += 1
        assert not f[(k_r - 1) % n] or w == n  # a run starts after a blocked sector
    np.testing.assert_array_equal(covered, f.astype(int))


def test_smoothing_spreads_a_spike_into_the_papers_triangle():
    h = np.zeros(72)
    h[3] = 11.0
    hs = smooth_histogram(h, 5)
    expect = np.zeros(72)
    for i in range(-5, 6):
        expect[(3 + i) % 72] = (6 - abs(i)) * 11.0 / 11.0
    np.testing.assert_allclose(hs, expect, atol=1e-12)
    assert hs.sum() == pytest.approx(h.sum() * 36 / 11)  # sum of weights / (2l + 1)


@settings(max_examples=60, deadline=None)
@given(cells=st.lists(st.tuples(st.floats(-1.6, 1.6), st.floats(-1.6, 1.6),
                                st.floats(0.1, 200.0)), min_size=1, max_size=40),
       r_rs=st.floats(0.0, 0.6))
def test_enlarged_histogram_equals_the_direct_definition(cells, r_rs):
    a = np.array(cells)
    dx, dy, m = a[:, 0], a[:, 1], a[:, 2]
    d = np.hypot(dx, dy)
    keep = d > 1e-6
    dx, dy, m, d = dx[keep], dy[keep], m[keep], d[keep]
    beta = np.arctan2(dy, dx)
    n = 72
    got = enlarged_histogram(beta, d, m, r_rs, n)
    gamma = np.arcsin(np.minimum(1.0, r_rs / d))
    for k in range(n):
        # Sector centre k alpha inside [beta - gamma, beta + gamma]; a centre on an
        # interval's end (to rounding) may count either way.
        diff = np.abs(np.mod(k * 2 * math.pi / n - beta + math.pi, 2 * math.pi) - math.pi)
        surely, maybe = m[diff <= gamma - 1e-9].sum(), m[diff <= gamma + 1e-9].sum()
        assert surely - 1e-9 <= got[k] <= maybe + 1e-9 * (1 + maybe)


def test_binary_histogram_has_hysteresis():
    h = np.array([0.0, 49.0, 75.0, 75.0, 101.0])
    prev = np.array([True, True, True, False, False])
    np.testing.assert_array_equal(binary_histogram(h, prev, 50.0, 100.0),
                                  [False, False, True, False, True])


def test_mask_blocks_the_side_of_a_cell_on_the_trajectory_circle():
    # Heading 0, r = 0.5: the right circle is centred at (0, -0.5). A cell at (0.5, -0.45)
    # is within r + r_rs of it: every direction right of its bearing (-42 deg) is
    # unreachable.
    free = np.zeros(72, dtype=bool)
    b = math.atan2(-0.45, 0.5)
    m, phi_r, phi_l = masked_histogram(free, np.array([0.5]), np.array([-0.45]),
                                       np.array([b]), 0.0, 0.5, 0.2)
    assert phi_r == pytest.approx(b) and phi_l == math.pi
    rel = (np.arange(72) * 5 + 180) % 360 - 180
    np.testing.assert_array_equal(m, rel < math.degrees(b))
    # The mirror cell masks the left side.
    m, phi_r, phi_l = masked_histogram(free, np.array([0.5]), np.array([0.45]),
                                       np.array([-b]), 0.0, 0.5, 0.2)
    assert phi_r == -math.pi and phi_l == pytest.approx(-b)
    np.testing.assert_array_equal(m, rel > -math.degrees(b))
    # Far from both circles, nothing is masked.
    m2, phi_r2, phi_l2 = masked_histogram(free, np.array([0.5]), np.array([-1.5]),
                                          np.array([math.atan2(-1.5, 0.5)]), 0.0, 0.5, 0.2)
    assert not m2.any() and (phi_r2, phi_l2) == (-math.pi, math.pi)


def test_wide_and_narrow_valley_candidates():
    free = np.zeros(72, dtype=bool)
    free[10:40] = True  # wide: 30 sectors > s_max = 18
    free[50:55] = True  # narrow: centre 52
    c = np.degrees(candidate_directions(free, math.radians(60.0), 18))
    np.testing.assert_allclose(sorted(c), sorted([95.0, 150.0, -100.0]))
    c = np.degrees(candidate_directions(free, math.radians(120.0), 18))
    np.testing.assert_allclose(sorted(c), sorted([95.0, 150.0, 120.0, -100.0]))


# -- the certainty grid (HIMM) ------------------------------------------------------------


def beam_scan(ranges, angle=0.0, inc=1e-6, pose=(0.05, 0.05, 0.0)):
    r = np.asarray(ranges, dtype=float)
    return LaserScan(angle, angle + inc * (len(r) - 1), inc, 0.05, 8.191, r, pose=pose)


def test_himm_hit_cell_gains_three_up_to_fifteen_and_rays_clear():
    g = CertaintyGrid(0.1, 41)
    g.recentre(0.05, 0.05)
    cell = lambda x, y: g.values[g.cell_of(x, y)[0] - g.origin[0], g.cell_of(x, y)[1] - g.origin[1]]  # noqa: E731
    for k in range(1, 7):
        g.update(beam_scan([1.0]))
        assert cell(1.05, 0.05) == min(3 * k, 15)
    assert g.values.sum() == 15  # the ray's cells stayed at 0 (clamped)
    g.update(beam_scan([math.inf]))  # no return: the whole ray loses 1
    assert cell(1.05, 0.05) == 14


def test_himm_does_not_erode_a_cell_hit_in_the_same_scan():
    g = CertaintyGrid(0.1, 41)
    g.recentre(0.05, 0.05)
    # Two beams along +x: the first (which casts the ray) reaches 2 m, the second hits at
    # 1 m. The 1 m cell is on the long ray but was hit: +3, not +3 - 1.
    g.update(beam_scan([2.0, 1.0]))
    i0, j0 = g.origin
    assert g.values[10 - i0, 0 - j0] == 3 and g.values[20 - i0, 0 - j0] == 3
    assert g.values.sum() == 6


def test_the_grid_follows_the_robot_and_keeps_world_positions():
    g = CertaintyGrid(0.1, 41)
    g.recentre(0.05, 0.05)
    g.update(beam_scan([1.0, 1.0], angle=math.pi / 2))
    before = g.occupied_points(1)
    g.recentre(0.37, -0.22)  # shift by (3, -3) cells
    np.testing.assert_allclose(g.occupied_points(1), before)
    g.recentre(9.0, 9.0)  # far away: everything shifted out
    assert g.values.sum() == 0


def test_params_reject_inconsistent_values():
    with pytest.raises(ValueError, match="^window_size:"):
        VFHParams(window_size=32)
    with pytest.raises(ValueError, match="^grid_size:"):
        VFHParams(grid_size=31)
    with pytest.raises(ValueError, match="^tau_low:"):
        replace(VFHParams(), tau_low=200.0)
