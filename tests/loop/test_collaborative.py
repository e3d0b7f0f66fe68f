"""Issue 21: the collaborative scheme on scenes of our own and on the paper's scenarios.

Scenes where the old default (``predictive``) falls or freezes and the collaborative scheme
reaches the goal: a drop-off only the person sees beside the laser's detour round a box
only the laser sees (the person alone passes: it is beside their straight line), and an L
corridor whose inside corner the person cuts (the person alone passes). A dead end the
person pushes into: the chair stops and stays stopped, no back and forth. The paper's
scenario 1 (goal through D, alpha's total variation at most a quarter of the paper
scheme's) and its limitation (fig. 9: E reached, C and H avoided).
"""

from __future__ import annotations

import numpy as np
import pytest

from mpcshare.analysis import alpha_total_variation
from mpcshare.collaborative import ESCAPES
from mpcshare.runspec import RunSpec
from mpcshare.scenario import scenario_from_dict

PLATFORM = {"width": 0.55, "length": 0.65}


def reversals(res) -> int:
    """Sign changes of v (|v| > 0.01 m/s)."""
    v = np.asarray(res.column("v"))
    s = np.sign(v[np.abs(v) > 0.01])
    return int(np.sum(s[1:] != s[:-1]))


def run(scene, scheme, seed=0, overrides=()):
    return RunSpec(scene, "collaborative", seed, tuple(overrides),
                   scheme=scheme).make_loop().run()


def drop_off():
    """A box only the laser sees 1.8 m ahead, a drop-off only the person sees to its right.

    The person drives straight for the goal (their straight line passes 0.13 m from the
    drop-off's edge with the footprint) and steers away (0.64 of full turn) when the
    platform's path, extrapolated 0.65 m, meets it.
    """
    hole = [[0.496, -1.014], [3.371, -1.014], [3.371, -0.406], [0.496, -0.406]]
    box = [[1.793, -0.161], [2.222, -0.161], [2.222, 0.268], [1.793, 0.268]]
    return scenario_from_dict({
        "name": "drop-off-beside-the-detour", "start": [0, 0, 0], "goal": [5.55, 0, 0],
        "sim": {"T": 0.1, "t_max": 60.0, "goal_tolerance": 0.25}, "platform": PLATFORM,
        "obstacles": [
            {"id": "H", "type": "hole", "vertices": hole, "perceived_by_human": True},
            {"id": "C", "type": "polygon", "vertices": box, "height": 0.6,
             "perceived_by_human": False}],
        "human": {"route": [[5.55, 0.0]], "speed": 0.3, "lookahead": 1.47,
                  "dangers": [hole], "avoid_distance": 0.65, "avoid_turn": 0.64},
        "anm": {"v_nominal": 0.3}})


def wall(a, b, out, i):
    ox, oy = 0.1 * out[0], 0.1 * out[1]
    return {"id": f"wall{i}", "type": "polygon", "height": 2.0, "perceived_by_human": True,
            "vertices": [list(a), list(b), [b[0] + ox, b[1] + oy], [a[0] + ox, a[1] + oy]]}


def l_corridor(t_max=45.0):
    """An L corridor 1.10 m wide turning left at x = 3.45 m; the person cuts the corner.

    Their route turns 0.33 m before the corner's centre line, pure pursuit 1.14 m ahead,
    tremor 0.05: alone, they reach the goal in 26.9 s.
    """
    h, cx, end = 0.552, 3.448, 5.721
    walls = [((-0.8, -h), (cx + h, -h), (0, -1)), ((cx + h, -h), (cx + h, end), (1, 0)),
             ((-0.8, h), (cx - h, h), (0, 1)), ((cx - h, h), (cx - h, end), (-1, 0)),
             ((cx - h, end), (cx + h, end), (0, 1)), ((-0.8, -h), (-0.8, h), (-1, 0))]
    return scenario_from_dict({
        "name": "l-corridor-cut-corner", "start": [0, 0, 0], "goal": [cx, 4.221, 1.5708],
        "sim": {"T": 0.1, "t_max": t_max, "goal_tolerance": 0.25}, "platform": PLATFORM,
        "obstacles": [wall(a, b, o, i) for i, (a, b, o) in enumerate(walls)],
        "human": {"route": [[3.116, 0.0], [cx, 0.332], [cx, 4.221]], "speed": 0.3,
                  "lookahead": 1.14, "tremor_amplitude": 0.05},
        "anm": {"v_nominal": 0.3}})


def dead_end():
    """A corridor 1.2 m wide closed 2.5 m ahead; the person pushes straight on into it."""
    walls = [((-0.8, -0.6), (2.5, -0.6), (0, -1)), ((-0.8, 0.6), (2.5, 0.6), (0, 1)),
             ((2.5, -0.7), (2.5, 0.7), (1, 0)), ((-0.8, -0.6), (-0.8, 0.6), (-1, 0))]
    return scenario_from_dict({
        "name": "dead-end", "start": [0, 0, 0], "goal": [4.0, 0, 0],
        "sim": {"T": 0.1, "t_max": 25.0, "goal_tolerance": 0.25}, "platform": PLATFORM,
        "obstacles": [wall(a, b, o, i) for i, (a, b, o) in enumerate(walls)],
        "human": {"route": [[4.0, 0.0]], "speed": 0.3, "lookahead": 1.0},
        "anm": {"v_nominal": 0.3}})


@pytest.mark.slow
def test_beside_the_detour_the_old_scheme_falls_the_collaborative_one_passes():
    # Broken on purpose (PersonSide.allowed always True: the person's reaction not heeded):
    # the ANM's detour goes on toward the drop-off and the collaborative run falls too.
    old = run(drop_off(), "predictive")
    assert old.termination == "fall" and old.hit == "H"
    new = run(drop_off(), "collaborative")
    assert new.termination == "goal", (new.termination, new.hit)


@pytest.mark.slow
def test_at_the_inside_corner_the_old_scheme_shuttles_the_collaborative_one_passes():
    # Broken on purpose (the ANM's direction VFH's, as the predictive scheme's): it goes
    # back and forth at the inside corner and times out.
    old = run(l_corridor(), "predictive")
    assert old.termination == "timeout" and reversals(old) > 10
    new = run(l_corridor(), "collaborative")
    assert new.termination == "goal", (new.termination, new.hit)
    assert reversals(new) <= 2


def test_in_a_dead_end_it_stops_and_stays_stopped():
    # Broken on purpose (no hold: CollaborativeLayer.step never sets _held): the plans
    # tremble at the wall's margin, v changing sign every few periods (24 sign changes).
    # (Measured: it backs out 3 times, ESCAPES, before it stops for good; the rule for a new
    # way out from a new spot does not tell this dead end apart. Said in the README.)
    res = run(dead_end(), "collaborative")
    assert res.termination == "timeout" and res.hit is None
    assert reversals(res) <= 2 * ESCAPES  # at most ESCAPES ways out for the one command
    v = np.asarray(res.column("v"))
    assert np.abs(v[-50:]).max() < 1e-3  # the last 5 s at rest


@pytest.fixture(scope="module")
def obstacles():
    return {(scheme, seed): run("paper-obstacles", scheme, seed)
            for scheme in ("paper", "collaborative") for seed in (0, 1, 2)}


@pytest.mark.parametrize("seed", (0, 1, 2))
def test_scenario_1_reaches_e_through_the_doorway(obstacles, seed):
    res = obstacles["collaborative", seed]
    assert res.termination == "goal", (res.termination, res.hit)
    assert np.asarray(res.column("x")).max() > 6.2


def test_alpha_varies_at_most_a_quarter_of_the_papers_on_scenario_1(obstacles):
    tv = {k: alpha_total_variation(r.column("alpha")) for k, r in obstacles.items()}
    assert tv["collaborative", 0] <= 0.25 * tv["paper", 0], tv
    total = {s: sum(tv[s, k] for k in (0, 1, 2)) for s in ("paper", "collaborative")}
    assert total["collaborative"] <= 0.25 * total["paper"], total


def test_the_limitation_reaches_e_round_c_clear_of_h():
    res = run("paper-limitation", "collaborative")
    assert res.termination == "goal", (res.termination, res.hit)
