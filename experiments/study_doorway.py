"""Study 2a (issue 6): the doorway benchmark.

Door width x lateral offset of the start x approach heading x mode (human, anm,
collaborative), 50 seeds per cell, the human's tremor and attention lapses on
(``experiments/sweeps/doorway.toml`` says the grid and the layout). Per cell: the success
rate (goal reached) with its 95 % Wilson interval, collisions, the minimum clearance over the
cell's trials (the least and the 5th percentile of the per-trial minima) and the time to pass
the door (the platform's centre crossing the door's line), median over the trials that reach
the goal.

The trial function is :func:`mpcshare.sweep.trials.door_trial`: the real closed loop
(``mpcshare.runner``) plus the time to pass, which needs the trace; a cell's numbers are
:func:`mpcshare.sweep.cells.door_cell`'s. It runs on a local process pool (fork start, so this
script's functions reach the workers whether it runs as a script or is imported), into
``runs/doorway.sqlite`` (resumable: run it again and only the missing trials run)::

    python experiments/study_doorway.py figures
"""

from __future__ import annotations

import math
import sys
from collections import defaultdict
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from mpcshare import plotting
from mpcshare.atomic import atomic_write_text
from mpcshare.sweep import Sweep, load_spec
from mpcshare.sweep.cells import door_cell
from mpcshare.sweep.study import (
    Study,
    from_json,
    group_rows,
    md_table,
    narrow,
    store_timing,
    timing_text,
)
from mpcshare.sweep.trials import door_trial

NAME = "doorway"
HERE = Path(__file__).resolve().parent
SPEC = HERE / "sweeps" / "doorway.toml"
RUNS = HERE.parent / "runs"
WORKERS = 2
DOOR_CENTRE = (1.0, 2.0)  # [m]: paper-doorway's gap centre (the layout in the spec)
MODES = ("human", "anm", "collaborative")


def start_geometry(start: Sequence[float]) -> tuple[float, float]:
    """(lateral offset from the door's axis [m], heading from the door's normal [deg])."""
    offset = float(start[0]) - DOOR_CENTRE[0]
    heading = math.degrees(float(start[2]) - math.pi / 2)
    return round(offset, 3), round(heading, 1)


def _quick(sweep: Sweep) -> Sweep:
    """A handful of trials: two widths, two start poses, two seeds."""
    starts = sweep.grid["start"]
    return narrow(sweep, {"obstacles.door.width": (0.60, 1.00),
                          "start": (starts[1], starts[8])}, seeds=(0, 1))


def cell(r: dict[str, Any]) -> tuple:
    """A cell: door width, start offset and heading, mode."""
    off, head = start_geometry(np.asarray(from_json(r["start"]), dtype=float))
    return float(r["obstacles.door.width"]), off, head, r["mode"]


MODE_ORDER = {m: i for i, m in enumerate(MODES)}


def main(out_dir: str | Path = "figures", quick: bool = False) -> dict[str, Any]:
    """Run the benchmark and write ``studies/doorway.md`` and ``studies/doorway.png``.

    ``out_dir`` and ``quick`` as every study takes them
    (:class:`~mpcshare.sweep.study.Study`). Returns ``cells`` (one dict per width x offset x
    heading x mode), ``pooled`` (per width x mode), ``markdown`` and ``figure`` (the paths
    written), ``report`` (the sweep's).
    """
    study = Study(NAME, out_dir, quick, runs=RUNS, workers=WORKERS)
    out = study.folder
    sweep = load_spec(SPEC)
    if quick:
        sweep = _quick(sweep)
    with study:
        rows, rep = study.run(sweep, door_trial)

    cells = group_rows(rows, cell, ("width", "offset", "heading", "mode"), door_cell,
                       order=lambda k: (*k[:3], MODE_ORDER[k[3]]))
    pooled = group_rows(rows, lambda r: (float(r["obstacles.door.width"]), r["mode"]),
                        ("width", "mode"), door_cell, order=lambda k: (k[0], MODE_ORDER[k[1]]))

    fig = plotting.plot_success_grid(
        cells, row_key="heading", col_key="offset", x_key="width", series_key="mode",
        row_label="heading {:+g} deg", col_label="offset {:g} m", x_label="door width [m]",
        title="Doorway benchmark: success rate (goal reached), 95 % Wilson intervals")
    png = out / f"{NAME}.png"
    plotting.save_figure(fig, png)

    elapsed = study.elapsed()
    md = out / f"{NAME}.md"
    by_seed: dict[int, int] = defaultdict(int)
    for r in rows:
        if r["mode"] == "human" and r["collided"]:
            by_seed[int(r["seed"])] += 1
    seeds_text = ", ".join(f"seed {k}: {v}" for k, v in
                           sorted(by_seed.items(), key=lambda kv: (-kv[1], kv[0])))
    atomic_write_text(md, fragment(sweep, cells, pooled, rep, store_timing(rows), elapsed,
                                   quick, seeds_text))
    return {"cells": cells, "pooled": pooled, "markdown": md, "figure": png, "report": rep}


def fragment(sweep: Sweep, cells: list[dict], pooled: list[dict], rep: Any,
             timing: tuple[float, int], elapsed: float, quick: bool,
             human_collisions: str = "") -> str:
    """The Markdown fragment of the study (figures/studies/doorway.md).

    ``human_collisions`` lists the human-alone collisions by seed (a seed is the same
    tremor and lapse realisation in every cell).
    """
    widths = sorted({c["width"] for c in cells})
    offsets = sorted({c["offset"] for c in cells})
    heads = sorted({c["heading"] for c in cells})
    n_seeds = len(sweep.seeds)
    by = {(c["width"], c["mode"]): c for c in pooled}

    def rate(w: float, m: str) -> str:
        c = by.get((w, m))
        return "-" if c is None else f"{c['goal']}/{c['n']}"

    def versus(a: str, b: str) -> str:
        """Where mode a's pooled success is above / below b's (95 % intervals apart)."""
        out: dict[str, list[str]] = {"above": [], "below": [], "not distinguishable from": []}
        for w in widths:
            ca, cb = by.get((w, a)), by.get((w, b))
            if ca is None or cb is None:
                continue
            key = ("above" if ca["lo"] > cb["hi"] else "below" if ca["hi"] < cb["lo"]
                   else "not distinguishable from")
            out[key].append(f"{w:.2f} m ({ca['rate']:.3f} [{ca['lo']:.3f}, {ca['hi']:.3f}] vs "
                            f"{cb['rate']:.3f} [{cb['lo']:.3f}, {cb['hi']:.3f}])"
                            if key != "not distinguishable from" else f"{w:.2f} m")
        return "; ".join(f"{k} {b} at {', '.join(v)}" for k, v in out.items() if v)

    coll_cells = [c for c in cells if c["mode"] == "collaborative"]
    worst = min(coll_cells, key=lambda c: c["rate"]) if coll_cells else None
    reading = ""
    if worst is not None:
        reading = (
            f"Collaboration is {versus('collaborative', 'human')}. It is "
            f"{versus('collaborative', 'anm')}. (Above / below: the 95 % intervals do not "
            "overlap.) Its worst cell is "
            f"{worst['width']:.2f} m, offset {worst['offset']:g} m, heading "
            f"{worst['heading']:+g} deg: {worst['goal']}/{worst['n']} goal, "
            f"{worst['collisions']} collisions."
            + (f" The human alone's collisions by seed (the same tremor and lapses in every "
               f"cell): {human_collisions}." if human_collisions else ""))
    fx = sweep.fixed
    lines = [
        "## Study: doorway benchmark (issue 6, 2a)",
        "",
        ("QUICK setting (a handful of trials): not the committed study. " if quick else "")
        + f"paper-doorway's wall and gap (centre (1, 2), passage along +y, goal (1, 3)), "
        "approached head-on: the platform (0.55 m wide) starts 1.5 m before the door line "
        "(y = 0.5 m), offset sideways from the door's axis by "
        f"{', '.join(f'{o:g}' for o in offsets)} m "
        f"and turned {', '.join(f'{h:+g}' for h in heads)} deg from the door's normal "
        "(+: towards the axis), for door widths "
        f"{', '.join(f'{w:.2f}' for w in widths)} m; modes human, anm, collaborative; "
        f"{n_seeds} seeds per cell (the same seeds in every cell), tremor "
        f"{fx.get('human.tremor_amplitude')} RMS (4-8 Hz), attention lapses "
        f"{fx.get('human.lapse_rate')}/s of mean {fx.get('human.lapse_duration')} s, the human's "
        f"route along the door's axis, t_max {fx.get('sim.t_max')} s. Success = goal reached; "
        "the Wilson interval is 95 %; clearance is the least footprint-to-wall distance of a "
        "trial (0 on contact), its minimum and 5th percentile over the cell's trials; time to "
        "pass is when the platform's centre crosses the door's line, median over the trials "
        "that reach the goal.",
        "",
        timing_text(rep.total, rep.run, rep.skipped, rep.failed, *timing, elapsed)
        + " (`python experiments/study_doorway.py figures`; "
        "spec `experiments/sweeps/doorway.toml`, store `runs/doorway.sqlite`).",
        "",
        "Successes per door width (all start poses pooled): "
        + "; ".join(f"{w:.2f} m: human {rate(w, 'human')}, anm {rate(w, 'anm')}, "
                    f"collaborative {rate(w, 'collaborative')}" for w in widths) + ". "
        + reading,
        "",
        f"![doorway benchmark](studies/{NAME}.png)",
        "",
        "Pooled over the start poses:",
        "",
        md_table(
            ["width [m]", "mode", "trials", "success", "95 % Wilson", "collisions", "other",
             "min clearance [m]", "5th pct clearance [m]", "time to pass [s]"],
            [[f"{c['width']:.2f}", c["mode"], c["n"], c["rate"],
              f"[{c['lo']:.3f}, {c['hi']:.3f}]", c["collisions"], c["other"], c["clear_min"],
              c["clear_p5"], c["t_pass"]] for c in pooled]),
        "",
        "<details><summary>Every cell (width x offset x heading x mode)</summary>",
        "",
        md_table(
            ["width [m]", "offset [m]", "heading [deg]", "mode", "trials", "success",
             "95 % Wilson", "collisions", "other", "min clearance [m]",
             "5th pct clearance [m]", "time to pass [s]"],
            [[f"{c['width']:.2f}", f"{c['offset']:g}", f"{c['heading']:+g}", c["mode"], c["n"],
              c["rate"], f"[{c['lo']:.3f}, {c['hi']:.3f}]", c["collisions"], c["other"],
              c["clear_min"], c["clear_p5"], c["t_pass"]] for c in cells]),
        "",
        "</details>",
    ]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "figures")
