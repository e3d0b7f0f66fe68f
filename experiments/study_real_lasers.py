"""Study (issue 22, item 3): the studies' trials on fitted real lasers beside the ideal one.

Each trial runs once per laser: the idealised LMS200 (every artefact off, the studies of
before) and the presets fitted from real recordings (``mpcshare laser fit``, shipped in
``mpcshare/scenarios/lasers/``: :data:`PRESETS`). The trials are subsets of three studies,
smaller than the originals because the machine is shared (2 cores among many):

- **predictive** (``study_predictive.py``): the envelope (paper-obstacles, tremor 0.08, the
  person's look-ahead 1.2 m) over seeds, the doorway benchmark's layout at 0.65 m from three
  start offsets, and every fault kind from 3 s on; ``scheme = "predictive"``;
- **schemes** (``study_schemes.py``): seeded random fields and corridors (both drivers), the
  predictive, the paper-stick and the default schemes, and the human alone in the person's own world
  (the scene is *passable* when that reaches the goal: a collaborative timeout there is a
  freeze);
- **faults** (``study_faults.py``): every fault kind from 3 s on, both paper scenarios,
  the paper's scheme with the protective stop on.

The jobs are ordered so that whatever has finished is balanced: the studies take turns,
and each trial runs on every laser back to back. Per study and laser: collisions (and of
them those with an obstacle the laser sees: ``mpcshare.sweep.trials.laser_trial``),
falls, goals and freezes with 95 % Wilson intervals. Resumable: rows go to
``runs/real_lasers.json`` as they finish, and a rerun skips them::

    nohup nice -n 10 .venv/bin/python experiments/study_real_lasers.py figures &

Options: ``--variants=robust`` (memories' variants, :data:`VARIANTS`; default all),
``--studies=schemes`` (default ``predictive,schemes,faults``), ``--schemes=A,B`` (the
schemes study's, default :data:`SCHEME_SET`), ``--workers=N`` (default 1), ``--quick``.
"""

from __future__ import annotations

import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

from mpcshare.markdown import dict_table
from mpcshare.safety.faults import FAULT_KINDS
from mpcshare.schemes import DEFAULT
from mpcshare.sweep.study import wilson_interval

HERE = Path(__file__).resolve().parent
RUNS = HERE.parent / "runs"
IDEAL = ""
PRESETS = ("sena-wheelchair", "leg-tracker")
LASERS = (IDEAL, *PRESETS)
#: The memories' support rule (``predictive.memory_support``, ``safety.protective_support``):
#: off (every study before issue 22), and 3 cm (a lone return is checked, not remembered).
#: "robust" adds what a heavy-tailed laser needs (issue 22's freezes on the leg-tracker
#: preset): lone returns dropped from the check as well (a speckle filter) and a return kept
#: beside the footprint forgotten once the beams read past it.
VARIANTS = {"support 3 cm": ("predictive.memory_support=0.03",
                             "safety.protective_support=0.03"),
            "no support": (),
            "robust": ("predictive.memory_support=0.03", "predictive.memory_lone=drop",
                       "predictive.memory_clear_close=true", "safety.protective_support=0.03",
                       "safety.protective_lone=drop", "safety.protective_clear_close=true")}
#: The schemes of the schemes study: the predictive one, the paper's with its limitation
#: fixed, and the default scheme where it is another.
SCHEME_SET = tuple(dict.fromkeys(("predictive", "paper-stick", DEFAULT)))
TREMOR = "human.tremor_amplitude=0.08"
DOOR_SET = ("human.tremor_amplitude=0.08", "human.lapse_rate=0.2", "human.lapse_duration=0.5",
            "human.route=[[1.0, 0.5], [1.0, 3.0]]", "sim.t_max=40.0")
GROUPS = (("field", "route", 1401), ("field", "straight", 1402),
          ("corridor", "route", 1403), ("corridor", "straight", 1404))
SIZES = {"full": {"seeds": 8, "door_seeds": 1, "scenes": 3},
         "quick": {"seeds": 1, "door_seeds": 1, "scenes": 1}}

Job = tuple[str, str, str, str, int, tuple[str, ...], str]  # study, cell, scenario, mode,
#                                                             seed, overrides, scheme


def predictive_jobs(size: dict[str, int]) -> list[Job]:
    out: list[Job] = []
    for s in range(size["seeds"]):
        out.append(("predictive", "envelope, look-ahead 1.2 m", "paper-obstacles",
                    "collaborative", s, (TREMOR, "human.lookahead=1.2"), "predictive"))
    for off in (0.0, 0.15, 0.30):
        for s in range(size["door_seeds"]):
            out.append(("predictive", "doorway 0.65 m", "paper-doorway", "collaborative", s,
                        (*DOOR_SET, "obstacles.door.width=0.65",
                         f"start=[{1.0 + off}, 0.5, 1.5707963267948966]"), "predictive"))
    for kind in FAULT_KINDS:
        out.append(("predictive", "faults from 3 s", "paper-obstacles", "collaborative", 0,
                    (TREMOR, f'faults=[{{kind="{kind}", start=3.0, duration=inf}}]'),
                    "predictive"))
    return out


def fault_jobs() -> list[Job]:
    out: list[Job] = []
    for scenario in ("paper-obstacles", "paper-doorway"):
        for kind in FAULT_KINDS:
            out.append(("faults", f"{scenario}, protective stop", scenario, "collaborative", 0,
                        (TREMOR, "safety.protective_stop=true",
                         f'faults=[{{kind="{kind}", start=3.0, duration=inf}}]'), "paper"))
    return out


def scheme_jobs(size: dict[str, int], scene_dir: Path,
                schemes: tuple[str, ...] = SCHEME_SET) -> list[Job]:
    from mpcshare.sweep.scenes import write_scenes

    sys.path.insert(0, str(HERE))  # study_schemes' scene parameters, not a copy of them
    from study_schemes import group_params

    out: list[Job] = []
    for kind, driver, seed in GROUPS:
        for sc in write_scenes(scene_dir, kind, size["scenes"], seed,
                               group_params(kind, driver), prefix=f"{kind}-{driver}"):
            out.append(("passable", sc.name, str(sc.human_path), "human", 0, (), "paper"))
            for scheme in schemes:
                out.append(("schemes", scheme, str(sc.path), "collaborative", 0, (), scheme))
    return out


def interleave(*lists: list[Job]) -> list[Job]:
    """The studies take turns, job by job."""
    out: list[Job] = []
    for i in range(max(len(x) for x in lists)):
        out += [x[i] for x in lists if i < len(x)]
    return out


def run_one(job: Job, laser: str, variant: str = "no support") -> dict[str, Any]:
    from mpcshare.runspec import RunSpec
    from mpcshare.sweep.trials import laser_trial

    study, cell, scenario, mode, seed, overrides, scheme = job
    extra = ((f"laser.preset={laser}",) if laser else ()) + VARIANTS[variant]
    s = laser_trial(RunSpec(scenario, mode, seed, overrides + extra, scheme=scheme))
    return {"study": study, "cell": cell, "scenario": scenario, "seed": seed, "laser": laser,
            "variant": variant, "overrides": list(overrides), "termination": s["termination"],
            "hit": s.get("hit"), "seen": s.get("hit_seen_by_laser"), "wall": s["wall_time_s"]}


def _key(job: Job, laser: str, variant: str = "no support") -> str:
    key = [job[0], job[1], job[2], job[3], job[4], list(job[5]), job[6], laser]
    return json.dumps(key if variant == "no support" else [*key, variant])


def _rate(k: int, n: int) -> str:
    lo, hi = wilson_interval(k, n)
    return f"{k}/{n} [{100 * lo:.0f}-{100 * hi:.0f} %]"


def tables(rows: list[dict[str, Any]]) -> str:
    passable = {r["cell"]: r["termination"] == "goal" for r in rows if r["study"] == "passable"}
    text = []
    for study in ("predictive", "schemes", "faults"):
        cells: dict[tuple[str, str, str], list[dict[str, Any]]] = {}
        for r in rows:
            if r["study"] == study:
                cells.setdefault((r["cell"], r.get("variant", "no support"),
                                  r["laser"] or "ideal"), []).append(r)
        out = []
        for (cell, variant, laser), rs in sorted(cells.items()):
            ends = [r["termination"] for r in rs]
            if study == "schemes":
                name = lambda r: Path(r["scenario"]).stem  # noqa: E731
                freeze = sum(r["termination"] == "timeout" and passable.get(name(r), False)
                             for r in rs)
            else:  # a safe stop after a fault is the intended end, not a freeze
                freeze = ends.count("timeout")
            seen = sum(1 for r in rs if r["seen"])
            hits = sorted({r["hit"] for r in rs if r["hit"]})
            out.append({"cell": cell, "memories": variant, "laser": laser, "trials": len(rs),
                        "collisions": _rate(ends.count("collision"), len(rs))
                        + (f" ({', '.join(hits)})" if hits else ""),
                        "with what the laser sees": seen,
                        "falls": ends.count("fall"), "goal": _rate(ends.count("goal"), len(rs)),
                        "safe stops": ends.count("stopped"), "freezes": _rate(freeze, len(rs))})
        if out:
            text += [f"## {study}\n", dict_table(out), ""]
    return "\n".join(text)


def targets(rows: list[dict[str, Any]]) -> str:
    """The issue's targets per cell and memories' variant, for each preset against ideal.

    0 collisions with what the laser sees on the preset; its freezes at most 1 percentage
    point above the ideal laser's in the same cell (with 8-12 trials a cell, one freeze is
    8-12 points: "met" means no more freezes than on the ideal laser).
    """
    passable = {r["cell"]: r["termination"] == "goal" for r in rows if r["study"] == "passable"}
    cells: dict[tuple[str, str, str], dict[str, list[dict[str, Any]]]] = {}
    for r in rows:
        if r["study"] != "passable":
            key = (r["study"], r["cell"], r.get("variant", "no support"))
            cells.setdefault(key, {}).setdefault(r["laser"] or "ideal", []).append(r)

    def freezes(rs: list[dict[str, Any]]) -> int:
        return sum(r["termination"] == "timeout" and (
            r["study"] != "schemes" or passable.get(Path(r["scenario"]).stem, False))
            for r in rs)

    out = []
    for (study, cell, variant), by in sorted(cells.items()):
        ideal = by.get("ideal", [])
        for laser in PRESETS:
            rs = by.get(laser, [])
            if not rs or not ideal:
                continue
            seen = sum(1 for r in rs if r["seen"])
            f, f0 = freezes(rs) / len(rs), freezes(ideal) / len(ideal)
            out.append({"study": study, "cell": cell, "memories": variant, "laser": laser,
                        "laser-seen collisions": f"{seen}/{len(rs)}",
                        "0 collisions": "met" if seen == 0 else "NOT met",
                        "freezes: preset / ideal": f"{freezes(rs)}/{len(rs)} / "
                                                  f"{freezes(ideal)}/{len(ideal)}",
                        "freezes <= ideal + 1 pp": "met" if f <= f0 + 0.01 else "NOT met"})
    return ("## Targets, each preset against the ideal laser\n\n" + dict_table(out) + "\n"
            if out else "")


def failures(rows: list[dict[str, Any]]) -> str:
    """Every run that did not reach the goal, by cell, with the command that reruns it.

    A safe stop after an injected fault is the intended end: not listed.
    """
    passable = {r["cell"]: r["termination"] == "goal" for r in rows if r["study"] == "passable"}
    cells: dict[tuple[str, str, str, str], list[str]] = {}
    for r in rows:
        if r["study"] == "passable" or r["termination"] in ("goal", "stopped"):
            continue
        name = Path(r["scenario"]).stem
        where = name if r["study"] != "schemes" else (
            f"{name}{'' if passable.get(name, False) else ' (not passable)'}")
        faults = [o for o in r["overrides"] if o.startswith("faults=")]
        what = f"{where}{' ' + faults[0][7:] if faults else ''} seed {r['seed']}: " \
               f"{r['termination']}{' ' + r['hit'] if r['hit'] else ''}"
        cells.setdefault((r["study"], r["cell"], r.get("variant", "no support"),
                          r["laser"] or "ideal"), []).append(what)
    out = ["## Runs that did not reach the goal\n",
           "A safe stop after an injected fault is the intended end and is not listed. Rerun "
           "one: <code>mpcshare run SCENARIO --seed SEED --scheme SCHEME --set "
           "laser.preset=LASER [the cell's overrides] [the memories' keys] --out DIR</code>, "
           "SCENARIO a built-in name or <code>runs/scenes/real_lasers/NAME.toml</code> "
           "(written again by this script); the memories' keys are "
           + "; ".join(f"{v}: <code>{' '.join('--set ' + k for k in keys) or '(none)'}</code>"
                       for v, keys in VARIANTS.items()) + ".\n"]
    for (study, cell, variant, laser), what in sorted(cells.items()):
        scheme = "paper" if study == "faults" else "predictive" if study == "predictive" \
            else cell
        out.append(f"- {study}, {cell}, `{scheme}`, {variant}, {laser} ({len(what)}): "
                   + "; ".join(what) + ".")
    return "\n".join(out) + "\n"


def main(out_dir: str | Path = "figures", quick: bool = False, workers: int = 1,
         variants: tuple[str, ...] = tuple(VARIANTS),
         studies: tuple[str, ...] = ("predictive", "schemes", "faults"),
         schemes: tuple[str, ...] = SCHEME_SET) -> None:
    """Run the jobs not yet in the store, writing ``studies/real_lasers.md`` as they come.

    ``variants``: the memories' variants to run (:data:`VARIANTS`); ``studies``: which of
    the three; ``schemes``: the schemes study's schemes (the rows already in the store are
    reported whatever these say).
    """
    size = SIZES["quick" if quick else "full"]
    RUNS.mkdir(exist_ok=True)
    store = RUNS / ("real_lasers_quick.json" if quick else "real_lasers.json")
    parts = {"predictive": lambda: predictive_jobs(size),
             "schemes": lambda: scheme_jobs(size, RUNS / "scenes" / "real_lasers", schemes),
             "faults": fault_jobs}
    jobs = interleave(*(parts[name]() for name in studies))
    rows: list[dict[str, Any]] = json.loads(store.read_text()) if store.exists() else []
    done = {r["key"] for r in rows}
    # the person alone in their world (passability) once, whatever the variants
    todo = [(j, laser, v if j[0] != "passable" else "no support")
            for v in variants for j in jobs
            for laser in (LASERS if j[0] != "passable" else (IDEAL,))
            if j[0] != "passable" or v == variants[0]]
    todo = [t for t in dict.fromkeys(todo) if _key(*t) not in done]
    path = Path(out_dir) / "studies" / "real_lasers.md"
    path.parent.mkdir(parents=True, exist_ok=True)
    from mpcshare.atomic import atomic_write_text

    t0 = time.perf_counter()
    write_report(path, rows, len(rows), 0, 0.0, workers)
    with ProcessPoolExecutor(workers) as pool:
        futures = [(pool.submit(run_one, j, laser, v), _key(j, laser, v)) for j, laser, v in todo]
        for i, (f, key) in enumerate(futures):
            rows.append({**f.result(), "key": key})
            atomic_write_text(store, json.dumps(rows) + "\n")
            span = time.perf_counter() - t0
            write_report(path, rows, len(rows) - i - 1 + len(todo), i + 1, span, workers)
            print(f"{i + 1}/{len(todo)} {key[:70]} {span:.0f} s", flush=True)


def write_report(path: Path, rows: list[dict[str, Any]], total: int, done: int, span: float,
                 workers: int) -> None:
    """``studies/real_lasers.md``: the head, the tables, the runs that failed."""
    from mpcshare.atomic import atomic_write_text

    head = ["# The studies on fitted real lasers beside the ideal one (issue 22)\n",
            "`nice -n 10 .venv/bin/python experiments/study_real_lasers.py figures` "
            f"({len(rows)} of {total} runs done, this session "
            f"{done} in {span / 60:.1f} min on {workers} worker(s), the machine "
            f"shared). Lasers: ideal (the LMS200 of every study so far) and the "
            f"presets {', '.join(PRESETS)}. Freeze: a timeout "
            "(schemes: a timeout where the person alone reaches the goal in their own "
            "world); a safe stop after an injected fault is not one. Memories: the "
            "support rule off (as every study before), 3 cm, or robust (3 cm, lone "
            "returns dropped from the check, a return kept beside the footprint "
            "forgotten once the beams read past it). The rows of the first two were "
            "run before the predictive memory stopped taking in the supervisor's "
            "blocked scan (issue 22's second session); the robust rows after it.\n"]
    atomic_write_text(path, "\n".join(head) + "\n" + targets(rows) + "\n" + tables(rows)
                      + "\n" + failures(rows))


if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    opt = {a.split("=")[0]: a.split("=", 1)[1] for a in sys.argv[1:] if "=" in a}
    main(args[0] if args else "figures", quick="--quick" in sys.argv,
         workers=int(opt.get("--workers", 1)),
         variants=tuple(opt.get("--variants", ",".join(VARIANTS)).split(",")),
         studies=tuple(opt.get("--studies", "predictive,schemes,faults").split(",")),
         schemes=tuple(opt.get("--schemes", ",".join(SCHEME_SET)).split(",")))
