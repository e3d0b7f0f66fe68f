"""Study (issue 16, item 4): the schemes in real floor plans, on maps built from real logs.

For each of the three Radish logs in ``../shared/realdata`` (Intel lab, Freiburg 079, ACES;
SLAM-corrected poses) a map is built at 5 cm (``mpcshare map``: log-odds, into
``runs/buildings/``). On each map, N start/goal pairs are drawn on free space from a seeded
generator and the human model's route between them is found by A* on the grid's free cells
with clearance (:mod:`mpcshare.world.gridroute`: at least 0.4 m from anything occupied or
unknown, preferring 0.8 m). The human follows it with tremor (0.08 RMS, 4-8 Hz) and
attention lapses (0.05 per s, 1 s); the platform and every layer are paper-doorway's (the
paper's 0.55 x 0.65 m platform). Every scheme that exists runs each pair, collaborative,
beside the human alone (mode ``human``: alpha = 0) as the reference. Outcomes
(:mod:`mpcshare.sweep.buildings`): success, collision, fall, freeze (5 s standing still away
from the goal), timeout, mean |U - U_h|, alpha's total variation, with Wilson intervals.

    nice -n 10 python experiments/study_buildings.py figures [--workers=N] [--report]
        [--schemes=A,B]

writes ``figures/studies/buildings.md`` and ``figures/studies/buildings_<building>.png``.
Without ``../shared/realdata`` it says so in one line and writes nothing. ``--report`` runs
nothing and reports the trials the store holds; ``--schemes=A,B`` runs those schemes only
(the person alone runs beside them), into the same store; ``--workers=N`` (default 2). Each
result records the git revision it ran on (``git_rev``, ``git_dirty``).
"""

from __future__ import annotations

import concurrent.futures as cf
import hashlib
import json
import multiprocessing
import os
import sys
import time
import tomllib
from pathlib import Path
from typing import Any

import numpy as np

from mpcshare import plotting
from mpcshare.atomic import atomic_write_text
from mpcshare.execution.params import PlatformParams
from mpcshare.scenario import builtin_scenarios
from mpcshare.sweep.buildings import building_doc, group_stats, place_pair, run_building_trial
from mpcshare.sweep.study import md_table, realdata_present, revisions_text, study_options
from mpcshare.world.gridroute import GridPlanner, GridRouteParams, route_length, sample_pairs
from mpcshare.world.mapping import MapParams, build_map
from mpcshare.world.maps import load_map, save_map
from mpcshare.world.recordings import read_recording

NAME = "buildings"
HERE = Path(__file__).resolve().parent
REALDATA = Path(os.environ.get("MPCSHARE_REALDATA", HERE.parent.parent / "shared" / "realdata"))
RUNS = HERE.parent / "runs" / NAME
BUILDINGS = {
    "intel": "radish_intel-corrected.log.gz",
    "freiburg-079": "radish_freiburg-079-corrected.log.gz",
    "aces": "radish_aces-corrected.log.gz",
}
N_PAIRS = 20
SEED = 16
#: The variant with a laser-only box and a person-only hazard placed on each route
#: (:func:`mpcshare.sweep.buildings.place_pair`), drawn from default_rng([SEED, b, i, 21]).
HAZARDS = " + hazards"
OWN_WORLD = "human alone, own world"
BASE = "paper-doorway"
HUMAN = {"tremor_amplitude": 0.08, "lapse_rate": 0.05, "lapse_duration": 1.0}
ROUTES = GridRouteParams(r_min=0.4, r_pref=0.8, weight=3.0, spacing=0.5, coarsen=2)
WORKERS = 2


def schemes() -> list[str]:
    """The schemes that exist: the registry's names, else those the loop offers.

    Without a registry: the paper's, and the predictive one when the
    :class:`~mpcshare.loop.Loop` takes ``predictive``.
    """
    try:
        from mpcshare.schemes import scheme_names  # issue 14's registry, when it lands
    except ImportError:
        import inspect

        from mpcshare.loop import Loop

        has = "predictive" in inspect.signature(Loop).parameters
        return ["paper", "predictive"] if has else ["paper"]
    return list(scheme_names())


def building_map(name: str, log: Path) -> Path:
    """Build (once) the building's 5 cm map from its log into runs/buildings/NAME.yaml."""
    out = RUNS / f"{name}.yaml"
    if out.exists() and out.stat().st_mtime >= log.stat().st_mtime:
        return out
    RUNS.mkdir(parents=True, exist_ok=True)
    rec = read_recording(log)
    save_map(build_map(rec.scans, MapParams(resolution=0.05)).grid(), out)
    return out


def jobs_for(name: str, map_yaml: Path, n: int,
             only: tuple[str, ...] | None = None) -> tuple[list[dict[str, Any]], list]:
    """The trials of one building: every scheme and the human alone on each seeded pair.

    Each pair runs as drawn and with a box and a hazard placed on its route (groups ending
    in :data:`HAZARDS`; the person alone also in their own world, without the box).
    ``only``: these schemes only (the person alone runs beside them).
    """
    base = tomllib.loads(builtin_scenarios()[BASE].read_text())
    base.pop("obstacles", None)
    planner = GridPlanner(load_map(map_yaml), ROUTES)
    b = list(BUILDINGS).index(name)
    rng = np.random.default_rng([SEED, b])
    pairs = sample_pairs(planner, rng, n, r_start=0.7, min_distance=5.0, max_distance=20.0)
    jobs = []
    for i, (start, goal, route) in enumerate(pairs):
        doc = building_doc(base, f"{name}-{i}", str(map_yaml.resolve()), start, goal, route,
                           human=HUMAN)
        label = {"seed": i, "building": name, "pair": i, "route": route,
                 "route_m": route_length(start, route)}
        variants = [("", doc, None)]
        th = doc["start"][2]
        placed = place_pair(np.random.default_rng([SEED, b, i, 21]), planner,
                            PlatformParams(**{k: base["platform"][k] for k in ("width",
                                                                            "length")}),
                            (start[0], start[1], th), route)
        if placed is not None:
            hdoc = dict(doc, obstacles=[*doc["obstacles"], *placed["obstacles"]],
                        human={**doc["human"], **placed["human"]},
                        description=f"{doc['description']}; {placed['text']}")
            own = dict(hdoc, obstacles=[*doc["obstacles"], placed["obstacles"][1]])
            variants.append((HAZARDS, hdoc, own))
        for suffix, d, own in variants:
            for scheme in (s for s in schemes() if only is None or s in only):
                jobs.append({"doc": dict(d, scheme=scheme), "mode": "collaborative",
                             "group": f"{scheme} scheme{suffix}", **label})
            jobs.append({"doc": d, "mode": "human", "group": f"human alone{suffix}", **label})
            if own is not None:
                jobs.append({"doc": own, "mode": "human", "group": OWN_WORLD + suffix,
                             **label})
    return jobs, pairs


def _priority(job: dict[str, Any]) -> tuple[int, int]:
    """Run order: the default scheme and the person alone first, then the others by pair."""
    from mpcshare.schemes import DEFAULT

    first = job["group"].startswith((f"{DEFAULT} scheme", "collaborative scheme",
                                     "human alone"))
    return (0 if first else 1, job["pair"])


def _key(job: dict[str, Any]) -> str:
    """A job's identity: its scenario document, mode, seed and scheme, hashed."""
    blob = json.dumps({k: v for k, v in job.items() if k not in ("route", "route_m")},
                      sort_keys=True, default=str)
    return hashlib.sha256(blob.encode()).hexdigest()[:20]


def run_cached(jobs: list[dict[str, Any]], store: Path, run: bool = True,
               workers: int = WORKERS) -> list[dict[str, Any]]:
    """Run the jobs not in ``store`` (one JSON line per finished trial), in a pool; resumable.

    ``run=False``: run nothing, return the jobs the store holds (a partial report). Each new
    line records the git revision it ran on (``git_rev``, ``git_dirty``).
    """
    from mpcshare.sweep.store import provenance

    prov = provenance()
    done: dict[str, dict[str, Any]] = {}
    if store.exists():
        for line in store.read_text().splitlines():
            if line.strip():
                r = json.loads(line)
                done[r["key"]] = r
    todo = sorted((j for j in jobs if _key(j) not in done), key=_priority) if run else []
    ctx = multiprocessing.get_context("fork")
    from tqdm import tqdm

    store.parent.mkdir(parents=True, exist_ok=True)
    with cf.ProcessPoolExecutor(workers, mp_context=ctx) as pool, open(store, "a") as f:
        futs = {pool.submit(run_building_trial, j): _key(j) for j in todo}
        for fut in tqdm(cf.as_completed(futs), total=len(futs), desc=NAME,
                        disable=not sys.stderr.isatty()):
            r = dict(fut.result(), key=futs[fut], git_rev=prov.git_rev,
                     git_dirty=prov.git_dirty)
            done[r["key"]] = r
            f.write(json.dumps(r, default=str) + "\n")
            f.flush()
    return [done[_key(j)] for j in jobs if _key(j) in done]


def scene_path(job: dict[str, Any], folder: Path) -> Path:
    """Where in ``folder`` a job's scenario is written (scheme-free: ``--scheme`` names it)."""
    g = job["group"]
    tail = ("-hazards" if g.endswith(HAZARDS) else "") + ("-own-world" if g.startswith(OWN_WORLD)
                                                         else "")
    return folder / f"{job['doc']['name']}{tail}.toml"


def write_scene_files(jobs: list[dict[str, Any]], folder: Path) -> None:
    """Write every job's scenario (once) so that any trial can be run again by hand."""
    from mpcshare.scenario import scenario_from_dict, scenario_to_toml

    for job in jobs:
        path = scene_path(job, folder)
        text = scenario_to_toml(scenario_from_dict(
            {k: v for k, v in job["doc"].items() if k != "scheme"}, str(path)))
        if not path.is_file() or path.read_text() != text:
            path.parent.mkdir(parents=True, exist_ok=True)
            atomic_write_text(path, text)


def rerun_command(job: dict[str, Any], folder: Path) -> str:
    """The ``mpcshare run`` command of one trial (from the repository's root)."""
    scheme = job["doc"].get("scheme")
    return (f"mpcshare run {scene_path(job, folder).relative_to(HERE.parent)}"
            + (f" --scheme {scheme}" if job["mode"] != "human" else " --mode human")
            + f" --seed {job['seed']} --out DIR")


def failures_section(results: list[dict[str, Any]], jobs: list[dict[str, Any]],
                     folder: Path) -> str:
    """Every trial not at the goal, named per group, each with its rerun command."""
    by_key = {_key(j): j for j in jobs}
    lines = ["", "<details><summary>Pairs a series did not bring to the goal (each with the "
             "command that runs it again)</summary>", ""]
    for g in dict.fromkeys(r["group"] for r in results):
        bad = [r for r in results if r["group"] == g and not r["success"]]
        lines.append(f"- `{g}` ({len(bad)} of {sum(r['group'] == g for r in results)}): "
                     + ("none." if not bad else ""))
        lines += [f"  - {r['building']}-{r['pair']}: {r['termination']}"
                  + (f" ({r['hit']})" if r.get("hit") else "")
                  + f": `{rerun_command(by_key[r['key']], folder)}`" for r in bad]
    return "\n".join([*lines, "", "</details>", ""]) + "\n"


def _ci(s: dict[str, Any], key: str) -> str:
    lo, hi = s[f"{key}_ci"]
    return f"{s[key]}/{s['n']} ({100 * lo:.0f}-{100 * hi:.0f} %)"


def main(out_dir: str | Path = "figures", quick: bool = False, run: bool = True,
         workers: int = WORKERS, only: tuple[str, ...] | None = None) -> dict[str, Any] | None:
    """Run the study; return its groups, or None when the recordings are absent.

    ``run=False`` (``--report``): write the report from the trials the store holds.
    ``only`` (``--schemes=A,B``): these schemes only, beside the person alone.
    """
    t0 = time.perf_counter()
    if not realdata_present("study_buildings", REALDATA, "the Radish logs are"):
        return None
    out = Path(out_dir) / "studies"
    out.mkdir(parents=True, exist_ok=True)
    n = 2 if quick else N_PAIRS
    maps, jobs = {}, []
    for name, log in BUILDINGS.items():
        maps[name] = building_map(name, REALDATA / log)
        jobs += jobs_for(name, maps[name], n, only)[0]
    scenes = RUNS / ("scenes-quick" if quick else "scenes")
    write_scene_files(jobs, scenes)
    results = run_cached(jobs, RUNS / ("results-quick.jsonl" if quick else "results.jsonl"),
                         run=run, workers=workers)
    groups = list(dict.fromkeys(r["group"] for r in results))
    rows, stats = [], {}
    for name in BUILDINGS:
        grid = load_map(maps[name])
        per = [(g, [r for r in results if r["building"] == name and r["group"] == g])
               for g in groups]
        fig = plotting.plot_building_trials(
            grid, per, title=f"{name}: {n} seeded start/goal pairs, A* routes; tremor 0.08, "
                             "lapses 0.05/s")
        plotting.save_figure(fig, out / f"{NAME}_{name}.png")
        for g, trials in per:
            s = group_stats(trials)
            stats[(name, g)] = s
            rows.append([name, g, s["n"], _ci(s, "success"), _ci(s, "collision"),
                         _ci(s, "fall"), _ci(s, "freeze"), _ci(s, "timeout"),
                         s["mean_intervention_m"], s["alpha_total_variation"], s["mean_alpha"],
                         s["min_clearance_m"]])
    subsets = [("all", "**all three**", lambda r: True)]
    for key, label, keep in subsets:
        for g in groups:
            trials = [r for r in results if r["group"] == g and keep(r)]
            s = group_stats(trials)
            stats[(key, g)] = s
            rows.append([label, g, s["n"], _ci(s, "success"), _ci(s, "collision"),
                         _ci(s, "fall"), _ci(s, "freeze"), _ci(s, "timeout"),
                         s["mean_intervention_m"], s["alpha_total_variation"],
                         s["mean_alpha"], s["min_clearance_m"]])
    elapsed = time.perf_counter() - t0
    route_m = [j["route_m"] for j in jobs if j["group"] == "human alone"]
    text = fragment(rows, groups, stats, n, len(results), elapsed, route_m, quick)
    text += hazard_section(results, len(jobs), quick) + failures_section(results, jobs, scenes)
    text += ("\nCode revisions of the results (git_rev): "
             + revisions_text(results, lambda r: r["group"]) + ".\n")
    atomic_write_text(out / f"{NAME}.md", text)
    return {"stats": stats, "results": results}


def fragment(rows, groups, stats, n, total, elapsed, route_m, quick) -> str:
    """The Markdown section of the study (figures/studies/buildings.md)."""
    scheme_groups = [g for g in groups if g != "human alone"]
    lines = [
        "## Study: the schemes in real floor plans (issue 16, item 4)",
        "",
        ("QUICK setting (2 pairs per building): not the committed study. " if quick else "")
        + "Maps built at 5 cm from the three Radish logs in `../shared/realdata` (Intel lab, "
        "Freiburg 079, ACES; SLAM-corrected poses) by `mpcshare map`'s log-odds grid; on each, "
        f"{n} start/goal pairs drawn on free space (seeded, start and goal at least 0.7 m from "
        "anything occupied or unknown, 5-20 m apart) and the human's route between them found "
        "by A* on the map's free cells (at least 0.4 m from occupied or unknown cells, "
        "preferring 0.8 m; `mpcshare.world.gridroute`), thinned to waypoints 0.5 m apart. "
        f"Routes {min(route_m):.1f}-{max(route_m):.1f} m (mean {np.mean(route_m):.1f} m). "
        "The human model follows the route with tremor (0.08 RMS, 4-8 Hz) and attention "
        "lapses (0.05 per s, mean 1 s, the stick frozen); platform and layers are "
        "paper-doorway's (0.55 x 0.65 m, M = 1, R_a = 1e-3 I); the map's occupied cells are "
        "the world (walls, furniture and whatever else the log saw), the laser is the "
        "simulated LMS200 in it. Schemes: "
        + ", ".join(scheme_groups)
        + " (every scheme on main when the study ran, each on every pair; groups ending in "
        f"'{HAZARDS}' are the variant below), beside the human alone (alpha = 0). "
        "Freeze: 5 s with less than 5 cm of motion away from the goal. Rates with 95 % "
        "Wilson intervals; seed i (tremor, lapses, laser noise) for pair i in every group.",
        "",
        f"{total} trials (a group with fewer than {n} per building had not finished when "
        "the report was written: the counts are of the trials that ran); this invocation "
        f"took {elapsed:.0f} s (`nice -n 10 python "
        "experiments/study_buildings.py figures`; maps and the trials' results, resumable, "
        "in `runs/buildings/`).",
        "",
        md_table(["building", "scheme", "trials", "success", "collision", "fall", "freeze",
                  "timeout", "mean abs(U - U_h) [m]", "alpha total variation", "mean alpha",
                  "mean min clearance [m]"], rows),
        "",
    ]
    paper = stats.get(("all", "paper scheme"))
    human = stats.get(("all", "human alone"))
    if paper and human:
        lines += [
            f"Over the three buildings the paper scheme reached the goal in {_ci(paper, 'success')}"
            f" of the trials and collided in {_ci(paper, 'collision')}; the human alone "
            f"reached it in {_ci(human, 'success')} and collided in "
            f"{_ci(human, 'collision')}.",
            "",
        ]
    for name in BUILDINGS:
        lines += [f"![{name}](studies/{NAME}_{name}.png)", ""]
    return "\n".join(lines) + "\n"


def hazard_section(results: list[dict[str, Any]], planned: int, quick: bool) -> str:
    """The variant with hazards placed on the routes: goal of the pairs the person passes."""
    from mpcshare.schemes import DEFAULT

    alone = {(r["building"], r["pair"]): r["success"] for r in results
             if r["group"] == OWN_WORLD + HAZARDS}
    rows, goal_ok = [], {}
    for g in dict.fromkeys(r["group"] for r in results):
        if not g.endswith(HAZARDS) or g.startswith(OWN_WORLD):
            continue
        ts = [r for r in results if r["group"] == g]
        ok = [r for r in ts if alone.get((r["building"], r["pair"]))]
        s_ok = group_stats(ok)
        s_all = group_stats(ts)
        goal_ok[g] = s_ok
        fails = [f"{r['building']}-{r['pair']}: {r['termination']}"
                 + (f" ({r['hit']})" if r.get("hit") else "") for r in ok if not r["success"]]
        rows.append([g, len(ts), len(ok), _ci(s_ok, "success"), _ci(s_all, "collision"),
                     _ci(s_all, "fall"), ", ".join(fails) or "-"])
    own = group_stats([r for r in results if r["group"] == OWN_WORLD + HAZARDS])
    d = goal_ok.get(f"{DEFAULT} scheme{HAZARDS}")
    met = bool(d and d["n"] and d["success"] >= 0.98 * d["n"])
    plain = [r for r in results if r["group"] == f"{DEFAULT} scheme"]
    coll = sum(r["collision"] for r in plain)
    lines = [
        "### With hazards placed on the routes (issue 21)", "",
        "On each pair's route a laser-only box (0.25-0.45 m, 0.8 m tall) is put on a straight "
        "stretch in the route's middle, leaning 1-10 cm away from a hazard only the person "
        "sees (a hole, a drop-off, a stairwell or a kerb) beside or across the laser's "
        "nearer detour, where the map leaves room to pass on the other side "
        "(`mpcshare.sweep.buildings.place_pair`, the pair of `mpcshare generate "
        "two-perception`); the person reacts to the hazard (strength and look-ahead drawn) and "
        "does not see the box. *Passes alone*: the person alone reaches the goal in their own "
        f"world (the map and the hazard, no box): {own['success']} of {own['n']} pairs "
        f"(of the {len({(r['building'], r['pair']) for r in results})} pairs run, these had "
        "a place for the pair on their route). "
        f"{len(results)} of {planned} planned trials have run.", "",
        md_table(["series", "pairs", "passes alone", "goal (of those)", "collision", "fall",
                  "not at the goal, of those passable"], rows), "",
        f"Targets, `{DEFAULT}`: 0 collisions on every pair (as drawn): "
        + (f"{coll} in {len(plain)} trials ({'met' if not coll else 'NOT met'})" if plain
           else "not run") + "; with the "
        "hazards placed, >= 98 % goal of the pairs the person alone passes: "
        + (f"{_ci(d, 'success')} ({'met' if met else 'NOT met'})" if d else "not run") + ".",
        "",
    ]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main(**study_options(sys.argv[1:], WORKERS))
