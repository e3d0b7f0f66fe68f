"""Sweeps over generated scenes: scene files, one spec per scene, one store and pool for all."""

from __future__ import annotations

import pytest

from mpcshare.errors import InputError
from mpcshare.generate import CorridorParams, generate_scenes, laser_only_ids
from mpcshare.scenario import load_scenario
from mpcshare.sweep.scenes import run_sweeps, scene_sweep, write_scenes
from mpcshare.sweep.testing import failing_trial, fake_trial


def test_scene_files_are_the_generated_scenes_and_rewritten_identically(tmp_path):
    files = write_scenes(tmp_path, "corridor", 2, seed=6, params=CorridorParams(),
                         prefix="c")
    assert [f.name for f in files] == ["c-0", "c-1"]
    api = generate_scenes("corridor", 2, seed=6)
    for f, sc in zip(files, api, strict=True):
        got = load_scenario(f.path)
        assert got.model_dump(exclude={"name"}) == sc.model_dump(exclude={"name"})
        assert not laser_only_ids(load_scenario(f.human_path))
    before = {f.path: (f.path.read_bytes(), f.path.stat().st_mtime_ns) for f in files}
    again = write_scenes(tmp_path, "corridor", 2, seed=6, params=CorridorParams(), prefix="c")
    for f in again:
        assert (f.path.read_bytes(), f.path.stat().st_mtime_ns) == before[f.path]


def test_a_scene_sweep_is_validated_against_its_scene(tmp_path):
    (f,) = write_scenes(tmp_path, "field", 1, seed=0)
    sw = scene_sweep(f.path, ["collaborative", "human"], [0, 1], {"sim.t_max": 5.0},
                     {"mediator.C": [0.5, 1.0]})
    assert sw.n_trials() == 2 * 2 * 2
    with pytest.raises(InputError, match="no_such_key"):
        scene_sweep(f.path, ["human"], [0], {"sim.no_such_key": 1.0})


@pytest.mark.parametrize("workers", [1, 2])
def test_run_sweeps_runs_every_trial_once_and_resumes(tmp_path, workers):
    files = write_scenes(tmp_path / "scenes", "field", 3, seed=2)
    sweeps = [scene_sweep(f.path, ["collaborative", "human"], [0, 1]) for f in files]
    store = tmp_path / "s.sqlite"
    rows, rep = run_sweeps(sweeps, store, workers, trial_fn=fake_trial)
    assert (rep.total, rep.run, rep.skipped, rep.failed) == (12, 12, 0, 0)
    assert len(rows) == 12 and len({r["trial_key"] for r in rows}) == 12
    assert {r["scenario"] for r in rows} == {str(f.path.resolve()) for f in files}
    rows2, rep2 = run_sweeps(sweeps, store, workers, trial_fn=fake_trial)
    assert (rep2.run, rep2.skipped) == (0, 12)
    assert sorted(r["trial_key"] for r in rows2) == sorted(r["trial_key"] for r in rows)


def test_failures_are_counted_not_raised(tmp_path):
    files = write_scenes(tmp_path / "scenes", "field", 2, seed=3)
    sweeps = [scene_sweep(f.path, ["human"], [0, 1]) for f in files]  # seed 1 raises
    rows, rep = run_sweeps(sweeps, tmp_path / "s.sqlite", 2, trial_fn=failing_trial)
    assert (rep.total, rep.failed) == (4, 2) and len(rows) == 2
    assert {r["seed"] for r in rows} == {0}
