"""Study (issue 21, 4): fig. 9's 200 Monte Carlo draws under every scheme, and the person alone.

Fig. 9's Monte Carlo (``sweeps/fig9_montecarlo.toml``: paper-limitation's ditch H at a drawn
offset left of the path, the person's reaction strength, look-ahead and pursuit drawn; draw
i on seed i) run collaboratively under ``paper``, ``paper-stick``, the old ``predictive``
and the default scheme, beside the person alone in the whole world and in their own world
(the scene without C, which only the laser sees). Per scheme: goal (E reached), collisions
(with C), falls (into H), and every fall paired with the person alone in their own world on
the same draw (:func:`mpcshare.sweep.two_perception.paired_falls`): a fall where the person
alone does not fall is one the assistance caused. Trials in ``runs/limitation.sqlite``
(resumable)::

    nice -n 10 python experiments/study_limitation.py figures [--workers=N] [--report]
        [--schemes=A,B]

``--report`` runs nothing and reports the trials the store holds (a partial count);
``--schemes=A,B`` runs (or reports) those schemes only, beside the person alone, into the
same store (a later full run skips them).
"""

from __future__ import annotations

import json
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from mpcshare.atomic import atomic_write_text
from mpcshare.generate import human_world
from mpcshare.markdown import md_table
from mpcshare.scenario import load_scenario, read_toml, scenario_to_toml
from mpcshare.schemes import DEFAULT, scheme_names
from mpcshare.sweep import spec_from_dict
from mpcshare.sweep.scenes import run_sweeps
from mpcshare.sweep.study import revisions_text, store_timing, study_options, timing_text
from mpcshare.sweep.two_perception import paired_falls
from mpcshare.toml_writer import toml_value

NAME = "limitation"
HERE = Path(__file__).resolve().parent
RUNS = HERE.parent / "runs"
MC_SPEC = HERE / "sweeps" / "fig9_montecarlo.toml"
WORKERS = 2
SCHEMES = ("paper", "paper-stick", "predictive", "collaborative", DEFAULT)
QUICK_DRAWS = 2
#: The issue's targets for the default scheme.
TARGET_GOAL = 0.95


def specs(scene_dir: Path, quick: bool,
          only: tuple[str, ...] | None = None) -> dict[str, Any]:
    """The Monte Carlo spec per series: each scheme (of ``only``), the person alone twice."""
    doc = read_toml(MC_SPEC)
    if quick:
        for r in doc["random"].values():
            r["n"] = QUICK_DRAWS
    scene_dir.mkdir(parents=True, exist_ok=True)
    own = scene_dir / "paper-limitation-human-world.toml"
    text = scenario_to_toml(human_world(load_scenario(doc["scenario"])))
    if not own.is_file() or own.read_text() != text:
        atomic_write_text(own, text)
    out = {s: spec_from_dict({**doc, "set": [f"scheme={s}"]}, str(MC_SPEC), MC_SPEC.parent)
           for s in dict.fromkeys(SCHEMES) if s in scheme_names()
           and (only is None or s in only)}
    out["human alone"] = spec_from_dict({**doc, "modes": ["human"]}, str(MC_SPEC),
                                        MC_SPEC.parent)
    out["human alone, own world"] = spec_from_dict(
        {**doc, "scenario": str(own), "modes": ["human"]}, str(MC_SPEC), MC_SPEC.parent)
    return out


def run_order(sweeps: dict[str, Any]) -> list[Any]:
    """The specs in the order they run: the targets' trials first, then the rest.

    The default scheme (and the new one) and the person alone in their own world go first.
    """
    first = [s for s in (DEFAULT, "collaborative", "human alone, own world") if s in sweeps]
    return [sweeps[s] for s in dict.fromkeys([*first, *sweeps])]


def main(out_dir: str | Path = "figures", quick: bool = False,
         workers: int = WORKERS, run: bool = True,
         only: tuple[str, ...] | None = None) -> dict[str, Any]:
    """Run the study; write ``studies/limitation.md``. Quick: 2 draws, a temporary store.

    ``run=False`` (``--report``): report the trials the store holds (a partial count).
    ``only`` (``--schemes=A,B``): these schemes only, beside the person alone.
    """
    t0 = time.perf_counter()
    out = Path(out_dir) / "studies"
    out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        base = Path(tmp) if quick else RUNS
        sweeps = specs(base / "scenes" / NAME, quick, only)
        rows, rep = run_sweeps(run_order(sweeps), base / f"{NAME}.sqlite",
                               1 if quick else workers, run=run)
        timing = store_timing(rows)
    got = {r["trial_key"]: r for r in rows}
    series = {name: [{**got[t.key], "seed": t.seed} for t in sw.trials() if t.key in got]
              for name, sw in sweeps.items()}
    series = {name: rows for name, rows in series.items() if rows or name.startswith("human")}
    alone = {t["seed"]: t for t in series["human alone, own world"]}
    cells = {name: paired_falls(ts, alone) for name, ts in series.items()}
    md = out / f"{NAME}.md"
    text = fragment(cells, max(c["n"] for c in cells.values()), rep, timing,
                    time.perf_counter() - t0, quick) + failed_draws(series)
    labelled = [{**r, "series": name} for name, ts in series.items() for r in ts]
    text += ("\nCode revisions of the rows (git_rev): "
             + revisions_text(labelled, lambda r: r["series"]) + ".\n")
    atomic_write_text(md, text)
    return {"cells": cells, "markdown": md, "report": rep}


def _rate(c: dict[str, Any]) -> str:
    return f"{c['k']}/{c['n']} [{c['lo']:.3f}, {c['hi']:.3f}]"


def fragment(cells: dict, n: int, rep: Any, timing: tuple[float, int], elapsed: float,
             quick: bool) -> str:
    """The Markdown fragment (figures/studies/limitation.md)."""
    rows = []
    for name, c in cells.items():
        rows.append([name, c["n"], _rate(c["goal"]), _rate(c["collision"]), _rate(c["fall"]),
                     f"{len(c['falls_alone_passes'])} of {len(c['falls_paired'])} paired",
                     ", ".join(f"{v} {h}" for h, v in c["hits"].items()) or "-",
                     ", ".join(c["other"]) or "-"])
    lines = [
        "## Study: fig. 9's Monte Carlo under every scheme (issue 21, 4)", "",
        ("QUICK setting (2 draws): not the committed study. " if quick else "")
        + f"{n} draws of fig. 9's Monte Carlo (`experiments/sweeps/fig9_montecarlo.toml`: "
        "ditch H's near edge 0.35-0.80 m left of the path, the person's reaction 0.3-1.0 "
        "of full turn watching 0.5-1.5 m ahead, pursuit look-ahead 0.8-1.5 m; draw i on "
        "seed i), each scheme collaborative, beside the person alone in the whole world and "
        "in their own world (without C, which only the laser sees). *Falls, person alone "
        "passes*: draws where the scheme fell into H and the person alone in their own world "
        "did not. Intervals are 95 % Wilson.", "",
        (f"**Partial**: {rep.run + rep.skipped} of {rep.total} trials had run when this was "
         "written; every count is of those. " if rep.run + rep.skipped < rep.total else "")
        + timing_text(rep.total, rep.run, rep.skipped, rep.failed, *timing, elapsed)
        + " (`nice -n 10 python experiments/study_limitation.py figures`; store "
        "`runs/limitation.sqlite`).", "",
        md_table(["series", "draws", "goal (E)", "collision", "fall (H)",
                  "falls, person alone passes", "hits", "other"], rows), "",
    ]
    for name, c in cells.items():
        if name.startswith("human"):
            continue
        lines.append(f"- `{name}`: falls on draws {c['falls'] or 'none'}; of them the person "
                     f"alone does not fall on {c['falls_alone_passes'] or 'none'}.")
    if DEFAULT in cells:
        c = cells[DEFAULT]
        g = c["goal"]
        lines += ["", f"Targets, `{DEFAULT}` (the default scheme):", "", md_table(
            ["target", "measured", ""],
            [[">= 95 % reach E", _rate(g), "met" if g["k"] >= TARGET_GOAL * g["n"] else
              "NOT met"],
             ["0 collisions with C", str(c["hits"].get("C", 0)),
              "met" if not c["hits"].get("C") else "NOT met"],
             ["every fall a draw where the person alone falls too",
              f"{len(c['falls'])} falls, {len(c['falls_alone_passes'])} where the person alone "
              "does not", "met" if not c["falls_alone_passes"] else "NOT met"]])]
    lines += ["", "Rerun one draw: `mpcshare sweep experiments/sweeps/fig9_montecarlo.toml` "
              "(the spec's trials; `--set scheme=NAME` in its `[set]`), or read the draw's "
              "overrides from the store (`mpcshare sweep export runs/limitation.sqlite`)."]
    return "\n".join(lines) + "\n"


def rerun_command(row: dict[str, Any], mode: str = "collaborative") -> str:
    """The one ``mpcshare run`` command that runs a stored draw again (its overrides)."""
    params = json.loads(row["params"] or "{}")
    sets = " ".join(f"--set '{k}={toml_value(v)}'" for k, v in sorted(params.items()))
    scenario = "paper-limitation" if row["scenario"] == "paper-limitation" else (
        f"runs/scenes/{NAME}/{Path(row['scenario']).name}")
    return (f"mpcshare run {scenario}{'' if mode == 'collaborative' else ' --mode ' + mode} "
            f"--seed {row['seed']} {sets} --out DIR")


def failed_draws(series: dict[str, list[dict[str, Any]]]) -> str:
    """Every draw a scheme did not bring to E, named, with its rerun command.

    Commands for schemes with at most 20 such draws; the others' draws are named (their
    overrides are in the store).
    """
    lines = ["", "Draws a scheme did not bring to E:", ""]
    for name, rows in series.items():
        if name.startswith("human"):
            continue
        bad = sorted((r for r in rows if r["termination"] != "goal"), key=lambda r: r["seed"])
        lines.append(f"- `{name}` ({len(bad)} of {len(rows)}): "
                     + (", ".join(f"draw {r['seed']}: {r['termination']}"
                                  + (f" ({r['hit']})" if r.get("hit") else "") for r in bad)
                        or "none") + ".")
        if 0 < len(bad) <= 20:
            lines += [f"  - draw {r['seed']}: `{rerun_command(r)}`" for r in bad]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main(**study_options(sys.argv[1:], WORKERS))
