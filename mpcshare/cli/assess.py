"""``mpcshare assess RECORDING --out DIR``: what the assist would have done on a recording."""

from __future__ import annotations

import argparse
import sys
from typing import Any

#: The scenario whose layers' parameters an assessment uses by default (its world is not).
DEFAULT_SCENARIO = "paper-doorway"


def add_parser(sub: Any) -> argparse.ArgumentParser:
    """Add ``assess`` to the subcommands."""
    sp = sub.add_parser(
        "assess", help="run the deliberative layer and the sequencer open-loop on a recording")
    sp.add_argument("recording", help="ROS 1 .bag, ROS 2 bag folder, or CARMEN log (.gz)")
    sp.add_argument("--out", required=True, help="output folder")
    sp.add_argument("--scan", default=None,
                    help="scan topic, or CARMEN message (default: the LaserScan topic with "
                         "the most messages)")
    sp.add_argument("--odom", default=None,
                    help="odometry topic, or /tf (default: the Odometry topic, else /tf)")
    sp.add_argument("--cmd", default=None,
                    help="command topic: Twist, TwistStamped or Joy (default: the one of "
                         "those types, else the motion between poses)")
    from mpcshare.schemes import scheme_names

    sp.add_argument("--scheme", default="paper",
                    help=f"shared-control scheme: {', '.join(scheme_names())} (default: paper)")
    sp.add_argument("--scenario", default=DEFAULT_SCENARIO,
                    help="scenario whose platform and layer parameters are used "
                         f"(default: {DEFAULT_SCENARIO}; its obstacles are not)")
    from mpcshare.cli._common import add_layer_args

    add_layer_args(sp)
    sp.add_argument("--set", dest="overrides", action="append", default=[],
                    metavar="KEY=VALUE",
                    help="override a scenario value (repeatable; default: none)")
    sp.add_argument("--period", type=float, default=None,
                    help="scan period [s] for a recording without time stamps (default: 0.2)")
    sp.add_argument("--no-figure", action="store_true", help="skip assess.png")
    return sp


def handle(args: argparse.Namespace) -> int:
    """Assess the recording; write trace.csv, summary.json (last) and assess.png."""
    import csv
    import io
    import json
    import math
    from dataclasses import replace
    from pathlib import Path

    from tqdm import tqdm

    from mpcshare.assess import ASSESS_COLUMNS, assess, summarize_assessment, trace_rows
    from mpcshare.atomic import OutputError, atomic_write_files
    from mpcshare.errors import InputError
    from mpcshare.runspec import RunSpec
    from mpcshare.targets import check_folder
    from mpcshare.world.recordings import DEFAULT_PERIOD, read_recording

    check_folder(args.out, "--out")  # before reading the recording ('' is not the cwd)
    period = DEFAULT_PERIOD if args.period is None else args.period
    if not (math.isfinite(period) and period > 0):
        raise InputError("argument", "--period", f"must be > 0 [s], got {period}")
    spec = RunSpec(args.scenario, mode=args.mode, seed=0, overrides=tuple(args.overrides),
                   backend=args.backend, horizon=args.horizon)
    loop = replace(spec, scheme=args.scheme).make_loop()  # RunSpec checks the name
    rec = read_recording(args.recording, scan=args.scan, odom=args.odom, cmd=args.cmd,
                         period=period)
    with tqdm(total=len(rec), unit="scan", desc="assess", disable=not sys.stderr.isatty(),
              leave=False) as bar:
        res = assess(rec, loop, scheme=args.scheme, progress=bar.update)
    summary = summarize_assessment(res)
    for text in res.warnings:  # before the outputs, which carry them too
        print(f"warning: {args.recording}: {text}", file=sys.stderr)
    out = Path(args.out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise InputError(str(out), "--out", f"cannot create folder: {e.strerror}") from None
    if not args.no_figure:
        from mpcshare import plotting

        try:
            plotting.save_figure(plotting.plot_assessment(res), out / "assess.png")
        except OSError as e:
            raise InputError(str(out / "assess.png"), "--out", e.strerror or "cannot write") \
                from None
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(ASSESS_COLUMNS)
    w.writerows(trace_rows(res))
    try:
        atomic_write_files([(out / "trace.csv", buf.getvalue()),
                            (out / "summary.json", json.dumps(summary, indent=2) + "\n")])
    except OutputError as e:
        raise InputError(str(e.filename), "--out", e.strerror or "cannot write") from None
    s = summary
    speed = f"{s['speedup']:.0f}x the recording's pace" if s["speedup"] else "no duration"
    mc = s["min_clearance_m"]
    clear = "none (no returns)" if mc is None else f"{mc:.3f} m"
    print(f"{args.recording}: {s['scans']} scans ({s['command_source']}); alpha mean "
          f"{s['mean_alpha']:.3f}, max {s['max_alpha']:.2f}; correction in "
          f"{100 * s['correction_fraction']:.1f}% of scans, stop in "
          f"{100 * s['stopped_fraction']:.1f}%; min clearance {clear}; "
          f"{s['wall_time_s']:.2f} s ({speed}); outputs in {out}")
    return 0
