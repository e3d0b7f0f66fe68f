"""Fig. 7: the ANM's weight alpha against x in the collaborative run of scenario 1."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import numpy as np

from mpcshare import plotting
from mpcshare.runner import simulate as run

SCENARIO = "paper-obstacles"


def main(out_dir: str | Path = "figures", quick: bool = False) -> dict[str, Any]:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    res, summ = run(SCENARIO, "collaborative")
    fig = plotting.plot_alpha_vs_x(res, marks={"B": 1.5, "C": 3.5, "D": 6.2},
                                   title="paper-obstacles, collaborative, seed 0")
    plotting.save_figure(fig, out / "fig7_alpha_vs_x.png")
    x, a = res.column("x"), res.column("alpha")
    near_b = a[(x >= 1.0) & (x <= 2.0)]
    near_c = a[(x >= 2.5) & (x <= 4.0)]
    max_b = float(near_b.max()) if near_b.size else float("nan")
    max_c = float(near_c.max()) if near_c.size else float("nan")
    claims = [
        {"claim": "alpha small near B (max for x in [1, 2] well under 0.5)",
         "measured": f"max alpha = {max_b:.3f}", "holds": bool(max_b < 0.25)},
        {"claim": "alpha close to 1 near C (above 0.9)",
         "measured": f"max alpha for x in [2.5, 4] = {max_c:.3f}", "holds": bool(max_c > 0.9)},
    ]
    return {"title": "Fig. 7 — alpha against x (scenario 1)", "figures": ["fig7_alpha_vs_x.png"],
            "text": "alpha comes in pulses near C, not as one smooth rise: each correction "
                    "turns the platform away, the human (who does not see C) steers back "
                    "toward their route, and a step whose U_h is a turn on the spot has no "
                    "translation, so P_h = 1 and the mediator returns to supervision "
                    "(DESIGN.md: no motion, P = 1). "
                    f"Collaborative run, termination: {summ['termination']}; "
                    f"correction phase in {100 * summ['correction_fraction']:.0f}% of steps; "
                    f"mean alpha {summ['mean_alpha']:.3f}; alpha > 0 for x in "
                    f"{_ranges(x, a)}.",
            "claims": claims}


def _ranges(x: np.ndarray, a: np.ndarray) -> str:
    on = a > 1e-9
    if not on.any():
        return "none"
    spans, start = [], None
    for i, v in enumerate(on):
        if v and start is None:
            start = i
        if (not v or i == len(on) - 1) and start is not None:
            end = i if v else i - 1
            spans.append(f"[{x[start]:.2f}, {x[end]:.2f}]")
            start = None
    return ", ".join(spans)


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "figures")
