"""Fixtures of the study tests: a study's sweep, narrowed, run through the package.

The tests here import the package (the trial functions of :mod:`mpcshare.sweep.trials`, the
cell statistics of :mod:`mpcshare.sweep.cells`, the grouping of :mod:`mpcshare.sweep.study`)
and read the studies' specs (``experiments/sweeps/*.toml``, data); the scripts themselves,
their figures and prose, are run by ``tests/experiments``.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from mpcshare.sweep import load_spec
from mpcshare.sweep.study import run_study_sweep

#: The studies' specs.
SWEEPS = Path(__file__).resolve().parents[2] / "experiments" / "sweeps"


@pytest.fixture(scope="module")
def run_quick(tmp_path_factory):
    """``run_quick(sweep, trial_fn) -> (ok rows, report)``: serially, into a fresh store."""

    def run(sweep, fn):
        store = tmp_path_factory.mktemp("store") / "quick.sqlite"
        return run_study_sweep(sweep, store, fn, workers=1)

    return run


@pytest.fixture(scope="session")
def study_spec():
    """``study_spec(NAME)``: the validated spec ``experiments/sweeps/NAME.toml``."""
    return lambda name: load_spec(SWEEPS / f"{name}.toml")
