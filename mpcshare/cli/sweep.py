"""``mpcshare sweep``: parameter sweeps and Monte Carlo into SQLite (:mod:`mpcshare.sweep`)."""

from __future__ import annotations

import argparse
import contextlib
import os
import sys
from collections.abc import Iterator
from concurrent.futures import Executor
from typing import Any

from mpcshare.errors import InputError
from mpcshare.sweep import (
    Store,
    SweepReport,
    dask_executor,
    default_window,
    load_spec,
    run_sweep,
    run_sweep_on_pool,
    toml_value,
)
from mpcshare.sweep.store import (
    CLAIM_RENEW_S,
    DEFAULT_CLAIM_TIMEOUT_S,
    MIN_CLAIM_TIMEOUT_S,
    check_csv_target,
)
from mpcshare.targets import check_file


def add_parser(sub: Any) -> argparse.ArgumentParser:
    """Add ``sweep`` to the subcommands."""
    sp = sub.add_parser("sweep", help="parameter sweeps and Monte Carlo into SQLite",
                        epilog="export: mpcshare sweep export FILE.sqlite [SPEC.toml] "
                               "[--csv OUT.csv]")
    sp.add_argument("spec", help="sweep spec TOML, or `export`")
    sp.add_argument("rest", nargs="*", help=argparse.SUPPRESS)
    sp.add_argument("--store", default=None,
                    help="SQLite store, resumable (no default: a sweep needs one)")
    sp.add_argument("--workers", type=int, default=None,
                    help="0 or 1: serial; default: all CPUs")
    sp.add_argument("--dask", default=None, metavar="local|tcp://HOST:PORT",
                    help="run the trials on Dask: a local cluster or a running scheduler "
                         "(default: a process pool)")
    sp.add_argument("--csv", default=None,
                    help="export to this CSV after the sweep, or the export's target "
                         "(default: none; an export without it prints to stdout)")
    sp.add_argument("--claim-timeout", default=None, metavar="DURATION",
                    help="lease of a claim: a trial that another sweep on the store holds and "
                         "has not renewed for this long (it died, on another host) is taken "
                         "over; seconds, or with a unit: 90s, 10min, 1h (default "
                         f"{DEFAULT_CLAIM_TIMEOUT_S:g} s, at least {MIN_CLAIM_TIMEOUT_S:g} s; "
                         f"a live sweep renews its claims every {CLAIM_RENEW_S:g} s)")
    return sp


_UNITS = {"": 1.0, "s": 1.0, "min": 60.0, "h": 3600.0}


def claim_timeout(text: str | None) -> float:
    """``--claim-timeout`` in [s]: a number of seconds, or one with a unit (s, min, h)."""
    if text is None:
        return DEFAULT_CLAIM_TIMEOUT_S
    t = text.strip().lower()
    num = t.rstrip("minhs").strip()
    unit = t[len(t.rstrip("minhs")):].strip()
    try:
        value = float(num) * _UNITS[unit]
    except (KeyError, ValueError):
        raise InputError("argument", "--claim-timeout",
                         f"expected seconds or a duration such as 90s, 10min, 1h; got {text!r}"
                         ) from None
    if not MIN_CLAIM_TIMEOUT_S <= value <= 7 * 86400:
        raise InputError("argument", "--claim-timeout",
                         f"must be between {MIN_CLAIM_TIMEOUT_S:g} s (3 renewals) and 7 days, "
                         f"got {text!r}")
    return value


_EXPORT_USAGE = "usage: mpcshare sweep export FILE.sqlite [SPEC.toml] [--csv OUT.csv]"
_MAX_FAILURES_SHOWN = 5
#: Most worker processes (or Dask threads) a sweep asks for.
MAX_WORKERS = 1024


@contextlib.contextmanager
def _executor(workers: int | None, dask: str | None) -> Iterator[tuple[Executor | None, int, str]]:
    """The executor the arguments ask for, its slots and a description.

    None with one slot is serial; None with more is a process pool, which
    :func:`run_sweep_on_pool` starts (and restarts, if a trial kills a worker).
    """
    if dask is not None:
        if dask != "local" and ":" not in dask:
            raise InputError("argument", "--dask",
                             f"expected local or tcp://HOST:PORT, got {dask!r}")
        with dask_executor(dask, workers) as (ex, slots):
            where = "a Dask LocalCluster" if dask == "local" else f"Dask at {dask}"
            yield ex, slots, f"{where} ({slots} threads)"
        return
    n = workers if workers is not None else (os.cpu_count() or 1)
    if n <= 1:
        yield None, 1, "this process (serial)"
        return
    yield None, n, f"{n} processes"


def _cmd_export(args: argparse.Namespace) -> int:
    rest = list(args.rest)
    store_path = rest.pop(0) if rest else args.store
    if store_path is None:
        raise InputError("argument", "export", _EXPORT_USAGE)
    spec_hash = None
    if rest:
        spec_hash = load_spec(rest.pop(0)).spec_hash
    if rest:
        raise InputError("argument", rest[0], f"unexpected argument; {_EXPORT_USAGE}")
    if args.csv is not None:
        check_csv_target(args.csv)
    with Store(store_path, create=False) as store:
        n = store.export_csv(args.csv, spec_hash)
    if args.csv is not None:
        print(f"exported {n} trials to {args.csv}")
    return 0


def handle(args: argparse.Namespace) -> int:
    """Run a spec into a store, or ``export`` a store to CSV.

    Parameters
    ----------
    args : argparse.Namespace
        ``spec`` (a spec file, or ``export``), ``rest`` (``export``'s store and optional spec),
        ``store``, ``workers`` (0 or 1: serial; default ``os.cpu_count()`` processes),
        ``dask`` (``local`` or a scheduler address), ``csv`` (export to this file after).

    Returns
    -------
    int
        0, or 1 if a trial failed or some trials could not run.
    """
    if args.spec == "export":
        return _cmd_export(args)
    if args.rest:
        raise InputError("argument", args.rest[0], "unexpected argument")
    if args.store is None:
        raise InputError("argument", "--store", "required: the SQLite file the rows go to")
    if args.workers is not None and not 0 <= args.workers <= MAX_WORKERS:
        raise InputError("argument", "--workers", f"must be in 0..{MAX_WORKERS}")
    if args.dask is not None and args.dask != "local" and ":" not in args.dask:
        raise InputError("argument", "--dask",
                         f"expected local or tcp://HOST:PORT, got {args.dask!r}")
    lease = claim_timeout(args.claim_timeout)
    sweep = load_spec(args.spec)
    if args.csv is not None:  # before the sweep, not after it
        check_csv_target(args.csv)
    check_file(args.store, "--store")
    with Store(args.store) as store:
        with _executor(args.workers, args.dask) as (ex, slots, where):
            print(f"sweep {args.spec}: {sweep.n_trials()} trials on {where} -> {args.store}",
                  file=sys.stderr, flush=True)
            if ex is None and slots > 1:
                report = run_sweep_on_pool(sweep, store, slots, claim_timeout_s=lease)
            else:
                report = run_sweep(sweep, store, ex, max_in_flight=default_window(slots),
                                   claim_timeout_s=lease)
        if args.csv is not None:
            store.export_csv(args.csv, sweep.spec_hash)
    _print_report(report, args)
    return 1 if (report.failed or report.not_run) else 0


def _print_report(report: SweepReport, args: argparse.Namespace) -> None:
    for trial, err in report.failures[:_MAX_FAILURES_SHOWN]:
        cell = ", ".join(f"{k}={toml_value(v)}" for k, v in sorted(trial.params.items()))
        print(f"failed: trial {trial.key} ({trial.mode}, seed {trial.seed}"
              f"{', ' + cell if cell else ''}): {err}", file=sys.stderr)
    if report.failed > _MAX_FAILURES_SHOWN:
        print(f"failed: ... and {report.failed - _MAX_FAILURES_SHOWN} more (see the store's "
              "error and traceback columns)", file=sys.stderr)
    if report.broken:
        print(f"stopped: worker processes kept dying ({report.broken}) and no trial was to "
              f"blame; {report.not_run} trials not run: run the same command again to resume",
              file=sys.stderr)
    extra = f"; exported to {args.csv}" if args.csv else ""
    print(f"sweep: {report.line()}; store {args.store}{extra}", flush=True)
