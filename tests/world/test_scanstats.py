"""scan_statistics: each measure on scans whose answer is known."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mpcshare.world.recordings import Recording
from mpcshare.world.scan import LaserScan
from mpcshare.world.scanstats import scan_statistics


def _rec(ranges_list, poses=None, rmin=0.05, rmax=8.0):
    n = len(ranges_list[0])
    scans = [LaserScan(angle_min=-math.pi / 2, angle_max=math.pi / 2,
                       angle_increment=math.pi / (n - 1), range_min=rmin, range_max=rmax,
                       ranges=np.asarray(r, dtype=float), pose=(0.0, 0.0, 0.0), time=0.1 * i)
             for i, r in enumerate(ranges_list)]
    poses = np.zeros((len(scans), 3)) if poses is None else poses
    return Recording(source="t", format="memory", scans=scans, poses=poses)


def test_fractions_of_no_returns_nan_dropouts_and_below_range_min():
    r = np.full(361, 2.0)
    r[10] = np.inf  # a dropout: both neighbours at 2 m
    r[100:110] = np.inf  # a run of no-returns: only its ends touch returns, not dropouts
    r[200] = np.nan
    r[300] = 0.01  # below range_min
    r[301] = -np.inf
    s = scan_statistics(_rec([r, r]))
    assert s["beams"] == [361] and s["span_deg"] == pytest.approx(180.0)
    assert s["no_return_fraction"] == pytest.approx(11 / 361)
    assert s["dropout_fraction"] == pytest.approx(1 / 361)
    assert s["nan_fraction"] == pytest.approx(1 / 361)
    assert s["below_range_min_fraction"] == pytest.approx(1 / 361)
    assert s["neg_inf_fraction"] == pytest.approx(1 / 361)


def test_mixed_pixels_are_returns_between_an_edge_and_its_background():
    r = np.full(361, 5.0)
    r[:180] = 1.0
    r[180] = 3.0  # between the 1 m foreground and the 5 m background
    s = scan_statistics(_rec([r]))
    assert s["mixed_pixel_fraction"] == pytest.approx(1 / 361)


def test_static_noise_and_quantisation_are_measured():
    rng = np.random.default_rng(0)
    base = rng.uniform(1.0, 6.0, 361)
    scans = [base + rng.normal(0.0, 0.01, 361) for _ in range(60)]
    s = scan_statistics(_rec(scans))
    assert s["static_pairs"] == 59
    assert s["static_noise_m"] == pytest.approx(0.01, rel=0.05)
    assert s["static_outlier_fraction"] < 1e-3
    q = scan_statistics(_rec([np.round(x, 2) for x in scans]))
    assert q["quantum_m"] == pytest.approx(0.01)
    # A moving platform gives no static pairs.
    poses = np.column_stack([np.arange(60) * 0.1, np.zeros(60), np.zeros(60)])
    assert scan_statistics(_rec(scans, poses))["static_pairs"] == 0


def _study():
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[2] / "experiments" / "study_laser.py"
    spec = importlib.util.spec_from_file_location("study_laser_t", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_the_measures_give_the_simulated_lms200_its_own_assumptions_back():
    s = scan_statistics(_study().simulated())
    assert s["beams"] == [361] and s["span_deg"] == pytest.approx(180.0)
    assert s["static_pairs"] >= 30
    assert s["static_noise_m"] == pytest.approx(0.005, rel=0.1)  # noise_std
    assert s["nan_fraction"] == 0 and s["dropout_fraction"] == 0
    assert s["quantum_m"] < 1e-4  # continuous ranges


def test_the_laser_study_says_so_in_one_line_without_the_recordings(tmp_path, monkeypatch,
                                                                       capsys):
    mod = _study()
    monkeypatch.setattr(mod, "REALDATA", tmp_path / "none")
    assert mod.main(tmp_path / "figs") is None
    err = capsys.readouterr().err
    assert err.startswith("study_laser: skipped: ") and err.count("\n") == 1
