"""summary.json's direction_reversals and time_stalled_s, against answers worked out by hand.

Breaks tried: counting every sign change without the dead band (``np.sign(a)`` over all of
``v``) fails ``test_reversals_skip_the_dead_band``; counting stalls without the person's
command (``still`` alone) fails ``test_stall_needs_the_person_to_ask_for_motion``; the
summary reading ``omega`` from ``uh_theta`` fails ``test_summary_counts_both_from_the_trace``.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from mpcshare.analysis import OMEGA_STILL, V_STILL, direction_reversals, time_stalled
from mpcshare.execution import UnicycleState
from mpcshare.loop import RunResult, StepRecord
from mpcshare.runner import summarize
from mpcshare.runspec import RunSpec
from mpcshare.scenario import load_scenario


def moving(k: int, v: float, omega: float, uh: tuple[float, float, float]) -> StepRecord:
    """Step k's record: everything zero but v, omega and U_h (and the text fields)."""
    kw = {f.name: 0.0 for f in dataclasses.fields(StepRecord)}
    kw.update(k=k, blocked=False, protective=False, phase="supervision", fault="",
              solver_status="optimal", clearance=1.0, v=v, omega=omega,
              uh_x=uh[0], uh_y=uh[1], uh_theta=uh[2])
    return StepRecord(**kw)


def test_reversals_of_a_sampled_sine_are_its_zero_crossings():
    # v = 0.3 sin(2 pi t) over 3 periods, sampled every 0.01 s: zero crossings at t = 0.5,
    # 1, 1.5, 2, 2.5 (t = 0 is inside the dead band and does not count).
    t = np.arange(0.0, 3.0, 0.01)
    assert direction_reversals(0.3 * np.sin(2 * math.pi * t)) == 5
    # A run that only goes forward (at any speed) has none; one trip back and forth, two.
    assert direction_reversals([0.3, 0.1, 0.25, 0.02]) == 0
    assert direction_reversals([0.2, -0.2, 0.2]) == 2
    assert direction_reversals([]) == 0 and direction_reversals([-0.3]) == 0


def test_reversals_skip_the_dead_band():
    # Passing through zero (or resting at it) counts once; noise about a standstill, below
    # the 1 cm/s band, not at all.
    eps = V_STILL
    assert direction_reversals([0.2, 0.0, 0.0, 0.0, -0.1]) == 1
    assert direction_reversals([0.2, 0.5 * eps, -0.5 * eps, 0.5 * eps, 0.2]) == 0
    assert direction_reversals([0.2, 0.5 * eps, -0.5 * eps, -eps, 0.2]) == 2
    assert direction_reversals([0.004, -0.004] * 50) == 0
    assert direction_reversals([0.004, -0.004] * 50, eps=0.001) == 99


def test_stall_is_still_platform_under_a_moving_command():
    # T = 0.1 s, 10 steps, the person asks 0.3 m/s throughout; the platform is told 0 on
    # steps 3..6 (4 steps = 0.4 s) and turns at 0.1 rad/s on step 4 (not still): 0.3 s.
    T = 0.1
    v = [0.3] * 3 + [0.0] * 4 + [0.3] * 3
    w = [0.0] * 10
    vh, wh = [0.3] * 10, [0.0] * 10
    assert time_stalled(v, w, vh, wh, T) == pytest.approx(0.4)
    w[4] = 0.1
    assert time_stalled(v, w, vh, wh, T) == pytest.approx(0.3)
    # Creeping below the thresholds is still a stall; at them it is motion.
    v2 = [0.5 * V_STILL] * 10
    assert time_stalled(v2, [0.5 * OMEGA_STILL] * 10, vh, wh, T) == pytest.approx(1.0)
    assert time_stalled([V_STILL] * 10, w, vh, wh, T) == 0.0


def test_stall_needs_the_person_to_ask_for_motion():
    # The platform stands for 10 steps; the person asks only on steps 2, 3 (forward) and
    # 7 (a turn on the spot at 0.2 rad/s): 3 stalled steps. A stick let go asks nothing.
    T = 0.1
    vh = [0.0, 0.0, 0.3, 0.3, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    wh = [0.0] * 7 + [0.2, 0.0, 0.0]
    assert time_stalled([0.0] * 10, [0.0] * 10, vh, wh, T) == pytest.approx(0.3)
    assert time_stalled([0.0] * 10, [0.0] * 10, [0.0] * 10, [0.0] * 10, T) == 0.0


def test_summary_counts_both_from_the_trace():
    # 7 steps of T = 0.1 s (paper-obstacles): v = +, 0, -, -, 0, 0, + (2 reversals); the
    # person asks 0.03 m per step (0.3 m/s) on steps 0-3 and turns 0.02 rad per step
    # (0.2 rad/s) on steps 4-5: step 1 (v = 0, omega = 0) and step 5 (v = 0, omega = 0) are
    # stalled, step 4 turns on the spot at 0.3 rad/s (not stalled): 0.2 s.
    vs = [0.2, 0.0, -0.1, -0.2, 0.0, 0.0, 0.1]
    ws = [0.0, 0.0, 0.0, 0.3, 0.3, 0.0, 0.0]
    uhs = [(0.03, 0.0, 0.0)] * 4 + [(0.0, 0.0, 0.02)] * 2 + [(0.0, 0.0, 0.0)]
    recs = [moving(k, v, w, uh) for k, (v, w, uh) in enumerate(zip(vs, ws, uhs, strict=True))]
    res = RunResult(load_scenario("paper-obstacles"), "collaborative", 0, recs, "timeout",
                    None, 0.0, 0, "riccati", 1, UnicycleState(0.0, 0.0, 0.0, 0.0, 0.0))
    s = summarize(res)
    assert s["direction_reversals"] == 2
    assert s["time_stalled_s"] == pytest.approx(0.2)


def test_paper_scenario_1_runs_forward_without_stalling():
    # The human alone and the paper's collaboration on scenario 1 only ever drive forward
    # (pure pursuit, the Riccati sequencer's M = 1 step toward X_m ahead): no reversal, no
    # stall (measured on seed 0; figs. 6-7's runs).
    for mode in ("human", "collaborative"):
        res = RunSpec("paper-obstacles", mode=mode, scheme="paper").make_loop().run()
        s = summarize(res)
        assert s["direction_reversals"] == 0 and s["time_stalled_s"] == 0.0, mode
