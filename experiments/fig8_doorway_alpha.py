"""Fig. 8: alpha against step k over ten seeded doorway trials with tremor (scenario 2)."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

from mpcshare import plotting
from mpcshare.runner import simulate as run
from mpcshare.runner import summary_row

SCENARIO = "paper-doorway"


def main(out_dir: str | Path = "figures", quick: bool = False) -> dict[str, Any]:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    seeds = range(3) if quick else range(10)
    runs = [run(SCENARIO, "collaborative", seed=s) for s in seeds]
    title = f"paper-doorway, collaborative, {len(runs)} seeded trials, tremor on"
    fig = plotting.plot_alpha_vs_k([r for r, _ in runs], title=title)
    plotting.save_figure(fig, out / "fig8_doorway_alpha.png")
    passed = sum(s["termination"] == "goal" for _, s in runs)
    claims = [{"claim": "ten of ten doorway trials pass",
               "measured": f"{passed} of {len(runs)} reach the goal beyond the doorway",
               "holds": passed == len(runs) and len(runs) == 10}]
    return {"title": "Fig. 8 — alpha against k, doorway passing (scenario 2)",
            "figures": ["fig8_doorway_alpha.png"],
            "text": "0.65 m doorway, 0.55 m platform; the human model's tremor on (4-8 Hz).",
            "claims": claims, "table": [summary_row(s) for _, s in runs]}


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "figures")
