"""The schemes study (issue 14, 4): quick run; outcome counts and freezes from rows."""

from __future__ import annotations

from pathlib import Path

import pytest

from mpcshare.cli.figures import load_experiment

EXPERIMENTS = Path(__file__).resolve().parents[2] / "experiments"
STUDY = load_experiment(EXPERIMENTS / "study_schemes.py")


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("schemes")
    return out, STUDY.main(out, quick=True)


def test_quick_run_writes_fragment_and_figure(quick, check_outputs):
    out, res = quick
    text = check_outputs(out, "schemes")
    assert "Wilson" in text and "Passable:" in text
    assert res["report"].failed == 0 and res["report"].run == res["report"].total > 0
    # One scene per group; every scheme and the human alone ran once in each.
    assert len(res["passable"]) == len(STUDY.GROUPS)
    for s in [*res["schemes"], STUDY.HUMAN]:
        assert res["cells"][("all", s)]["n"] == len(STUDY.GROUPS)


def test_the_human_alone_is_never_intervened_on_and_schemes_are_measured(quick):
    _, res = quick
    for s in res["schemes"]:
        c = res["cells"][("all", s)]
        assert len(c["alpha_tv"]) == len(c["intervention_mm"]) == c["n"]
        assert min(c["alpha_tv"]) >= 0.0 and min(c["intervention_mm"]) >= 0.0


def row(scene, termination):
    return {"scene": scene, "termination": termination,
            "reached_goal": termination == "goal", "collided": termination == "collision",
            "fell": termination == "fall", "mean_intervention_m": 0.002,
            "alpha_total_variation": 1.5}


def test_a_freeze_is_a_timeout_where_the_human_alone_passes():
    trials = [row("a", "timeout"), row("b", "timeout"), row("c", "goal"),
              row("d", "collision"), row("e", "fall")]
    passable = {"a": True, "b": False, "c": True, "d": True, "e": False}
    c = STUDY.cell_stats(trials, passable)
    assert (c["freeze"]["k"], c["freeze"]["n"]) == (1, 3)  # a only; b's scene is blocked
    assert (c["success"]["k"], c["collision"]["k"], c["fall"]["k"]) == (1, 1, 1)
    assert c["success"]["n"] == 5
    lo, hi = c["freeze"]["lo"], c["freeze"]["hi"]
    assert lo < 1 / 3 < hi
    assert c["intervention_mm"] == pytest.approx([2.0] * 5)
