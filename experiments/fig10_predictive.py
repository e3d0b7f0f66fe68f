"""Fig. 10: the paper's scheme and the predictive one on scenario 1 and on a random field.

Both schemes in collaborative mode on ``paper-obstacles`` and on one seeded random obstacle
field (``mpcshare.generate``, seed declared below, a straight-driving person who does
not see the laser-only boxes); the predictive run's plans are drawn at a few steps (the
footprint every 0.6 s of the plan and where it ends at rest), and alpha against x for both.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from mpcshare import plotting
from mpcshare.analysis import alpha_total_variation
from mpcshare.generate import FieldParams, generate
from mpcshare.runspec import RunSpec

FIELD_SEED = 10  # the field drawn (declared, not picked by outcome)
PLAN_EVERY = 40  # steps between the plans drawn


def runs(scenario: Any) -> tuple[dict[str, Any], list[tuple[int, np.ndarray]]]:
    """({scheme: RunResult}, [(k, plan poses)] of the predictive run) on one scenario."""
    out: dict[str, Any] = {}
    plans: list[tuple[int, np.ndarray]] = []
    for scheme in ("paper", "predictive"):
        loop = RunSpec(scenario, scheme=scheme).make_loop()

        def keep(rec, loop=loop) -> None:
            if loop.predictive is not None and rec.k % PLAN_EVERY == 0:
                plans.append((rec.k, loop.predictive.sequencer.last.x.copy()))

        out[scheme] = loop.run(on_step=keep)
    return out, plans


def main(out_dir: str | Path = "figures", quick: bool = False) -> dict[str, Any]:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    field = generate("field", np.random.default_rng(FIELD_SEED), FieldParams(driver="straight"),
                     name=f"field-{FIELD_SEED}")
    panels, rows = [], []
    for label, sc in (("paper-obstacles (scenario 1)", "paper-obstacles"),
                      (f"random field (seed {FIELD_SEED}, straight driver)", field)):
        res, plans = runs(sc)
        panels.append({"runs": res, "plans": plans, "label": label})
        for scheme, r in res.items():
            rows.append({"scene": label, "scheme": scheme, "termination": r.termination
                         + (f" ({r.hit})" if r.hit else ""),
                         "time [s]": round(r.records[-1].t, 1) if r.records else 0.0,
                         "alpha TV": round(alpha_total_variation(r.column("alpha")), 2),
                         "plan fallbacks": r.plan_fallbacks})
    fig = plotting.plot_predictive(panels, title="paper vs predictive scheme, collaborative")
    plotting.save_figure(fig, out / "fig10_predictive.png")
    from mpcshare.markdown import dict_table

    tv = {(r["scene"], r["scheme"]): r["alpha TV"] for r in rows}
    s1 = "paper-obstacles (scenario 1)"
    claims = [{"claim": "on scenario 1, alpha's total variation with the predictive scheme is "
                        "at most a quarter of the paper scheme's",
               "measured": f"{tv[(s1, 'predictive')]:.2f} vs {tv[(s1, 'paper')]:.2f}",
               "holds": bool(tv[(s1, "predictive")] <= 0.25 * tv[(s1, "paper")])}]
    ends = [f"{r['scheme']}: {r['termination']}" for r in rows if r["scene"] != s1]
    unseen = [r["scheme"] for r in rows if r["scene"] != s1
              and r["termination"].startswith("collision (human_")]
    why = (f" The {' and '.join(unseen)} run ends on an obstacle that the person sees and the "
           "laser does not (`human_*`, below the scan plane): the generator's straight driver "
           "does not react to what they see, and a scheme that keeps the footprint off what "
           "its laser sees cannot keep it off what it does not." if unseen else "")
    return {"title": "Fig. 10 — the predictive scheme beside the paper's",
            "figures": ["fig10_predictive.png"],
            "text": "Top: trajectories of both schemes (collaborative), the predictive run's "
                    f"plans every {PLAN_EVERY} steps (path, footprints, and the footprint "
                    "where each plan ends at rest). Bottom: alpha against x. In the field: "
                    + "; ".join(ends) + "." + why + "\n\n" + dict_table(rows),
            "claims": claims}
