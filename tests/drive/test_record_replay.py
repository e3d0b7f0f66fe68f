"""A driven session's recording replays step for step; the CLI's errors are one line."""

from __future__ import annotations

import csv
import json
import math
import os
import subprocess
import sys

import pytest

from mpcshare.cli import main
from mpcshare.drive import (
    ReplaySource,
    Session,
    compare_traces,
    drive_session,
    read_session,
)
from mpcshare.drive.record import session_header, session_scenario
from mpcshare.loop import TRACE_COLUMNS
from mpcshare.runner import SUMMARY_KEYS, trace_csv
from mpcshare.runspec import RunSpec
from mpcshare.scenario import builtin_scenarios, load_scenario

N = 40


def _rows(text):
    return list(csv.DictReader(text.splitlines()))


@pytest.fixture
def session(tmp_path, scripted):
    rec = tmp_path / "session.jsonl"
    out = drive_session("paper-obstacles", scripted, steps=N, record=rec, window=True,
                        realtime=False)
    return rec, out


def test_recording_holds_inputs_trace_and_metadata(session):
    rec, out = session
    s = read_session(rec)
    assert s.header["scenario"] == "paper-obstacles" and s.header["mode"] == "collaborative"
    assert s.header["seed"] == 0 and s.header["T"] == 0.1 and s.header["overrides"] == []
    assert s.header["source"] == "scripted weave"
    # The raw inputs, bit for bit, one per step.
    assert s.steps == N == len(out.result.records)
    assert s.inputs == out.result.inputs
    assert [i.t for i in s.inputs] == [r.t for r in out.result.records]
    # The trace and summary exactly as `run` writes them.
    assert s.trace_csv == trace_csv(out.result)
    assert s.termination == "stopped" == s.summary["termination"]
    assert set(SUMMARY_KEYS) <= set(s.summary)


def test_replay_matches_the_session_step_for_step(session, tmp_path, capsys):
    rec, out = session
    dest = tmp_path / "replay"
    assert main(["replay", str(rec), "--out", str(dest)]) == 0
    io = capsys.readouterr()
    assert "matches the recording step for step" in io.out and io.err == ""
    got = _rows((dest / "trace.csv").read_text())
    want = [{c: str(v) for c, v in row.items()} for row in _rows(trace_csv(out.result))]
    assert len(got) == len(want) == N
    assert list(got[0]) == list(TRACE_COLUMNS)
    # Every column, every step; solve_us is a measured time, not a result of the run.
    for k, (g, w) in enumerate(zip(got, want, strict=True)):
        for c in TRACE_COLUMNS:
            if c != "solve_us":
                assert g[c] == w[c], f"step {k}, column {c}"
    summ = json.loads((dest / "summary.json").read_text())
    assert set(SUMMARY_KEYS) <= set(summ)
    assert summ["termination"] == "stopped" and summ["steps"] == N
    assert summ["final_pose"] == out.summary["final_pose"]
    # The session really moved and turned (so a misaligned replay could not agree).
    xs = [r.x for r in out.result.records]
    ths = [r.theta for r in out.result.records]
    assert xs[-1] - xs[0] > 0.3 and max(ths) - min(ths) > 0.1


def test_replayed_trace_holds_plain_numbers(session, tmp_path):
    # trace.csv is read by other tools (pandas, a spreadsheet): every numeric cell parses.
    rec, _ = session
    dest = tmp_path / "replay"
    assert main(["replay", str(rec), "--out", str(dest)]) == 0
    rows = _rows((dest / "trace.csv").read_text())
    text_cols = {"phase", "solver_status", "fault"}
    for k, row in enumerate(rows):
        for c, v in row.items():
            if c not in text_cols and v != "":
                try:
                    float(v)
                except ValueError:
                    pytest.fail(f"step {k}, column {c}: {v!r} is not a number")


def test_replay_uses_the_recorded_inputs(session, tmp_path, capsys):
    rec, _ = session
    lines = rec.read_text().splitlines()
    step = json.loads(lines[1 + 10])
    assert step["k"] == 10
    step["omega_axis"] = -1.0  # a different stick at step 10
    lines[1 + 10] = json.dumps(step)
    tampered = tmp_path / "tampered.jsonl"
    tampered.write_text("\n".join(lines) + "\n")
    # A replay that differs is an outcome, exit 1 (issue 15).
    assert main(["replay", str(tampered), "--out", str(tmp_path / "t")]) == 1
    err = capsys.readouterr().err
    assert err.startswith("warning: ") and "step 10, column jw" in err
    rows = _rows((tmp_path / "t" / "trace.csv").read_text())
    assert float(rows[10]["jw"]) == -1.0


def test_replay_of_a_run_that_ended_by_itself(tmp_path, capsys):
    # Human alone, straight ahead: the platform falls into the hole B.
    from mpcshare.human import HumanInput

    class Straight:
        def reset(self, rng):
            pass

        def step(self, t, pose):  # neutral at switch-on, then full ahead
            return HumanInput(t=float(t), v_axis=1.0 if t > 0.15 else 0.0, omega_axis=0.0,
                              valid=True)

    rec = tmp_path / "fall.jsonl"
    out = drive_session(RunSpec("paper-obstacles", mode="human"), Straight(), record=rec,
                        window=False, realtime=False)
    assert out.result.termination == "fall" and out.result.hit == "B"
    assert main(["replay", str(rec), "--out", str(tmp_path / "r")]) == 0
    summ = json.loads((tmp_path / "r" / "summary.json").read_text())
    assert summ["termination"] == "fall" and summ["fell"] and summ["hit"] == "B"
    assert summ["steps"] == len(out.result.records)
    assert compare_traces(read_session(rec).trace_csv,
                          (tmp_path / "r" / "trace.csv").read_text()) is None


def test_compare_traces_finds_the_first_difference():
    a = "k,x,solve_us\n0,1.0,5.0\n1,2.0,6.0\n"
    assert compare_traces(a, a.replace("6.0", "9.0")) is None  # solve_us is ignored
    assert compare_traces(a, a.replace("2.0", "2.5")) == \
        "step 1, column x: recorded 2.0, replayed 2.5"
    assert compare_traces(a, "k,x,solve_us\n0,1.0,5.0\n") == "recorded 2 steps, replayed 1"


def test_realtime_pacing_asks_the_clock_for_one_step_per_period(monkeypatch, scripted):
    # The pacing itself is pygame's Clock: the session must ask it for 1/T frames a second,
    # once before the first step and once after each (a fake clock, so a busy machine
    # cannot fail this).
    import pygame

    ticks: list[float] = []

    class FakeClock:
        def tick(self, framerate: float = 0.0) -> int:
            ticks.append(framerate)
            return 0

    monkeypatch.setattr(pygame.time, "Clock", FakeClock)
    out = drive_session("paper-obstacles", scripted, steps=8, window=True, realtime=True)
    assert len(out.result.records) == 8
    assert ticks == [pytest.approx(1.0 / 0.1)] * 9


def test_realtime_pacing_never_runs_faster_than_the_period(scripted):
    # The real clock: load can only lengthen a period, so only the lower bound is checked.
    out = drive_session("paper-obstacles", scripted, steps=8, window=True, realtime=True)
    assert len(out.periods) == 8
    assert out.realtime()["mean_period_s"] >= 0.1 * 0.9


@pytest.mark.parametrize("content,key", [
    ("", "(file)"),
    ("not json\n", "line 1"),
    ('{"format": "something-else"}\n', "format"),
    ('{"format": "mpcshare-session", "format_version": 1, "mode": "human", "seed": 0,'
     ' "T": 0.1, "scenario_doc": {}}\n', "end"),
])
def test_a_bad_recording_is_one_error_line(tmp_path, capsys, content, key):
    f = tmp_path / "bad.jsonl"
    f.write_text(content)
    assert main(["replay", str(f), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"error: {f}: {key}: ")
    assert not (tmp_path / "o" / "trace.csv").exists()


def test_missing_joystick_is_one_error_line(capsys, tmp_path):
    rec = tmp_path / "x.jsonl"
    rc = main(["drive", "paper-obstacles", "--joystick", "99", "--steps", "3",
               "--record", str(rec)])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2
    assert len(err) == 1 and err[0].startswith("error: argument: --joystick: no joystick 99")
    assert not rec.exists()


def test_record_into_a_missing_folder_fails_before_driving(capsys, tmp_path):
    rc = main(["drive", "paper-obstacles", "--keyboard", "--steps", "3",
               "--record", str(tmp_path / "nope" / "x.jsonl")])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "--record: folder" in err[0]


def test_cli_drive_keyboard_headless_records_a_replayable_session(tmp_path, capsys):
    rec = tmp_path / "kb.jsonl"
    assert main(["drive", "paper-obstacles", "--keyboard", "--steps", "5",
                 "--set", "sim.t_max=30", "--record", str(rec)]) == 0
    assert "stopped after 5 steps" in capsys.readouterr().out
    s = read_session(rec)
    assert s.steps == 5 and s.header["source"] == "keyboard"
    assert s.header["overrides"] == ["sim.t_max=30"]
    assert s.header["scenario_doc"]["sim"]["t_max"] == 30
    assert all(i.v_axis == 0.0 and i.omega_axis == 0.0 and i.valid for i in s.inputs)
    assert main(["replay", str(rec), "--out", str(tmp_path / "r")]) == 0
    assert "matches the recording" in capsys.readouterr().out


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="needs Linux's SDL fallbacks")
def test_no_display_is_one_error_line(tmp_path):
    env = {k: v for k, v in os.environ.items()
           if k not in ("SDL_VIDEODRIVER", "DISPLAY", "WAYLAND_DISPLAY")}
    p = subprocess.run([sys.executable, "-m", "mpcshare", "drive", "paper-obstacles",
                        "--keyboard", "--steps", "2"], capture_output=True, text=True,
                       env=env, timeout=60)
    lines = p.stderr.strip().splitlines()
    assert p.returncode == 2, p.stderr
    assert len(lines) == 1 and lines[0].startswith("error: display: (pygame): no display")


@pytest.mark.parametrize("name", sorted(builtin_scenarios()))
def test_the_recorded_scenario_reloads_identically(name, tmp_path):
    # A replay rebuilds the scenario from the recording alone: it must be the same scenario.
    sc = load_scenario(name, ["faults=[{kind = 'joystick_nan', start = 1.0}]"])
    assert math.isinf(sc.faults[0].duration)
    loop = RunSpec(sc).make_loop(human=ReplaySource([]))
    header = json.loads(json.dumps(session_header(loop, name)))
    again = session_scenario(Session(header=header, inputs=[], termination="stopped",
                                     hit=None, trace_csv="", summary={}))
    assert again.model_dump() == sc.model_dump()
