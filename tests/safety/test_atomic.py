"""Nothing half-written: an interrupted run leaves no output or a complete one.

A real ``mpcshare run`` subprocess is interrupted (SIGINT, SIGKILL) while it runs; a write
that fails midway (the disk fills) is simulated in-process with monkeypatch. Whatever is
left in the output folder must parse completely, and what was there before must survive.
"""

from __future__ import annotations

import csv
import errno
import json
import os
import resource
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from mpcshare.cli import main

# The human drives 0.3 m and stands still: nothing ends the run before t_max. The longest
# run allowed, 3600 s, takes about 22 s of CPU (0.6 ms a step measured), some 10x what it
# has used when it is interrupted (twice a short run's CPU), and it is interrupted, so the
# length costs nothing.
LONG = ["--mode", "human", "--set", "sim.t_max=3600", "--set", "human.route=[[0.3, 0.0]]"]
SHORT = ["--mode", "human", "--set", "sim.t_max=1.0"]


def check_outputs(out: Path) -> dict | None:
    """Parse whatever the run left; None if it left nothing. Fails on a partial file."""
    trace, summary = out / "trace.csv", out / "summary.json"
    if not summary.exists():
        if trace.exists():  # a trace alone must still be whole
            rows = list(csv.DictReader(trace.open()))
            assert rows and all(None not in r and None not in r.values() for r in rows)
        return None
    s = json.loads(summary.read_text())  # whole JSON, or this raises
    assert trace.exists(), "summary.json without trace.csv"
    with trace.open() as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == s["steps"], (len(rows), s["steps"])
    assert all(None not in r and None not in r.values() for r in rows)  # no short row
    assert [int(r["k"]) for r in rows] == list(range(len(rows)))
    return s


# Start `python -m mpcshare` as a terminal would: SIGINT at its default and unblocked. A
# child inherits an ignored signal, and a non-interactive shell ignores SIGINT in what it
# starts with `&` (POSIX), so `(make test &)` gave every child SIG_IGN: Python then installs
# no KeyboardInterrupt handler and the SIGINT did nothing (exit 0 once the run ended, or no
# exit within 60 s). The exec keeps the pid.
_AS_FROM_A_SHELL = ("import os, signal, sys; signal.signal(signal.SIGINT, signal.SIG_DFL); "
                    "signal.pthread_sigmask(signal.SIG_UNBLOCK, [signal.SIGINT]); "
                    "os.execv(sys.executable, [sys.executable, '-m', 'mpcshare', *sys.argv[1:]])")


def _spawn(out: Path, extra: list[str]) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-c", _AS_FROM_A_SHELL, "run", "paper-obstacles", *extra,
         "--out", str(out)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )


def _signal_state(p: subprocess.Popen) -> list[str]:
    """The child's State and Sig* lines of /proc (SigCgt bit 2: Python's SIGINT handler)."""
    try:
        status = Path(f"/proc/{p.pid}/status").read_text().splitlines()
    except OSError:
        return ["(ended)"]
    return [ln for ln in status if ln.startswith(("State", "Sig"))]


def _children_cpu_s() -> float:
    """User + system CPU seconds of this process's ended (waited-for) children."""
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def _wait_for_cpu(p: subprocess.Popen, seconds: float) -> None:
    """Return once the running child ``p`` has used ``seconds`` of CPU (Linux /proc)."""
    tick = os.sysconf("SC_CLK_TCK")
    deadline = time.monotonic() + 300.0  # a hang, not a slow machine: ~4 s on a quiet one
    while time.monotonic() < deadline:
        try:
            fields = Path(f"/proc/{p.pid}/stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            return  # it has ended (the caller's poll() says so)
        if fields[0] == "Z" or (int(fields[11]) + int(fields[12])) / tick >= seconds:
            return
        time.sleep(0.05)
    raise AssertionError(f"the run did not use {seconds:.1f} s of CPU in 300 s")


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGKILL], ids=["SIGINT", "SIGKILL"])
def test_interrupted_run_leaves_nothing_or_a_whole_output(tmp_path, sig):
    fresh, reused = tmp_path / "fresh", tmp_path / "reused"
    # A complete earlier run in `reused` (a subprocess, its CPU time measured: start-up is
    # what the interrupt below must come after, so that it lands in the loop, not in the
    # imports).
    cpu0 = _children_cpu_s()
    p = _spawn(reused, SHORT)
    p.communicate(timeout=120)
    startup = _children_cpu_s() - cpu0
    assert p.returncode == 0 and check_outputs(reused) is not None
    before = {p.name: p.read_bytes() for p in reused.iterdir()}
    procs = [_spawn(fresh, LONG), _spawn(reused, LONG)]
    for p in procs:
        # CPU, not wall time: the same point of the child's work on any load.
        _wait_for_cpu(p, 2 * startup + 0.2)
    states = []
    for p in procs:
        assert p.poll() is None, "the run ended before it was interrupted: make it longer"
        states.append(_signal_state(p))  # how it stood towards the signal, for a failure
        p.send_signal(sig)
    for p, state in zip(procs, states, strict=True):
        try:
            _, err = p.communicate(timeout=60)
        except subprocess.TimeoutExpired:
            p.kill()
            raise AssertionError(f"no exit 60 s after the signal; before it: {state}") from None
        if sig == signal.SIGINT:
            # 130, or death by SIGINT: when the interrupt lands in main()'s lazy imports,
            # CPython kills itself with SIGINT at exit although main() caught it (strace:
            # one SIGINT in, "error: interrupted" written, then kill(self, SIGINT)).
            assert p.returncode in (130, -signal.SIGINT), (p.returncode, err, state)
            assert err == "error: interrupted\n", err
        else:
            assert p.returncode == -signal.SIGKILL
    assert check_outputs(fresh) is None
    assert {p.name: p.read_bytes() for p in reused.iterdir()
            if not p.name.startswith(".")} == before
    if sig == signal.SIGINT:  # an orderly stop also removes its temporary files
        leftovers = [p.name for d in (fresh, reused) if d.exists() for p in d.iterdir()
                     if p.name.startswith(".")]
        assert leftovers == []


def test_a_run_interrupted_at_any_moment_leaves_a_parseable_output(tmp_path):
    # Kill short runs at moments spread over their whole life, end and writes included.
    run = ["--mode", "human", "--set", "sim.t_max=20", "--set", "human.route=[[0.3, 0.0]]"]
    t0 = time.perf_counter()
    p = _spawn(tmp_path / "whole", run)
    p.communicate(timeout=120)
    life = time.perf_counter() - t0
    assert p.returncode == 0 and check_outputs(tmp_path / "whole") is not None
    fracs = (0.7, 0.85, 0.95, 1.0, 1.05, 1.1)
    procs = [_spawn(tmp_path / f"k{i}", run) for i in range(len(fracs))]
    t0 = time.perf_counter()
    for p, frac in zip(procs, fracs, strict=True):
        time.sleep(max(0.0, t0 + life * frac - time.perf_counter()))
        p.kill()
    for i, p in enumerate(procs):
        p.communicate(timeout=60)
        check_outputs(tmp_path / f"k{i}")


NON_NUMERIC = {"phase", "solver_status", "fault"}


def test_trace_values_parse_as_numbers(tmp_path):
    out = tmp_path / "o"
    assert main(["run", "paper-obstacles", *SHORT, "--out", str(out)]) == 0
    with (out / "trace.csv").open() as f:
        rows = list(csv.DictReader(f))
    bad = {(k, v) for r in rows for k, v in r.items() if k not in NON_NUMERIC
           and not _is_number(v)}
    assert not bad, sorted(bad)[:5]


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def test_outputs_get_the_usual_file_mode(tmp_path):
    out = tmp_path / "o"
    assert main(["run", "paper-obstacles", *SHORT, "--out", str(out)]) == 0
    umask = os.umask(0)
    os.umask(umask)
    plain = tmp_path / "plain"
    plain.write_text("x")
    for name in ("trace.csv", "summary.json"):
        assert (out / name).stat().st_mode & 0o777 == plain.stat().st_mode & 0o777 == (
            0o666 & ~umask)


def _res_and_summary(t_max: float):
    from mpcshare.runner import simulate

    res, summary = simulate("paper-obstacles", "human", 0, [f"sim.t_max={t_max}"])
    return res, summary


class _DiskFull:
    """``os.fdopen`` whose files accept half of what is written, then raise ENOSPC."""

    def __init__(self, real, fail_on: str):
        self.real, self.fail_on = real, fail_on

    def __call__(self, fd, *args, **kwargs):
        f = self.real(fd, *args, **kwargs)
        name = os.readlink(f"/proc/self/fd/{fd}") if os.path.exists("/proc/self/fd") else ""
        if self.fail_on not in Path(name).name:
            return f
        write = f.write

        def half_then_fail(text):
            write(text[: len(text) // 2])
            f.flush()
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

        f.write = half_then_fail
        return f


@pytest.mark.parametrize("target", ["trace.csv", "summary.json"])
def test_a_write_failing_midway_leaves_the_previous_file_intact(tmp_path, monkeypatch, target):
    from mpcshare import atomic, runner

    out = tmp_path / "o"
    res, summary = _res_and_summary(1.0)
    runner.write_outputs(out, res, summary)
    before = (out / target).read_bytes()
    res2, summary2 = _res_and_summary(2.0)
    monkeypatch.setattr(atomic.os, "fdopen", _DiskFull(os.fdopen, f".{target}."))
    with pytest.raises(OSError):
        runner.write_outputs(out, res2, summary2)
    monkeypatch.undo()
    assert (out / target).read_bytes() == before
    assert [p.name for p in out.iterdir() if p.name.startswith(".")] == []  # no debris


def test_a_failed_summary_write_does_not_leave_a_mismatched_pair(tmp_path, monkeypatch):
    from mpcshare import atomic, runner

    out = tmp_path / "o"
    runner.write_outputs(out, *_res_and_summary(1.0))
    res2, summary2 = _res_and_summary(2.0)
    monkeypatch.setattr(atomic.os, "fdopen", _DiskFull(os.fdopen, ".summary.json."))
    with pytest.raises(OSError):
        runner.write_outputs(out, res2, summary2)
    monkeypatch.undo()
    check_outputs(out)


def test_disk_full_is_one_error_line(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(os, "fdopen", _DiskFull(os.fdopen, ".trace.csv."))
    rc = main(["run", "paper-obstacles", *SHORT, "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert rc == 2 and err.startswith("error: ") and err.count("\n") == 1
