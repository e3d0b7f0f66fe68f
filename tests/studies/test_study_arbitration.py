"""The arbitration study (issue 6, 2b): disagreement is |U - U_h| of the trace."""

from __future__ import annotations

import pytest

from mpcshare.runspec import RunSpec
from mpcshare.sweep.cells import arbitration_cell
from mpcshare.sweep.study import group_rows, narrow
from mpcshare.sweep.trials import arbitration_trial


@pytest.fixture(scope="module")
def lookahead(run_quick, study_spec):
    """The look-ahead sweep at two look-aheads, one seed: (report, cells by look-ahead x mode)."""
    sweep = narrow(study_spec("arbitration_lookahead"), {"human.lookahead": (0.5, 1.0)},
                   seeds=(0,))
    rows, rep = run_quick(sweep, arbitration_trial)
    cells = group_rows(rows, lambda r: (float(r["human.lookahead"]), r["mode"]),
                       ("lookahead", "mode"), arbitration_cell)
    return rep, cells


def test_human_alone_has_no_disagreement_and_collaboration_has_some(lookahead):
    # In human mode alpha = 0, so X_m = X + U_h and the sequencer adds U_a = g (U_m - U_h) = 0:
    # U equals U_h at every step. Collaboration on paper-obstacles corrects round C.
    rep, cells = lookahead
    assert rep.failed == 0 and {c["mode"] for c in cells} == {"human", "collaborative"}
    for c in cells:
        if c["mode"] == "human":
            assert c["dis_mm"] == 0.0 and c["mean_alpha"] == 0.0
        else:
            assert c["dis_mm"] > 0.0 and c["mean_alpha"] > 0.0


def test_disagreement_is_measured_on_the_trace():
    s = arbitration_trial(RunSpec("paper-obstacles", "collaborative", 0, ("sim.t_max=12.0",)))
    # Bounded by the human's own step plus the ANM's (both about 30 mm at 0.3 m/s).
    assert 0.0 < s["disagreement_mm"] < 2 * s["step_mm"] + 1e-9
    assert s["disagreement_corr_mm"] > s["disagreement_mm"]  # all of it is in correction
