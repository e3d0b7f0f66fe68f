"""Fig. 9 (beyond the paper): the limitation of its sec. 2.4, built, shown failing, and solved.

The case (scenario ``paper-limitation``): a ditch H only the human perceives on the left of
the path, a box C only the laser perceives in front, the platform driving straight. The
paper's scheme (VFH, no human-direction term, the unconstrained Riccati sequencer with
M = 1) steers left round C, into H. Ours (:data:`FIX`) lets the person's steering choose the
side: VFH+ with its human-direction term mu_human, the human's direction read from where
the stick points (``anm.human_direction = "stick"``).

Everything comes out of runs: the two trajectories of the figure (seed 0), an ablation of
the fix's parts on the built-in scenario, the paper's outcomes under the fix's settings, a
sweep of mu_human, and a Monte Carlo over the ditch's offset and the person's steering.
"""

from __future__ import annotations

import os
import sys
import tempfile
from collections import Counter
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from mpcshare import plotting
from mpcshare.analysis import outcome_rate, wilson_interval
from mpcshare.limitation import CLEARANCE, ditch
from mpcshare.markdown import dict_table
from mpcshare.runner import describe, simulate
from mpcshare.scenario import read_toml
from mpcshare.schemes import get_scheme
from mpcshare.sweep import Sweep, Trial, spec_from_dict
from mpcshare.sweep.scenes import run_sweeps
from mpcshare.sweep.study import by_trial

SCENARIO = "paper-limitation"

#: The paper's scheme: the scenario file's own settings (VFH, mu_h = 0, Riccati M = 1).
PAPER: tuple[str, ...] = ()
#: Ours: VFH+ with the human-direction term, the human's direction read from the stick
#: (mu_human = 5 weighs the person's stick as much as VFH+'s target, mu1 = 5): the scheme
#: ``paper-stick`` of :mod:`mpcshare.schemes`, its one definition.
FIX: tuple[str, ...] = get_scheme("paper-stick").settings
# The sequencer's clearance constraints (CLEARANCE) and the ditch's placement (ditch) are
# data in mpcshare.limitation, which the tests read too.
#: The ditch moved 5 m to the left, out of every path: a control without the limitation.
NO_DITCH = ditch(5.45)

ABLATION: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("paper's scheme: VFH, mu_h = 0, Riccati M = 1", PAPER),
    ("paper's scheme + clearance constraints (OSQP, 0.3 m)", PAPER + CLEARANCE),
    ("plain VFH+ (mu_h = 0)", ("anm.vfh.method=vfh+",)),
    ("VFH+, mu_h = 5 on U_h's motion direction", ("anm.vfh.method=vfh+", "anm.vfh.mu_human=5")),
    ("ours: VFH+, mu_h = 5 on the stick's direction", FIX),
    ("ours + clearance constraints (OSQP, 0.3 m)", FIX + CLEARANCE),
    ("ours, the person does not react (avoid_distance = 0)", FIX + ("human.avoid_distance=0",)),
    ("control: paper's scheme, no ditch", PAPER + NO_DITCH),
    ("control: ours, no ditch", FIX + NO_DITCH),
)

#: Fig. 9's Monte Carlo: the ditch's near edge [m] left of the path and the person's
#: steering (the reaction's turn deflection, how far along the path they watch [m], how far
#: ahead they aim when following their line [m]), uniform, 200 draws, draw i on seed i.
MC_SPEC = Path(__file__).resolve().parent / "sweeps" / "fig9_montecarlo.toml"
MC_QUICK_DRAWS = 4
MU_SWEEP = (2.0, 3.0, 5.0, 7.0, 8.0, 9.0)


def mc_sweeps(quick: bool = False) -> dict[str, Sweep]:
    """The Monte Carlo spec under each scheme: ``{"paper": ..., "ours": ...}``.

    The spec's draws and derived overrides are the same for both; each scheme adds its own
    settings as the spec's ``[set]``. Quick: the first :data:`MC_QUICK_DRAWS` draws.
    """
    doc = read_toml(MC_SPEC)
    if quick:
        for r in doc["random"].values():
            r["n"] = MC_QUICK_DRAWS
    return {name: spec_from_dict({**doc, "set": list(ov)}, str(MC_SPEC), MC_SPEC.parent)
            for name, ov in (("paper", PAPER), ("ours", FIX))}


def mc_ranges(sweep: Sweep) -> dict[str, tuple[float, float]]:
    """The Monte Carlo's draw variables and their ranges, in the spec's order."""
    return {k: (sweep.random[k].low, sweep.random[k].high) for k in sweep.variables}


def runs(scenario: str, overrides: Sequence[str], seeds: Sequence[int] = (0,),
         modes: Sequence[str] = ("collaborative",), grid: dict[str, Any] | None = None
         ) -> Sweep:
    """A spec of plain runs: ``overrides`` on ``scenario``, every mode and seed (and grid)."""
    return spec_from_dict({"scenario": scenario, "modes": list(modes), "seeds": list(seeds),
                           "set": list(overrides), "grid": grid or {}},
                          f"fig9:{scenario}")


def _count(summaries: Sequence[dict[str, Any]]) -> str:
    c = Counter(describe(s) for s in summaries)
    return ", ".join(f"{v} {k}" for k, v in sorted(c.items(), key=lambda kv: -kv[1]))


def mc_table(ranges: dict[str, tuple[float, float]], draws: list[dict[str, float]],
             mc: dict[tuple[int, str], dict[str, Any]]) -> list[dict[str, Any]]:
    """Success (goal) rates of both schemes, all draws and by halves of each range."""
    groups: list[tuple[str, list[int]]] = [("all draws", list(range(len(draws))))]
    for key, (lo, hi) in ranges.items():
        mid = 0.5 * (lo + hi)
        unit = "" if key == "avoid_turn" else " m"
        groups.append((f"{key} < {mid:.3g}{unit}",
                       [i for i, d in enumerate(draws) if d[key] < mid]))
        groups.append((f"{key} >= {mid:.3g}{unit}",
                       [i for i, d in enumerate(draws) if d[key] >= mid]))
    rows = []
    for name, idx in groups:
        if not idx:
            continue
        row: dict[str, Any] = {"draws": name, "n": len(idx)}
        for scheme in ("paper", "ours"):
            ss = [mc[(i, scheme)] for i in idx]
            k = sum(s["termination"] == "goal" for s in ss)
            label = "paper's scheme" if scheme == "paper" else "ours"
            row[f"{label}: reached E [95% Wilson]"] = outcome_rate(k, len(idx)).text()
            row[f"{label}: falls / collisions"] = (
                f"{sum(s['termination'] == 'fall' for s in ss)} / "
                f"{sum(s['termination'] == 'collision' for s in ss)}")
        rows.append(row)
    return rows


def _side(res: Any) -> str:
    """Which side of the path a run went round C on: ``left`` or ``right``."""
    y = res.column("y")
    return "left" if y.max() > -y.min() else "right"


def _goals(ss: Any) -> int:
    return sum(s["termination"] == "goal" for s in ss)


def _specs(seeds: range, quick: bool) -> dict[str, Sweep]:
    """Every sweep of the section but the Monte Carlo.

    The ablation, the agents alone, and (in the full setting) the paper's scenarios and the
    mu_human sweep (a :data:`MU_SWEEP` grid).
    """
    specs = {f"abl:{name}": runs(SCENARIO, ov, seeds) for name, ov in ABLATION}
    specs["alone"] = runs(SCENARIO, PAPER, modes=("human", "anm"))
    if not quick:
        specs["obstacles"] = runs("paper-obstacles", FIX,
                                  modes=("human", "anm", "collaborative"))
        specs["doorway"] = runs("paper-doorway", FIX, range(10))
        stick = ("anm.vfh.method=vfh+", "anm.human_direction=stick")
        for scenario in ("paper-limitation", "paper-obstacles"):
            specs[f"mu:{scenario}"] = runs(scenario, stick, range(3),
                                           grid={"anm.vfh.mu_human": list(MU_SWEEP)})
    return specs


def _run_all(sweeps: dict[str, Sweep], workers: int) -> dict[str, list[tuple[Trial, dict]]]:
    """Run every sweep on one pool into a temporary store: fresh runs, every time.

    Every trial must succeed: a section built from part of its runs would say something else.
    """
    with tempfile.TemporaryDirectory() as tmp:
        rows, rep = run_sweeps(list(sweeps.values()), Path(tmp) / "fig9.sqlite", workers)
    if rep.failures:
        raise RuntimeError(f"fig9: {rep.line()}: {rep.failures[0][1]}")
    try:
        return {name: by_trial(sweep, rows) for name, sweep in sweeps.items()}
    except KeyError as e:
        raise RuntimeError(f"fig9: {rep.line()}: trial {e} has no result") from None


def _draw(out: Path, draws: list[dict[str, float]], mc: dict[tuple[int, str], dict[str, Any]],
          paper: tuple[Any, dict[str, Any]], ours: tuple[Any, dict[str, Any]]) -> None:
    """Fig. 9: the two schemes' seed-0 runs above, their Monte Carlo outcome maps below."""
    (paper_res, paper_s), (ours_res, ours_s) = paper, ours
    n_mc = len(draws)
    fig = plotting.plot_runs_and_outcome_maps(
        [(f"paper's scheme (VFH, mu_h = 0, Riccati M = 1): {describe(paper_s)}", paper_res),
         (f"ours (VFH+, mu_h = 5 on the stick's direction): {describe(ours_s)}", ours_res)],
        [(f"paper's scheme, {n_mc} draws", [d["edge"] for d in draws],
          [d["avoid_turn"] for d in draws], [mc[(i, "paper")]["termination"]
                                             for i in range(n_mc)]),
         (f"ours, {n_mc} draws", [d["edge"] for d in draws],
          [d["avoid_turn"] for d in draws], [mc[(i, "ours")]["termination"]
                                             for i in range(n_mc)])],
        map_labels=("ditch's near edge left of the path [m]", "person's avoid_turn (deflection)"),
        title="paper-limitation (sec. 2.4): ditch H seen by the human only, box C by the laser "
              "only; sizes are ours (see the scenario file)\nabove: seed 0; below: the Monte "
              "Carlo draws, marked by how each run ended",
    )
    plotting.save_figure(fig, out / "fig9_limitation.png")


def main(out_dir: str | Path = "figures", quick: bool = False) -> dict[str, Any]:
    """Run everything, draw figures/fig9_limitation.png, return the README section."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    seeds = range(1) if quick else range(10)
    workers = 1 if quick else max(1, min(2, os.cpu_count() or 1))
    mc_specs = mc_sweeps(quick)
    done = _run_all({**{f"mc:{k}": v for k, v in mc_specs.items()}, **_specs(seeds, quick)},
                    workers)
    draws = [t.draws for t in mc_specs["paper"].trials()]
    mc = {(t.sample, name): row for name in ("paper", "ours") for t, row in done[f"mc:{name}"]}
    r = _results(done)
    # The figure's two runs, with their records.
    paper = simulate(SCENARIO, "collaborative", 0, list(PAPER))
    ours = simulate(SCENARIO, "collaborative", 0, list(FIX))
    clr_res, _ = simulate(SCENARIO, "collaborative", 0, list(FIX + CLEARANCE))
    _draw(out, draws, mc, paper, ours)
    return _section(r, mc, mc_ranges(mc_specs["paper"]), draws, seeds, quick, paper, ours,
                    clr_res)


def _results(done: dict[str, list[tuple[Trial, dict]]]) -> dict[Any, dict[str, Any]]:
    """The rows of the plain runs by what the section asks for them."""
    r: dict[Any, dict[str, Any]] = {}
    for name, pairs in done.items():
        for t, row in pairs:
            if name.startswith("abl:"):
                r[("abl", name[4:], t.seed)] = row
            elif name in ("alone", "obstacles"):
                r[(name, t.mode)] = row
            elif name == "doorway":
                r[("doorway", t.seed)] = row
            elif name.startswith("mu:"):
                where = "lim" if name == "mu:paper-limitation" else "obs"
                r[("mu", t.params["anm.vfh.mu_human"], where, t.seed)] = row
    return r


def _paper_outcomes_claim(r: dict[Any, dict[str, Any]]) -> dict[str, Any]:
    """The claim that the fix keeps the paper's outcomes (paper-obstacles, paper-doorway)."""
    obs = {m: r[("obstacles", m)] for m in ("human", "anm", "collaborative")}
    door = [r[("doorway", s)] for s in range(10)]
    return {
        "claim": "ours keeps the paper's outcomes: paper-obstacles (human alone hits C, "
                 "ANM alone falls into B, collaboration reaches E) and paper-doorway "
                 "(10 of 10 trials pass)",
        "measured": f"human {describe(obs['human'])}, ANM {describe(obs['anm'])}, "
                    f"collaboration {describe(obs['collaborative'])} (min clearance "
                    f"{obs['collaborative']['min_clearance_m']:.3f} m); doorway "
                    f"{_goals(door)}/10",
        "holds": (obs["human"]["termination"] == "collision" and obs["human"].get("hit") == "C"
                  and obs["anm"]["termination"] == "fall" and obs["anm"].get("hit") == "B"
                  and obs["collaborative"]["termination"] == "goal" and _goals(door) == 10),
    }


def _mu_text(r: dict[Any, dict[str, Any]]) -> list[str]:
    """The mu_human sweep's paragraph and table."""
    return [
        "**How much mu_human** (stick reading; seeds 0-2 of each scenario). Too small, "
        "the person's turn is outweighed by the target, heading and previous-direction "
        "terms; too large, the ANM follows the pursuing human of paper-obstacles round "
        "the far side of its C, where the person, in the supervision phase, cuts the "
        "corner into C (the mediator's straight corridor does not see a turning "
        "footprint). mu_human = 5 (VFH+'s own target weight) is inside the window:",
        "",
        dict_table([{"mu_human": f"{mu:g}",
                     "paper-limitation": _count([r[("mu", mu, "lim", s)] for s in range(3)]),
                     "paper-obstacles": _count([r[("mu", mu, "obs", s)] for s in range(3)])}
                    for mu in MU_SWEEP], cell=str),
        "",
    ]


class _Counts(NamedTuple):
    """What the section's claims and text say of the runs."""

    n_mc: int  # Monte Carlo draws
    n_seeds: int  # seeds of the ablation
    on_seeds: str  # "seed 0" or "seeds 0-9"
    abl: dict[str, list[dict[str, Any]]]  # the ablation's rows by setting
    clr_shift: float  # [m] ours' seed-0 path moved by the clearance constraints, at most
    falls: list[float]  # avoid_turn of ours' Monte Carlo falls
    n_coll: int  # ours' Monte Carlo collisions
    k_paper: int  # Monte Carlo goals, the paper's scheme
    k_ours: int  # ... and ours


def _counts(r: dict[Any, dict[str, Any]], mc: dict[tuple[int, str], dict[str, Any]],
            draws: list[dict[str, float]], seeds: range, ours_res: Any,
            clr_res: Any) -> _Counts:
    """The numbers the section reads from the runs."""
    n_mc = len(draws)
    n_both = min(len(ours_res.records), len(clr_res.records))
    clr_shift = float(np.max(np.hypot(
        ours_res.column("x")[:n_both] - clr_res.column("x")[:n_both],
        ours_res.column("y")[:n_both] - clr_res.column("y")[:n_both]))) if n_both else 0.0
    n_seeds = len(seeds)
    return _Counts(
        n_mc=n_mc, n_seeds=n_seeds,
        on_seeds="seed 0" if n_seeds == 1 else f"seeds 0-{n_seeds - 1}",
        abl={name: [r[("abl", name, s)] for s in seeds] for name, _ in ABLATION},
        clr_shift=clr_shift,
        falls=[draws[i]["avoid_turn"] for i in range(n_mc)
               if mc[(i, "ours")]["termination"] == "fall"],
        n_coll=sum(mc[(i, "ours")]["termination"] == "collision" for i in range(n_mc)),
        k_paper=_goals(mc[(i, "paper")] for i in range(n_mc)),
        k_ours=_goals(mc[(i, "ours")] for i in range(n_mc)),
    )


def _claims(c: _Counts, paper: tuple[Any, dict[str, Any]],
            ours: tuple[Any, dict[str, Any]]) -> list[dict[str, Any]]:
    """The section's claims, each with what was measured and whether it holds."""
    (paper_res, paper_s), (ours_res, ours_s) = paper, ours
    lo_o, _ = wilson_interval(c.k_ours, c.n_mc)
    _, hi_p = wilson_interval(c.k_paper, c.n_mc)
    paper_abl, ours_abl = c.abl[ABLATION[0][0]], c.abl[ABLATION[4][0]]
    clr_abl = c.abl[ABLATION[1][0]]
    passive = c.abl[ABLATION[6][0]]
    return [
        {"claim": "sec. 2.4: with the paper's scheme the ANM steers left round C, into the "
                  "danger H",
         "measured": f"seed 0: {describe(paper_s)}, went {_side(paper_res)}; "
                     f"{c.on_seeds}: {_count(paper_abl)}",
         "holds": paper_s["termination"] == "fall" and paper_s.get("hit") == "H"
                  and _side(paper_res) == "left"},
        {"claim": "ours (VFH+, mu_h = 5 on the stick's direction) reaches E",
         "measured": f"seed 0: {describe(ours_s)}, went {_side(ours_res)}; "
                     f"{c.on_seeds}: {_count(ours_abl)}",
         "holds": ours_s["termination"] == "goal"},
        {"claim": "the clearance constraints alone cannot keep the platform out of H "
                  "(the laser returns no point of it)",
         "measured": f"paper's scheme + clearance, {c.on_seeds}: {_count(clr_abl)}",
         "holds": all(s["termination"] == "fall" for s in clr_abl)},
        {"claim": "the person's steering is what tells the ANM about H: if they do not "
                  "react, ours falls too",
         "measured": f"{c.on_seeds}: {_count(passive)}",
         "holds": all(s["termination"] == "fall" for s in passive)},
        {"claim": f"Monte Carlo ({c.n_mc} draws of the ditch's offset and the person's "
                  "steering): ours reaches E more often than the paper's scheme",
         "measured": f"paper's scheme {outcome_rate(c.k_paper, c.n_mc).text()}, "
                     f"ours {outcome_rate(c.k_ours, c.n_mc).text()}",
         "holds": lo_o > hi_p},
    ]


def _story(c: _Counts, r: dict[Any, dict[str, Any]], paper_s: dict[str, Any]) -> list[str]:
    """The scenario, what does what, and the ablation's table."""
    return [
        "Beyond the paper: the case its sec. 2.4 names and leaves open. **Scenario** "
        "`paper-limitation` (every size ours, stated in the file): a ditch H (human only) "
        "along the left of the path, near edge 0.45 m left of the centre line; a 0.4 m box C "
        "(laser only) in front at x = 2.5 m, 1 cm right of the path so that VFH goes round "
        "it on the left by geometry. The person drives straight for E(5, 0) (pure pursuit, "
        "aiming 1 m ahead) and, when the path they extrapolate from the platform's motion "
        "meets the ditch, steers away with 0.8 of full turn (`human.avoid_*`).",
        "",
        "**What does what.** The ANM cannot know about H: nothing of it crosses the laser's "
        "plane. The only information is the person's steering. In the correction phase "
        "the paper's eq. 5 gives the ANM the larger weight (alpha up to "
        f"{paper_s['max_alpha']:.2f} on the way into H here), and VFH's choice of side "
        "ignores the person. *VFH+'s mu_human term* makes the person's commanded direction "
        "a cost in the ANM's choice of side; read from U_h's motion (the default) it moves "
        "by omega T / 2 (0.06 rad at full turn) and does nothing; read from where the *stick* "
        "points (`anm.human_direction = \"stick\"`) it carries the person's turn, and the "
        "ANM goes round C on the right. *The sequencer's clearance constraints* see only "
        "laser points: they can keep the platform's centre off C, never out of H, and their "
        "0.3 m (at most the doorway's 0.325 m half-width) is less than the footprint's "
        "0.43 m half-diagonal, so they cannot keep its corners off C either. Here they never "
        "bind: with them, ours' seed-0 trajectory moves by at most "
        f"{c.clr_shift:.1e} m (the QP's tolerance), and no outcome changes (table below). "
        "Ours is mu_human alone.",
        "",
        f"**Ablation on the built-in scenario** ({c.on_seeds}, collaborative "
        "mode; the ANM alone: "
        f"{describe(r[('alone', 'anm')])}, the human alone: {describe(r[('alone', 'human')])}):",
        "",
        dict_table([{"settings": name, "outcomes": _count(c.abl[name]),
                     "reached E": f"{_goals(c.abl[name])}/{c.n_seeds}"}
                    for name, _ in ABLATION], cell=str),
        "",
    ]


def _mc_text(c: _Counts, ranges: dict[str, tuple[float, float]]) -> list[str]:
    """The Monte Carlo's paragraph: its ranges, and what ours' failures are."""
    return [
        f"**Monte Carlo** ({c.n_mc} draws, each run under both schemes with the same seed): "
        "ditch near edge U" + str(ranges["edge"]) + " m; the person's reaction "
        "deflection avoid_turn U" + str(ranges["avoid_turn"]) + ", the path they watch "
        "avoid_distance U" + str(ranges["avoid_distance"]) + " m, their pursuit "
        "lookahead U" + str(ranges["lookahead"]) + " m; 95% Wilson intervals. "
        f"Ours' remaining failures: {len(c.falls)} falls, when the person's turn is too weak "
        "for mu_human = 5 to outweigh VFH+'s other terms"
        + (f" (all with avoid_turn <= {max(c.falls):.2f})" if c.falls else "")
        + f"; {c.n_coll} collisions with C's corner on the way round its right side: the "
        "person, who does not see C, turns back toward their line while the box is beside "
        "the platform, the mediator checks the footprint along straight corridors only, and "
        "the turns (the person's, and the ANM's own sharp corrections) swing a corner into "
        "C. The no-ditch control of the paper's scheme above shows such collisions without "
        "any ditch: they come from the mediator's straight-corridor check, which the fix "
        "leaves as it is.",
    ]


def _section(r: dict[Any, dict[str, Any]], mc: dict[tuple[int, str], dict[str, Any]],
             ranges: dict[str, tuple[float, float]], draws: list[dict[str, float]],
             seeds: range, quick: bool,
             paper: tuple[Any, dict[str, Any]], ours: tuple[Any, dict[str, Any]],
             clr_res: Any) -> dict[str, Any]:
    """The README section: claims, text and the Monte Carlo table, from the runs."""
    c = _counts(r, mc, draws, seeds, ours[0], clr_res)
    claims = _claims(c, paper, ours)
    text = _story(c, r, paper[1])
    if not quick:
        claims.append(_paper_outcomes_claim(r))
        text += _mu_text(r)
    text += _mc_text(c, ranges)
    return {"title": "Fig. 9 — beyond the paper: the limitation of sec. 2.4 "
                     "(paper-limitation), the paper's scheme and ours",
            "figures": ["fig9_limitation.png"], "text": "\n".join(text), "claims": claims,
            "table": mc_table(ranges, draws, mc)}


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "figures")
