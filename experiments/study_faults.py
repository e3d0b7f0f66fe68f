"""Study 4 (issue 7): fault injection, every fault kind x onset time x scenario.

Collaborative mode on paper-obstacles and paper-doorway (tremor 0.08 on both so that seeds
differ); each trial injects one fault of one kind at one onset time for the rest of the run
(``experiments/sweeps/faults_obstacles.toml``, ``faults_doorway.toml``: 10 kinds x 10 onsets
x 10 seeds each, 100 trials per kind and scenario), each once with the paper's scheme as it
is and once with the protective stop (``safety.protective_stop``, beyond the paper:
:mod:`mpcshare.safety.protective`). The safety supervisor is expected to stop the platform
without a collision. Per kind and scenario: collisions (after the onset, and
apart those before it, when no fault was active yet), falls, runs that stopped, reached the
goal or timed out; and for the runs that stopped, the stopping distance (the path the
platform's centre travels from the onset to rest) and the stopping time (onset to rest),
beside the speed at the onset and two bounds with t_h = T + t_detect (t_detect: the first
period after the supervisor's timeout for a stale input, 0 otherwise): the speed held until
the fault is seen, v^2 / (2 a_max) + v t_h, and the worst case, in which the last command
accelerates the platform at a_max until then, v t_h + a_max t_h^2 / 2 + v_1^2 / (2 a_max)
with v_1 = min(v + a_max t_h, v_max) (the same as the first for the faults seen at once,
whose command is zeroed in the step they arrive).

The trial function is :func:`fault_trial` (the real closed loop plus the stop measured on its
trace), on a local process pool (fork start), into ``runs/faults.sqlite`` (resumable)::

    python experiments/study_faults.py figures
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

from mpcshare import plotting
from mpcshare.safety import SafetySupervisor
from mpcshare.safety.faults import FAULT_KINDS
from mpcshare.scenario import load_scenario
from mpcshare.sweep import Sweep, load_spec
from mpcshare.sweep.cells import fault_group, fault_of, protective
from mpcshare.sweep.study import (
    Study,
    fmt_value,
    group_rows,
    md_table,
    narrow,
    timing_text,
)
from mpcshare.sweep.trials import NO_FAULT, fault_trial

NAME = "faults"
HERE = Path(__file__).resolve().parent
SPECS = (HERE / "sweeps" / "faults_obstacles.toml", HERE / "sweeps" / "faults_doorway.toml")
RUNS = HERE.parent / "runs"
WORKERS = 2


def _quick(sweep: Sweep) -> Sweep:
    """Three kinds (a latched, a braking and a stale one) at one onset, one seed."""
    keep = {"joystick_nan", "scan_empty", "joystick_stale"}
    onset = sorted({f[0]["start"] for f in sweep.grid["faults"] if f})[2]
    faults = tuple(f for f in sweep.grid["faults"]
                   if not f or (f[0]["kind"] in keep and f[0]["start"] == onset))
    return narrow(sweep, {"faults": faults}, seeds=(0,))


#: The order of the groups: protective stop off first, then the specs', then the kinds'.
PROTECTIVE_ORDER = {"off": 0, "on": 1}
KIND_ORDER = {k: i for i, k in enumerate((NO_FAULT, *FAULT_KINDS))}


def kind_cell(r: dict[str, Any]) -> tuple:
    """A group: protective stop, scenario, fault kind."""
    return protective(r), r["scenario_name"], fault_of(r["faults"])[0]


def onset_cell(r: dict[str, Any]) -> tuple:
    """A group: protective stop, scenario, fault kind, onset [s]."""
    return (*kind_cell(r), fault_of(r["faults"])[1])


def main(out_dir: str | Path = "figures", quick: bool = False) -> dict[str, Any]:
    """Run both sweeps and write ``studies/faults.md`` and ``studies/faults.png``.

    ``out_dir`` and ``quick`` as every study takes them
    (:class:`~mpcshare.sweep.study.Study`). Returns ``groups`` (one per scenario x kind),
    ``rows`` (every trial), ``markdown``, ``figure``, ``reports``.
    """
    study = Study(NAME, out_dir, quick, runs=RUNS, workers=WORKERS)
    sweeps = [load_spec(p) for p in SPECS]
    if quick:
        sweeps = [_quick(sw) for sw in sweeps]
    with study:
        rows, reports, timing = study.run_each(sweeps, fault_trial)
    scen = [sw.scenario for sw in sweeps]
    baseline = {(r["scenario_name"], protective(r), int(r["seed"])): r for r in rows
                if r["fault_kind"] == NO_FAULT}

    def stats(g: list[dict[str, Any]]) -> dict[str, Any]:
        return fault_group(g, baseline)

    def order(k: tuple) -> tuple:
        return (PROTECTIVE_ORDER[k[0]], scen.index(k[1]), KIND_ORDER[k[2]], *k[3:])

    groups = group_rows(rows, kind_cell, ("protective", "scenario", "kind"), stats, order)
    onsets = group_rows([r for r in rows if fault_of(r["faults"])[0] != NO_FAULT], onset_cell,
                        ("protective", "scenario", "kind", "onset"), stats, order)
    # The stops are the supervisor's (the protective stop acts only when it does not brake):
    # drawn for the paper's scheme.
    points = [{"scenario": r["scenario_name"], "kind": r["fault_kind"], "v": r["v_onset"],
               "dist": r["stop_dist_m"], "time": r["stop_time_s"]}
              for r in rows if r["stop_dist_m"] is not None and protective(r) == "off"]
    sc0 = load_scenario(sweeps[0].scenario_ref)
    fig = plotting.plot_fault_stops(
        points, a_max=sc0.platform.a_max, T=sc0.sim.T,
        delays=(0.0,
                SafetySupervisor(sc0.safety, sc0.sim.T).detection_delay("joystick_stale")),
        title="Fault injection, collaborative: stopping distance and time against the speed "
              "at the onset")
    png = study.png
    plotting.save_figure(fig, png)
    md = study.write(fragment(sweeps, groups, onsets, reports, timing, study.elapsed(), quick))
    return {"groups": groups, "rows": rows, "markdown": md, "figure": png, "reports": reports}


def _headline(title: str, groups: list[dict]) -> list[str]:
    """The paragraphs of one setting of the protective stop: baseline, collisions, stops."""
    faulty = [g for g in groups if g["kind"] != NO_FAULT]
    base = [g for g in groups if g["kind"] == NO_FAULT]
    coll = sum(g["collisions"] for g in faulty)
    same = sum(g["collisions_as_baseline"] for g in faulty)
    active = sum(g["active"] for g in faulty)
    falls = sum(g["falls"] for g in faulty)
    coll_kinds = [f"{g['kind']} on {g['scenario']} ({g['collisions'] - g['collisions_as_baseline']}"
                  f" of {g['collisions']}: {g['hits']})"
                  for g in faulty if g["collisions"] > g["collisions_as_baseline"]]
    going_on = [f"{g['kind']} on {g['scenario']} ({g['goal']} goal, {g['timeout']} timeout, "
                f"{g['stopped']} stopped, {g['collisions']} collisions, {g['falls']} falls of "
                f"{g['active']}; {g['as_baseline']} end exactly as the no-fault run of their "
                "seed)" for g in faulty if g["goal"] + g["timeout"] > 0]
    over = [g for g in faulty if g["n_ratio"] and g["within_bound"] < g["n_ratio"]]
    over_worst = [g for g in faulty if g["n_worst"] and g["within_worst"] < g["n_worst"]]
    base_text = "; ".join(f"{g['scenario']}: {g['goal']} of {g['n']} reach the goal, "
                          f"{g['collisions']} collide ({g['hits']}), {g['timeout']} time out, "
                          f"{g['falls']} fall" for g in base)
    return [
        f"### {title}",
        "",
        f"**Without a fault** (the baseline, same seeds): {base_text}.",
        "",
        f"**Collisions after a fault's onset: {coll} in {active} active trials"
        + (f"; {same} of them are the no-fault run's own collision (same seed, same step, "
           "same obstacle: the fault came too late to change it, or changed nothing)"
           if coll else "") + "**"
        + ("; the others, which the fault's run has and the no-fault run has not: "
           + "; ".join(coll_kinds) if coll_kinds else "") + f". Falls (into B, which the "
        f"laser cannot see) after the onset: {falls}. "
        + ("Kinds after which the platform goes on (goal or timeout) instead of stopping: "
           + "; ".join(going_on) + ". " if going_on else
           "Every active fault stopped the platform or ended as the no-fault run. ")
        + (("Stops longer than the held-speed bound: " + "; ".join(
            f"{g['kind']} on {g['scenario']} ({g['n_ratio'] - g['within_bound']} of "
            f"{g['n_ratio']}, up to {g['ratio_max']:.2f} x the bound)" for g in over) + ". ")
           if over else "Every stop is within the held-speed bound. ")
        + (("Stops longer than the worst-case bound: " + "; ".join(
            f"{g['kind']} on {g['scenario']} ({g['n_worst'] - g['within_worst']} of "
            f"{g['n_worst']}, up to {g['worst_max']:.2f} x)" for g in over_worst) + ".")
           if over_worst else "Every stop is within the worst-case bound."),
        "",
    ]


def fragment(sweeps: list[Sweep], groups: list[dict], onsets: list[dict], reports: list,
             timing: tuple[float, int], elapsed: float, quick: bool) -> str:
    """The Markdown fragment of the study (figures/studies/faults.md)."""
    total = sum(r.total for r in reports)
    run = sum(r.run for r in reports)
    skipped = sum(r.skipped for r in reports)
    failed = sum(r.failed for r in reports)
    onset_list = {sw.scenario: sorted({float(f[0]["start"]) for f in sw.grid["faults"] if f})
                  for sw in sweeps}
    per_kind = len(sweeps[0].seeds) * len(onset_list[sweeps[0].scenario])
    lines = [
        "## Study: fault injection (issue 7, item 4)",
        "",
        ("QUICK setting (a handful of trials): not the committed study. " if quick else "")
        + "Collaborative mode, tremor 0.08 on both scenarios; one fault per trial, of each "
        f"kind ({', '.join(FAULT_KINDS)}), for the rest of the run, at each onset ("
        + "; ".join(f"{sc}: {', '.join(f'{t:g}' for t in ts)} s" for sc, ts in onset_list.items())
        + f"), {len(sweeps[0].seeds)} seeds, and each seed once without a fault (the "
        f"baseline); each trial once with the paper's scheme as it is and once with the "
        "protective stop on (`safety.protective_stop`, beyond the paper: a command whose "
        "period and full stop would come within 2 cm of a point the laser has seen (and "
        "remembers within 1.5 m) is refused and the platform brakes; "
        "`mpcshare/safety/protective.py`): "
        f"{total} trials, {per_kind} per kind, scenario and setting. "
        "A fault whose onset comes after the run has ended (the goal reached sooner) never "
        "acts: such trials are counted in 'trials' but not in 'active', and a collision before "
        "the onset is not the fault's (column 'collisions before onset'). Stopping distance is "
        "the path of the platform's centre from the onset to rest (the pose changing by less "
        "than rest_speed T = 1e-4 m and 1e-4 rad per step from then on), stopping time the time"
        " from the onset to rest; both over the runs that ended 'stopped'. Two bounds, with v "
        "the speed at the onset, a_max = 1 m/s^2, v_max = 0.5 m/s, T = 0.1 s and t_h = T + "
        "t_detect, t_detect the first period after the supervisor's timeout for a stale "
        "joystick (0.2 s) or scan (2 T), i.e. 0.3 s (a sample is stale once strictly older), 0"
        " for the other kinds: the held-speed bound v^2 / (2 a_max) + v t_h assumes the speed "
        "at the onset is held until the fault is seen; the worst-case bound v t_h + a_max t_h^2"
        " / 2 + v_1^2 / (2 a_max), v_1 = min(v + a_max t_h, v_max), lets a stale input's last "
        "command accelerate the platform until then (for the kinds seen at once it is the "
        "held-speed bound).",
        "",
        *(line for p, title in (("off", "The paper's scheme (protective stop off)"),
                                ("on", "With the protective stop (beyond the paper)"))
          for line in _headline(title, [g for g in groups if g["protective"] == p])),
        timing_text(total, run, skipped, failed, *timing, elapsed)
        + " (`python experiments/study_faults.py figures`; specs "
        "`experiments/sweeps/faults_obstacles.toml` and `faults_doorway.toml`, store "
        "`runs/faults.sqlite`).",
        "",
        f"![fault stops](studies/{NAME}.png)",
        "",
        md_table(
            ["protective stop", "scenario", "fault", "trials", "active", "collisions (hit)",
             "of them as without the fault", "collisions before onset", "falls", "stopped",
             "goal", "timeout", "ends as without the fault", "runs with protective stops",
             "max speed at onset [m/s]",
             "stopping distance median / max [m]", "stopping time median / max [s]",
             "max distance / held-speed bound", "max distance / worst-case bound",
             "max detection [s]"],
            [[g["protective"], g["scenario"], g["kind"], g["n"], g["active"],
              f"{g['collisions']} ({g['hits']})",
              g["collisions_as_baseline"] if g["kind"] != NO_FAULT else "-",
              g["collisions_before"], g["falls"], g["stopped"], g["goal"], g["timeout"],
              g["as_baseline"] if g["kind"] != NO_FAULT else "-",
              g["protective_stops"] if g["protective"] == "on" else "-", g["v_max"],
              f"{fmt_value(g['dist_med'])} / {fmt_value(g['dist_max'])}",
              f"{fmt_value(g['time_med'])} / {fmt_value(g['time_max'])}", g["ratio_max"],
              g["worst_max"], g["detect_max"]] for g in groups]),
        "",
        "<details><summary>Per onset time</summary>",
        "",
        md_table(
            ["protective stop", "scenario", "fault", "onset [s]", "trials", "active",
             "collisions",
             "of them as without the fault", "falls", "stopped", "goal", "timeout",
             "max speed at onset [m/s]", "stopping distance median / max [m]",
             "stopping time median / max [s]"],
            [[g["protective"], g["scenario"], g["kind"], f"{g['onset']:g}", g["n"], g["active"],
              g["collisions"], g["collisions_as_baseline"], g["falls"], g["stopped"], g["goal"],
              g["timeout"], g["v_max"],
              f"{fmt_value(g['dist_med'])} / {fmt_value(g['dist_max'])}",
              f"{fmt_value(g['time_med'])} / {fmt_value(g['time_max'])}"] for g in onsets]),
        "",
        "</details>",
    ]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "figures")
