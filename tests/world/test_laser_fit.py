"""Fitting the laser model to a recording (issue 22, item 2), and the presets a fit writes.

The central check: a synthetic scanner with known parameters, in a room with boxes (edges
for mixed pixels, near surfaces for dropouts), driven round it with stops (static pairs for
the noise), is recorded as a ROS 1 bag; ``fit_laser`` on what the bag reader gives back
recovers every parameter within the bounds of :data:`BOUNDS` (relative, or exact).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from mpcshare.cli import main
from mpcshare.errors import InputError
from mpcshare.laser_preset import preset_names, read_preset
from mpcshare.scenario import load_scenario
from mpcshare.world import Circle, Laser, Polygon, Wall, World, lms200
from mpcshare.world.laser_fit import fit_laser
from mpcshare.world.recordings import read_recording, write_bag

TRUE = {"quantum": 0.01, "noise_std": 0.012, "tail_fraction": 0.03, "tail_std": 0.08,
        "nan_fraction": 0.01, "dropout": 0.004, "dropout_burst": 2.5, "mixed_pixel": 0.4,
        "time_jitter": 0.004}
#: Relative bounds of the recovered values (quantum exact); the rates are rare events over
#: a few hundred scans (dropouts: ~300 beams; mixed pixels: ~200 edges) and the tail is
#: three per cent of a thousand static changes, hence the wider bounds for those.
BOUNDS = {"noise_std": 0.15, "nan_fraction": 0.2, "dropout": 0.4, "dropout_burst": 0.4,
          "mixed_pixel": 0.35, "tail_fraction": 0.6, "time_jitter": 0.3}


def _laser_fit(capsys, *args) -> tuple[int, str]:
    """``mpcshare laser fit ARGS`` in this process: (exit code, stderr). An exception that
    escapes ``main`` (a traceback at the command line) fails the test."""
    capsys.readouterr()
    rc = main(["laser", "fit", *map(str, args)])
    return rc, capsys.readouterr().err


def _room() -> list:
    walls = [Wall(id=f"w{i}", start=a, end=b) for i, (a, b) in enumerate((
        ((-3.0, -2.0), (4.0, -2.0)), ((4.0, -2.0), (4.0, 2.0)), ((4.0, 2.0), (-3.0, 2.0)),
        ((-3.0, 2.0), (-3.0, -2.0))))]
    boxes = [Polygon(id="b1", vertices=[(1.5, 0.3), (1.9, 0.3), (1.9, 0.7), (1.5, 0.7)]),
             Circle(id="c1", center=(2.5, -0.8), radius=0.15),
             Circle(id="c2", center=(0.8, 1.2), radius=0.1)]
    return walls + boxes


def synthetic_bag(path, n_moves: int = 120, seed: int = 3):
    """Scans of a known scanner along a path: each pose held for 3 scans (static pairs)."""
    params = lms200(mount_x=0.0, **TRUE)
    laser = Laser(params, World(_room()))
    rng = np.random.default_rng(seed)
    scans, poses = [], []
    t = 0.0
    for k in range(n_moves):
        pose = (-1.5 + 2.5 * k / n_moves, 0.4 * math.sin(k / 9.0), 0.3 * math.sin(k / 17.0))
        for _ in range(3):
            t += 0.1
            s = laser.scan(pose, rng, t)
            scans.append(s)
            poses.append(pose)
    write_bag(path, scans, np.array(poses))
    return path


#: The progress ticks of the module's fit (the ``fitted`` fixture).
PROGRESS: list[int] = []


@pytest.fixture(scope="module")
def fitted(tmp_path_factory):
    bag = synthetic_bag(tmp_path_factory.mktemp("fit") / "synthetic.bag")
    PROGRESS.clear()
    return bag, fit_laser(read_recording(bag), progress=PROGRESS.append)


def test_the_fits_progress_reaches_its_total(fitted):
    """``laser fit``'s bar: the stages counted add up to ``rounds + 2`` (a fit that stops
    early counts the rounds it skips). (Break: drop the tick after a round's replays.)"""
    from mpcshare.world.laser_fit import CALIBRATION_ROUNDS

    assert fitted[1] is not None and sum(PROGRESS) == CALIBRATION_ROUNDS + 2


def test_a_synthetic_scanner_is_recovered_within_the_stated_bounds(fitted):
    """(Break: keep the recording's own dropouts as no-returns in the replay's geometry
    (:func:`replay_geometry` without its gap filling), and the recovered dropout rate is
    off beyond its bound. A biased direct estimate alone does not break it: the simulated
    moments correct it, which is what they are for.)"""
    _, fit = fitted
    v = fit.values
    assert v["beams"] == 361 and v["no_return"] == "inf"
    assert v["quantum"] == pytest.approx(TRUE["quantum"])
    assert v["range_max"] == pytest.approx(8.191, rel=1e-6)
    for key, tol in BOUNDS.items():
        assert v[key] == pytest.approx(TRUE[key], rel=tol), key


def test_the_fitted_model_reproduces_the_recordings_statistics(fitted):
    """Every matched statistic of the replayed fit within a factor 1.5 of the recording's."""
    _, fit = fitted
    for stat, ratio in fit.ratios().items():
        assert 1 / 1.5 <= ratio <= 1.5, (stat, ratio)


def test_laser_fit_writes_a_preset_a_scenario_uses(fitted, tmp_path, capsys):
    bag, fit = fitted
    out = tmp_path / "chair.toml"
    rc, err = _laser_fit(capsys, bag, "--out", out, "--max-scans", "400")
    assert rc == 0, err
    sc = load_scenario("paper-doorway", [f"laser.preset={out}", "laser.noise_std=0.02"])
    assert sc.laser.quantum == pytest.approx(0.01) and sc.laser.beams == 361
    assert sc.laser.noise_std == 0.02  # the scenario's own key over the preset's
    assert sc.laser.preset == str(out)
    assert "ratio" in out.read_text()


def test_bad_output_is_one_error_line_and_no_file(fitted, tmp_path, capsys):
    bag, _ = fitted
    for target in (tmp_path / "x.yaml", tmp_path / "missing" / "x.toml"):
        rc, err = _laser_fit(capsys, bag, "--out", target)
        assert rc == 2 and err.count("\n") == 1
        assert err.startswith("error: ") and not target.exists()


@pytest.mark.parametrize("name", preset_names())
def test_every_shipped_preset_loads_and_keeps_the_platforms_mount(name):
    sc = load_scenario("paper-doorway", [f"laser.preset={name}"])
    base = load_scenario("paper-doorway")
    assert sc.laser.height == base.laser.height and sc.laser.mount_x == base.laser.mount_x
    assert sc.laser.beams == read_preset(name)["beams"]
    Laser(sc.laser, World([])).scan((0.0, 0.0, 0.0), np.random.default_rng(0))


def test_the_presets_named_in_the_issue_ship():
    assert {"intel", "freiburg-079", "aces", "laserazos", "laserazos-carmen", "leg-tracker",
            "sena-wheelchair"} <= set(preset_names())


def test_bad_presets_are_input_errors_naming_the_key(tmp_path):
    with pytest.raises(InputError) as e:
        load_scenario("paper-doorway", ["laser.preset=no-such-laser"])
    assert e.value.key == "laser.preset"
    bad = tmp_path / "bad.toml"
    bad.write_text("[laser]\nheight = 0.5\n")
    with pytest.raises(InputError) as e:
        load_scenario("paper-doorway", [f"laser.preset={bad}"])
    assert e.value.key == "laser.height"
    bad.write_text("[laser]\nbeams = 1\n")
    with pytest.raises(InputError) as e:
        load_scenario("paper-doorway", [f"laser.preset={bad}"])
    assert "beams" in e.value.key


def test_recordings_no_model_takes_are_one_error_line(tmp_path, capsys):
    """Beams 0.03 deg apart (below the model's 1e-3 rad) and ranges that never change:
    one error line and exit 2, or a fit with no noise; never a traceback."""
    from mpcshare.world.scan import LaserScan

    def bag(inc, name):
        scans = [LaserScan(-0.1, -0.1 + inc * 99, inc, 0.05, 8.0, np.full(100, 2.0),
                           time=0.1 * k) for k in range(5)]
        return write_bag(tmp_path / name, scans, np.zeros((5, 3)))

    rc, err = _laser_fit(capsys, bag(0.0005, "fine.bag"), "--out", tmp_path / "a.toml")
    assert rc == 2 and err.count("\n") == 1, err
    fit = fit_laser(read_recording(bag(0.01, "still.bag")))
    assert fit.values["noise_std"] == 0.0 and fit.values["beams"] == 100
