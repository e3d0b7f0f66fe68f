"""``mpcshare bench``: benchmark the layers and the sequencer backends (:mod:`mpcshare.bench`)."""

from __future__ import annotations

import argparse
import json
import os
import platform
from typing import Any


def add_parser(sub: Any) -> argparse.ArgumentParser:
    """Add ``bench`` to the subcommands."""
    from mpcshare.bench import SECTIONS  # the one list: its error names the same sections

    sp = sub.add_parser("bench", help="benchmark the layers and the sequencer backends")
    sp.add_argument("--quick", action="store_true",
                    help="fewer repetitions, smaller sizes (a smoke test, not a measurement)")
    sp.add_argument("--json", default=None, metavar="FILE",
                    help="also write the rows as JSON to FILE (default: none)")
    names = ", ".join(f"{s} (needs ROS 1)" if s == "ros" else s for s in SECTIONS)
    sp.add_argument("--only", action="append", default=None, metavar="SECTION",
                    help=f"run only this section (repeatable; default: all): {names}")
    return sp


def handle(args: argparse.Namespace) -> int:
    """Run the benchmark sections, print a table, optionally write ``--json``."""
    from mpcshare.atomic import atomic_write_text
    from mpcshare.bench import SECTIONS, format_table, run_sections
    from mpcshare.errors import InputError
    from mpcshare.targets import check_file, write_error

    wanted = args.only or list(SECTIONS)
    for w in wanted:
        if w not in SECTIONS:
            raise InputError("argument", "--only", f"unknown section {w!r} ({', '.join(SECTIONS)})")
    if args.json is not None:  # before the bench, not after it
        check_file(args.json, "--json", create_folder=False)
    rows = run_sections(wanted, bool(args.quick))
    print(f"# mpcshare bench ({platform.node()}, {os.cpu_count()} cores,"
          f" python {platform.python_version()}{', quick' if args.quick else ''})")
    print(format_table(rows))
    if args.json is not None:
        try:
            atomic_write_text(args.json, json.dumps(rows, indent=2) + "\n")
        except OSError as e:
            raise write_error(args.json, "--json", e) from None
    return 0
