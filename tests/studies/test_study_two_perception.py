"""The two-perception study's counts (issue 21, 4), from rows written by hand.

Breaks tried: a kerb hit counted as a laser-seen collision (``startswith("human_")`` made
``== "fall"``) fails ``test_a_kerb_hit_is_a_hazard_and_a_wall_hit_is_the_lasers``; the goal
rate taken over every scene instead of the passable ones fails
``test_goal_and_freeze_are_out_of_the_passable_scenes``; a fall counted as the
assistance's whatever the person alone did fails ``test_falls_are_paired_with_the_person_alone``.
"""

from __future__ import annotations

import pytest

from mpcshare.sweep.two_perception import failed_scenes, outcome_cell, outcome_of, paired_falls


def row(scene, termination, hit=None, passable=True, **kw):
    r = {"scene": scene, "termination": termination, "hit": hit, "passable": passable,
         "reached_goal": termination == "goal", "collided": termination == "collision",
         "fell": termination == "fall", "direction_reversals": 2, "time_stalled_s": 0.5,
         "mean_intervention_m": 0.004, "alpha_total_variation": 1.0, **kw}
    r["outcome"] = outcome_of(r, passable)
    return r


def test_a_kerb_hit_is_a_hazard_and_a_wall_hit_is_the_lasers():
    assert outcome_of(row("a", "fall", "human_hole1"), True) == "hazard"
    assert outcome_of(row("a", "collision", "human_kerb1"), True) == "hazard"
    assert outcome_of(row("a", "collision", "laser_box1"), True) == "laser"
    assert outcome_of(row("a", "collision", "wall2"), True) == "laser"
    assert outcome_of(row("a", "timeout"), True) == "freeze"
    assert outcome_of(row("a", "timeout"), False) == "timeout"
    assert outcome_of(row("a", "goal"), True) == "goal"


def test_goal_and_freeze_are_out_of_the_passable_scenes():
    # 5 scenes, 4 passable: goal in 2 of those (and in the impassable one, not counted), a
    # freeze in 1 of those; the hazard and laser counts are out of all 5.
    trials = [row("a", "goal"), row("b", "goal"), row("c", "timeout"),
              row("d", "collision", "human_kerb1"), row("e", "goal", passable=False)]
    c = outcome_cell(trials)
    assert (c["n"], c["passable"]) == (5, 4)
    assert (c["goal"]["k"], c["goal"]["n"]) == (2, 4)
    assert (c["freeze"]["k"], c["freeze"]["n"]) == (1, 4)
    assert (c["hazard"]["k"], c["hazard"]["n"]) == (1, 5)
    assert (c["laser"]["k"], c["laser"]["n"]) == (0, 5)
    assert c["goal"]["lo"] < 0.5 < c["goal"]["hi"]
    assert c["mean_direction_reversals"] == 2 and c["mean_time_stalled_s"] == 0.5


def test_failed_scenes_are_named_in_natural_order():
    trials = [row("tp-10", "fall", "human_hole1"), row("tp-2", "timeout"), row("tp-3", "goal"),
              row("tp-1", "collision", "laser_box1", passable=False)]
    assert failed_scenes(trials) == [("tp-1", "collision (laser_box1)"), ("tp-2", "timeout"),
                                     ("tp-10", "fall (human_hole1)")]
    assert [s for s, _ in failed_scenes(trials, passable_only=True)] == ["tp-2", "tp-10"]


def test_falls_are_paired_with_the_person_alone():
    # The scheme falls on draws 0 and 1; the person alone (own world) falls on 1 only: one
    # fall the assistance caused. A collision with C is counted by what it hit.
    trials = [row("", "fall", "H", seed=0), row("", "fall", "H", seed=1),
              row("", "collision", "C", seed=2), row("", "goal", seed=3)]
    alone = {0: {"termination": "goal"}, 1: {"termination": "fall"},
             2: {"termination": "goal"}, 3: {"termination": "goal"}}
    c = paired_falls(trials, alone)
    assert c["falls"] == [0, 1] and c["falls_alone_passes"] == [0]
    assert paired_falls(trials, {1: alone[1]})["falls_paired"] == [1]
    assert c["hits"] == {"C": 1}
    assert (c["goal"]["k"], c["fall"]["k"], c["collision"]["k"], c["n"]) == (1, 2, 1, 4)
    assert c["goal"]["rate"] == pytest.approx(0.25)
