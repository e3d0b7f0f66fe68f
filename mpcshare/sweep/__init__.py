"""Parameter sweeps and Monte Carlo over the closed loop, resumable, into SQLite.

A spec (:mod:`mpcshare.sweep.spec`) names a base scenario, a grid and random ranges over
dotted scenario keys, modes and seeds; :func:`run_sweep` runs its trials on any
:class:`concurrent.futures.Executor` and commits each row to a :class:`Store` as the trial
returns, skipping trials the store already holds::

    from mpcshare.sweep import Store, default_window, load_spec, process_pool, run_sweep

    sweep = load_spec("experiments/sweeps/example.toml")
    with Store("example.sqlite") as store, process_pool(2) as (pool, slots):
        report = run_sweep(sweep, store, pool, max_in_flight=default_window(slots))
    print(report.line())

The command line (:mod:`mpcshare.cli.sweep`): ``mpcshare sweep SPEC.toml --store
FILE.sqlite [--workers N | --dask local | --dask tcp://HOST:PORT] [--csv OUT.csv]`` and
``mpcshare sweep export FILE.sqlite [SPEC.toml] [--csv OUT.csv]``.
"""

from __future__ import annotations

from mpcshare.sweep.draws import RandomRange
from mpcshare.sweep.executor import (
    SweepReport,
    TrialResult,
    dask_executor,
    default_window,
    execute_trial,
    process_pool,
    run_sweep,
    run_sweep_on_pool,
)
from mpcshare.sweep.read import load_spec, spec_from_dict
from mpcshare.sweep.spec import DEFAULT_TRIAL, Sweep, Trial, trial_key
from mpcshare.sweep.store import TIMING_COLUMNS, Store, flatten_summary, provenance
from mpcshare.toml_writer import toml_value

__all__ = [
    "DEFAULT_TRIAL",
    "TIMING_COLUMNS",
    "RandomRange",
    "Store",
    "Sweep",
    "SweepReport",
    "Trial",
    "TrialResult",
    "dask_executor",
    "default_window",
    "execute_trial",
    "flatten_summary",
    "load_spec",
    "process_pool",
    "provenance",
    "run_sweep",
    "run_sweep_on_pool",
    "spec_from_dict",
    "toml_value",
    "trial_key",
]
