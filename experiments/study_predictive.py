"""Study (issue 14, item 4): the predictive scheme's outcomes, from the simulation.

Collaborative mode, ``scheme = "predictive"``, the protective stop off throughout:

- **envelope**: paper-obstacles over the human's look-ahead 0.5, 0.7, 0.9, 1.2 m, tremor on
  (0.08 RMS, as the doorway and fault studies), seeds 0..49 each;
- **limitation**: paper-limitation's Monte Carlo (the ditch's offset and the person's
  steering: the first draws of fig. 9's spec, ``sweeps/fig9_montecarlo.toml``);
- **doorway**: the doorway benchmark's layout (``sweeps/doorway.toml``: tremor, lapses, the
  door's axis as the route) over the door widths, three start offsets, heading 0;
- **faults**: paper-obstacles with each fault kind from two onsets, for the rest of the run.

Per group: collisions, falls, goals, timeouts (a timeout where the human's route is
passable is a freeze), with 95 % Wilson intervals, the alpha total variation and the plan
fallbacks. Writes ``figures/studies/predictive.md``::

    nice -n 10 .venv/bin/python experiments/study_predictive.py figures [--quick]
"""

from __future__ import annotations

import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

from mpcshare.markdown import dict_table
from mpcshare.safety.faults import FAULT_KINDS
from mpcshare.sweep import load_spec, toml_value
from mpcshare.sweep.study import wilson_interval

LOOKAHEADS = (0.5, 0.7, 0.9, 1.2)
TREMOR = ("human.tremor_amplitude=0.08",)
#: Fig. 9's Monte Carlo, the one definition of its ranges and of the ditch they move.
MC_SPEC = Path(__file__).resolve().parent / "sweeps" / "fig9_montecarlo.toml"
DOOR_SET = ("human.tremor_amplitude=0.08", "human.lapse_rate=0.2", "human.lapse_duration=0.5",
            "human.route=[[1.0, 0.5], [1.0, 3.0]]", "sim.t_max=40.0")
WIDTHS = (0.60, 0.65, 0.70, 0.80, 1.00)
OFFSETS = (0.0, 0.15, 0.30)
ONSETS_FULL = (3.0, 12.0)
SIZES = {"full": {"seeds": 50, "mc": 60, "door_seeds": 7, "fault_seeds": 1},
         "quick": {"seeds": 2, "mc": 2, "door_seeds": 1, "fault_seeds": 1}}


def trials(size: dict[str, int]) -> list[tuple[str, str, str, int, tuple[str, ...]]]:
    """(group, cell, scenario, seed, overrides) of every trial."""
    out = []
    for la in LOOKAHEADS:
        for s in range(size["seeds"]):
            out.append(("envelope", f"look-ahead {la} m", "paper-obstacles", s,
                        TREMOR + (f"human.lookahead={la}",)))
    mc = load_spec(MC_SPEC)  # its sample i: draw i of default_rng(9), keys in file order
    for i, sample in enumerate(mc.samples[:size["mc"]]):
        out.append(("limitation", "Monte Carlo", mc.scenario, i,
                    tuple(f"{k}={toml_value(v)}" for k, v in sample.items())))
    for w in WIDTHS:
        for off in OFFSETS:
            for s in range(size["door_seeds"]):
                out.append(("doorway", f"width {w:.2f} m", "paper-doorway", s, DOOR_SET + (
                    f"obstacles.door.width={w}", f"start=[{1.0 + off}, 0.5, 1.5707963267948966]")))
    for kind in FAULT_KINDS:
        for onset in ONSETS_FULL:
            for s in range(size["fault_seeds"]):
                out.append(("faults", kind, "paper-obstacles", s, TREMOR + (
                    f'faults=[{{kind="{kind}", start={onset}, duration=inf}}]',)))
    return out


def run_one(job: tuple[str, str, str, int, tuple[str, ...]]) -> dict[str, Any]:
    from mpcshare.runner import simulate
    from mpcshare.runspec import RunSpec

    group, cell, scenario, seed, overrides = job
    _, s = simulate(RunSpec(scenario, "collaborative", seed, overrides, scheme="predictive"))
    return {"group": group, "cell": cell, "seed": seed, "termination": s["termination"],
            "hit": s.get("hit"), "tv": s["alpha_total_variation"],
            "fallbacks": s["plan_fallbacks"], "t": s["sim_time_s"], "wall": s["wall_time_s"]}


def _rate(k: int, n: int) -> str:
    lo, hi = wilson_interval(k, n)
    return f"{k}/{n} [{100 * lo:.0f}-{100 * hi:.0f} %]"


def table(rows: list[dict[str, Any]], group: str) -> str:
    cells: dict[str, list[dict[str, Any]]] = {}
    for r in rows:
        if r["group"] == group:
            cells.setdefault(r["cell"], []).append(r)
    out = []
    for cell, rs in cells.items():
        n = len(rs)
        ends = [r["termination"] for r in rs]
        hits = sorted({r["hit"] for r in rs if r["hit"]})
        out.append({"cell": cell, "collisions": _rate(ends.count("collision"), n)
                    + (f" ({', '.join(hits)})" if hits else ""),
                    "falls": _rate(ends.count("fall"), n), "goal": _rate(ends.count("goal"), n),
                    "timeouts": _rate(ends.count("timeout"), n),
                    "stopped": ends.count("stopped"),
                    "alpha TV (median)": f"{np.median([r['tv'] for r in rs]):.2f}",
                    "plan fallbacks (mean)": f"{np.mean([r['fallbacks'] or 0 for r in rs]):.1f}"})
    return dict_table(out)


def main(out_dir: str | Path = "figures", quick: bool = False, workers: int = 2) -> None:
    """Run every trial and write ``studies/predictive.md`` under ``out_dir``."""
    size = SIZES["quick" if quick else "full"]
    jobs = trials(size)
    path = Path(out_dir) / "studies" / "predictive.md"
    path.parent.mkdir(parents=True, exist_ok=True)
    from tqdm import tqdm

    from mpcshare.atomic import atomic_write_text

    heads = {"envelope": "Human-behaviour envelope: paper-obstacles, tremor 0.08 RMS, by the "
                         "person's look-ahead",
             "limitation": "paper-limitation's Monte Carlo (fig. 9's ranges)",
             "doorway": "Doorway widths (sweeps/doorway.toml's layout, 3 start offsets)",
             "faults": "Faults from 2 onsets (paper-obstacles, tremor)"}
    rows: list[dict[str, Any]] = []
    t0 = time.perf_counter()
    with ProcessPoolExecutor(workers) as pool:
        for group in heads:  # one group after the other, the file rewritten after each
            todo = [j for j in jobs if j[0] == group]
            rows += list(tqdm(pool.map(run_one, todo, chunksize=2), total=len(todo),
                              desc=group, mininterval=10))
            span = time.perf_counter() - t0
            text = ["# The predictive scheme's outcomes (issue 14)\n",
                    "`nice -n 10 .venv/bin/python experiments/study_predictive.py figures` "
                    f"({len(rows)} trials on {workers} workers in {span / 60:.1f} min, the "
                    "machine shared); collaborative, `scheme = \"predictive\"`, the protective "
                    "stop off. Counts with 95 % Wilson intervals.\n"]
            for g, head in heads.items():
                if any(r["group"] == g for r in rows):
                    text += [f"## {head}\n", table(rows, g), ""]
            atomic_write_text(path, "\n".join(text) + "\n")
            atomic_write_text(path.with_suffix(".json"), json.dumps(rows) + "\n")
            print(f"wrote {path} ({len(rows)} trials, {span:.0f} s)", flush=True)


if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    workers = next((int(a.split("=")[1]) for a in sys.argv if a.startswith("--workers=")), 2)
    main(args[0] if args else "figures", quick="--quick" in sys.argv, workers=workers)
