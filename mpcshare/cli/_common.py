"""Arguments and output lines that several subcommands share."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING, Any

from mpcshare.modes import MODES

if TYPE_CHECKING:
    from mpcshare.runspec import RunSpec


def add_run_args(p: argparse.ArgumentParser) -> None:
    """Add the arguments of one run (``run`` and ``drive``).

    The scenario, ``--mode``, ``--sequencer``, ``--horizon``, ``--seed``, ``--scheme`` and
    ``--set``.
    """
    p.add_argument("scenario", help="built-in name (see `mpcshare scenarios`) or a TOML file")
    p.add_argument("--mode", choices=list(MODES), default="collaborative")
    p.add_argument("--sequencer", dest="backend", default=None,
                   help="riccati, casadi, osqp, qpsolvers:NAME")
    p.add_argument("--horizon", type=int, default=None, help="sequencer horizon M")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--scheme", default=None,
                   help="shared-control scheme (see `mpcshare scenarios --schemes`); "
                        "the scenario's own by default")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scenario value by dotted key (repeatable)")


def write_run_outputs(out: str | Path, res: Any, summary: dict[str, Any]) -> None:
    """Write a run's ``trace.csv`` and ``summary.json``; a failed write is an ``--out`` error."""
    from mpcshare.atomic import OutputError
    from mpcshare.errors import InputError
    from mpcshare.runner import write_outputs

    try:
        write_outputs(out, res, summary)
    except OutputError as e:
        raise InputError(str(e.filename), "--out", e.strerror or "cannot write") from None


def run_spec(args: argparse.Namespace) -> RunSpec:
    """The :class:`~mpcshare.runspec.RunSpec` the arguments of :func:`add_run_args` describe."""
    from mpcshare.runspec import RunSpec

    return RunSpec(args.scenario, mode=args.mode, seed=args.seed,
                   overrides=tuple(args.overrides or ()), backend=args.backend,
                   horizon=args.horizon, scheme=getattr(args, "scheme", None))
