"""``mpcshare run``: one run of a scenario, its ``trace.csv`` and ``summary.json``."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from mpcshare.cli._common import add_run_args, progress_bar, run_spec, write_run_outputs


def add_parser(sub: Any) -> argparse.ArgumentParser:
    """Add ``run`` to the subcommands."""
    sp = sub.add_parser("run", help="run one scenario and write trace.csv and summary.json")
    add_run_args(sp)
    sp.add_argument("--out", required=True, help="output folder")
    sp.add_argument("--animate", action="store_true", help="also write DIR/run.gif")
    return sp


def handle(args: argparse.Namespace) -> int:
    """One run, its trace and summary; a collision is an outcome (exit 0)."""
    from mpcshare.runner import describe, run_label, simulate
    from mpcshare.targets import check_folder, write_error

    check_folder(args.out, "--out")  # before the run, not after it
    with progress_bar("run", "step") as bar:
        res, summary = simulate(run_spec(args), progress=bar)
    gif = Path(args.out) / "run.gif"
    try:  # a GIF of an earlier run must not sit beside this run's outputs
        gif.unlink(missing_ok=True)
    except OSError as e:
        raise write_error(gif, "--out", e) from None
    write_run_outputs(args.out, res, summary)
    if getattr(args, "animate", False):
        from mpcshare import plotting

        try:
            with progress_bar("run.gif", "frame") as bar:
                plotting.animate_run(res, gif, progress=bar)
        except OSError as e:  # a full disk: the trace and summary stand, the GIF is not left
            raise write_error(gif, "--out", e) from None
    s = summary
    print(
        f"{run_label(s)}: {describe(s)} after {s['steps']} steps"
        f" ({s['sim_time_s']:.1f} s simulated in {s['wall_time_s']:.2f} s);"
        f" max alpha {s['max_alpha']:.2f}; outputs in {args.out}"
    )
    return 0
