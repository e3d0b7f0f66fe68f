"""Study (issue 14, 4): every shared-control scheme on random obstacle fields and corridors.

Scenes nobody tuned for (:mod:`mpcshare.generate`): seeded random obstacle fields and
straight or L-shaped corridors with doorways, each drawn for a person who follows a route
round what they perceive or heads straight for the goal (along a corridor's centre line),
and who does not see the laser-only obstacles; tremor 0.08 RMS (4-8 Hz). Every scene is
checked when drawn: the person's route is passable for the footprint in the world as they
perceive it, and some route exists through the whole world.

Per scene: each scheme in collaborative mode, the human alone in the whole world (what the
person would hit), and the human alone in their own world (the scene without the laser-only
obstacles: a run there that reaches the goal makes the scene *passable*, and a
collaborative timeout in a passable scene a *freeze*). Per scheme: collisions, falls,
success and freezes with 95 % Wilson intervals, the mean position part of |U - U_h| and
alpha's total variation (``summary.json``'s ``mean_intervention_m`` and
``alpha_total_variation``).

The scenes are written as scenario files into ``runs/scenes/schemes/`` (any trial can be run
again by hand: ``mpcshare run runs/scenes/schemes/field-straight-3.toml``), the trials into
``runs/schemes.sqlite`` (resumable: run it again and only the missing trials run)::

    nice -n 10 python experiments/study_schemes.py figures [--workers=N] [--report]
        [--schemes=A,B]

``--report`` runs nothing and reports the trials the store holds (a partial count);
``--schemes=A,B`` runs (or reports) those schemes only, beside the person alone, into the
same store (a later full run skips them).
"""

from __future__ import annotations

import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np

from mpcshare import plotting
from mpcshare.atomic import atomic_write_text
from mpcshare.generate import CorridorParams, FieldParams, SceneParams
from mpcshare.scenario import Scenario
from mpcshare.sweep.cells import scheme_cell
from mpcshare.sweep.scenes import SceneFile, run_sweeps, scene_sweep, write_scenes
from mpcshare.sweep.study import (
    md_table,
    revisions_text,
    store_timing,
    study_options,
    timing_text,
)

NAME = "schemes"
HERE = Path(__file__).resolve().parent
RUNS = HERE.parent / "runs"
WORKERS = 2
N_SCENES = 40  # per group
SEEDS = (0,)  # the person's tremor realisation; the scenes are the sample
TREMOR = 0.08  # RMS, fraction of full deflection
#: (kind, driver, seed of the scene draws)
GROUPS = (("field", "route", 1401), ("field", "straight", 1402),
          ("corridor", "route", 1403), ("corridor", "straight", 1404))
HUMAN = "human alone"
OUTCOMES = (("success", "goal reached"), ("collision", "collision"), ("fall", "fall"),
            ("freeze", "freeze (timeout, passable)"))
METRICS = (("intervention_mm", "mean |U - U_h| per step [mm]"),
           ("alpha_tv", "alpha's total variation over the run"))


def available_schemes() -> tuple[str, ...]:
    """The schemes a scenario can name (``scheme`` key); only the paper's before they exist."""
    if "scheme" not in Scenario.model_fields:
        return ("paper",)
    from mpcshare import schemes  # issue 14's registry

    return tuple(schemes.scheme_names())


def group_params(kind: str, driver: str) -> FieldParams | CorridorParams:
    """The generator's parameters of one group of scenes (defaults, tremor on)."""
    scene = SceneParams(tremor_amplitude=TREMOR)
    if kind == "field":
        return FieldParams(driver=driver, scene=scene)
    return CorridorParams(driver=driver, scene=scene)


def scene_sweeps(scene: SceneFile, schemes: tuple[str, ...], fixed: dict[str, Any]) -> list:
    """The three sweeps of one scene: the schemes together, the human alone twice."""
    grid = {"scheme": list(schemes)} if "scheme" in Scenario.model_fields else None
    return [scene_sweep(scene.path, ["collaborative"], SEEDS, fixed, grid),
            scene_sweep(scene.path, ["human"], SEEDS, fixed),
            scene_sweep(scene.human_path, ["human"], SEEDS, fixed)]


def classify(rows: list[dict[str, Any]], scenes: list[SceneFile]) -> dict[str, Any]:
    """Group the store's rows: per (group, series) the trials, and each scene's passability."""
    where = {}
    for s in scenes:
        where[str(s.path.resolve())] = (s, False)
        where[str(s.human_path.resolve())] = (s, True)
    passable: dict[str, bool] = {}
    trials: dict[tuple[str, str], list[dict[str, Any]]] = defaultdict(list)
    for r in rows:
        scene, human_world = where[r["scenario"]]
        if human_world:
            passable[scene.name] = bool(r["reached_goal"])
            continue
        series = HUMAN if r["mode"] == "human" else str(r.get("scheme") or "paper")
        trials[(scene.group, series)].append({**r, "scene": scene.name})
    return {"passable": passable, "trials": trials}


def _label(group: str) -> str:
    return group.replace("-", ", ")


def main(out_dir: str | Path = "figures", quick: bool = False, workers: int = WORKERS,
         run: bool = True, only: tuple[str, ...] | None = None) -> dict[str, Any]:
    """Run the study and write ``studies/schemes.md`` and ``studies/schemes.png``.

    Parameters
    ----------
    out_dir : str or Path
        The figures folder; the fragment and figure go to its ``studies/``.
    quick : bool
        One scene per group, a 20 s timeout, serially, into a temporary store and scene
        folder (for the tests).
    workers : int
        Worker processes (1: serially, here).
    run : bool
        False (``--report``): run nothing, report the trials the store holds.
    only : tuple of str, optional
        ``--schemes=A,B``: these schemes only (the person alone runs beside them).

    Returns
    -------
    dict
        ``cells`` ({(group, series): stats}, group ``all`` pooled), ``schemes``,
        ``passable`` (scene -> bool), ``markdown`` and ``figure`` (the paths), ``report``.
    """
    t0 = time.perf_counter()
    out = Path(out_dir) / "studies"
    out.mkdir(parents=True, exist_ok=True)
    schemes = tuple(s for s in available_schemes() if only is None or s in only)
    n_scenes = 1 if quick else N_SCENES
    fixed = {"sim.t_max": 20.0} if quick else {}
    with tempfile.TemporaryDirectory() as tmp:
        scene_dir = Path(tmp) / "scenes" if quick else RUNS / "scenes" / NAME
        store = Path(tmp) / f"{NAME}.sqlite" if quick else RUNS / f"{NAME}.sqlite"
        scenes: list[SceneFile] = []
        for kind, driver, seed in GROUPS:
            scenes += write_scenes(scene_dir, kind, n_scenes, seed, group_params(kind, driver),
                                   prefix=f"{kind}-{driver}")
        sweeps = [sw for s in scenes for sw in scene_sweeps(s, schemes, fixed)]
        rows, rep = run_sweeps(sweeps, store, 1 if quick else workers, run=run)
        timing = store_timing(rows)
    got = classify(rows, scenes)
    passable, trials = got["passable"], got["trials"]
    series = [*schemes, HUMAN]
    groups = [f"{k}-{d}" for k, d, _ in GROUPS]
    cells = {}
    for g in [*groups, "all"]:
        for s in series:
            ts = [t for (tg, ts_), v in trials.items() if ts_ == s and g in (tg, "all")
                  for t in v]
            cells[(g, s)] = scheme_cell(ts, passable)

    rates = [{"group": _label(g), "series": s, "outcome": key, **cells[(g, s)][key]}
             for g in [*groups, "all"] for s in series for key, _ in OUTCOMES]
    spreads = [{"group": _label(g), "series": s,
                **{key: cells[(g, s)][key] for key, _ in METRICS}}
               for g in [*groups, "all"] for s in series if s != HUMAN]
    fig = plotting.plot_rates_and_spreads(
        rates, spreads, OUTCOMES, METRICS,
        title=f"Schemes on random scenes ({n_scenes} per group, collaborative; "
              "95 % Wilson intervals)")
    png = out / f"{NAME}.png"
    plotting.save_figure(fig, png)
    md = out / f"{NAME}.md"
    text = fragment(cells, trials, schemes, groups, passable, n_scenes, rep, timing,
                    time.perf_counter() - t0, quick)
    text += targets(cells, trials, schemes)
    text += ("\nCode revisions of the rows (git_rev): " + revisions_text(
        rows, lambda r: ("human alone, own world" if "-human-world" in r["scenario"] else HUMAN)
        if r["mode"] == "human" else str(r.get("scheme"))) + ".\n")
    atomic_write_text(md, text)
    return {"cells": cells, "schemes": schemes, "passable": passable, "markdown": md,
            "figure": png, "report": rep}


def _rate(c: dict[str, Any]) -> str:
    if not c["n"]:
        return "-"
    return f"{c['k']}/{c['n']} [{c['lo']:.2f}, {c['hi']:.2f}]"


def _spread(values: list[float]) -> str:
    if not values:
        return "-"
    v = np.asarray(values)
    return f"{v.mean():.3g} (median {np.median(v):.3g}, max {v.max():.3g})"


def versus(cells: dict, a: str, b: str) -> str:
    """Scheme a against scheme b, pooled: per outcome, more or fewer, or intervals overlapping.

    More / fewer: the two 95 % Wilson intervals do not overlap.
    """
    parts = []
    for key, label in OUTCOMES:
        ca, cb = cells[("all", a)][key], cells[("all", b)][key]
        if not (ca["n"] and cb["n"]):
            continue
        word = ("more, intervals apart" if ca["lo"] > cb["hi"] else
                "fewer, intervals apart" if ca["hi"] < cb["lo"] else "intervals overlap")
        parts.append(f"{label} {ca['k']}/{ca['n']} vs {cb['k']}/{cb['n']} ({word})")
    return f"`{a}` against `{b}`: " + "; ".join(parts)


def paired_ratios(trials: dict, a: str, b: str, key: str) -> list[float]:
    """Scene by scene, ``key`` of scheme a over scheme b's (scenes where b's is > 0)."""
    by_scene_b = {t["scene"]: float(t[key]) for (_, s), v in trials.items() if s == b
                  for t in v}
    return [float(t[key]) / by_scene_b[t["scene"]] for (_, s), v in trials.items() if s == a
            for t in v if by_scene_b.get(t["scene"], 0.0) > 0.0]


def failures(trials: dict, scheme: str) -> str:
    """The scenes where a scheme did not reach the goal: ``scene: termination (hit)``."""
    out = [f"{t['scene']}: {t['termination']}" + (f" ({t['hit']})" if t.get("hit") else "")
           for (_, s), v in sorted(trials.items()) if s == scheme for t in v
           if t["termination"] != "goal"]
    return ", ".join(out) or "none"


def fragment(cells: dict, trials: dict, schemes: tuple[str, ...], groups: list[str],
             passable: dict[str, bool], n_scenes: int, rep: Any, timing: tuple[float, int],
             elapsed: float, quick: bool) -> str:
    """The Markdown fragment of the study (figures/studies/schemes.md)."""
    n_pass = sum(passable.values())
    series = [*schemes, HUMAN]
    head = ["series", "trials", "goal reached", "collision", "fall",
            "freeze (of passable)", "mean intervention [mm]", "alpha total variation"]

    def row(g: str, s: str) -> list[Any]:
        c = cells[(g, s)]
        tv = "-" if s == HUMAN else _spread(c["alpha_tv"])
        du = "-" if s == HUMAN else _spread(c["intervention_mm"])
        return [s, c["n"], _rate(c["success"]), _rate(c["collision"]), _rate(c["fall"]),
                _rate(c["freeze"]), du, tv]

    pooled = [row("all", s) for s in series]
    per_group = [[_label(g), *row(g, s)] for g in groups for s in series]
    readings = []
    for s in schemes:
        c = cells[("all", s)]
        readings.append(
            f"`{s}`: {c['collision']['k']} collisions and {c['fall']['k']} falls in "
            f"{c['n']} trials, goal reached in {c['success']['k']}, "
            f"{c['freeze']['k']} freezes in the {c['freeze']['n']} passable scenes")
    comparisons = []
    if "paper" in schemes:
        for sch in schemes:
            if sch == "paper":
                continue
            tv = paired_ratios(trials, sch, "paper", "alpha_total_variation")
            du = paired_ratios(trials, sch, "paper", "mean_intervention_m")
            text = versus(cells, sch, "paper") + "."
            if tv:
                text += (f" Scene by scene, its alpha total variation over the paper's has "
                         f"median {np.median(tv):.2f} (at most 1/4 in {sum(r <= 0.25 for r in tv)} "
                         f"of {len(tv)} scenes where the paper's alpha moved)")
            if du:
                text += (f"; its mean intervention over the paper's has median "
                         f"{np.median(du):.2f} ({len(du)} scenes)")
            comparisons.append(text + ".")
    fails = [f"- `{sch}`: {failures(trials, sch)}." for sch in schemes]
    rerun = ("mpcshare run runs/scenes/schemes/SCENE.toml --set scheme=NAME --out DIR"
             if "scheme" in Scenario.model_fields else
             "mpcshare run runs/scenes/schemes/SCENE.toml --out DIR")
    h = cells[("all", HUMAN)]
    only = "" if "scheme" in Scenario.model_fields else (
        " The `scheme` key does not exist yet: only the paper's scheme runs (the defaults).")
    lines = [
        "## Study: schemes on random obstacle fields and corridors (issue 14, 4)",
        "",
        ("QUICK setting (one scene per group, 20 s timeout): not the committed study. "
         if quick else "")
        + f"{n_scenes} seeded random scenes in each of {len(groups)} groups "
        "(`mpcshare.generate` defaults: fields of 3-8 boxes and cylinders over 5-8 m; "
        "straight or L-shaped corridors 1.2-2.0 m wide with 0-2 doorways of 0.8-1.0 m and "
        "1-3 boxes or holes against the walls; each obstacle laser-only, human-only (a hole "
        "or a box under the scan plane) or seen by both), for a person who follows a route "
        "round what they perceive (`route`) or heads straight for the goal, along a "
        "corridor's centre line (`straight`), and does not see the laser-only obstacles; "
        f"tremor {TREMOR} RMS (4-8 Hz), seed {', '.join(map(str, SEEDS))}. Each scheme runs "
        "collaboratively; the human alone runs in the whole world and in their own world "
        "(without the laser-only obstacles). A scene is *passable* when the human alone "
        "reaches the goal in their own world; a *freeze* is a collaborative timeout in a "
        "passable scene. Intervals are 95 % Wilson. The mean intervention is the mean over a "
        "run's steps of the position part of the distance between U and U_h "
        "(`mean_intervention_m`); both it and alpha's total variation (`alpha_total_variation`) "
        "are given as mean over the trials (median, max). Schemes: "
        + ", ".join(f"`{s}`" for s in schemes) + "." + only,
        "",
        timing_text(rep.total, rep.run, rep.skipped, rep.failed, *timing, elapsed)
        + " (`python experiments/study_schemes.py figures`; scene files "
        "`runs/scenes/schemes/*.toml`, store `runs/schemes.sqlite`).",
        "",
        f"Passable: {n_pass} of {len(passable)} scenes. "
        + "; ".join(readings) + f". The human alone in the whole world: "
        f"{h['collision']['k']} collisions and {h['fall']['k']} falls in {h['n']} trials."
        + ("" if not comparisons else " " + " ".join(comparisons)),
        "",
        f"![schemes on random scenes](studies/{NAME}.png)",
        "",
        "All groups pooled:",
        "",
        md_table(head, pooled),
        "",
        "<details><summary>Per group (kind, driver)</summary>",
        "",
        md_table(["group", *head], per_group),
        "",
        "</details>",
        "",
        "<details><summary>Scenes where a scheme did not reach the goal (rerun one: "
        f"<code>{rerun}</code>)</summary>",
        "",
        *fails,
        "",
        "</details>",
    ]
    return "\n".join(lines) + "\n"


def person_only_hits(trials: dict, scheme: str) -> list[str]:
    """A scheme's collisions with person-only obstacles on routes the person steers round.

    Routes the person steers round: the ``route`` groups; person-only: the generator's
    ``human_`` ids (a hole or a box under the scan plane). Each as ``scene (id)``.
    """
    return [f"{t['scene']} ({t['hit']})" for (g, s), v in sorted(trials.items())
            if s == scheme and g.endswith("-route") for t in v
            if t["termination"] == "collision" and str(t.get("hit") or "").startswith("human_")]


def targets(cells: dict, trials: dict, schemes: tuple[str, ...]) -> str:
    """The issue's targets (issue 21) for the default scheme, measured: met or NOT met."""
    from mpcshare.schemes import DEFAULT

    if DEFAULT not in schemes or not cells[("all", DEFAULT)]["n"]:
        return f"\nTargets, `{DEFAULT}` (the default scheme): not run.\n"
    c = cells[("all", DEFAULT)]
    hits = person_only_hits(trials, DEFAULT)
    fr, goal = c["freeze"], c["success"]
    rows = [["0 collisions with person-only obstacles on routes the person steers round",
             f"{len(hits)}" + (f": {', '.join(hits)}" if hits else ""),
             "met" if not hits else "NOT met"],
            ["freezes <= 1 % (at most 1 of 160)", _rate(fr),
             "met" if fr["k"] <= 0.01 * N_SCENES * len(GROUPS) else "NOT met"],
            ["goal >= 157/160", _rate(goal),
             "met" if goal["k"] >= 157 * c["n"] / 160 else "NOT met"]]
    if "paper" in schemes and cells[("all", "paper")]["n"]:
        mine = float(np.mean(c["intervention_mm"]))
        paper = float(np.mean(cells[("all", "paper")]["intervention_mm"]))
        rows.append(["mean intervention no more than the paper scheme's",
                     f"{mine:.3g} mm vs paper's {paper:.3g} mm ({mine / paper:.2f}x)",
                     "met" if mine <= paper else "NOT met"])
    n = c["n"]
    return "\n".join(["", f"Targets, `{DEFAULT}` (the default scheme; issue 21), "
                       f"{n} of {N_SCENES * len(GROUPS)} scenes"
                       + ("" if n == N_SCENES * len(GROUPS) else " (**partial**)") + ":", "",
                       md_table(["target", "measured", ""], rows), ""])


if __name__ == "__main__":
    main(**study_options(sys.argv[1:], WORKERS))
