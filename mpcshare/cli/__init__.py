"""The ``mpcshare`` command line.

Subcommands: ``scenarios``, ``run``, ``figures``, ``sweep``, ``bench``, ``drive``, ``replay``.
Bad input of any kind is one line ``error: FILE: KEY: message`` on stderr and exit code 2;
a run that ends in a collision is an outcome, not an error (exit 0).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence

from mpcshare.errors import InputError


class _Parser(argparse.ArgumentParser):
    """argparse that reports a usage problem as one ``error:`` line, exit 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        prog = self.prog.split()[-1] if " " in self.prog else "mpcshare"
        raise InputError("argument", prog, message)


def _cmd_scenarios(args: argparse.Namespace) -> int:
    from mpcshare.scenario import builtin_scenarios, load_scenario

    if getattr(args, "keys", False):
        from mpcshare.scenario import override_keys

        for key, tp in override_keys():
            print(f"{key:<40} {tp}")
        return 0
    for name in builtin_scenarios():
        sc = load_scenario(name)
        print(f"{name:<22} {sc.description}")
    return 0


def _cmd_run(args: argparse.Namespace) -> int:
    from mpcshare.runner import cli_run

    return cli_run(args)


def _cmd_figures(args: argparse.Namespace) -> int:
    from mpcshare.runner import cli_figures

    return cli_figures(args)


def _cmd_bench(args: argparse.Namespace) -> int:
    from mpcshare.bench import cli_bench

    return cli_bench(args)


def _cmd_sweep(args: argparse.Namespace) -> int:
    from mpcshare.sweep import cli_sweep

    return cli_sweep(args)


def _cmd_drive(args: argparse.Namespace) -> int:
    from mpcshare.drive import cli_drive

    return cli_drive(args)


def _cmd_replay(args: argparse.Namespace) -> int:
    from mpcshare.drive import cli_replay

    return cli_replay(args)


def _add_run_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("scenario", help="built-in name (see `mpcshare scenarios`) or a TOML file")
    p.add_argument("--mode", choices=["collaborative", "human", "anm"], default="collaborative")
    p.add_argument("--sequencer", dest="backend", default=None,
                   help="riccati, casadi, osqp, qpsolvers:NAME")
    p.add_argument("--horizon", type=int, default=None, help="sequencer horizon M")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scenario value by dotted key (repeatable)")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of every subcommand."""
    parser = _Parser(prog="mpcshare", description=__doc__.splitlines()[0])
    from mpcshare import __version__

    parser.add_argument("--version", action="version", version=f"mpcshare {__version__}")
    sub = parser.add_subparsers(dest="command", parser_class=_Parser, required=True)

    sp = sub.add_parser("scenarios", help="list the built-in scenarios")
    sp.add_argument("--keys", action="store_true", help="list every --set KEY instead")
    sp.set_defaults(func=_cmd_scenarios)

    sp = sub.add_parser("run", help="run one scenario and write trace.csv and summary.json")
    _add_run_args(sp)
    sp.add_argument("--out", required=True, help="output folder")
    sp.add_argument("--animate", action="store_true", help="also write DIR/run.gif")
    sp.set_defaults(func=_cmd_run)

    sp = sub.add_parser("figures", help="regenerate the paper's figures from fresh runs")
    sp.add_argument("--out", default="figures")
    sp.add_argument("--quick", action="store_true", help="fewer trials (for tests)")
    sp.add_argument("--only", action="append", default=None, help="run only these experiments")
    sp.set_defaults(func=_cmd_figures)

    sp = sub.add_parser("bench", help="benchmark the layers and the sequencer backends")
    sp.add_argument("--quick", action="store_true")
    sp.add_argument("--json", default=None, metavar="FILE")
    sp.add_argument("--only", action="append", default=None,
                    help="sections: world, execution, human, deliberative, sequencer, loop")
    sp.set_defaults(func=_cmd_bench)

    sp = sub.add_parser("sweep", help="parameter sweeps and Monte Carlo into SQLite",
                        epilog="export: mpcshare sweep export FILE.sqlite [SPEC.toml] "
                               "[--csv OUT.csv]")
    sp.add_argument("spec", help="sweep spec TOML, or `export`")
    sp.add_argument("rest", nargs="*", help=argparse.SUPPRESS)
    sp.add_argument("--store", default=None, help="SQLite store (resumable)")
    sp.add_argument("--workers", type=int, default=None,
                    help="0 or 1: serial; default: all CPUs")
    sp.add_argument("--dask", default=None, metavar="local|tcp://HOST:PORT")
    sp.add_argument("--csv", default=None,
                    help="export to this CSV after the sweep (or the export target)")
    sp.set_defaults(func=_cmd_sweep)

    sp = sub.add_parser("drive", help="drive a scenario yourself (joystick or keyboard)")
    _add_run_args(sp)
    g = sp.add_mutually_exclusive_group()
    g.add_argument("--joystick", type=int, default=None, metavar="N")
    g.add_argument("--keyboard", action="store_true")
    sp.add_argument("--record", default=None, metavar="FILE")
    sp.add_argument("--steps", type=int, default=None, help=argparse.SUPPRESS)
    sp.set_defaults(func=_cmd_drive)

    sp = sub.add_parser("replay", help="re-run the loop on a recorded session")
    sp.add_argument("file")
    sp.add_argument("--out", required=True)
    sp.set_defaults(func=_cmd_replay)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the console script; returns the exit code."""
    try:
        args = build_parser().parse_args(list(argv) if argv is not None else None)
        func: Callable[[argparse.Namespace], int] = args.func
        return int(func(args) or 0)
    except InputError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0
