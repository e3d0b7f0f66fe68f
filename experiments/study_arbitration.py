"""Study 2b (issue 6): arbitration, the mediator's C x P0 and the human's look-ahead.

On paper-obstacles (scenario 1), collaborative, tremor on: the mediator's C (eqs. 2-4,
P = exp(-C / d)) x P0 (eq. 5, supervision while P_h > P0) x the human's pursuit look-ahead
(``experiments/sweeps/arbitration.toml``), and the look-ahead alone at the scenario's C and
P0, human alone beside collaboration, with more seeds
(``experiments/sweeps/arbitration_lookahead.toml``). Per cell: success (goal reached) with
its 95 % Wilson interval, collisions and falls, mean alpha, the correction fraction and the
disagreement |U - U_h| between the applied increment and the human's, mean over the steps.

The trial function is :func:`mpcshare.sweep.trials.arbitration_trial`: the real closed loop
plus the disagreement, which needs the trace; a cell's numbers are
:func:`mpcshare.sweep.cells.arbitration_cell`'s. It runs on a local process pool (fork start), into
``runs/arbitration.sqlite`` (resumable)::

    python experiments/study_arbitration.py figures
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

from mpcshare import plotting
from mpcshare.atomic import atomic_write_text
from mpcshare.sweep import Sweep, load_spec
from mpcshare.sweep.cells import arbitration_cell
from mpcshare.sweep.study import Study, group_rows, md_table, narrow, store_timing, timing_text
from mpcshare.sweep.trials import arbitration_trial

NAME = "arbitration"
HERE = Path(__file__).resolve().parent
SPEC = HERE / "sweeps" / "arbitration.toml"
SPEC_LOOKAHEAD = HERE / "sweeps" / "arbitration_lookahead.toml"
RUNS = HERE.parent / "runs"
WORKERS = 2
#: The human's look-ahead in paper-obstacles.toml [m] (what fig. 6 runs).
SCENARIO_LOOKAHEAD = 1.0


#: The cells: C x P0 x look-ahead of the grid, look-ahead x mode of the second sweep.
GRID_CELLS = (("C", "mediator.C"), ("P0", "mediator.P0"), ("lookahead", "human.lookahead"))
MODE_ORDER = {"human": 0, "collaborative": 1}


def grid_cell(r: dict[str, Any]) -> tuple:
    return tuple(float(r[key]) for _, key in GRID_CELLS)


def lookahead_cell(r: dict[str, Any]) -> tuple:
    return float(r["human.lookahead"]), r["mode"]


def main(out_dir: str | Path = "figures", quick: bool = False) -> dict[str, Any]:
    """Run both sweeps and write ``studies/arbitration.md`` and its two figures.

    ``out_dir`` and ``quick`` as every study takes them
    (:class:`~mpcshare.sweep.study.Study`). Returns ``cells`` (C x P0 x look-ahead),
    ``lookahead`` (look-ahead x mode), ``markdown``, ``figures`` and ``reports``.
    """
    study = Study(NAME, out_dir, quick, runs=RUNS, workers=WORKERS)
    out = study.folder
    grid_sweep, look_sweep = load_spec(SPEC), load_spec(SPEC_LOOKAHEAD)
    if quick:
        grid_sweep = narrow(grid_sweep, {"mediator.C": (0.5,), "mediator.P0": (0.4, 0.6),
                                         "human.lookahead": (1.0,)}, seeds=(0,))
        look_sweep = narrow(look_sweep, {"human.lookahead": (0.5, 1.0)}, seeds=(0,))
    with study:
        rows, rep = study.run(grid_sweep, arbitration_trial)
        look_rows, look_rep = study.run(look_sweep, arbitration_trial)

    cells = group_rows(rows, grid_cell, [n for n, _ in GRID_CELLS], arbitration_cell)
    look = group_rows(look_rows, lookahead_cell, ("lookahead", "mode"), arbitration_cell,
                      order=lambda k: (k[0], MODE_ORDER[k[1]]))

    fig = plotting.plot_heatmaps(
        cells, x_key="C", y_key="P0", col_key="lookahead",
        metrics=[("rate", "success rate", 0.0, 1.0), ("mean_alpha", "mean alpha", None, None),
                 ("correction", "correction fraction", None, None),
                 ("dis_mm", "|U - U_h| [mm/step]", None, None)],
        col_label="human look-ahead {:g} m", x_label="C [m]", y_label="P0",
        title=f"Arbitration on paper-obstacles, collaborative, tremor on "
              f"({len(grid_sweep.seeds)} seeds per cell)")
    png = out / f"{NAME}.png"
    plotting.save_figure(fig, png)
    fig = plotting.plot_success_grid(
        look, row_key=None, col_key=None, x_key="lookahead", series_key="mode",
        x_label="human's pursuit look-ahead [m]",
        title=f"paper-obstacles at C = 0.5 m, P0 = 0.6, tremor on: success, 95 % Wilson "
              f"({len(look_sweep.seeds)} seeds)")
    png2 = out / f"{NAME}_lookahead.png"
    plotting.save_figure(fig, png2)

    elapsed = study.elapsed()
    md = out / f"{NAME}.md"
    (s1, w1), (s2, w2) = store_timing(rows), store_timing(look_rows)
    atomic_write_text(md, fragment(grid_sweep, look_sweep, cells, look, (rep, look_rep),
                                   (s1 + s2, max(w1, w2)), elapsed, quick))
    return {"cells": cells, "lookahead": look, "markdown": md, "figures": [png, png2],
            "reports": (rep, look_rep)}


def fragment(grid_sweep: Sweep, look_sweep: Sweep, cells: list[dict], look: list[dict],
             reports: tuple, timing: tuple[float, int], elapsed: float,
             quick: bool) -> str:
    """The Markdown fragment of the study (figures/studies/arbitration.md)."""
    total = sum(r.total for r in reports)
    run = sum(r.run for r in reports)
    skipped = sum(r.skipped for r in reports)
    failed = sum(r.failed for r in reports)
    coll = {c["lookahead"]: c for c in look if c["mode"] == "collaborative"}
    hum = {c["lookahead"]: c for c in look if c["mode"] == "human"}
    la_line = "; ".join(
        f"{la:g} m: collaborative {coll[la]['goal']}/{coll[la]['n']} goal "
        f"[{coll[la]['lo']:.2f}, {coll[la]['hi']:.2f}], {coll[la]['collisions']} collisions"
        + (f" ({coll[la]['hits']})" if coll[la]["collisions"] else "")
        + (f", human alone {hum[la]['goal']}/{hum[la]['n']}" if la in hum else "")
        for la in sorted(coll))
    best = max(cells, key=lambda c: (c["rate"], -c["dis_mm"])) if cells else None
    lines = [
        "## Study: arbitration, C x P0 and the human's look-ahead (issue 6, 2b)",
        "",
        ("QUICK setting (a handful of trials): not the committed study. " if quick else "")
        + "paper-obstacles (scenario 1), collaborative, tremor "
        f"{grid_sweep.fixed.get('human.tremor_amplitude')} RMS (4-8 Hz), no lapses: the "
        "mediator's C (P = exp(-C/d), eqs. 2-4) x P0 (supervision while P_h > P0, eq. 5) x "
        "the human's pursuit look-ahead, "
        f"C in {{{', '.join(f'{v:g}' for v in grid_sweep.grid['mediator.C'])}}} m, "
        f"P0 in {{{', '.join(f'{v:g}' for v in grid_sweep.grid['mediator.P0'])}}}, "
        f"look-ahead in {{{', '.join(f'{v:g}' for v in grid_sweep.grid['human.lookahead'])}}} m, "
        f"{len(grid_sweep.seeds)} seeds per cell. Disagreement is |U - U_h|, the position part "
        "of the applied increment minus the human's, mean over a run's steps (the human's own "
        "step is about 30 mm at 0.3 m/s), then over the cell's trials. Note that P0 >= "
        "exp(-C / 3 m), the index of free space at the mediator's 3 m look-ahead cap, puts "
        "every step in correction (e.g. C = 1, P0 = 0.8).",
        "",
        timing_text(total, run, skipped, failed, *timing, elapsed)
        + " (`python experiments/study_arbitration.py figures`; specs "
        "`experiments/sweeps/arbitration.toml` and `arbitration_lookahead.toml`, store "
        "`runs/arbitration.sqlite`).",
        "",
        "**The human's look-ahead** (C = 0.5 m, P0 = 0.6, the scenario's; "
        f"{len(look_sweep.seeds)} seeds; the lead measured one seed without tremor: "
        "collaboration reaches E at 1.0 m and collides with C at 0.5-0.8 m): " + la_line + ". "
        + (f"So with tremor the scenario's own look-ahead ({SCENARIO_LOOKAHEAD:g} m) reaches E "
           f"in {coll[SCENARIO_LOOKAHEAD]['goal']} of {coll[SCENARIO_LOOKAHEAD]['n']} runs, "
           "not in all of them." if SCENARIO_LOOKAHEAD in coll
           and coll[SCENARIO_LOOKAHEAD]["goal"] < coll[SCENARIO_LOOKAHEAD]["n"] else ""),
        "",
    ]
    if best is not None:
        full = [c for c in cells if c["n"] and c["goal"] == c["n"]]
        stuck = [c for c in cells if c["n"] and c["other"] == c["n"]]
        hit_d = [c for c in cells if "D" in c["hits"]]
        la_set = sorted({c["lookahead"] for c in cells})
        lines += [
            "**C x P0**: cells in which every trial reaches E: "
            + ("; ".join(f"look-ahead {la:g} m: " + (", ".join(
                f"(C {c['C']:g}, P0 {c['P0']:g})" for c in full if c["lookahead"] == la)
                or "none") for la in la_set) if full else "none")
            + ". Cells in which every trial times out (P0 at or above exp(-C / 3 m)): "
            + (", ".join(f"(C {c['C']:g}, P0 {c['P0']:g}, look-ahead {c['lookahead']:g}: "
                         f"ends near ({c['end_x']:.1f}, {c['end_y']:.1f}) m, correction "
                         f"fraction {c['correction']:.2f})" for c in stuck) or "none")
            + ". Collisions are with C unless said: "
            + (", ".join(f"(C {c['C']:g}, P0 {c['P0']:g}, look-ahead {c['lookahead']:g}): "
                         f"{c['hits']}" for c in hit_d) or "none with D or the walls")
            + ".",
            "",
        ]
    lines += [
        f"![arbitration heatmaps](studies/{NAME}.png)",
        "",
        f"![look-ahead](studies/{NAME}_lookahead.png)",
        "",
        md_table(
            ["look-ahead [m]", "mode", "trials", "success", "95 % Wilson", "collisions (hit)",
             "falls", "other", "mean alpha", "correction fraction", "\\|U - U_h\\| [mm/step]"],
            [[f"{c['lookahead']:g}", c["mode"], c["n"], c["rate"],
              f"[{c['lo']:.3f}, {c['hi']:.3f}]", f"{c['collisions']} ({c['hits']})",
              c["falls"], c["other"], c["mean_alpha"], c["correction"], c["dis_mm"]]
             for c in look]),
        "",
        "<details><summary>C x P0 x look-ahead, every cell</summary>",
        "",
        md_table(
            ["C [m]", "P0", "look-ahead [m]", "trials", "success", "95 % Wilson",
             "collisions (hit)", "falls", "other", "mean alpha", "correction fraction",
             "\\|U - U_h\\| [mm/step]", "\\|U - U_h\\| in correction [mm/step]",
             "\\|U_theta - U_h,theta\\| [mrad/step]"],
            [[f"{c['C']:g}", f"{c['P0']:g}", f"{c['lookahead']:g}", c["n"], c["rate"],
              f"[{c['lo']:.3f}, {c['hi']:.3f}]", f"{c['collisions']} ({c['hits']})",
              c["falls"], c["other"], c["mean_alpha"], c["correction"], c["dis_mm"],
              c["dis_corr_mm"], c["dis_mrad"]] for c in cells]),
        "",
        "</details>",
    ]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "figures")
