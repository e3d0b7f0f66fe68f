"""The paper's outcomes (sec. 4) come out of the simulation on the built-in scenarios.

Nothing is arranged: the human model follows its own route, the ANM sees only what the
simulated laser returns, and the mediator's C and P0 are the defaults of MediatorParams.
Each outcome is checked under the paper's scheme and under ``paper-stick``, fig. 9's fix of
the paper's limitation (sec. 2.4), which must keep them.
"""

from __future__ import annotations

import numpy as np
import pytest

from mpcshare.runner import simulate
from mpcshare.schemes import get_scheme

#: The scenarios' own settings (the paper's scheme), and fig. 9's fix over them.
SCHEMES = {"paper": [], "paper-stick": list(get_scheme("paper-stick").settings)}


@pytest.fixture(scope="module", params=list(SCHEMES))
def obstacles_runs(request):
    return {m: simulate("paper-obstacles", m, 0, SCHEMES[request.param])
            for m in ("human", "anm", "collaborative")}


def test_human_alone_avoids_b_and_hits_c(obstacles_runs):
    res, s = obstacles_runs["human"]
    assert s["termination"] == "collision" and s["hit"] == "C"
    # It went round the hole: it passed x = 1.5 without falling.
    assert res.column("x").max() > 1.75


def test_anm_alone_avoids_c_and_falls_into_b(obstacles_runs):
    res, s = obstacles_runs["anm"]
    assert s["termination"] == "fall" and s["hit"] == "B"


def test_collaboration_avoids_both_passes_d_and_reaches_e(obstacles_runs):
    res, s = obstacles_runs["collaborative"]
    assert s["termination"] == "goal", s
    assert not s["collided"] and not s["fell"]
    assert res.column("x").max() > 6.2  # through the doorway D
    assert s["min_clearance_m"] > 0.0


def test_alpha_small_near_b_and_close_to_one_near_c(obstacles_runs):
    res, _ = obstacles_runs["collaborative"]
    x, a = res.column("x"), res.column("alpha")
    assert a[(x >= 1.0) & (x <= 2.0)].max() < 0.25
    assert a[(x >= 2.5) & (x <= 4.0)].max() > 0.9


def test_alpha_in_unit_interval_and_phases_consistent(obstacles_runs):
    for res, _ in obstacles_runs.values():
        a = res.column("alpha")
        assert np.all((a >= 0) & (a <= 1))
        sup = res.column("phase") == "supervision"
        assert np.all(a[sup] == 0.0)


@pytest.mark.parametrize("scheme", list(SCHEMES))
def test_ten_of_ten_doorway_trials_pass_with_tremor(scheme):
    out = [simulate("paper-doorway", "collaborative", s, SCHEMES[scheme])[1]
           for s in range(10)]
    assert [s["termination"] for s in out] == ["goal"] * 10
