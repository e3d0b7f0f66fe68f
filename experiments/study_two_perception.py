"""Study (issue 21, 4): the schemes where the person and the laser each see what the other misses.

Scenes (:mod:`mpcshare.generate.two_perception`, ``mpcshare generate two-perception --seed
21 --count 300 --tremor 0.08``): a laser-only box on the person's way, offset so the laser's nearer
detour is toward a hazard only the person sees (a hole, a drop-off, a stairwell, a kerb)
beside or across that detour, on either side, on open floor, in corridors, by doorways and
in L corners (some drivers cutting the inside corner); the person reacts to the hazard with
a strength and look-ahead drawn per scene, and does not see the box. Every scene was kept
only if the person alone passes it in their own world (without the box), and that run is
repeated here: the denominator of the goal rate.

Per scene: each scheme collaboratively, the person alone in the whole world and in their
own world; tremor 0.08 RMS (4-8 Hz), seed 0. Outcomes (:mod:`mpcshare.sweep.two_perception`):
goal and freeze out of the passable scenes, hazard (a fall, or a kerb hit) and laser-seen
collisions out of all, with 95 % Wilson intervals; every failed scene named. Scene files in
``runs/scenes/two-perception/``, trials in ``runs/two-perception.sqlite`` (resumable)::

    nice -n 10 python experiments/study_two_perception.py figures [--workers N]
        [--set KEY=VALUE ...] [--name NAME] [--report] [--schemes A,B] [--scenes N]

``--set`` applies to every trial (e.g. ``--set laser.preset=FILE.toml``: the same scenes with
a fitted laser); ``--name`` writes ``studies/NAME.md`` instead (default ``two-perception``);
``--report`` runs nothing and reports the trials the store holds (a partial count);
``--schemes A,B`` runs (or reports) those schemes only, into the same store; ``--scenes N``
takes the first N of the 300 scenes (scene i is the same draw whatever N: a subset for a
slower setting, e.g. a fitted laser on a shared machine).
"""

from __future__ import annotations

import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

from mpcshare import plotting
from mpcshare.generate.two_perception import TwoPerceptionParams, scene_tags
from mpcshare.markdown import md_table
from mpcshare.scenario import load_scenario, parse_value
from mpcshare.schemes import DEFAULT, scheme_names
from mpcshare.sweep.scenes import run_sweeps, scene_sweep, write_scenes
from mpcshare.sweep.study import revisions_text, store_timing, timing_text
from mpcshare.sweep.two_perception import (
    HUMAN,
    OUTCOMES,
    failed_scenes,
    outcome_cell,
    scene_trials,
)

NAME = "two-perception"
KIND = "two-perception"
HERE = Path(__file__).resolve().parent
RUNS = HERE.parent / "runs"
WORKERS = 2
SEED = 21  # the scenes' draws: scene i from default_rng(21).spawn(300)[i]
N_SCENES = 300
SEEDS = (0,)  # the person's tremor realisation; the scenes are the sample
TREMOR = 0.08  # RMS, fraction of full deflection
#: The schemes compared: the paper's, its stick fix, the old predictive and the default.
SCHEMES = tuple(dict.fromkeys(("paper", "paper-stick", "predictive", "collaborative", DEFAULT)))
#: The generator's defaults with the tremor on: ``mpcshare generate two-perception --tremor 0.08``.
PARAMS = TwoPerceptionParams(scene=replace(TwoPerceptionParams().scene, tremor_amplitude=TREMOR))
METRICS = (("reversals", "direction reversals per run"),
           ("stalled", "time stalled per run [s]"),
           ("intervention_mm", "mean |U - U_h| per step [mm]"))
#: The issue's targets for the default scheme: goal >= 98 % of passable, none else.
TARGET_GOAL = 0.98


def schemes() -> tuple[str, ...]:
    """:data:`SCHEMES` that exist (the default scheme may not have landed yet)."""
    return tuple(s for s in SCHEMES if s in scheme_names())


def sweeps(scenes: list, fixed: dict[str, Any], names: tuple[str, ...]) -> list:
    """Per scene: the schemes collaboratively, the person alone in both worlds."""
    out = []
    for sc in scenes:
        out += [scene_sweep(sc.path, ["collaborative"], SEEDS, fixed, {"scheme": list(names)}),
                scene_sweep(sc.path, ["human"], SEEDS, fixed),
                scene_sweep(sc.human_path, ["human"], SEEDS, fixed)]
    return out


def main(out_dir: str | Path = "figures", quick: bool = False, workers: int = WORKERS,
         overrides: tuple[str, ...] = (), name: str = NAME, run: bool = True,
         only: tuple[str, ...] | None = None, scenes: int | None = None) -> dict[str, Any]:
    """Run the study; write ``studies/NAME.md`` and ``studies/NAME.png``.

    Quick: 2 scenes, a 20 s timeout, serially, into a temporary store and scene folder.
    ``run=False`` (``--report``): report the trials the store holds, run none. ``only``
    (``--schemes A,B``): these schemes only (the same store: a later full run skips them).
    ``scenes`` (``--scenes N``): the first N scenes only.
    Returns ``cells`` ({(group, series): stats}, group ``all`` pooled), ``passable``,
    ``trials`` ({series: rows}), ``markdown``, ``figure``, ``report``.
    """
    t0 = time.perf_counter()
    out = Path(out_dir) / "studies"
    out.mkdir(parents=True, exist_ok=True)
    names = tuple(s for s in schemes() if only is None or s in only)
    n = 2 if quick else N_SCENES if scenes is None else max(1, min(N_SCENES, scenes))
    fixed: dict[str, Any] = {k.strip(): parse_value(v.strip())
                             for k, v in (o.split("=", 1) for o in overrides)}
    if quick:
        fixed["sim.t_max"] = 20.0
    with tempfile.TemporaryDirectory() as tmp:
        scene_dir = Path(tmp) / "scenes" if quick else RUNS / "scenes" / NAME
        store = Path(tmp) / f"{NAME}.sqlite" if quick else RUNS / f"{NAME}.sqlite"
        scenes = write_scenes(scene_dir, KIND, n, SEED, PARAMS)
        layout = {s.name: scene_tags(load_scenario(s.path)).get("layout", "?") for s in scenes}
        rows, rep = run_sweeps(sweeps(scenes, fixed, names), store, 1 if quick else workers,
                               run=run)
        timing = store_timing(rows)
    passable, trials = scene_trials(rows, scenes, group_of=lambda s: layout[s.name])
    groups = sorted(set(layout.values()))
    series = [s for s in (*names, HUMAN) if s in trials]
    cells = {(g, s): outcome_cell([t for t in trials[s] if g in ("all", t["group"])])
             for g in [*groups, "all"] for s in series}
    rates = [{"group": g, "series": s, "outcome": key, **cells[(g, s)][key]}
             for g in [*groups, "all"] for s in series for key, _ in OUTCOMES]
    spreads = [{"group": g, "series": s,
                "reversals": [t["direction_reversals"] for t in trials[s]
                              if g in ("all", t["group"])],
                "stalled": [t["time_stalled_s"] for t in trials[s] if g in ("all", t["group"])],
                "intervention_mm": [1e3 * t["mean_intervention_m"] for t in trials[s]
                                    if g in ("all", t["group"])]}
               for g in [*groups, "all"] for s in series if s != HUMAN]
    fig = plotting.plot_rates_and_spreads(
        rates, spreads, OUTCOMES, METRICS,
        title=f"Two perceptions: {n} scenes, collaborative (95 % Wilson intervals)")
    png = out / f"{name}.png"
    plotting.save_figure(fig, png)
    md = out / f"{name}.md"
    from mpcshare.atomic import atomic_write_text

    atomic_write_text(md, fragment(cells, trials, names, groups, passable, n, rep, timing,
                                   time.perf_counter() - t0, quick, overrides, name)
                      + revisions(rows))
    return {"cells": cells, "passable": passable, "trials": trials, "markdown": md,
            "figure": png, "report": rep, "schemes": names}


def revisions(rows: list[dict[str, Any]]) -> str:
    """The code revisions the store's rows ran on, per series (a line of the fragment)."""
    def series(r: dict[str, Any]) -> str:
        if r["mode"] == "human":
            return "human alone, own world" if "-human-world" in r["scenario"] else "human alone"
        return str(r.get("scheme"))

    return f"Code revisions of the rows (git_rev): {revisions_text(rows, series)}.\n"


def _rate(c: dict[str, Any]) -> str:
    return "-" if not c["n"] else f"{c['k']}/{c['n']} [{c['lo']:.3f}, {c['hi']:.3f}]"


def targets(cells: dict, scheme: str) -> list[list[Any]]:
    """The issue's three targets for one scheme: measured against target, met or not."""
    c = cells[("all", scheme)]
    g, hz, la = c["goal"], c["hazard"], c["laser"]
    return [
        ["goal in >= 98 % of passable scenes", _rate(g),
         "met" if g["n"] and g["k"] / g["n"] >= TARGET_GOAL else "NOT met"],
        ["0 falls into (or hits of) hazards the person reacts to", _rate(hz),
         "met" if hz["k"] == 0 else "NOT met"],
        ["0 collisions with anything the laser sees", _rate(la),
         "met" if la["k"] == 0 else "NOT met"],
    ]


def fragment(cells, trials, names, groups, passable, n, rep, timing, elapsed, quick,
             overrides, name) -> str:
    """The Markdown fragment (figures/studies/NAME.md)."""
    series = [s for s in (*names, HUMAN) if s in trials]
    head = ["series", "trials", "goal (of passable)", "hazard: fall or kerb",
            "collision, laser-seen", "freeze (of passable)", "reversals (mean)",
            "stalled [s] (mean)", "intervention [mm] (mean)"]

    def row(g: str, s: str) -> list[Any]:
        c = cells[(g, s)]
        return [s, c["n"], _rate(c["goal"]), _rate(c["hazard"]), _rate(c["laser"]),
                _rate(c["freeze"]), f"{c['mean_direction_reversals']:.2f}",
                f"{c['mean_time_stalled_s']:.1f}", f"{1e3 * c['mean_mean_intervention_m']:.1f}"]

    fails = []
    for s in series:
        fs = failed_scenes(trials[s])
        fails.append(f"- `{s}` ({len(fs)}): "
                     + (", ".join(f"{sc}: {how}" for sc, how in fs) or "none") + ".")
    over = "".join(f" --set {o}" for o in overrides)
    subset = (f"The first {n} of the {N_SCENES} scenes (`--scenes {n}`): " if n < N_SCENES
              and not quick else "")
    lines = [
        f"## Study: two perceptions, one chair (issue 21, 4){'' if name == NAME else f' ({name})'}",
        "",
        ("QUICK setting (2 scenes, 20 s timeout): not the committed study. " if quick else "")
        + subset + f"{n} scenes from `mpcshare generate two-perception --seed {SEED} --count {n} "
        f"--tremor {TREMOR}` "
        "(`mpcshare.generate.two_perception` defaults): a laser-only box on the person's way, "
        "offset 1-10 cm so that the laser's nearer detour is toward a hazard only the person "
        "sees (a hole, a drop-off, a stairwell or a kerb), beside or across that detour, on "
        "either side, on open floor, in straight corridors, by doorways and in L corners (half "
        "the L drivers cut the inside corner); the person does not see the box, sees the "
        "hazard and reacts to it with a strength (0.3-1.0 of full turn) and look-ahead "
        "(0.5-1.5 m) drawn per scene; tremor "
        f"{TREMOR} RMS, seed {', '.join(map(str, SEEDS))}. A scene is *passable* when the "
        "person alone reaches the goal in their own world (without the box); the goal and "
        "freeze rates are out of those, the hazard and laser-seen collision rates out of all "
        "scenes. Intervals are 95 % Wilson." + (f" Every trial ran with `{over.strip()}`."
                                                if overrides else ""),
        "",
        timing_text(rep.total, rep.run, rep.skipped, rep.failed, *timing, elapsed)
        + f" (`nice -n 10 python experiments/study_two_perception.py figures{over}"
        f"{f' --name {name}' if name != NAME else ''}"
        f"{f' --scenes {n}' if subset else ''}`; scene "
        f"files `runs/scenes/{NAME}/*.toml`, store `runs/{NAME}.sqlite`).",
        "",
        (f"**Partial**: {rep.run + rep.skipped} of {rep.total} trials had run when this was "
         "written; every count below is of those. " if rep.run + rep.skipped < rep.total
         else "")
        + f"Passable: {sum(passable.values())} of {len(passable)} scenes.",
        "",
    ]
    for s in names:
        label = f"Targets, `{s}`{' (the default scheme)' if s == DEFAULT else ''}:"
        if s not in trials:
            lines += [f"{label} not run (no trials in the store).", ""]
            continue
        lines += [label, "", md_table(["target", "measured", ""], targets(cells, s)), ""]
    lines += [
        f"![two perceptions](studies/{name}.png)", "",
        "All scenes:", "", md_table(head, [row("all", s) for s in series]), "",
        "<details><summary>Per layout</summary>", "",
        md_table(["layout", *head], [[g, *row(g, s)] for g in groups for s in series]), "",
        "</details>", "",
        "Scenes a series did not bring to the goal (rerun one: <code>mpcshare run "
        f"runs/scenes/{NAME}/SCENE.toml --set scheme=NAME{over} --out DIR</code>; draw them "
        f"again: <code>mpcshare generate two-perception --seed {SEED} --count {n} --tremor "
        f"{TREMOR} --out "
        f"runs/scenes/{NAME}</code>):", "", *fails, "",
    ]
    return "\n".join(lines) + "\n"


def _args(argv: list[str]) -> dict[str, Any]:
    out: dict[str, Any] = {"overrides": []}
    rest = []
    it = iter(argv)
    for a in it:
        if a == "--set":
            out["overrides"].append(next(it))
        elif a == "--name":
            out["name"] = next(it)
        elif a == "--workers":
            out["workers"] = int(next(it))
        elif a == "--quick":
            out["quick"] = True
        elif a == "--report":
            out["run"] = False
        elif a == "--schemes":
            out["only"] = tuple(next(it).split(","))
        elif a == "--scenes":
            out["scenes"] = int(next(it))
        else:
            rest.append(a)
    out["overrides"] = tuple(out["overrides"])
    out["out_dir"] = rest[0] if rest else "figures"
    return out


if __name__ == "__main__":
    main(**_args(sys.argv[1:]))
