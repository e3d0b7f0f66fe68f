"""Where trials run does not change what the store holds: serial, processes, Dask."""

from __future__ import annotations

import json
import sqlite3

import pytest

from mpcshare import __version__
from mpcshare.sweep import Store, load_spec, process_pool, run_sweep
from mpcshare.sweep.testing import failing_trial, fake_trial


def test_serial_process_pool_and_dask_give_identical_rows(
    tmp_path, write_spec, small_spec_text, small_spec_trials, cli, rows_of, assert_same_rows
):
    # A trial that takes CPU time (~40 ms), so that both workers get some.
    spec = write_spec(small_spec_text.replace("fake_trial", "busy_trial"))
    with Store(tmp_path / "serial.sqlite") as store:  # serial, in this process
        assert run_sweep(load_spec(spec), store).run == small_spec_trials
    stores = {"serial": rows_of(tmp_path / "serial.sqlite")}
    for name, opts in [("pool", ["--workers", "2"]),
                       ("dask", ["--dask", "local", "--workers", "2"])]:
        db = tmp_path / f"{name}.sqlite"
        r = cli("sweep", spec, "--store", db, *opts)
        assert r.returncode == 0, r.stderr
        assert f"{small_spec_trials} run, 0 skipped, 0 failed" in r.stdout
        stores[name] = rows_of(db)
    serial = stores["serial"]
    assert len(serial) == small_spec_trials
    for name in ("pool", "dask"):
        assert_same_rows(serial, stores[name])
    # Each ran where it says: in this process serially, in worker processes otherwise (at
    # most the two asked for; how many of them got a trial is the scheduler's business: on
    # a busy machine one worker can take every trial before the other has started).
    here = {r["worker"] for r in serial.values()}
    assert len(here) == 1
    for name in ("pool", "dask"):
        workers = {r["worker"] for r in stores[name].values()}
        assert 1 <= len(workers) <= 2 and not workers & here, (name, workers)


def test_rows_hold_the_trial_the_summary_and_the_provenance(tmp_path, small_spec):
    sweep = load_spec(small_spec)
    with Store(tmp_path / "s.sqlite") as store:
        report = run_sweep(sweep, store)
        columns = store.columns
    assert report.run == sweep.n_trials() and report.failed == 0
    con = sqlite3.connect(tmp_path / "s.sqlite")
    con.row_factory = sqlite3.Row
    assert con.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
    rows = {r["trial_key"]: dict(r) for r in con.execute("SELECT * FROM trials")}
    # One column per swept (and fixed) key, named by the dotted key.
    for key in ("mediator.C", "mediator.P0", "obstacles.door.width", "human.tremor_amplitude"):
        assert key in columns
    for t in sweep.trials():
        row = rows[t.key]
        expected = fake_trial(t.run_spec())
        assert row["status"] == "ok" and row["error"] is None
        assert (row["mode"], row["seed"], row["scenario"]) == (t.mode, t.seed, "paper-doorway")
        assert json.loads(row["params"]) == t.params
        for k, v in t.params.items():
            assert row[k] == v
        for k in ("termination", "steps", "sim_time_s", "min_clearance_m", "path_length_m",
                  "mean_alpha", "max_alpha", "correction_fraction"):
            assert row[k] == expected[k], k
        for k in ("reached_goal", "collided", "fell"):
            assert row[k] == int(expected[k])
        assert json.loads(row["final_pose"]) == expected["final_pose"]
        assert [row["final_pose_x"], row["final_pose_y"], row["final_pose_theta"]] == \
            expected["final_pose"]
        for k, v in expected["sequencer"].items():
            assert row[f"sequencer_{k}"] == v
        assert row["version"] == __version__
        assert row["git_rev"] == "unknown" or len(row["git_rev"]) == 40
        assert row["spec_hash"] == sweep.with_trial("mpcshare.sweep.testing:fake_trial").spec_hash
        assert row["started"] <= row["finished"]


def test_an_injected_trial_function_runs_on_a_process_pool(tmp_path, small_spec, rows_of):
    """The trial function is a parameter: here a failing one, on two processes."""
    sweep = load_spec(small_spec)
    with Store(tmp_path / "s.sqlite") as store, process_pool(2) as (pool, slots):
        report = run_sweep(sweep, store, pool, trial_fn=failing_trial, max_in_flight=2 * slots)
    n = sweep.n_trials()
    assert (report.run, report.failed, report.skipped) == (n, n // 2, 0)
    rows = rows_of(tmp_path / "s.sqlite")
    failed = [r for r in rows.values() if r["status"] == "failed"]
    assert len(rows) == n and len(failed) == n // 2
    assert all(r["seed"] % 2 == 1 for r in failed)
    assert all(r["error"] == f"RuntimeError: injected failure for seed {r['seed']}"
               for r in failed)
    assert all("Traceback" in r["traceback"] and r["termination"] is None for r in failed)
    assert {r["trial_fn"] for r in rows.values()} == {"mpcshare.sweep.testing:failing_trial"}


def test_a_rerun_skips_finished_trials_and_retries_failed_ones(tmp_path, small_spec, rows_of):
    sweep = load_spec(small_spec)
    db = tmp_path / "s.sqlite"
    with Store(db) as store:
        first = run_sweep(sweep, store, trial_fn=failing_trial)
    before = rows_of(db)
    with Store(db) as store:
        second = run_sweep(sweep, store, trial_fn=failing_trial)
    after = rows_of(db)
    n = sweep.n_trials()
    assert (first.run, first.failed) == (n, n // 2)
    assert (second.skipped, second.run, second.failed) == (n // 2, n // 2, n // 2)
    assert len(after) == n
    for key, row in after.items():
        if row["status"] == "ok":
            assert row == before[key]  # untouched
        else:
            assert row["started"] >= before[key]["finished"]  # run again


def test_a_grown_spec_runs_only_its_new_trials(tmp_path, write_spec, rows_of):
    text = """
        scenario = "paper-doorway"
        seeds = {seeds}
        trial = "mpcshare.sweep.testing:fake_trial"
        [grid]
        "mediator.C" = [0.5, 1.0]
        """
    small = load_spec(write_spec(text.format(seeds=2), "small.toml"))
    big = load_spec(write_spec(text.format(seeds=5), "big.toml"))
    db = tmp_path / "s.sqlite"
    with Store(db) as store:
        run_sweep(small, store)
        report = run_sweep(big, store)
        assert (report.skipped, report.run) == (4, 6)
        assert len(list(store.rows(small.spec_hash))) == 4
        assert len(list(store.rows(big.spec_hash))) == 10
    rows = rows_of(db)
    assert len(rows) == 10
    assert sorted(r["spec_hash"] for r in rows.values()) == sorted(
        [small.spec_hash] * 4 + [big.spec_hash] * 6)


@pytest.mark.parametrize("processes", [False])
def test_dask_executor_in_process(tmp_path, small_spec, rows_of, assert_same_rows, processes):
    """The API's Dask path (threads in this process, for speed) matches serial too."""
    from mpcshare.sweep import dask_executor

    sweep = load_spec(small_spec)
    with Store(tmp_path / "serial.sqlite") as store:
        run_sweep(sweep, store)
    with Store(tmp_path / "dask.sqlite") as store, \
            dask_executor("local", workers=2, processes=processes) as (ex, slots):
        assert slots == 2
        report = run_sweep(sweep, store, ex, max_in_flight=3)
    assert report.run == sweep.n_trials() and report.failed == 0
    assert_same_rows(rows_of(tmp_path / "serial.sqlite"), rows_of(tmp_path / "dask.sqlite"))


def test_dask_executor_connects_to_a_running_scheduler(tmp_path, small_spec, rows_of,
                                                       assert_same_rows):
    from distributed import LocalCluster

    from mpcshare.sweep import dask_executor

    sweep = load_spec(small_spec)
    with Store(tmp_path / "serial.sqlite") as store:
        run_sweep(sweep, store)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                      dashboard_address=None) as cluster:
        with Store(tmp_path / "dask.sqlite") as store, \
                dask_executor(cluster.scheduler_address) as (ex, slots):
            assert slots == 2
            report = run_sweep(sweep, store, ex)
        # The client is closed, the cluster it did not start is left running.
        assert cluster.status.name == "running"
    assert report.run == sweep.n_trials() and report.failed == 0
    assert_same_rows(rows_of(tmp_path / "serial.sqlite"), rows_of(tmp_path / "dask.sqlite"))


def test_an_unreachable_scheduler_is_an_input_error():
    from mpcshare.errors import InputError
    from mpcshare.sweep import dask_executor

    with pytest.raises(InputError) as exc:
        with dask_executor("tcp://127.0.0.1:9", timeout=0.5):
            pass
    assert (exc.value.file, exc.value.key) == ("argument", "--dask")
    assert "cannot connect" in exc.value.message


def test_a_local_cluster_starts_its_workers_quiet():
    """The workers of ``--dask local`` run without the profiler and with slow health checks
    (:data:`SWEEP_WORKER_CONFIG`, what brings Dask to the pool's speed), and the setting does
    not leak into this process's Dask configuration."""
    import dask.config
    import distributed  # noqa: F401  (loads Dask's distributed defaults)

    from mpcshare.sweep.executor import SWEEP_WORKER_CONFIG, dask_executor

    before = {k: dask.config.get(k) for k in SWEEP_WORKER_CONFIG}
    assert before["distributed.worker.profile.enabled"] is True  # Dask's default
    with dask_executor("local", workers=1, processes=True) as (ex, _):
        seen = {k: ex.submit(dask.config.get, k).result(timeout=30) for k in SWEEP_WORKER_CONFIG}
    assert seen == SWEEP_WORKER_CONFIG
    assert {k: dask.config.get(k) for k in SWEEP_WORKER_CONFIG} == before
