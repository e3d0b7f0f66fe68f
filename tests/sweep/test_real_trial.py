"""Sweeps over the real closed loop (``mpcshare.runner.run_trial``), short runs."""

from __future__ import annotations

from mpcshare.sweep import Store, flatten_summary, load_spec, process_pool, run_sweep

# Short runs (4 s of simulated time) with tremor on, so that the seed matters.
REAL_SPEC = """
scenario = "paper-doorway"
modes = ["human", "collaborative"]
seeds = 2
[set]
"sim.t_max" = 4.0
"human.tremor_amplitude" = 0.1
[grid]
"mediator.C" = [0.5, 1.0]
"""


def test_real_trials_give_identical_rows_serially_and_on_processes(
    tmp_path, write_spec, rows_of, assert_same_rows
):
    from mpcshare.runner import run_trial

    sweep = load_spec(write_spec(REAL_SPEC))
    assert sweep.trial == "mpcshare.runner:run_trial"
    with Store(tmp_path / "serial.sqlite") as store:
        serial = run_sweep(sweep, store)
    with Store(tmp_path / "pool.sqlite") as store, process_pool(2) as (pool, slots):
        pooled = run_sweep(sweep, store, pool, max_in_flight=2 * slots)
    assert serial.failed == pooled.failed == 0, serial.failures or pooled.failures
    rows = rows_of(tmp_path / "serial.sqlite")
    assert len(rows) == sweep.n_trials() == 8
    assert_same_rows(rows, rows_of(tmp_path / "pool.sqlite"))
    # A row is the trial's summary.json, flattened: check one against a direct call.
    t = sweep.trials()[-1]
    direct = flatten_summary(run_trial(t.run_spec()))
    for col, value in direct.items():
        if col not in ("wall_time_s", "sequencer_solve_us_median", "sequencer_solve_us_p99"):
            assert rows[t.key][col] == (int(value) if isinstance(value, bool) else value), col


def test_the_cli_runs_the_real_loop_by_default(tmp_path, write_spec, cli, rows_of):
    spec = write_spec('scenario = "paper-obstacles"\n[set]\n"sim.t_max" = 2.0\n')
    r = cli("sweep", spec, "--store", tmp_path / "s.sqlite", "--workers", "0")
    assert r.returncode == 0, r.stderr
    (row,) = rows_of(tmp_path / "s.sqlite").values()
    assert row["status"] == "ok" and row["trial_fn"] == "mpcshare.runner:run_trial"
    assert row["termination"] in ("goal", "collision", "fall", "timeout", "stopped")
    assert row["sim_time_s"] <= 2.0 + 1e-9
