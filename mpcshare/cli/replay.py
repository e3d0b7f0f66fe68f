"""``mpcshare replay FILE --out DIR``: re-run the loop on a recorded session."""

from __future__ import annotations

import argparse
import sys
from typing import Any


def add_parser(sub: Any) -> argparse.ArgumentParser:
    """Add ``replay`` to the subcommands."""
    sp = sub.add_parser("replay", help="re-run the loop on a recorded session")
    sp.add_argument("file", help="a session recorded by `mpcshare drive --record`")
    sp.add_argument("--out", required=True, help="output folder (trace.csv, summary.json)")
    return sp


def handle(args: argparse.Namespace) -> int:
    """Re-run a recorded session; write run's outputs. Exit 1 if it differs from the recording."""
    from mpcshare.cli._common import write_run_outputs
    from mpcshare.drive.record import compare_traces, read_session, replay_session
    from mpcshare.runner import describe, run_label, trace_csv
    from mpcshare.targets import check_folder

    check_folder(args.out, "--out")
    session = read_session(args.file)
    res, summary = replay_session(session, str(args.file))
    write_run_outputs(args.out, res, summary)

    diff = compare_traces(session.trace_csv, trace_csv(res))
    s = summary
    head = (f"replay of {args.file}: {run_label(s)}: "
            f"{describe(s)} after {s['steps']} steps")
    if diff is None and res.termination == session.termination:
        print(f"{head}; matches the recording step for step (every column but solve_us); "
              f"outputs in {args.out}")
    else:
        why = diff or (f"termination {res.termination!r}, recorded {session.termination!r}")
        print(f"warning: {args.file}: replay differs from the recording: {why} "
              f"(recorded with mpcshare {session.header.get('mpcshare_version')})",
              file=sys.stderr)
        print(f"{head}; outputs in {args.out}")
        return 1  # an outcome, not bad input: the recording and this code disagree
    return 0
