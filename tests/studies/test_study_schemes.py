"""The schemes study (issue 14, 4): outcome counts and freezes from rows."""

from __future__ import annotations

import pytest

from mpcshare.sweep.cells import scheme_cell


def row(scene, termination):
    return {"scene": scene, "termination": termination,
            "reached_goal": termination == "goal", "collided": termination == "collision",
            "fell": termination == "fall", "mean_intervention_m": 0.002,
            "alpha_total_variation": 1.5}


def test_a_freeze_is_a_timeout_where_the_human_alone_passes():
    trials = [row("a", "timeout"), row("b", "timeout"), row("c", "goal"),
              row("d", "collision"), row("e", "fall")]
    passable = {"a": True, "b": False, "c": True, "d": True, "e": False}
    c = scheme_cell(trials, passable)
    assert (c["freeze"]["k"], c["freeze"]["n"]) == (1, 3)  # a only; b's scene is blocked
    assert (c["success"]["k"], c["collision"]["k"], c["fall"]["k"]) == (1, 1, 1)
    assert c["success"]["n"] == 5
    lo, hi = c["freeze"]["lo"], c["freeze"]["hi"]
    assert lo < 1 / 3 < hi
    assert c["intervention_mm"] == pytest.approx([2.0] * 5)
