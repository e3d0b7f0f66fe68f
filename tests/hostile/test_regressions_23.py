"""One named regression test per defect of issue 23 (the newer commands), and its rough edges.

Each reproduces the defect as the issue describes it and checks the contract: exit 2 with one
``error: FILE: KEY: message`` line before any long work, or the documented outcome. Every test
here failed on main before its fix (each docstring says how it failed there). Cases that
could exhaust memory or hang on a broken build run bounded in memory and time
(``cli.capped``, :func:`conftest.capped`).
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import re
import stat
import sys
from pathlib import Path

import numpy as np
import pytest

from mpcshare.cli import COMMANDS, build_parser, main

README = Path(__file__).resolve().parents[2] / "README.md"
SHORT = ["--set", "sim.t_max=0.3"]


class _Terminal(io.StringIO):
    """A stderr that says it is a terminal (progress bars draw on it)."""

    def isatty(self) -> bool:
        return True


def _bag(tmp_path: Path, n: int = 12) -> Path:
    from mpcshare.bench.recordings import synthetic_recording
    from mpcshare.world.recordings import write_bag

    scans, poses = synthetic_recording(n)
    return write_bag(tmp_path / "rec.bag", scans, poses)


def _subparser(*names: str):
    p = build_parser()
    for name in names:
        sub = next(a for a in p._actions if a.__class__.__name__ == "_SubParsersAction")
        p = sub.choices[name]
    return p


# -- 1. ros node without a master ----------------------------------------------------------------

@pytest.mark.parametrize("argv, start", [
    (["nope.toml"], "error: nope.toml: (file): no such file"),
    (["--set", "sim.tmax=1"], "error: --set: sim.tmax: unknown key"),
    (["--scheme", "nope"], "error: argument: --scheme: unknown scheme 'nope'"),
    (["paper-doorway", "--set", "obstacles.nope.width=1"], "error: --set: obstacles.nope"),
])
def test_defect_01_ros_node_checks_its_arguments_before_ros(cli, argv, start, monkeypatch):
    """Arguments first: before rospy is imported and before the master is asked.

    On main the node imported rospy and called ``init_node`` first: without ROS installed
    the line was "rospy: (import): ROS 1 is not installed" whatever the arguments; with ROS
    and no master it waited for ever.
    """
    import mpcshare.ros.node as node

    def no_ros():  # the arguments must fail before this is reached
        raise AssertionError("rospy imported before the arguments were checked")

    monkeypatch.setattr(node, "import_rospy", no_ros)
    r = cli.call(["ros", "node", *argv])
    assert r.rc == 2, r.err
    assert r.error_line().startswith(start), r.err


def test_defect_01_ros_node_without_a_master_is_one_line_naming_it(cli, monkeypatch):
    """No master at ROS_MASTER_URI: one line naming it, at once with ``--master-wait 0``.

    rospy is replaced by a stand-in whose ``init_node`` fails the test: the master is asked
    (over XML-RPC, on a loopback port nothing listens on) before rospy would register. On
    main ``--master-wait`` did not exist (an argparse error line), and rospy's ``init_node``
    retried for ever.
    """
    import types

    import mpcshare.ros.node as node
    from mpcshare.ros.master import free_port

    fake = types.SimpleNamespace(ROSInitException=RuntimeError,
                                 init_node=lambda *a, **k: pytest.fail("init_node called"))
    monkeypatch.setattr(node, "import_rospy", lambda: fake)
    uri = f"http://127.0.0.1:{free_port()}"
    monkeypatch.setenv("ROS_MASTER_URI", uri)
    r = cli.call(["ros", "node", "--master-wait", "0"])
    assert r.rc == 2, r.err
    line = r.error_line()
    assert line.startswith("error: ROS_MASTER_URI: (master): no ROS master answers at "
                           f"{uri}"), line
    r = cli.call(["ros", "node", "--master-wait", "-1"])
    assert r.rc == 2 and "--master-wait" in r.error_line()


# -- 2. special files and oversized inputs: refused before reading -------------------------------

def _special(tmp_path: Path, kind: str) -> Path:
    """A path of one kind that no reader may read: a device, a FIFO, a socket."""
    if kind == "device":
        return Path("/dev/zero")
    p = tmp_path / kind
    if kind == "fifo":
        os.mkfifo(p)
    else:
        import socket

        s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        s.bind(str(p))  # left bound: the path is a socket for the test's life
        _SOCKETS.append(s)
    return p


_SOCKETS: list = []


def _guarded(argv: list, seconds: float = 30.0) -> tuple[int, str]:
    """``mpcshare ARGV`` in this process, a hang cut by an alarm: for FIFOs and sockets,
    which cannot exhaust memory (a device can: those go through ``cli.capped``, which
    bounds the memory too)."""
    import signal

    def alarm(signum, frame):
        raise TimeoutError(f"{argv[0]} still blocked after {seconds} s")

    old = signal.signal(signal.SIGALRM, alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    err = io.StringIO()
    try:
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            rc = main([str(a) for a in argv])
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)
    return rc, err.getvalue()


def _timed(cli, argv: list) -> tuple[int, str]:
    """``mpcshare ARGV`` bounded in memory and time (``cli.capped``): (exit code, stderr)."""
    r = cli.capped(argv)
    return r.rc, r.err


def _call_for(cli, kind: str, argv: list) -> tuple[int, str]:
    return _timed(cli, argv) if kind == "device" else _guarded(argv)


@pytest.mark.parametrize("kind, what", [("device", "a character device"),
                                        ("fifo", "a FIFO"), ("socket", "a socket")])
@pytest.mark.parametrize("verb", ["run", "replay", "run-map", "sweep"])
def test_defect_02_special_files_are_refused_unread(cli, tmp_path, kind, what, verb):
    """On main a FIFO blocked for ever (run, replay, a map's YAML, a sweep spec) and replay
    read /dev/zero without limit; now one line naming what the path is, at once."""
    bad = _special(tmp_path, kind)
    out = tmp_path / "o"
    argv = {"run": ["run", bad, "--out", out],
            "replay": ["replay", bad, "--out", out],
            "sweep": ["sweep", bad, "--store", tmp_path / "s.sqlite"]}.get(verb)
    if verb == "run-map":
        sc = tmp_path / "sc.toml"
        sc.write_text('name = "m"\nstart = [0.0, 0.0, 0.0]\ngoal = [1.0, 0.0, 0.0]\n'
                      f'[[obstacles]]\nid = "m"\ntype = "map"\nyaml = "{bad}"\n')
        argv = ["run", sc, "--out", out]
    rc, err = _call_for(cli, kind, argv)
    assert rc == 2, err
    (line,) = err.splitlines()
    assert line.startswith("error: ") and f"is {what}" in line and "refused unread" in line, line


@pytest.mark.parametrize("kind, what", [("device", "a character device"),
                                        ("fifo", "a FIFO"), ("socket", "a socket")])
@pytest.mark.parametrize("verb", ["assess", "map"])
def test_defect_02_recordings_that_are_special_files_are_refused_unread(cli, tmp_path, kind,
                                                                        what, verb):
    """On main ``assess``/``map`` read /dev/zero without limit (8-12 GB in 15 s) and a FIFO
    blocked for ever."""
    bad = _special(tmp_path, kind)
    out = tmp_path / ("o" if verb == "assess" else "m.yaml")
    rc, err = _call_for(cli, kind, [verb, bad, "--out", out])
    assert rc == 2, err
    (line,) = err.splitlines()
    assert line.startswith(f"error: {bad}: (file): is {what}"), line


def test_defect_02_a_ros2_bag_with_a_special_storage_file_is_refused(tmp_path):
    """A ROS 2 bag folder whose storage file is a FIFO: refused before rosbags opens it."""
    from mpcshare.bench.recordings import synthetic_recording
    from mpcshare.world.recordings import write_bag

    scans, poses = synthetic_recording(4)
    bag = write_bag(tmp_path / "r2", scans, poses, version=2)
    (db,) = [f for f in bag.iterdir() if f.suffix in (".db3", ".mcap")]
    db.unlink()
    os.mkfifo(db)
    rc, err = _guarded(["assess", bag, "--out", tmp_path / "o"])
    assert rc == 2, err
    (line,) = err.splitlines()
    assert line.startswith(f"error: {db}: (file): is a FIFO"), line


@pytest.mark.parametrize("name, size, gz", [("big.bag", 2 << 30, False),
                                             ("big.log", 256 << 20, False),
                                             ("big.log.gz", 64 << 20, True)])
def test_defect_02_oversized_recordings_are_refused_by_their_size(cli, tmp_path, name, size, gz):
    """Sparse files one byte above their format's bound: refused by the size, unread."""
    big = tmp_path / name
    with open(big, "wb") as f:
        f.write(b"\x1f\x8b" if gz else b"#ROSBAG V2.0\n" if name.endswith(".bag") else b"F")
        f.truncate(size + 1)
    rc, err = _timed(cli, ["assess", big, "--out", tmp_path / "o"])
    assert rc == 2, err
    (line,) = err.splitlines()
    assert line.startswith(f"error: {big}: (file): ") and "larger than" in line, line


def test_defect_02_a_gzip_bomb_is_refused_by_what_it_decompresses_to(tmp_path, monkeypatch):
    """A small .gz that inflates beyond a CARMEN log's bound is refused by what it inflates
    to. The bound is lowered to 1 MiB here (the mechanism is the same at 256 MiB): on main
    any .gz was inflated whole into memory."""
    import gzip

    import mpcshare.inputs as inputs

    monkeypatch.setitem(inputs.LIMITS, "carmen", 1 << 20)
    bomb = tmp_path / "bomb.log.gz"
    with gzip.open(bomb, "wb", compresslevel=9) as g:
        g.write((b"# " + b"0" * 4094 + b"\n") * 600)  # 2.4 MiB of text
    assert bomb.stat().st_size < 64 << 10
    rc, err = _guarded(["map", bomb, "--out", tmp_path / "m.yaml"])
    assert rc == 2, err
    (line,) = err.splitlines()
    assert line.startswith(f"error: {bomb}: (gzip): decompresses to more than"), line


@pytest.mark.parametrize("verb, name, size", [
    ("run", "big.toml", 4 << 20), ("replay", "big.jsonl", 256 << 20)])
def test_defect_02_oversized_inputs_are_refused_by_their_size(cli, tmp_path, verb, name, size):
    """A sparse file one byte above its format's bound (LIMITS) is refused unread: on main
    replay read the whole of any session file."""
    from mpcshare.inputs import LIMITS

    big = tmp_path / name
    with open(big, "wb") as f:
        f.truncate(size + 1)
    assert size in LIMITS.values()
    rc, err = _timed(cli, [verb, big, "--out", tmp_path / "o"])
    assert rc == 2, err
    (line,) = err.splitlines()
    assert line.startswith(f"error: {big}: (file): ") and "larger than" in line, line


def test_defect_02_the_readme_states_every_bound():
    """Each format's bound (mpcshare.inputs.LIMITS) is in the README's table, as it says it."""
    from mpcshare.inputs import LIMITS, describe_size
    from mpcshare.world.recordings.carmen import MAX_BEAMS

    text = README.read_text(encoding="utf-8")
    table = text[text.index("| input | at most |"):]
    table = table[:table.index("\n\n")]
    for fmt, n in LIMITS.items():
        assert describe_size(n) in table, (fmt, describe_size(n))
    assert f"{MAX_BEAMS:,}".replace(",", " ") in table


# -- 3. generate --count: bounded, checked before any work ---------------------------------------

@pytest.mark.parametrize("count", ["100000000", "100000000000", "10001", "0"])
def test_defect_03_generate_count_is_bounded_before_any_work(cli, tmp_path, count):
    """On main 10^8 grew past 1.4 GB with no output, 10^11 ended in an OverflowError."""
    rc, err = _timed(cli, ["generate", "field", "--count", count, "--out", tmp_path / "g"])
    assert rc == 2, err
    (line,) = err.splitlines()
    assert line.startswith("error: argument: --count: must be in [1, 10000]"), line
    assert not (tmp_path / "g").exists()


# -- 4. the paper sequencer's flags under the predictive scheme ---------------------------------

@pytest.mark.parametrize("flag, value", [("--horizon", "40"), ("--sequencer", "osqp")])
def test_defect_04_paper_sequencer_flags_are_refused_under_predictive(cli, tmp_path, flag,
                                                                      value):
    """``run --scheme predictive --horizon 40`` changed nothing but summary.json on main.

    Refused now, naming the key that sets the predictive sequencer; the same flags still
    mean what they say for the paper scheme and for the agents alone.
    """
    r = cli.run("paper-obstacles", "--scheme", "predictive", flag, value, *SHORT,
                "--out", tmp_path / "o")
    assert r.rc == 2, r.err
    line = r.error_line()
    assert line.startswith(f"error: argument: {flag}: the predictive scheme"), line
    assert "--set predictive." in line
    assert not (tmp_path / "o").exists()
    for extra in (["--scheme", "paper"], ["--scheme", "predictive", "--mode", "human"]):
        r = cli.run("paper-obstacles", *extra, flag, value, *SHORT, "--out", tmp_path / "p")
        assert r.rc == 0, r.err


def test_defect_04_summary_reports_the_solver_that_ran(cli, tmp_path):
    """A predictive run said ``backend: riccati, horizon: 1`` on main (the unused one)."""
    r = cli.run("paper-obstacles", "--scheme", "predictive", *SHORT,
                "--set", "predictive.horizon=12", "--out", tmp_path / "o")
    assert r.rc == 0, r.err
    seq = json.loads((tmp_path / "o" / "summary.json").read_text())["sequencer"]
    assert seq["backend"] == "predictive:sqp+daqp" and seq["horizon"] == 12, seq
    r = cli.run("paper-obstacles", "--sequencer", "osqp", "--horizon", "5", *SHORT,
                "--out", tmp_path / "p")
    seq = json.loads((tmp_path / "p" / "summary.json").read_text())["sequencer"]
    assert seq["backend"] == "osqp" and seq["horizon"] == 5, seq


def test_defect_04_assess_refuses_them_and_reports_the_solver_too(cli, tmp_path):
    """The same for ``assess``: on main a predictive assessment said riccati, M = 1."""
    bag = _bag(tmp_path, 6)
    r = cli.call(["assess", bag, "--scheme", "predictive", "--horizon", "40", "--no-figure",
                  "--out", tmp_path / "o"])
    assert r.rc == 2 and "--horizon: the predictive scheme" in r.error_line()
    r = cli.call(["assess", bag, "--scheme", "predictive", "--no-figure",
                  "--out", tmp_path / "o"])
    assert r.rc == 0, r.err
    seq = json.loads((tmp_path / "o" / "summary.json").read_text())["sequencer"]
    assert seq["backend"].startswith("predictive:") and seq["horizon"] == 25, seq


# -- 5. --odom /tf on a bag without /tf ------------------------------------------------------------

@pytest.mark.parametrize("verb", ["assess", "map"])
def test_defect_05_odom_tf_on_a_bag_without_tf_names_the_missing_topic(cli, tmp_path, verb):
    """On main: exit 0, every pose (0, 0, 0), pose_source none, "(motion between poses)"."""
    bag = _bag(tmp_path)  # poses on /odom, no /tf
    out = tmp_path / ("o" if verb == "assess" else "m.yaml")
    r = cli.call([verb, bag, "--odom", "/tf", "--out", out])
    assert r.rc == 2, r.out
    line = r.error_line()
    assert line.startswith(f"error: {bag}: --odom: no topic '/tf' in the bag (topics: "), line
    assert "/odom (nav_msgs/msg/Odometry)" in line
    assert not out.exists()


def test_defect_05_odom_tf_still_reads_a_bag_with_tf(cli, tmp_path):
    """The same flag on a bag whose poses are on /tf: read from there (the fix refuses only
    the missing topic)."""
    from mpcshare.bench.recordings import synthetic_recording
    from mpcshare.world.recordings import read_recording, write_bag

    scans, poses = synthetic_recording(6)
    bag = write_bag(tmp_path / "tf.bag", scans, poses, odom_topic=None, mount=(0.2, 0.0, 0.0))
    rec = read_recording(bag, odom="/tf")
    assert rec.pose_source == "tf"
    np.testing.assert_allclose(rec.poses[:, :2], poses[:, :2], atol=1e-6)
    dth = np.angle(np.exp(1j * (rec.poses[:, 2] - poses[:, 2])))  # headings come wrapped
    np.testing.assert_allclose(dth, 0.0, atol=1e-6)


# -- 6. map --out: checked before the mapping, its folder made ----------------------------------

def test_defect_06_map_out_is_checked_before_the_mapping(cli, tmp_path, monkeypatch):
    """On main a target that cannot be written failed only after 2.5-9.7 s of mapping.

    ``build_map`` is replaced by one that fails the test: each target is refused first. (A
    read-only folder is the harness's case, on a read-only mount: root writes anywhere else.)
    """
    import mpcshare.world.mapping as mapping

    bag = _bag(tmp_path)
    (tmp_path / "taken.pgm").mkdir()  # where the image beside taken.yaml would go
    (tmp_path / "dir.yaml").mkdir()
    monkeypatch.setattr(mapping, "build_map", lambda *a, **k: pytest.fail("mapped first"))
    for out in (tmp_path / "taken.yaml", tmp_path / "dir.yaml", bag / "m.yaml", ""):
        r = cli.call(["map", bag, "--out", out])
        assert r.rc == 2, r.err
        assert ": --out: " in r.error_line(), r.err


def test_defect_06_map_makes_a_missing_folder_as_run_does(cli, tmp_path):
    """On main ``map --out new/folder/m.yaml`` failed (after the mapping): no such folder."""
    from mpcshare.world.maps import load_map

    bag = _bag(tmp_path)
    out = tmp_path / "new" / "folder" / "m.yaml"
    r = cli.call(["map", bag, "--out", out])
    assert r.rc == 0, r.err
    assert load_map(out).width > 0 and out.with_suffix(".pgm").is_file()


# -- 7. progress ---------------------------------------------------------------------------------

def test_defect_07_run_animate_shows_progress_on_a_terminal(tmp_path):
    """On main ``run --animate`` drew no bar, neither for the run nor for the GIF's frames."""
    err = _Terminal()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        rc = main(["run", "paper-obstacles", "--set", "sim.t_max=0.4", "--animate",
                   "--out", str(tmp_path / "o")])
    assert rc == 0, err.getvalue()
    text = err.getvalue()
    assert re.search(r"run: .*\d+/\d+ \[", text), text
    assert re.search(r"run\.gif: .*\d+/\d+ \[", text), text
    assert (tmp_path / "o" / "run.gif").is_file()


def test_defect_07_generate_prints_each_scene_as_it_is_written(tmp_path, monkeypatch):
    """On main every line came after the last scene: nothing until the end when piped."""
    import mpcshare.sweep.scenes as scenes

    events: list[str] = []
    real = scenes.generate

    def generate(*a, **k):
        events.append("drawn")
        return real(*a, **k)

    class Out(io.StringIO):
        def write(self, s):
            if s.strip():
                events.append("printed")
            return super().write(s)

    monkeypatch.setattr(scenes, "generate", generate)
    with contextlib.redirect_stdout(Out()):
        assert main(["generate", "field", "--count", "3", "--out", str(tmp_path)]) == 0
    assert events == ["drawn", "printed"] * 3, events


# -- 8. one set of limits for a map's resolution ------------------------------------------------

@pytest.mark.parametrize("res", ["1e9", "100.5", "0.0009", "nan", "0"])
def test_defect_08_map_resolution_has_the_loaders_limits(cli, tmp_path, res):
    """On main ``map --resolution 1e9`` wrote a map that the scenario loader then refused."""
    r = cli.call(["map", _bag(tmp_path), "--out", tmp_path / "m.yaml", "--resolution", res])
    assert r.rc == 2, r.err
    assert r.error_line().startswith("error: argument: --resolution: must be in [0.001, 100]")
    assert not (tmp_path / "m.yaml").exists()


def test_defect_08_a_map_at_the_limit_loads_in_a_scenario(cli, tmp_path):
    """The largest resolution allowed writes a map that a scenario reads back."""
    from mpcshare.scenario import load_scenario

    r = cli.call(["map", _bag(tmp_path), "--out", tmp_path / "m.yaml", "--resolution", "100"])
    assert r.rc == 0, r.err
    sc = tmp_path / "sc.toml"
    sc.write_text('name = "m"\nstart = [0.0, 0.0, 0.0]\ngoal = [1.0, 0.0, 0.0]\n'
                  '[[obstacles]]\nid = "m"\ntype = "map"\nyaml = "m.yaml"\n')
    assert load_scenario(sc).build_world().grids["m"].resolution == 100.0


# -- 9. a long legal output name -----------------------------------------------------------------

@pytest.mark.parametrize("length", [245, 250, 255])
def test_defect_09_map_out_with_a_long_legal_name(cli, tmp_path, length):
    """On main a 245-255-byte name failed after the work: the temporary name was longer."""
    name = "m" * (length - len(".yaml")) + ".yaml"
    out = tmp_path / name
    r = cli.call(["map", _bag(tmp_path), "--out", out])
    assert r.rc == 0, r.err
    assert out.is_file() and out.with_suffix(".pgm").is_file()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


def test_defect_09_every_writer_bounds_its_temporary_name(tmp_path):
    """The one temporary-file maker serves every writer: a 255-byte target, a UTF-8 one."""
    from mpcshare.atomic import atomic_write_files, atomic_write_text

    for name in ("t" * 255, "é" * 126 + ".jk"):  # 255 bytes, two-byte characters
        atomic_write_text(tmp_path / name, "x\n")
        assert (tmp_path / name).read_text() == "x\n"
    atomic_write_files([(tmp_path / ("a" * 250 + ".csv"), "1\n"),
                        (tmp_path / ("s" * 250 + ".json"), "{}\n")])
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


# -- 10. output modes follow the umask -----------------------------------------------------------

def test_defect_10_assess_png_follows_the_umask(cli, tmp_path):
    """On main assess.png was 0600 (mkstemp's mode) while the other outputs were 0644 (run.gif
    is written through the same atomic.temp_beside)."""
    old = os.umask(0o022)
    try:
        r = cli.call(["assess", _bag(tmp_path, 6), "--out", tmp_path / "a"])
        assert r.rc == 0, r.err
        for f in ("assess.png", "trace.csv", "summary.json"):
            assert stat.S_IMODE((tmp_path / "a" / f).stat().st_mode) == 0o644, f
    finally:
        os.umask(old)


# -- 11. would_hit: the recorded motion held straight, whatever the scheme ----------------------

def test_defect_11_would_hit_does_not_depend_on_the_scheme(tmp_path):
    """On main the predictive scheme's arc replaced the straight corridor (0.486 vs 0.418 on
    the SENA bag; here 14 of 40 scans with the paper scheme, 0 with the predictive one)."""
    from mpcshare.assess import assess
    from mpcshare.bench.recordings import synthetic_recording
    from mpcshare.runspec import RunSpec
    from mpcshare.world.recordings import Recording

    scans, poses = synthetic_recording(40)
    rec = Recording(source="synthetic", format="ros1", scans=scans, poses=np.asarray(poses),
                    pose_source="odometry")
    cols = {}
    for scheme in ("paper", "predictive", "paper-stick"):
        loop = RunSpec("paper-doorway", scheme=scheme,
                       overrides=("mediator.lookahead=1.5",)).make_loop()  # the room: 6 x 4 m
        res = assess(rec, loop, scheme=scheme)
        cols[scheme] = (res.column("would_hit"), res.column("ttc_s"), res.column("d_h"))
    hit, ttc, _ = cols["paper"]
    assert 0 < hit.sum() < len(hit)  # the check can tell
    for scheme in ("predictive", "paper-stick"):
        np.testing.assert_array_equal(cols[scheme][0], hit)
        np.testing.assert_array_equal(cols[scheme][1], ttc)
    # The predictive mediator's own d_h (along its arc) does differ: the column still says it.
    assert not np.array_equal(cols["predictive"][2], cols["paper"][2])


# -- 12. scenarios --keys --schemes ---------------------------------------------------------------

def test_defect_12_scenarios_refuses_two_lists_at_once(cli):
    """On main ``scenarios --keys --schemes`` printed only the schemes, without complaint."""
    r = cli.call(["scenarios", "--keys", "--schemes"])
    assert r.rc == 2 and r.out == ""
    assert "not allowed with" in r.error_line()


# -- 13. a CARMEN laser line with far more values than it declares -------------------------------

def _carmen(tmp_path: Path, extra: str) -> Path:
    from mpcshare.bench.recordings import synthetic_recording
    from mpcshare.world.recordings import carmen_text

    scans, poses = synthetic_recording(3)
    log = tmp_path / "rec.log"
    log.write_text(carmen_text(scans, poses) + extra)
    return log


@pytest.mark.parametrize("values, want", [
    (3_000_000, "longer than"),  # a tenth of the line (2.6 GB on main, one "scan")
    (1000, "declares 180 ranges but has"),  # short enough to split, still not a FLASER
])
def test_defect_13_a_laser_line_with_too_many_values_is_refused(tmp_path, values, want):
    """On main ``FLASER 180`` followed by 30 million values was accepted as one scan."""
    line = "FLASER 180 " + " ".join(["1.0"] * values) + " 0 0 0 0 0 0 1.0 host 1.0\n"
    log = _carmen(tmp_path, line)
    rc, err = _guarded(["map", log, "--out", tmp_path / "m.yaml"])
    assert rc == 2, err
    (line,) = err.splitlines()
    assert line.startswith(f"error: {log}: line ") and want in line, line


def test_defect_13_declared_beam_counts_are_bounded(tmp_path):
    """A count no scanner has (10^9 beams) is refused by itself, before any range is read."""
    log = _carmen(tmp_path, "FLASER 1000000000 1 2 3\n")
    rc, err = _guarded(["assess", log, "--out", tmp_path / "o"])
    assert rc == 2, err
    assert "declares 1000000000 ranges (a laser line has 1 to 65536)" in err


# -- 14. words ------------------------------------------------------------------------------------

def test_defect_14_readme_names_only_commands_that_exist():
    """The README's ROS table pointed to ``mpcshare schemes``, which does not exist."""
    text = README.read_text(encoding="utf-8")
    named = set(re.findall(r"`mpcshare ([a-z][a-z0-9-]*)", text))
    assert named and named <= set(COMMANDS), named - set(COMMANDS)


def test_defect_14_bench_only_help_lists_every_section(cli):
    """``bench --only``'s help omitted ``recordings``, which its error lists."""
    from mpcshare.bench import SECTIONS

    help_text = _subparser("bench").format_help()
    for s in SECTIONS:
        assert s in help_text, s
    r = cli.call(["bench", "--only", "nope"])
    assert r.rc == 2 and all(s in r.err for s in SECTIONS)


@pytest.mark.parametrize("key, said", [
    ("obstacles.door.width=-1", "obstacles.door.width"),
    ("obstacles.0.width=-1", "obstacles.0.width"),
])
def test_defect_14_set_error_names_the_obstacle_as_typed(cli, tmp_path, key, said):
    """On main ``--set obstacles.door.width=-1`` was reported as ``obstacles.0.width``."""
    r = cli.run("paper-doorway", "--set", key, "--out", tmp_path / "o")
    assert r.rc == 2
    assert r.error_line().startswith(f"error: --set: {said}: "), r.err
    from mpcshare.errors import InputError
    from mpcshare.runspec import RunSpec
    from mpcshare.scenario import load_scenario

    with pytest.raises(InputError) as e:  # a loaded scenario with overrides: the same key
        RunSpec(load_scenario("paper-doorway"), overrides=(key,)).load()
    assert e.value.key == said


# -- rough edges ---------------------------------------------------------------------------------

def _options(parser, where=()):
    for a in parser._actions:
        if a.__class__.__name__ == "_SubParsersAction":
            for name, sp in a.choices.items():
                yield from _options(sp, (*where, name))
        elif a.help not in (None, "==SUPPRESS==") or a.option_strings:
            yield where, a


def test_rough_every_option_says_its_default():
    """On main ``--mode``, ``--seed``, ``--horizon``, ``generate --seed`` gave none."""
    missing = []
    for where, a in _options(build_parser()):
        if a.dest in ("help", "version") or a.help == "==SUPPRESS==" or a.required:
            continue
        if not a.option_strings and a.nargs != "?":
            continue  # a required positional has no default to say
        if a.nargs == 0 and a.const is True:
            continue  # a switch: off unless given
        if "default" not in (a.help or ""):
            missing.append(" ".join((*where, a.option_strings[-1] if a.option_strings
                                     else a.dest)))
    assert not missing, missing


def test_rough_top_level_help_is_plain_text(cli):
    """On main ``mpcshare --help`` showed a literal ````mpcshare````."""
    text = build_parser().format_help()
    assert "``" not in text and "mpcshare COMMAND --help" in text


def test_rough_run_line_names_the_scheme(cli, tmp_path):
    """On main the summary line said ``[collaborative, seed 0]``: which scheme ran?"""
    r = cli.run("paper-obstacles", *SHORT, "--out", tmp_path / "o")
    assert r.out.startswith("paper-obstacles [collaborative, paper scheme, seed 0]: "), r.out
    r = cli.run("paper-obstacles", "--scheme", "predictive", *SHORT, "--out", tmp_path / "o")
    assert "[collaborative, predictive scheme, seed 0]" in r.out, r.out


def test_rough_gif_is_framed_on_the_scene_with_a_legend(tmp_path):
    """On main the frame was the path's: the doorway's walls (y up to 1.8 m) fell off it,
    60 % of a frame was margin, and nothing said which colour is who's."""
    import matplotlib

    matplotlib.use("Agg")
    from mpcshare import plotting
    from mpcshare.runner import simulate
    from mpcshare.runspec import RunSpec

    res, _ = simulate(RunSpec("paper-obstacles", overrides=("sim.t_max=0.3",)))
    fig, ax, _ = plotting._animation_axes(res, plans=False)
    fig.canvas.draw()
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    pts = plotting._obstacle_points(res.scenario)
    assert pts[:, 1].max() > 1.7  # the doorway's walls
    assert x0 <= pts[:, 0].min() and pts[:, 0].max() <= x1
    assert y0 <= pts[:, 1].min() and pts[:, 1].max() <= y1
    assert res.scenario.goal[0] <= x1
    # The scene (obstacles, start, goal) fills the frame: at least 3/4 of the axes' area.
    sc = res.scenario
    box = np.ptp(np.vstack([pts, [sc.start[:2], sc.goal[:2]]]), axis=0)
    assert box[0] * box[1] >= 0.75 * (x1 - x0) * (y1 - y0)
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    for want in ("seen by the laser only", "seen by the person only (a hole)", "seen by both",
                 "platform", "goal"):
        assert want in labels, labels
    import matplotlib.pyplot as plt

    plt.close(fig)


def test_rough_assess_png_shows_hits_over_the_path_and_warns_without_poses(cli, tmp_path,
                                                                           monkeypatch):
    """On main the would-hit dots lay under the path, the legend said "every 2. scan", and a
    recording without poses said "motion between poses" with no warning."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.collections import LineCollection

    from mpcshare import plotting
    from mpcshare.assess import assess
    from mpcshare.bench.recordings import synthetic_recording
    from mpcshare.runspec import RunSpec
    from mpcshare.world.recordings import Recording

    scans, poses = synthetic_recording(40)
    rec = Recording(source="s", format="ros1", scans=scans, poses=np.asarray(poses),
                    pose_source="odometry")
    res = assess(rec, RunSpec("paper-doorway", scheme="paper").make_loop())
    fig = plotting.plot_assessment(res, max_points=2000)
    ax = fig.axes[0]
    lines = [c for c in ax.collections if isinstance(c, LineCollection)]
    path = next(c for c in lines if c.get_array() is not None)
    halo = next(c for c in lines if c.get_array() is None)
    assert halo.get_linewidth()[0] > 2 * path.get_linewidth()[0]  # it shows beside the path
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert any(re.fullmatch(r"returns of every \d+(st|nd|rd|th) scan", t) for t in labels), \
        labels
    assert not res.warnings
    import matplotlib.pyplot as plt

    plt.close(fig)
    # A recording without poses (as the leg tracker's bag): read as the reader gives it.
    import mpcshare.world.recordings as recordings

    still = Recording(source="s", format="ros1", scans=scans,
                      poses=np.zeros((len(scans), 3)), pose_source="none")
    monkeypatch.setattr(recordings, "read_recording", lambda *a, **k: still)
    bag = "still.bag"
    r = cli.call(["assess", bag, "--out", tmp_path / "o"])
    assert r.rc == 0, r.err
    assert r.err.startswith(f"warning: {bag}: the recording has no poses and no command"), r.err
    assert "at rest (no poses, no command)" in r.out
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert summary["command_source"] == "at rest (no poses, no command)"
    assert summary["warnings"] and "no poses" in summary["warnings"][0]


if __name__ == "__main__":  # pragma: no cover
    sys.exit(pytest.main([__file__, "-q"]))
