"""A real scanner's artefacts (issue 22, item 1): each does what its key says, off by default.

Fractions are checked on many beams against their binomial spread (bounds of about 5 sigma,
stated per test); layouts and encodings exactly.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from mpcshare.scenario import load_scenario
from mpcshare.world import Laser, Wall, World, lms200
from mpcshare.world.laser_model import apply_artefacts, burst_mask, mixed_pixels

WALL = [Wall(id="w", start=(2.0, -50.0), end=(2.0, 50.0))]  # 2 m ahead, every beam sees it


def _laser(world=WALL, **kw):
    return Laser(lms200(mount_x=0.0, **kw), World(world))


def test_defaults_draw_exactly_what_the_idealised_laser_drew():
    """With every new key at its default a scan is the old formula, draw for draw: the exact
    range plus one normal variate per beam, then REP 117's limits. (Break: draw the tail's
    uniform variates whatever tail_fraction is, and the second scan differs.)"""
    laser = _laser()
    a, b = np.random.default_rng(5), np.random.default_rng(5)
    for _ in range(3):
        got = laser.scan((0.0, 0.0, 0.0), a, 0.0, twist=(0.4, 0.3)).ranges
        exact = laser.true_ranges((0.0, 0.0, 0.0))
        want = exact + b.normal(0.0, 0.005, len(exact))
        want[want > 8.191] = np.inf
        np.testing.assert_array_equal(got, want)


def test_a_count_spreads_the_beams_over_the_span_and_a_list_is_taken_as_given():
    s = _laser(angle_min=-math.radians(90), angle_max=math.radians(89), beams=180).scan((0, 0, 0))
    assert len(s.ranges) == 180 and s.angle_increment == pytest.approx(math.radians(1))
    assert s.angles[-1] == pytest.approx(math.radians(89))
    ang = (-1.0, -0.2, 0.0, 0.05, 0.9)
    laser = _laser(angles=ang, noise_std=0.0)
    s = laser.scan((0.0, 0.0, 0.0))
    np.testing.assert_allclose(s.angles, ang)
    np.testing.assert_allclose(s.ranges, 2.0 / np.cos(ang), rtol=1e-12)  # a wall at 2 m
    dense = Laser(laser.params, World(WALL), method="dense")
    np.testing.assert_array_equal(dense.scan((0.3, 0.1, 0.2)).ranges,
                                  laser.scan((0.3, 0.1, 0.2)).ranges)


def test_bad_layouts_are_refused_naming_the_key():
    from mpcshare.errors import InputError

    for item, key in (("laser.beams=1", "laser.beams"), ("laser.angles=[0.1, 0.0]", "angles"),
                      ("laser.no_return=5.0", "no_return"), ("laser.dropout=1.0", "dropout")):
        with pytest.raises(InputError) as e:
            load_scenario("paper-doorway", [item])
        assert key in e.value.key


def test_ranges_come_in_steps_of_the_quantum():
    r = _laser(quantum=0.01).scan((0.0, 0.0, 0.0), np.random.default_rng(0)).ranges
    fin = r[np.isfinite(r)]
    np.testing.assert_allclose(fin / 0.01, np.round(fin / 0.01), atol=1e-9)


def test_the_tail_is_a_contaminated_normal_with_the_stated_fraction():
    """200 scans x 361 beams; tail 5 % of std 0.2 m on a core of 5 mm: beyond 25 mm are
    the tail's beams that land beyond it (P(|N(0, 0.2)| > 0.025) = 0.9), so 4.5 % +- 0.5 %."""
    laser = _laser(tail_fraction=0.05, tail_std=0.2, angle_min=-1.2, angle_max=1.2)
    rng = np.random.default_rng(1)
    d = np.concatenate([laser.scan((0, 0, 0), rng).ranges - laser.true_ranges((0, 0, 0))
                        for _ in range(200)])
    d = d[np.isfinite(d)]
    far = np.mean(np.abs(d) > 0.025)
    assert far == pytest.approx(0.05 * 0.9005, abs=0.005)
    core = d[np.abs(d) < 0.025]
    assert np.std(core) == pytest.approx(0.005, rel=0.05)


@pytest.mark.parametrize("code", ["nan", 0.0, 81.83])
def test_no_returns_are_encoded_as_the_key_says(code):
    s = _laser(world=[], no_return=code).scan((0.0, 0.0, 0.0), np.random.default_rng(0))
    if code == "nan":
        assert np.isnan(s.ranges).all()
    else:
        assert (s.ranges == code).all() and not s.valid().any()


def test_dropouts_and_nan_come_at_their_fractions_and_only_where_there_was_a_return():
    """Dropout 3 %, NaN 2 % over 200 x 361 beams: each within 0.4 % (5 binomial sigma)."""
    laser = _laser(dropout=0.03, nan_fraction=0.02, angle_min=-1.2, angle_max=1.2)
    rng = np.random.default_rng(2)
    assert np.isfinite(laser.true_ranges((0, 0, 0))).all()  # every beam has a return
    r = np.concatenate([laser.scan((0, 0, 0), rng).ranges for _ in range(200)])
    assert np.mean(np.isposinf(r)) == pytest.approx(0.03, abs=0.004)
    assert np.mean(np.isnan(r)) == pytest.approx(0.97 * 0.02, abs=0.004)
    open_space = _laser(world=[], dropout=0.5, nan_fraction=0.5)
    assert np.isposinf(open_space.scan((0, 0, 0), rng).ranges).all()  # nothing to lose


@pytest.mark.parametrize("burst", [1.0, 4.0, 12.0])
def test_bursts_have_the_stated_mean_length_and_fraction(burst):
    """Runs of dropouts: mean length ``burst`` (independent beams: 1 / (1 - f)) within 10 %,
    the fraction within 15 % (runs make it vary more). (Break: rho = 1 - 1 / burst, and the
    mean run is burst / (1 - f).)"""
    rng = np.random.default_rng(3)
    m = np.concatenate([burst_mask(361, 0.3, burst, rng) for _ in range(500)])
    edges = np.diff(np.r_[0, m.astype(int), 0])
    runs = np.flatnonzero(edges == -1) - np.flatnonzero(edges == 1)
    want = max(burst, 1.0 / 0.7)
    assert runs.mean() == pytest.approx(want, rel=0.1)
    assert m.mean() == pytest.approx(0.3, rel=0.15)


def test_glass_loses_its_beams_and_a_diffuse_wall_behind_it_is_seen():
    """Glass at 1 m before a diffuse wall at 2 m: with glass_dropout 1 every beam reads the
    wall; with 0, the glass. Dark at 0.5: half the beams lost (within 5 sigma)."""
    glass = Wall(id="g", start=(1.0, -50.0), end=(1.0, 50.0), laser_return="glass")
    rng = np.random.default_rng(4)
    fov = {"angle_min": -1.2, "angle_max": 1.2, "noise_std": 0.0}
    s = _laser(world=[glass, *WALL], glass_dropout=1.0, **fov).scan((0, 0, 0), rng)
    np.testing.assert_allclose(s.ranges, 2.0 / np.cos(s.angles), rtol=1e-9)
    s = _laser(world=[glass, *WALL], glass_dropout=0.0, **fov).scan((0, 0, 0), rng)
    np.testing.assert_allclose(s.ranges, 1.0 / np.cos(s.angles), rtol=1e-9)
    dark = Wall(id="d", start=(2.0, -50.0), end=(2.0, 50.0), laser_return="dark")
    r = np.concatenate([_laser(world=[dark], angle_min=-1.2, angle_max=1.2).scan(
        (0, 0, 0), rng).ranges for _ in range(20)])
    assert np.mean(np.isposinf(r)) == pytest.approx(0.5, abs=5 * math.sqrt(0.25 / r.size))


def test_a_mixed_pixel_lies_between_the_near_and_the_far_surface():
    r = np.r_[np.full(50, 1.0), np.full(50, 3.0), np.full(50, np.inf)]
    p = lms200(mixed_pixel=1.0)
    out = mixed_pixels(r, p, np.random.default_rng(0))
    changed = np.flatnonzero(out != r)
    assert changed.size == 1 and changed[0] in (49, 50)  # the one finite edge; not the inf
    assert 1.0 < out[changed[0]] < 3.0
    rng = np.random.default_rng(1)
    hits = sum(np.count_nonzero(mixed_pixels(r, lms200(mixed_pixel=0.3), rng) != r)
               for _ in range(2000))
    assert hits / 2000 == pytest.approx(0.3, abs=5 * math.sqrt(0.21 / 2000))


def test_time_jitter_gives_the_stated_interval_spread_and_scans_are_never_from_the_future():
    """2000 scans: the intervals' std within 5 % of time_jitter, every age >= 0; the scan is
    taken where the platform was (driving at 0.5 m/s toward the wall, older scans read
    farther)."""
    laser = _laser(time_jitter=0.01, noise_std=0.0)
    rng = np.random.default_rng(6)
    t = np.array([laser.scan((0, 0, 0), rng, 10.0 * k, twist=(0.5, 0.0)).time
                  for k in range(2000)])
    ages = 10.0 * np.arange(2000) - t
    assert (ages >= 0).all()
    assert np.std(np.diff(t)) == pytest.approx(0.01, rel=0.05)
    s = laser.scan((0, 0, 0), np.random.default_rng(7), 0.0, twist=(0.5, 0.0))
    assert s.ranges[180] == pytest.approx(2.0 + 0.5 * (0.0 - s.time), abs=1e-9)


def test_without_a_generator_only_the_deterministic_steps_apply():
    p = lms200(quantum=0.1, dropout=0.5, no_return="nan")
    out = apply_artefacts(np.array([1.04, 9.0, 0.01]), p, None)
    assert out[0] == pytest.approx(1.0) and math.isnan(out[1]) and out[2] == -math.inf
