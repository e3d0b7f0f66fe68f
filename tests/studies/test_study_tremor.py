"""The tremor study (issue 6, 2c): band energies; the relation U = (1 - g) U_h + g U_m it uses."""

from __future__ import annotations

import numpy as np
import pytest

from mpcshare.runner import simulate
from mpcshare.scenario import load_scenario
from mpcshare.sequencer import first_step_gain
from mpcshare.sweep.cells import tremor_cell
from mpcshare.sweep.study import from_json, group_rows, narrow
from mpcshare.sweep.trials import tremor_trial


@pytest.fixture(scope="module")
def quick(run_quick, study_spec):
    """The paper's M = 1, R_a = 1e-3 I, tremor 0 and 0.08, one seed: (report, cells)."""
    sweep = study_spec("tremor")
    sweep = narrow(sweep, {"sequencer.horizon": (1,), "sequencer.r": sweep.grid["sequencer.r"][:1],
                           "human.tremor_amplitude": (0.0, 0.08)}, seeds=(0,))
    rows, rep = run_quick(sweep, tremor_trial)
    cells = group_rows(rows, lambda r: (int(r["sequencer.horizon"]),
                                        float(from_json(r["sequencer.r"])[0]),
                                        float(r["human.tremor_amplitude"])),
                       ("M", "r", "amp"), tremor_cell)
    return rep, {"cells": cells, "report": rep}


def test_the_band_measured_holds_the_tremor(quick):
    # The aliased 4-8 Hz tremor must dominate 2-5 Hz: U_h's band RMS with tremor 0.08 is
    # many times that without (the intent's own content there).
    rep, res = quick
    assert rep.failed == 0 and len(res["cells"]) == 2
    by = {c["amp"]: c for c in res["cells"]}
    assert by[0.08]["fwd_uh_rms"] > 5 * by[0.0]["fwd_uh_rms"]
    assert by[0.08]["rot_uh_rms"] > 3 * by[0.0]["rot_uh_rms"]


@pytest.mark.parametrize(("M", "r", "g"), [(1, 1e-3, 1 / 1.001), (1, 1.0, 0.5)])
def test_first_gain_at_m1_is_q_over_q_plus_r(M, r, g):
    sc = load_scenario("paper-obstacles", [f"sequencer.horizon={M}", f"sequencer.r=[{r},{r},{r}]"])
    assert first_step_gain(sc.sequencer)[0] == pytest.approx(g, rel=1e-12)


def test_sequencer_output_is_between_human_and_blend_on_the_trace():
    # U(k) = (1 - g) U_h(k) + g U_m(k) under constant prediction: the relation the fragment's
    # reading of eq. 22 rests on, checked on a closed-loop trace with R_a = I (g = 0.5).
    over = ["human.tremor_amplitude=0.08", "sequencer.r=[1.0, 1.0, 1.0]", "sim.t_max=15.0"]
    res, _ = simulate("paper-obstacles", "collaborative", 3, over)
    g = first_step_gain(res.scenario.sequencer)[0]
    a = res.column("alpha")
    assert (a > 0).any()
    for ax in ("x", "y", "theta"):
        uh, uc = res.column(f"uh_{ax}"), res.column(f"uc_{ax}")
        um = (1 - a) * uh + a * uc
        np.testing.assert_array_equal(res.column(f"um_{ax}"), um)  # the trace's U_m column
        np.testing.assert_allclose(res.column(f"u_{ax}"), (1 - g) * uh + g * um, atol=1e-12)
