"""write_scenes draws a folder of scenes once: again only when what decides them changes.

Break tried: the stamp check made ``if False`` (always draw) fails
``test_unchanged_scenes_are_not_drawn_again`` (the patched generator is called).
"""

from __future__ import annotations

import pytest

from mpcshare.generate import FieldParams
from mpcshare.sweep import scenes


def test_unchanged_scenes_are_not_drawn_again(tmp_path, monkeypatch):
    first = scenes.write_scenes(tmp_path, "field", 2, 5, FieldParams(driver="straight"))
    text = [f.path.read_bytes() for f in first]

    def refuse(*args, **kwargs):
        raise AssertionError("drawn again")

    monkeypatch.setattr(scenes, "generate", refuse)
    again = scenes.write_scenes(tmp_path, "field", 2, 5, FieldParams(driver="straight"))
    assert again == first and [f.path.read_bytes() for f in again] == text
    # Other parameters, or a scene file gone: drawn again.
    with pytest.raises(AssertionError, match="drawn again"):
        scenes.write_scenes(tmp_path, "field", 2, 5, FieldParams(driver="route"))
    first[1].human_path.unlink()
    with pytest.raises(AssertionError, match="drawn again"):
        scenes.write_scenes(tmp_path, "field", 2, 5, FieldParams(driver="straight"))


def test_a_report_finds_what_other_specs_ran_and_runs_nothing(tmp_path):
    # One spec ran seed 0; a report over a spec of seeds 0 and 1 finds seed 0's row (by its
    # trial key), counts 2 trials, and runs none (seed 1 stays missing).
    (f,) = scenes.write_scenes(tmp_path, "field", 1, 5, FieldParams(driver="straight"))
    fixed = {"sim.t_max": 1.0}
    store = tmp_path / "s.sqlite"
    ran, _ = scenes.run_sweeps([scenes.scene_sweep(f.path, ["human"], [0], fixed)], store, 1)
    both = scenes.scene_sweep(f.path, ["human"], [0, 1], fixed)
    rows, rep = scenes.run_sweeps([both], store, 1, run=False)
    assert [r["trial_key"] for r in rows] == [ran[0]["trial_key"]]
    assert (rep.total, rep.run, rep.skipped) == (2, 0, 1)
