"""Arguments and output lines that several subcommands share."""

from __future__ import annotations

import argparse
import contextlib
import sys
from collections.abc import Callable, Iterator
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
    add_layer_args(p)
    p.add_argument("--seed", type=int, default=0,
                   help="seeds the laser's noise and the human model (default: 0)")
    p.add_argument("--scheme", default=None,
                   help="shared-control scheme (see `mpcshare scenarios --schemes`; "
                        "default: the scenario's, else collaborative)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scenario value by dotted key (repeatable; default: none)")


def add_layer_args(p: argparse.ArgumentParser) -> None:
    """Add ``--mode``, ``--sequencer`` and ``--horizon`` (``run``, ``drive``, ``assess``)."""
    p.add_argument("--mode", choices=list(MODES), default="collaborative",
                   help="who drives: both, the human alone, the ANM alone "
                        "(default: collaborative)")
    p.add_argument("--sequencer", dest="backend", default=None, metavar="BACKEND",
                   help="the paper sequencer's backend: riccati, casadi, osqp, "
                        "qpsolvers:NAME (default: the scenario's sequencer.backend, riccati; "
                        "the predictive scheme's is --set predictive.solver=...)")
    p.add_argument("--horizon", type=int, default=None, metavar="M",
                   help="the paper sequencer's horizon M (default: the scenario's "
                        "sequencer.horizon, 1; the predictive scheme's is "
                        "--set predictive.horizon=N)")


@contextlib.contextmanager
def progress_bar(desc: str, unit: str) -> Iterator[Callable[[int, int], None]]:
    """A tqdm bar on stderr, shown only on a terminal: yields ``update(done, total)``.

    The total may be learnt late (a GIF's frame count) or be an upper bound (a run's
    steps up to t_max: the bar stops where the run ends). The bar is cleared at the end.
    """
    from tqdm import tqdm

    with tqdm(desc=desc, unit=unit, disable=not sys.stderr.isatty(), leave=False,
              dynamic_ncols=True) as bar:
        def update(done: int, total: int) -> None:
            if bar.total != total:
                bar.total = total
            bar.update(done - bar.n)

        yield update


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
