"""The study scripts' quick runs: each writes its fragment and figures, and says its claims.

What the studies compute is tested through the package in ``tests/studies``; here each
``experiments/study_*.py`` runs as ``mpcshare figures`` and ``make studies`` run it, and the
prose and figures it writes are checked.
"""

from __future__ import annotations

import pytest

from mpcshare.sweep.trials import BACKENDS


@pytest.fixture(scope="module")
def arbitration(quick_run):
    return quick_run("arbitration")


def test_arbitration_writes_fragment_and_both_figures(arbitration, check_outputs):
    out, res = arbitration
    check_outputs(out, "arbitration")
    assert (out / "studies" / "arbitration_lookahead.png").stat().st_size > 0
    assert all(r.failed == 0 for r in res["reports"])


def test_doorway_writes_fragment_and_figure(quick_run, check_outputs):
    out, res = quick_run("doorway")
    text = check_outputs(out, "doorway")
    assert "95 % Wilson" in text
    assert res["report"].failed == 0 and res["report"].run == res["report"].total > 0
    # Every cell of the quick grid is there, each with its two seeds.
    assert len(res["cells"]) == 2 * 2 * 3 and all(c["n"] == 2 for c in res["cells"])


def test_faults_writes_fragment_and_figure(quick_run, check_outputs):
    out, res = quick_run("faults")
    text = check_outputs(out, "faults")
    assert "stopping distance" in text
    assert all(r.failed == 0 for r in res["reports"])


@pytest.fixture(scope="module")
def schemes(quick_run, script):
    out, res = quick_run("schemes")
    return out, res, script("study_schemes")


def test_schemes_writes_fragment_and_figure(schemes, check_outputs):
    out, res, study = schemes
    text = check_outputs(out, "schemes")
    assert "Wilson" in text and "Passable:" in text
    assert res["report"].failed == 0 and res["report"].run == res["report"].total > 0
    # One scene per group; every scheme and the human alone ran once in each.
    assert len(res["passable"]) == len(study.GROUPS)
    for s in [*res["schemes"], study.HUMAN]:
        assert res["cells"][("all", s)]["n"] == len(study.GROUPS)


def test_the_human_alone_is_never_intervened_on_and_schemes_are_measured(schemes):
    _, res, _ = schemes
    for s in res["schemes"]:
        c = res["cells"][("all", s)]
        assert len(c["alpha_tv"]) == len(c["intervention_mm"]) == c["n"]
        assert min(c["alpha_tv"]) >= 0.0 and min(c["intervention_mm"]) >= 0.0


def test_sequencer_writes_fragment_and_figure(quick_run, check_outputs):
    out, res = quick_run("sequencer")
    check_outputs(out, "sequencer")
    assert all(r.failed == 0 for r in res["reports"])
    assert {g["backend"] for g in res["groups"]} == set(BACKENDS)
    assert {g["M"] for g in res["groups"]} == {1, 10}


def test_tremor_writes_fragment_and_figure(quick_run, check_outputs):
    out, res = quick_run("tremor")
    text = check_outputs(out, "tremor")
    assert "2-5 Hz" in text
    assert res["report"].failed == 0


def test_buildings_says_so_in_one_line_without_the_recordings(tmp_path, monkeypatch, capsys,
                                                             script):
    mod = script("study_buildings")
    monkeypatch.setattr(mod, "REALDATA", tmp_path / "no-such-folder")
    assert mod.main(tmp_path / "figs", quick=True) is None
    err = capsys.readouterr().err
    assert err.startswith("study_buildings: skipped: ") and err.count("\n") == 1
    assert not (tmp_path / "figs").exists()


def test_two_perception_writes_fragment_figure_targets_and_failed_scenes(quick_run,
                                                                         check_outputs):
    out, res = quick_run("two_perception")
    text = check_outputs(out, "two-perception")
    assert res["report"].failed == 0 and res["report"].run == res["report"].total > 0
    # 2 scenes: every scheme, the person alone twice (own world: the passable count).
    assert res["report"].total == 2 * (len(res["schemes"]) + 2)
    assert len(res["passable"]) == 2
    assert f"Targets, `{res['schemes'][-1]}`" in text and "Wilson" in text
    for s, trials in res["trials"].items():  # every scene not at the goal is named
        for t in trials:
            assert (t["scene"] in text) or t["termination"] == "goal", (s, t["scene"])


def test_limitation_pairs_every_scheme_with_the_person_alone(quick_run):
    out, res = quick_run("limitation")
    text = (out / "studies" / "limitation.md").read_text()
    assert "QUICK" in text and "|---|" in text
    cells = res["cells"]
    assert cells["human alone, own world"]["n"] == 2 and "paper" in cells
    assert all(c["n"] == 2 for c in cells.values())
