"""One way to run: every entry point builds its loop from a RunSpec and runs it with Loop.run.

So a run, a driven session and its replay write the same summary, bad input is reported the
same way by all of them, and a loaded scenario is treated like a named one.
"""

from __future__ import annotations

import json
import os

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")

import pytest  # noqa: E402

from mpcshare.cli import main  # noqa: E402
from mpcshare.errors import InputError  # noqa: E402
from mpcshare.runner import simulate  # noqa: E402
from mpcshare.runspec import RunSpec  # noqa: E402
from mpcshare.scenario import load_scenario, scenario_to_dict  # noqa: E402

#: A run that a fault ends, with the protective stop on (both once missing from a replay).
FAULTED = ("sim.t_max=8", 'faults=[{kind="scan_stale", start=2.0}]',
           "safety.protective_stop=true")


def _comparable(summary: dict) -> dict:
    """A summary without what measures the computer (wall time, solver times)."""
    s = json.loads(json.dumps(summary))
    s.pop("wall_time_s")
    for k in ("solve_us_median", "solve_us_p99"):
        s["sequencer"].pop(k)
    return s


def test_run_drive_and_replay_write_the_same_summary_in_full(tmp_path, capsys):
    from mpcshare.drive import drive_session

    spec = RunSpec("paper-doorway", overrides=FAULTED)
    rec = tmp_path / "s.jsonl"
    driven = drive_session(spec, None, record=rec, window=False, realtime=False)
    args = [a for o in FAULTED for a in ("--set", o)]
    assert main(["run", "paper-doorway", *args, "--out", str(tmp_path / "run")]) == 0
    assert main(["replay", str(rec), "--out", str(tmp_path / "replay")]) == 0
    assert "matches the recording" in capsys.readouterr().out
    run = json.loads((tmp_path / "run" / "summary.json").read_text())
    replay = json.loads((tmp_path / "replay" / "summary.json").read_text())
    assert run["fault"] == "scan_stale" and run["termination"] == "stopped"
    assert "protective_stops" in run
    assert _comparable(replay) == _comparable(run) == _comparable(driven.summary)


def test_the_result_carries_the_final_state():
    res, summary = simulate("paper-obstacles", "human", 0, ["sim.t_max=3"])
    assert summary["final_pose"] == res.final_pose.tolist()
    assert res.final_state.v == pytest.approx(res.final_state.v)  # a state, not only a pose
    assert res.final_pose.tolist() != [res.records[-1].x, res.records[-1].y,
                                       res.records[-1].theta]  # after the last step


def _error_line(capsys, argv) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    return err[0]


def test_an_unknown_backend_is_the_same_error_for_run_drive_and_replay(tmp_path, capsys):
    run = _error_line(capsys, ["run", "paper-obstacles", "--sequencer", "nosuch",
                               "--out", str(tmp_path / "o")])
    drive = _error_line(capsys, ["drive", "paper-obstacles", "--sequencer", "nosuch",
                                 "--keyboard", "--steps", "1"])
    # A recording whose scenario names the unknown backend.
    from mpcshare.drive import drive_session

    rec = tmp_path / "s.jsonl"
    drive_session(RunSpec("paper-obstacles", overrides=("sim.t_max=0.3",)), None, record=rec,
                  window=False, realtime=False)
    lines = rec.read_text().splitlines()
    head = json.loads(lines[0])
    head["scenario_doc"]["sequencer"]["backend"] = "nosuch"
    rec.write_text("\n".join([json.dumps(head), *lines[1:]]) + "\n")
    replay = _error_line(capsys, ["replay", str(rec), "--out", str(tmp_path / "r")])
    assert run.startswith("error: argument: --sequencer: ")
    assert run == drive
    # One mapping, which names where the backend was given (issue 15): here the recording.
    msg = run.split(": ", 3)[3]
    assert replay == f"error: {rec}: scenario_doc.sequencer.backend: {msg}"


@pytest.mark.parametrize(("spec", "key"), [
    (RunSpec("paper-obstacles", horizon=0), "--horizon"),
    (RunSpec("paper-obstacles", horizon=501), "--horizon"),  # the file's own bound, le=500
    (RunSpec("paper-obstacles", mode="robot"), "--mode"),
    (RunSpec("paper-obstacles", scheme="no-such-scheme"), "--scheme"),
])
def test_arguments_are_validated_by_the_scenario_model(spec, key):
    with pytest.raises(InputError) as e:
        spec.make_loop()
    assert (e.value.file, e.value.key) == ("argument", key)


def test_overrides_of_a_loaded_scenario_are_validated_like_a_files():
    sc = load_scenario("paper-obstacles")
    with pytest.raises(InputError) as e:
        RunSpec(sc, overrides=("sim.T=-1",)).load()
    assert (e.value.file, e.value.key) == ("--set", "sim.T")
    over = ("sim.t_max=7", "human.tremor_amplitude=0.05", "start.1=0.1")
    assert scenario_to_dict(RunSpec(sc, overrides=over).load()) == scenario_to_dict(
        load_scenario("paper-obstacles", over))
    assert RunSpec(sc, overrides=over).load().source == sc.source


def test_backend_and_horizon_reach_the_sequencer():
    sc = RunSpec("paper-obstacles", overrides=("sequencer.horizon=3",), backend="osqp",
                 horizon=5).load()
    assert (sc.sequencer.backend, sc.sequencer.horizon) == ("osqp", 5)  # after the overrides


def test_the_env_turns_the_switch_on_check_off_for_any_scenario():
    pytest.importorskip("gymnasium")
    from mpcshare.gym import SharedControlEnv

    loaded = load_scenario("paper-obstacles")
    assert loaded.safety.switch_on_requires_neutral
    for scenario in ("paper-obstacles", loaded):
        env = SharedControlEnv(scenario)
        assert not env.scenario.safety.switch_on_requires_neutral
        env = SharedControlEnv(scenario, overrides=["safety.switch_on_requires_neutral=true"])
        assert env.scenario.safety.switch_on_requires_neutral
