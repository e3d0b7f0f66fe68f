"""``mpcshare scenarios``: list the built-in scenarios, or every ``--set`` key."""

from __future__ import annotations

import argparse
from typing import Any


def add_parser(sub: Any) -> argparse.ArgumentParser:
    """Add ``scenarios`` to the subcommands."""
    sp = sub.add_parser("scenarios", help="list the built-in scenarios")
    what = sp.add_mutually_exclusive_group()  # one list at a time: never one silently
    what.add_argument("--keys", action="store_true", help="list every --set KEY instead")
    what.add_argument("--schemes", action="store_true",
                    help="list the shared-control schemes and the keys each sets instead")
    return sp


def handle(args: argparse.Namespace) -> int:
    """Print one line per built-in scenario (or per override key with ``--keys``)."""
    from mpcshare.scenario import builtin_scenarios, load_scenario, override_keys

    if getattr(args, "schemes", False):
        from mpcshare.schemes import DEFAULT, SCHEMES

        for s in SCHEMES.values():
            default = " (default)" if s.name == DEFAULT else ""
            print(f"{s.name:<14} {s.layers} layers{default}: {s.description}")
            for item in s.settings:
                print(f"{'':<14}   sets {item}")
        return 0
    if getattr(args, "keys", False):
        for key, tp in override_keys():
            print(f"{key:<40} {tp}")
        return 0
    for name in builtin_scenarios():
        sc = load_scenario(name)
        print(f"{name:<22} {sc.description}")
    return 0
