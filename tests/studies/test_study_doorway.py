"""The doorway benchmark study (issue 6, 2a): a narrowed sweep, and its Wilson interval."""

from __future__ import annotations

import math

import pytest
from scipy import stats

from mpcshare.analysis import wilson_interval
from mpcshare.sweep.cells import door_cell
from mpcshare.sweep.study import from_json, group_rows, narrow
from mpcshare.sweep.trials import door_trial


@pytest.fixture(scope="module")
def quick(run_quick, study_spec):
    """Two widths x two start poses x three modes, two seeds: (report, cells)."""
    sweep = study_spec("doorway")
    starts = sweep.grid["start"]
    sweep = narrow(sweep, {"obstacles.door.width": (0.60, 1.00),
                           "start": (starts[1], starts[8])}, seeds=(0, 1))
    rows, rep = run_quick(sweep, door_trial)
    cells = group_rows(rows, lambda r: (float(r["obstacles.door.width"]),
                                        tuple(from_json(r["start"])), r["mode"]),
                       ("width", "start", "mode"), door_cell)
    return rep, cells


def test_every_cell_of_the_narrowed_grid_has_its_seeds(quick):
    rep, cells = quick
    assert rep.failed == 0 and rep.run == rep.total > 0
    # Every cell of the quick grid is there, each with its two seeds.
    assert len(cells) == 2 * 2 * 3 and all(c["n"] == 2 for c in cells)


def test_wilson_interval_of_8_in_10_is_the_textbook_value():
    # Wilson (1927) score interval, 95 %: 8 of 10 -> [0.4902, 0.9433] (e.g. Newcombe 1998).
    lo, hi = wilson_interval(8, 10)
    assert lo == pytest.approx(0.4902, abs=5e-5) and hi == pytest.approx(0.9433, abs=5e-5)


@pytest.mark.parametrize(("k", "n"), [(0, 50), (1, 50), (25, 50), (49, 50), (50, 50), (3, 7)])
def test_wilson_interval_agrees_with_scipy(k, n):
    ci = stats.binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
    lo, hi = wilson_interval(k, n)
    assert lo == pytest.approx(ci.low, abs=1e-12) and hi == pytest.approx(ci.high, abs=1e-12)
    assert 0.0 <= lo <= k / n <= hi <= 1.0


def test_time_to_pass_is_when_the_centre_crosses_the_door_line(quick):
    _, cells = quick
    # The platform starts 1.5 m before the door line at 0.25 m/s (plus the switch-on delay
    # and the acceleration): a successful pass takes more than 6 s and well under t_max.
    for c in cells:
        if c["goal"]:
            assert 6.0 <= c["t_pass"] < 20.0, c
        else:
            assert math.isnan(c["t_pass"])
