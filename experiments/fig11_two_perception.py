"""Fig. 11 (issue 21): two perceptions, one chair: the schemes side by side on one scene.

One scene of the two-perception study (:mod:`mpcshare.generate.two_perception`, ``mpcshare
generate two-perception --seed 21 --count 300 --tremor 0.08``; the scene declared below)
where the laser's detour round a box only it sees leads toward a hazard only the person
sees: each scheme in collaborative mode (seed 0), its trajectory, alpha and the
intervention |U - U_h| against time.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from mpcshare import plotting
from mpcshare.generate.two_perception import (
    TwoPerceptionParams,
    generate_two_perception,
    scene_tags,
)
from mpcshare.runner import describe, simulate
from mpcshare.runspec import RunSpec
from mpcshare.schemes import DEFAULT, scheme_names

#: The study's draws (experiments/study_two_perception.py): seed 21, tremor 0.08.
SEED, TREMOR = 21, 0.08
#: The scene drawn: scene 7 of seed 21. Chosen from the old schemes' runs in the study (the
#: laser's detour leads into the hole: paper and predictive fall), not from the new scheme's.
SCENE = 7
SCHEMES = ("paper", "paper-stick", "predictive", "collaborative", DEFAULT)


def scene() -> Any:
    """Scene SCENE of the study, drawn as ``write_scenes`` draws it."""
    params = TwoPerceptionParams(scene=replace(TwoPerceptionParams().scene,
                                               tremor_amplitude=TREMOR))
    rng = np.random.default_rng(SEED).spawn(SCENE + 1)[SCENE]
    return generate_two_perception(rng, params, name=f"two-perception-{SEED}-{SCENE}")


def main(out_dir: str | Path = "figures", quick: bool = False) -> dict[str, Any]:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    sc = scene()
    names = tuple(s for s in dict.fromkeys(SCHEMES) if s in scheme_names())
    runs, rows = {}, []
    short = ("sim.t_max=8.0",) if quick else ()  # quick: the first 8 s only (tests)
    for s in names:
        res, summ = simulate(RunSpec(sc, scheme=s, overrides=short))
        runs[s] = res
        rows.append({"scheme": s, "termination": describe(summ),
                     "time [s]": round(summ["sim_time_s"], 1),
                     "alpha TV": round(summ["alpha_total_variation"], 2),
                     "mean abs(U - U_h) [mm]": round(1e3 * summ["mean_intervention_m"], 2),
                     "direction reversals": summ["direction_reversals"],
                     "stalled [s]": round(summ["time_stalled_s"], 1)})
    _, alone_s = simulate(RunSpec(sc, mode="human", overrides=short))
    tags = scene_tags(sc)
    fig = plotting.plot_two_perception(
        runs, title=f"{sc.name} ({tags['layout']}): the box (red) only the laser sees, the "
                    f"{tags['hazard']} (hatched) only the person sees; collaborative, seed 0")
    plotting.save_figure(fig, out / "fig11_two_perception.png")
    from mpcshare.markdown import dict_table

    ends = "; ".join(f"`{r['scheme']}`: {r['termination']}" for r in rows)
    return {"title": "Fig. 11 — two perceptions, one chair",
            "figures": ["fig11_two_perception.png"],
            "text": f"Scene `{sc.name}` (`mpcshare generate two-perception --seed {SEED} "
                    f"--count {SCENE + 1} --tremor {TREMOR}` writes it): {sc.description}. "
                    "Each scheme collaborative, seed 0; top: the trajectory (the footprint "
                    "every 2 s, the person's route dotted), middle: alpha, bottom: the "
                    "intervention |U - U_h| per step. " + ends + f". The person alone in the "
                    f"whole world: {describe(alone_s)} (they do not see the box)."
                    + "\n\n" + dict_table(rows)}


if __name__ == "__main__":
    main()
