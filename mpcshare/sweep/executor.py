"""Running a sweep's trials on any :class:`concurrent.futures.Executor`.

The parent process enumerates the trials, skips those the store already holds, submits the
rest (a bounded number in flight), and commits each result to the store as it returns:
workers only run the trial function and send back a :class:`TrialResult`. A trial that
raises is recorded as failed with its error and does not stop the sweep.

Executors: none (serial, in this process), a local process pool (:func:`process_pool`),
or Dask distributed (:func:`dask_executor`: a LocalCluster, or a running scheduler).
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import multiprocessing
import os
import signal
import socket
import sys
import time
import traceback
from collections.abc import Callable, Collection, Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any

from mpcshare.errors import InputError
from mpcshare.runspec import RunSpec
from mpcshare.sweep.spec import Sweep, Trial
from mpcshare.sweep.store import (
    DEFAULT_CLAIM_TIMEOUT_S,
    Holder,
    Provenance,
    Store,
    claim_owner,
    provenance,
    utc_now,
)
from mpcshare.sweep.trialfn import TrialFn, resolve_trial_fn, trial_fn_name

#: Seconds between looks at trials another sweep on the same store holds.
CLAIM_POLL_S = 0.5


@dataclass(frozen=True)
class TrialResult:
    """What a worker sends back for one trial.

    Attributes
    ----------
    key : str
        The trial's key.
    summary : dict or None
        The trial function's summary, None if it raised.
    error : str or None
        ``Type: message`` of the exception, None if it returned.
    traceback : str or None
        The formatted traceback of the exception.
    started, finished : str
        UTC ISO 8601 times around the call, taken in the worker.
    worker : str
        ``host:pid`` of the worker.
    """

    key: str
    summary: dict[str, Any] | None
    error: str | None
    traceback: str | None
    started: str
    finished: str
    worker: str


@dataclass
class SweepReport:
    """The outcome of :func:`run_sweep`.

    Attributes
    ----------
    total : int
        Trials in the spec.
    run : int
        Trials run now (ok or failed).
    skipped : int
        Trials already finished in the store.
    failed : int
        Trials run now that raised.
    wall_time_s : float
        Elapsed time in [s].
    elsewhere : int
        Trials another sweep on the same store ran while this one ran (claimed there).
    not_run : int
        Trials neither skipped nor run (the executor broke, or the sweep was interrupted).
    failures : list of (Trial, str)
        The failed trials and their errors.
    broken : str or None
        Why the executor stopped running trials (a worker process died), if it did.
    in_flight : list of Trial
        The trials submitted but not recorded when the executor broke.
    """

    total: int
    run: int = 0
    skipped: int = 0
    failed: int = 0
    wall_time_s: float = 0.0
    not_run: int = 0
    elsewhere: int = 0
    failures: list[tuple[Trial, str]] = field(default_factory=list)
    broken: str | None = None
    in_flight: list[Trial] = field(default_factory=list)

    def line(self) -> str:
        """The one-line summary printed at the end of a sweep."""
        rate = f" ({self.run / self.wall_time_s:.1f} trials/s)" if self.run and \
            self.wall_time_s > 0 else ""
        tail = f", {self.not_run} not run" if self.not_run else ""
        if self.elsewhere:
            tail += f", {self.elsewhere} run by another sweep on the store"
        return (f"{self.total} trials: {self.run} run, {self.skipped} skipped, "
                f"{self.failed} failed{tail} in {self.wall_time_s:.1f} s{rate}")


def execute_trial(fn: TrialFn, key: str, spec: RunSpec) -> TrialResult:
    """Run one trial in a worker; an exception becomes a failed result, not a crash.

    Parameters
    ----------
    fn : callable
        The trial function, called as ``fn(spec)``; it returns the summary dict.
    key : str
        The trial's key, sent back with the result.
    spec : RunSpec
        The trial's run (:meth:`~mpcshare.sweep.spec.Trial.run_spec`).
    """
    worker = f"{socket.gethostname()}:{os.getpid()}"
    started = utc_now()
    try:
        summary = fn(spec)
        if not isinstance(summary, dict):
            raise TypeError(f"the trial function returned {type(summary).__name__}, not a dict")
    except Exception as e:  # a bug in a trial: recorded, the sweep goes on
        return TrialResult(key, None, f"{type(e).__name__}: {e}", traceback.format_exc(),
                           started, utc_now(), worker)
    return TrialResult(key, summary, None, None, started, utc_now(), worker)


def _worker_init() -> None:
    """Process-pool worker start: Ctrl-C is the parent's to handle (it stops the workers)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


@contextlib.contextmanager
def process_pool(
    workers: int | None = None, preload: Sequence[str] = ()
) -> Iterator[tuple[cf.Executor, int]]:
    """A local process pool (forkserver start where available), shut down on exit.

    Workers fork from one server process that has imported this module and ``preload``
    once, so starting (or restarting) a pool does not import numpy and the loop again.

    Parameters
    ----------
    workers : int, optional
        Number of processes (default ``os.cpu_count()``).
    preload : sequence of str
        Modules for the fork server to import (the trial function's), if it is not yet
        running; a module that fails to import is left to the workers.

    Yields
    ------
    (executor, slots)
        The pool and how many trials it runs at once.
    """
    n = workers or os.cpu_count() or 1
    if "forkserver" in multiprocessing.get_all_start_methods():
        ctx = multiprocessing.get_context("forkserver")
        ctx.set_forkserver_preload(list(dict.fromkeys([__name__, *preload])))
    else:
        ctx = multiprocessing.get_context("spawn")
    pool = cf.ProcessPoolExecutor(max_workers=n, mp_context=ctx, initializer=_worker_init)
    try:
        yield pool, n
    except BaseException:
        _shutdown_pool(pool, abort=True)
        raise
    _shutdown_pool(pool, abort=False)


def _shutdown_pool(pool: cf.ProcessPoolExecutor, abort: bool) -> None:
    """Cancel what is queued; on an abort, stop the workers (they are ours) at once."""
    if abort:
        procs = list(getattr(pool, "_processes", {}).values())
        pool.shutdown(wait=False, cancel_futures=True)
        for p in procs:
            with contextlib.suppress(Exception):
                p.terminate()
        for p in procs:
            with contextlib.suppress(Exception):
                p.join(timeout=5)
    else:
        pool.shutdown(wait=True, cancel_futures=True)


#: Dask settings for the workers of a LocalCluster that runs a sweep. A trial is pure Python
#: and small numpy arrays in a worker's task thread, so whatever else wakes in the worker
#: takes the GIL from it: the statistical profiler (every 10 ms), the event-loop health tick
#: (20 ms), the memory monitor (100 ms) and the system monitor (500 ms). A sweep reads none of
#: them (no dashboard), so they are turned off or slowed. Measured on 2 workers with 200 real
#: trials (experiments/sweeps/bench_executors.py), Dask's run time went from 1.23x to
#: 1.08-1.11x the process pool's, best of 5-6 (README "Performance"). The memory monitor
#: still acts, once a second.
SWEEP_WORKER_CONFIG: dict[str, Any] = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "1s",
    "distributed.worker.memory.monitor-interval": "1s",
    "distributed.admin.system-monitor.interval": "2s",
}


@contextlib.contextmanager
def dask_executor(
    address: str, workers: int | None = None, processes: bool = True, timeout: float = 15.0,
    quiet_workers: bool = True,
) -> Iterator[tuple[cf.Executor, int]]:
    """A Dask distributed executor (``Client.get_executor()``), cleaned up on exit.

    Parameters
    ----------
    address : str
        ``local`` starts a LocalCluster (``n_workers=workers``, one thread each); anything
        else (``tcp://HOST:PORT``) is a running scheduler to connect to.
    workers : int, optional
        Workers of a LocalCluster (default ``os.cpu_count()``); ignored for a scheduler.
    processes : bool
        LocalCluster workers as processes (True) or threads in this process (for tests).
    timeout : float
        How long to try to reach a scheduler, in [s].
    quiet_workers : bool
        Start a LocalCluster's workers with :data:`SWEEP_WORKER_CONFIG` (no profiler, slow
        health checks); False keeps Dask's configuration. A running scheduler's workers
        keep their own configuration either way.

    Yields
    ------
    (executor, slots)
        The executor and the cluster's total threads (trials run at once).

    Raises
    ------
    InputError
        If the ``dask`` extra is missing or the scheduler cannot be reached.
    """
    try:
        import logging

        import dask.config
        from distributed import Client, LocalCluster
    except ImportError:
        raise InputError("argument", "--dask",
                         "needs the dask extra: pip install 'mpcshare[dask]'") from None
    cluster = None
    client = None
    try:
        if address == "local":
            n = workers or os.cpu_count() or 1
            # Each worker's nanny copies the configuration when it is created (and reuses it
            # when it restarts a worker), so it is set only around the cluster's start.
            with dask.config.set(SWEEP_WORKER_CONFIG if quiet_workers else {}):
                cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=processes,
                                       dashboard_address=None, silence_logs=logging.ERROR)
            client = Client(cluster)
        else:
            try:
                client = Client(address, timeout=timeout)
            except (OSError, TimeoutError, ValueError) as e:
                raise InputError("argument", "--dask",
                                 f"cannot connect to a scheduler at {address}: {e}") from None
        slots = max(1, sum(client.nthreads().values()))
        yield client.get_executor(pure=False), slots
    finally:
        if client is not None:
            with contextlib.suppress(Exception):
                client.close()
        if cluster is not None:
            with contextlib.suppress(Exception):
                cluster.close()


def default_window(slots: int) -> int:
    """Trials to keep in flight on an executor that runs ``slots`` at once.

    Enough to hide a distributed scheduler's round trip (Dask: a few ms a task), few enough
    that a killed sweep loses little (trials in flight are simply run again).
    """
    return max(8 * slots, 32)


def _progress_bar(total: int, enabled: bool | None) -> Any:
    from tqdm import tqdm

    if enabled is None:
        enabled = sys.stdout.isatty() and sys.stderr.isatty()
    return tqdm(total=total, disable=not enabled, unit="trial", dynamic_ncols=True,
                smoothing=0.05)


def run_sweep(
    sweep: Sweep,
    store: Store,
    executor: cf.Executor | None = None,
    *,
    trial_fn: TrialFn | None = None,
    max_in_flight: int | None = None,
    progress: bool | None = None,
    only: Collection[str] | None = None,
    exclude: Collection[str] = (),
    claim_timeout_s: float = DEFAULT_CLAIM_TIMEOUT_S,
    notify: Callable[[str], None] | None = None,
) -> SweepReport:
    """Run a sweep's unfinished trials and commit each result as it returns.

    Parameters
    ----------
    sweep : Sweep
        The validated spec (:func:`mpcshare.sweep.load_spec`).
    store : Store
        Where rows go; trials it already holds as ``ok`` are skipped.
    executor : concurrent.futures.Executor, optional
        Where trials run; None runs them here, one after the other. The caller owns it
        (it is not shut down here); pending trials are cancelled if the sweep stops.
    trial_fn : callable, optional
        The trial function, ``fn(scenario, mode, seed, overrides, backend, horizon) -> dict``;
        default: the spec's ``trial`` (``mpcshare.runner.run_trial``). A function given here
        must be importable by the workers (a module-level function); trial keys and rows
        record its ``module:qualname``.
    max_in_flight : int, optional
        Trials submitted and not yet returned (default: all at once).
    progress : bool, optional
        Show a tqdm bar; default: only when stdout and stderr are terminals.
    only, exclude : collections of str, optional
        Run only the unfinished trials with these keys / not those (neither counts as
        skipped).
    claim_timeout_s : float
        The lease of a claim [s]: a trial another sweep claimed and has not renewed for
        this long (it died, on another host) is taken over. This sweep renews its own
        claims every :data:`~mpcshare.sweep.store.CLAIM_RENEW_S` while it runs.
    notify : callable, optional
        ``notify(line)`` is told, in one line, whenever this sweep starts waiting for
        trials that other sweeps hold (which sweep, how many, and when its lease expires);
        default: printed on stderr.

    Returns
    -------
    SweepReport
        Counts and the failures; if a worker died, ``broken`` and ``in_flight``.
    """
    t0 = time.perf_counter()
    sweep, fn = _trial_function(sweep, trial_fn)
    trials = sweep.trials()
    prov = provenance()
    store.add_spec(sweep, trials)
    done = store.finished_keys([t.key for t in trials])
    skipped = sum(t.key in done for t in trials)
    excluded = set(exclude)
    todo = [t for t in trials if t.key not in done and t.key not in excluded
            and (only is None or t.key in only)]
    report = SweepReport(total=len(trials), skipped=skipped)
    run = _SweepRun(sweep, store, report, {t.key: t for t in todo}, prov, claim_owner(),
                    utc_now(), _progress_bar(len(todo), progress),
                    claim_timeout_s=claim_timeout_s)
    say = notify if notify is not None else _print_stderr
    told: tuple[str, ...] = ()
    try:
        with store.renewing(run.owner):
            batch = todo
            while batch:
                run.busy.clear()
                if executor is None:
                    for t in run.claimed(batch):
                        run.commit(execute_trial(fn, t.key, t.run_spec()))
                else:
                    _run_on(executor, fn, run.claimed(batch), run.commit,
                            max_in_flight or len(todo) or 1)
                batch = list(run.busy)
                if batch:  # held by another sweep: wait for it to finish them (or to die)
                    told = _tell_waiting(store, batch, claim_timeout_s, told, say)
                    _poll()
    except _Broken as e:
        # A worker died (a crash in native code, the OOM killer): which trial killed it is
        # unknown, so nothing is recorded for the trials in flight; a rerun resumes.
        report.broken = str(e)
        report.in_flight = e.in_flight
    finally:
        run.bar.close()
        with contextlib.suppress(InputError):
            store.release(run.owner)
        report.not_run = len(todo) - report.run - report.elsewhere
        report.wall_time_s = time.perf_counter() - t0
    return report


def _poll() -> None:
    """Wait one poll period for trials another sweep holds."""
    time.sleep(CLAIM_POLL_S)


def _print_stderr(line: str) -> None:
    print(line, file=sys.stderr, flush=True)


def _duration(s: float) -> str:
    s = max(0.0, s)
    if s < 120:
        return f"{s:.0f} s"
    if s < 7200:
        return f"{s / 60:.0f} min"
    return f"{s / 3600:.1f} h"


def _tell_waiting(store: Store, batch: Sequence[Trial], timeout_s: float,
                  told: tuple[str, ...], say: Callable[[str], None]) -> tuple[str, ...]:
    """Say :func:`waiting_line` when the sweeps holding ``batch`` are not those last told."""
    holders = store.holders([t.key for t in batch], timeout_s)
    owners = tuple(h.owner for h in holders)
    if owners != told:
        say(waiting_line(len(batch), holders, timeout_s))
    return owners


def waiting_line(n: int, holders: Sequence[Holder], timeout_s: float) -> str:
    """The line a sweep says when it starts waiting for ``n`` trials other sweeps hold."""
    what = f"{n} trial{'s' if n != 1 else ''}"
    if not holders:  # released between the claim and this look: the next round takes them
        return f"sweep: waiting for {what} another sweep held a moment ago"
    h = holders[0]
    others = f" (and {len(holders) - 1} other sweep{'s' if len(holders) > 2 else ''})" \
        if len(holders) > 1 else ""
    return (f"sweep: waiting for {what} held by the live sweep {h.owner}{others}: its lease "
            f"expires in {_duration(h.expires_in_s)} unless it renews it (claim timeout "
            f"{_duration(timeout_s)}); then this sweep takes them over")


def _trial_function(sweep: Sweep, trial_fn: TrialFn | None) -> tuple[Sweep, TrialFn]:
    """The sweep's trial function (the spec's ``trial``), or the one given and named in it."""
    if trial_fn is None:
        try:
            return sweep, resolve_trial_fn(sweep.trial)
        except (ImportError, AttributeError, TypeError) as e:
            raise InputError(sweep.source, "trial",
                             f"cannot import the trial function {sweep.trial}: {e}") from None
    return sweep.with_trial(trial_fn_name(trial_fn)), trial_fn


@dataclass
class _SweepRun:
    """One sweep's run on its store: claiming trials, committing results, counting both."""

    sweep: Sweep
    store: Store
    report: SweepReport
    by_key: dict[str, Trial]
    prov: Provenance
    owner: str
    since: str
    bar: Any
    busy: list[Trial] = field(default_factory=list)
    claim_timeout_s: float = DEFAULT_CLAIM_TIMEOUT_S

    def commit(self, res: TrialResult) -> None:
        """Record one result, count it, and move the bar."""
        trial, report = self.by_key[res.key], self.report
        self.store.record(trial, self.sweep, self.prov, summary=res.summary, error=res.error,
                          traceback=res.traceback, started=res.started,
                          finished=res.finished, worker=res.worker)
        report.run += 1
        if res.error is not None:
            report.failed += 1
            report.failures.append((trial, res.error))
        self.bar.update(1)
        if report.failed:
            self.bar.set_postfix(failed=report.failed, refresh=False)

    def claimed(self, trials: list[Trial]) -> Iterator[Trial]:
        """The trials this sweep claims, each as it is about to be submitted.

        So two sweeps on one store share the work; one held by another live sweep is left
        for later (:attr:`busy`), one finished elsewhere is counted.
        """
        for t in trials:
            state = self.store.claim(t.key, self.owner, self.since, self.claim_timeout_s)
            if state == "mine":
                yield t
            elif state == "done":
                self.report.elsewhere += 1
                self.bar.update(1)
            else:
                self.busy.append(t)


class _Broken(Exception):
    """The executor broke; ``in_flight`` are the trials submitted and not recorded."""

    def __init__(self, cause: BaseException, in_flight: list[Trial]) -> None:
        super().__init__(f"{type(cause).__name__}: {cause}")
        self.in_flight = in_flight


def _run_on(
    executor: cf.Executor,
    fn: TrialFn,
    todo: Iterable[Trial],
    commit: Callable[[TrialResult], None],
    window: int,
) -> None:
    """Keep up to ``window`` trials in flight; commit each as it completes."""
    queue = iter(todo)
    pending: dict[cf.Future[TrialResult], Trial] = {}

    def fill() -> None:
        while len(pending) < window:
            t = next(queue, None)
            if t is None:
                return
            try:
                fut = executor.submit(execute_trial, fn, t.key, t.run_spec())
            except cf.BrokenExecutor as e:
                raise _Broken(e, [*pending.values(), t]) from e
            pending[fut] = t

    try:
        fill()
        while pending:
            finished, _ = cf.wait(pending, return_when=cf.FIRST_COMPLETED)
            for fut in finished:
                try:
                    res = fut.result()
                except cf.BrokenExecutor as e:
                    raise _Broken(e, list(pending.values())) from e
                except Exception as e:  # the executor failed the task (pickling, a lost worker)
                    now = utc_now()
                    res = TrialResult(pending[fut].key, None, f"{type(e).__name__}: {e}",
                                      "".join(traceback.format_exception(e)), now, now, "")
                del pending[fut]
                commit(res)
            fill()
    finally:
        for fut in pending:
            fut.cancel()


#: Pool restarts without finding a trial that kills its worker, before a sweep gives up.
MAX_BLIND_RESTARTS = 3


def run_sweep_on_pool(
    sweep: Sweep,
    store: Store,
    workers: int | None = None,
    *,
    trial_fn: TrialFn | None = None,
    progress: bool | None = None,
    claim_timeout_s: float = DEFAULT_CLAIM_TIMEOUT_S,
    notify: Callable[[str], None] | None = None,
) -> SweepReport:
    """:func:`run_sweep` on a local process pool that outlives a trial that kills its worker.

    When a worker process dies (a crash in native code), every trial in flight is a
    suspect: they run again one at a time on a single worker, so the one that kills it is
    known; it is recorded as failed (``WorkerDied: ...``) and the sweep goes on on a fresh
    pool. A pool that breaks with no such trial to blame (the OOM killer) is restarted
    :data:`MAX_BLIND_RESTARTS` times, then the sweep stops with ``broken`` set.

    Parameters
    ----------
    sweep, store, trial_fn, progress, claim_timeout_s, notify
        As for :func:`run_sweep`.
    workers : int, optional
        Processes of the pool (default ``os.cpu_count()``).
    """
    t0 = time.perf_counter()
    named = sweep if trial_fn is None else sweep.with_trial(trial_fn_name(trial_fn))
    preload = [named.trial.partition(":")[0]]
    crashed: set[str] = set()
    total: SweepReport | None = None
    blind = 0

    def add(r: SweepReport) -> None:
        assert total is not None
        total.run += r.run
        total.failed += r.failed
        total.elsewhere += r.elsewhere
        total.failures.extend(r.failures)

    while True:
        with process_pool(workers, preload) as (ex, slots):
            rep = run_sweep(sweep, store, ex, trial_fn=trial_fn,
                            max_in_flight=default_window(slots), progress=progress,
                            exclude=crashed, claim_timeout_s=claim_timeout_s, notify=notify)
        if total is None:
            total = SweepReport(total=rep.total, skipped=rep.skipped)
        add(rep)
        if rep.broken is None:
            break
        suspects = sorted(rep.in_flight, key=lambda t: t.index)
        found = False
        while suspects:
            with process_pool(1, preload) as (ex, _):
                one = run_sweep(sweep, store, ex, trial_fn=trial_fn, max_in_flight=1,
                                progress=False, only={t.key for t in suspects},
                                claim_timeout_s=claim_timeout_s, notify=notify)
            add(one)
            if one.broken is None:
                break
            (culprit,) = one.in_flight
            error = "WorkerDied: the process running this trial died (a crash in native code?)"
            store.record(culprit, named, provenance(), summary=None, error=error,
                         finished=utc_now())
            crashed.add(culprit.key)
            total.run += 1
            total.failed += 1
            total.failures.append((culprit, error))
            found = True
            suspects = [t for t in suspects if t.index > culprit.index]
        blind = 0 if found else blind + 1
        if blind >= MAX_BLIND_RESTARTS:
            total.broken = rep.broken
            break
    total.not_run = total.total - total.skipped - total.run - total.elsewhere
    total.wall_time_s = time.perf_counter() - t0
    return total
