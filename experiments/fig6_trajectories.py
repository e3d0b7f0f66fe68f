"""Fig. 6: trajectories of the human alone, the ANM alone and the collaboration (scenario 1)."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

from mpcshare import plotting
from mpcshare.runner import simulate as run
from mpcshare.runner import summary_row

SCENARIO = "paper-obstacles"


def main(out_dir: str | Path = "figures", quick: bool = False) -> dict[str, Any]:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    results = {m: run(SCENARIO, m) for m in ("human", "anm", "collaborative")}
    fig = plotting.plot_trajectories(
        [r for r, _ in results.values()],
        title="paper-obstacles: hole B (human only), box C (laser only), doorway D (both); "
        "sizes are ours (see the scenario file)",
    )
    plotting.save_figure(fig, out / "fig6_trajectories.png")
    s = {m: summ for m, (_, summ) in results.items()}
    claims = [
        {"claim": "human alone avoids B and hits C",
         "measured": f"{s['human']['termination']} ({s['human'].get('hit', '-')})",
         "holds": s["human"]["termination"] == "collision" and s["human"].get("hit") == "C"},
        {"claim": "ANM alone avoids C and falls into B",
         "measured": f"{s['anm']['termination']} ({s['anm'].get('hit', '-')})",
         "holds": s["anm"]["termination"] == "fall" and s["anm"].get("hit") == "B"},
        {"claim": "collaboration avoids both, passes D and reaches E",
         "measured": f"{s['collaborative']['termination']}, min clearance "
                     f"{s['collaborative']['min_clearance_m']:.3f} m",
         "holds": s["collaborative"]["termination"] == "goal"},
    ]
    return {"title": "Fig. 6 — trajectories (scenario 1, paper-obstacles)",
            "figures": ["fig6_trajectories.png"],
            "text": "Seed 0; M = 1, Q_a = I, R_a = 1e-3 I (the paper's). "
                    "Each run's outcome is marked where it ends.",
            "claims": claims, "table": [summary_row(v) for v in s.values()]}


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "figures")
