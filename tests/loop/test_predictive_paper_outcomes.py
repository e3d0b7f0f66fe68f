"""Issue 14: the predictive scheme keeps the paper's outcomes on scenario 1 (paper-obstacles).

The agents alone step the paper's layers in every scheme (tests/loop/test_paper_outcomes.py
checks them); here the collaboration under ``scheme = "predictive"`` must still avoid B and C
and reach E, with alpha small near the hole B (which the ANM would drive into) and high near
the box C (which the person would hit), and alpha's total variation over the run at most a
quarter of the paper scheme's (no on/off chatter): on the scenario's own run (seed 0, fig. 10)
and over seeds 0-4 together. Seed by seed it is not always so: seed 1 gives 3.86 against
14.17 (0.27; measured at issue 14's close, where seeds 0-7 gave 0.15-0.27).
"""

from __future__ import annotations

import numpy as np
import pytest

from mpcshare.analysis import alpha_total_variation
from mpcshare.runspec import RunSpec

SEEDS = (0, 1, 2, 3, 4)


@pytest.fixture(scope="module")
def runs():
    return {(scheme, seed): RunSpec("paper-obstacles", "collaborative", seed,
                                    scheme=scheme).make_loop().run()
            for scheme in ("paper", "predictive") for seed in SEEDS}


@pytest.mark.parametrize("seed", SEEDS)
def test_predictive_collaboration_reaches_e_with_alpha_low_at_b_high_at_c(runs, seed):
    res = runs["predictive", seed]
    assert res.termination == "goal", (res.termination, res.hit)
    x, alpha = np.asarray(res.column("x")), np.asarray(res.column("alpha"))
    assert x.max() > 6.2  # through the doorway D
    assert alpha[(x >= 1.0) & (x <= 2.0)].max() < 0.5  # near B: the person leads
    assert alpha[(x >= 2.5) & (x <= 4.0)].max() > 0.9  # near C: the ANM leads


def test_predictive_alpha_varies_at_most_a_quarter_of_the_papers(runs):
    tv = {(scheme, seed): alpha_total_variation(runs[scheme, seed].column("alpha"))
          for scheme in ("paper", "predictive") for seed in SEEDS}
    assert tv["paper", 0] > 0.0
    assert tv["predictive", 0] <= 0.25 * tv["paper", 0], tv
    total = {scheme: sum(tv[scheme, seed] for seed in SEEDS) for scheme in ("paper", "predictive")}
    assert total["predictive"] <= 0.25 * total["paper"], total
