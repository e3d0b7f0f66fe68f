"""The hostile harness on recordings: ROS 1 bags, ROS 2 bags and CARMEN logs through ``assess``
and ``map``.

The recordings are written once per module with the project's writers
(:func:`~mpcshare.world.recordings.write_bag` on rosbags' writers, and
:func:`~mpcshare.world.recordings.carmen_text`): a room driven round a pillar, 6 scans with
odometry and commands (few scans: a case is two verbs' runs, tens of ms of CPU), in five
variants (ROS 1 with odometry and twists, ROS 1 with a Joy, /tf and a mounted laser, ROS 2,
CARMEN's FLASER and ROBOTLASER1). The cases, each run through both verbs in this process
(``mpcshare.cli.main``, output captured):

* **corrupted bytes** of each file (a ROS 2 bag's database or its ``metadata.yaml``);
* **hostile fields written by the writers**: NaN and inf in every scan field, zero and
  negative increments, ranges that do not match the angles, 10^6 m ranges, time going
  backwards or standing still, stamps far in the future, non-finite poses and commands;
* **hostile CARMEN tokens**: a number replaced by NaN, inf, 1e308, a negative count, a word;
* **quaternions of norm 0** in the odometry (the bag's bytes of each orientation zeroed).

The contract of a case (:func:`_check`): exit 0 or 2; on 2 exactly one stderr line
``error: ...``; never a traceback or an exception out of ``main``; no temporary file left;
a failed call leaves its output as it was (absent, or the earlier output planted there),
and a successful one writes it whole (``trace.csv`` has a row per scan ``summary.json``
counts).

Before the fixes it found (a break that makes it fail again): a recorded Twist of NaN, inf
or 1e300 raised out of ``assess`` (``u_h: must be finite``, ``math domain error``,
``OverflowError``), and so did a pose of 1e300 m.
"""

from __future__ import annotations

import json
import math
import re
import shutil
import struct
from pathlib import Path

import numpy as np
import pytest
from _corrupt import corrupted  # tests/_corrupt.py
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from mpcshare.world.scan import LaserScan

MIN_CASES = 450
CASES: dict[str, int] = {}

FUZZ = settings(deadline=None, database=None, derandomize=True,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                       HealthCheck.function_scoped_fixture,
                                       HealthCheck.filter_too_much])

N_SCANS = 6
T0 = 1.0e9  # the first stamp [s] (a 2001 epoch time, as a real log's)

#: The variants: name -> the path a verb is given (a file, or a ROS 2 bag's folder).
VARIANTS = ("ros1", "ros1-joy-tf", "ros2", "carmen", "carmen-robotlaser")


def _synthetic():
    from mpcshare.bench.recordings import synthetic_recording

    scans, poses = synthetic_recording(N_SCANS)
    cmds = np.column_stack([np.full(N_SCANS, 0.3), np.linspace(-0.2, 0.2, N_SCANS)])
    return scans, poses, cmds


def _write(dest: Path, variant: str, scans, poses, cmds, t0: float = T0) -> Path:
    """One recording of a variant at ``dest`` (a ``.bag``, a folder or a ``.log``)."""
    from mpcshare.world.recordings import carmen_text, write_bag

    if variant == "ros1":
        return write_bag(dest.with_suffix(".bag"), scans, poses, cmds, t0=t0)
    if variant == "ros1-joy-tf":
        return write_bag(dest.with_suffix(".bag"), scans, poses, np.clip(cmds, -1, 1),
                         command_kind="joy", odom_topic=None, mount=(0.2, 0.0, 0.0), t0=t0)
    if variant == "ros2":
        return write_bag(dest, scans, poses, cmds, version=2, t0=t0)
    message = "ROBOTLASER1" if variant == "carmen-robotlaser" else "FLASER"
    p = dest.with_suffix(".log")
    p.write_text(carmen_text(scans, poses, message=message, t0=t0))
    return p


@pytest.fixture(scope="module")
def recordings(tmp_path_factory) -> dict[str, Path]:
    """The five valid recordings, written once."""
    ws = tmp_path_factory.mktemp("recordings")
    scans, poses, cmds = _synthetic()
    return {v: _write(ws / v, v, scans, poses, cmds) for v in VARIANTS}


@pytest.fixture(scope="module")
def synthetic():
    return _synthetic()


_counter = iter(range(10**9))


def _case_dir(tmp_path_factory) -> Path:
    return tmp_path_factory.getbasetemp() / "recording-cases" / f"case{next(_counter)}"


# -- the contract ------------------------------------------------------------------------------

def _listing(d: Path) -> dict[str, bytes]:
    return {str(p.relative_to(d)): p.read_bytes() for p in sorted(d.rglob("*")) if p.is_file()}


def _check(family: str, cli, case: Path, rec: Path, plant: bool) -> None:
    """Both verbs on one recording in its case folder; see the module docstring."""
    for verb in ("assess", "map"):
        out = case / ("out" if verb == "assess" else "map.yaml")
        if plant:  # an earlier output: a failed call must leave it as it was
            if verb == "assess":
                out.mkdir(exist_ok=True)
                (out / "trace.csv").write_text("k\n")
                (out / "summary.json").write_text('{"steps": 0}\n')
            else:
                out.write_text("image: earlier.pgm\n")
        before = _listing(case)
        argv = (["assess", rec, "--no-figure", "--out", out] if verb == "assess"
                else ["map", rec, "--out", out])
        r = cli.call(argv)
        what = f"{family}: {verb} {rec.name}: rc {r.rc}\nstderr: {r.err[-1500:]}"
        assert r.rc in (0, 2), what
        assert "Traceback" not in r.err, what
        if r.rc == 2:
            lines = r.err.splitlines()
            assert len(lines) == 1 and lines[0].startswith("error: "), what
            assert _listing(case) == before, f"{what}\na failed call changed its output"
        else:
            assert not any(x.startswith("error: ") for x in r.err.splitlines()), what
            if verb == "assess":
                summary = json.loads((out / "summary.json").read_text())
                rows = (out / "trace.csv").read_text().splitlines()
                assert len(rows) == summary["scans"] + 1, what
            else:
                assert out.read_text() != "image: earlier.pgm\n", what
        left = [str(p) for p in case.rglob(".*") if p.is_file()]
        assert not left, f"{what}\ntemporary files left: {left}"
        CASES[family] = CASES.get(family, 0) + 1


def _copy(rec: Path, case: Path) -> Path:
    case.mkdir(parents=True)
    dest = case / rec.name
    if rec.is_dir():
        shutil.copytree(rec, dest)
    else:
        shutil.copy(rec, dest)
    return dest


def test_the_valid_recordings_pass_both_verbs(recordings, cli, tmp_path_factory):
    """The baseline: every variant assesses and maps (exit 0), so a case's exit 2 is its own."""
    for v, rec in recordings.items():
        case = _case_dir(tmp_path_factory)
        copy = _copy(rec, case)
        for argv in (["assess", copy, "--no-figure", "--out", case / "o"],
                     ["map", copy, "--out", case / "m.yaml"]):
            r = cli.call(argv)
            assert r.rc == 0, (v, argv[0], r.err)


# -- 1. corrupted bytes ------------------------------------------------------------------------

FILES = [(v, f) for v in VARIANTS for f in ((".db3", "metadata.yaml") if v == "ros2" else ("",))]


@pytest.mark.parametrize("variant, part", FILES, ids=[f"{v}{p}" for v, p in FILES])
@settings(FUZZ, max_examples=20)
@given(data=st.data())
def test_corrupted_recordings(recordings, cli, tmp_path_factory, variant, part, data):
    case = _case_dir(tmp_path_factory)
    rec = _copy(recordings[variant], case)
    if part == "":
        target = rec
    elif part == ".db3":
        target = next(rec.glob("*.db3"))
    else:
        target = rec / part
    target.write_bytes(data.draw(corrupted(target.read_bytes())))
    _check("corrupted bytes", cli, case, rec, plant=data.draw(st.booleans()))


# -- 2. hostile fields, written by the writers ---------------------------------------------------

BAD = [math.nan, math.inf, -math.inf, 1e300, -1e300, 0.0, -0.0, 1e6, -1e6, -1.0, 5e-324]
BAD_VALUES = st.sampled_from(BAD)
SCAN_FIELDS = ("angle_min", "angle_max", "angle_increment", "range_min", "range_max")


@st.composite
def hostile_recording(draw, synthetic) -> tuple[list, np.ndarray, np.ndarray, float]:
    """The synthetic recording with one to three hostile edits (see the module docstring)."""
    scans, poses, cmds = synthetic
    scans = [dict(angle_min=s.angle_min, angle_max=s.angle_max,
                  angle_increment=s.angle_increment, range_min=s.range_min,
                  range_max=s.range_max, ranges=s.ranges.copy(), pose=s.pose, time=s.time)
             for s in scans]
    poses, cmds, t0 = poses.copy(), cmds.copy(), T0
    for _ in range(draw(st.integers(1, 3))):
        what = draw(st.sampled_from(["field", "field", "ranges", "length", "time", "future",
                                     "pose", "command", "reverse-increment"]))
        which = draw(st.sampled_from(["one", "all"]))
        idx = range(N_SCANS) if which == "all" else [draw(st.integers(0, N_SCANS - 1))]
        if what == "field":
            key, v = draw(st.sampled_from(SCAN_FIELDS)), draw(BAD_VALUES)
            for i in idx:
                scans[i][key] = v
        elif what == "ranges":
            v = draw(BAD_VALUES)
            for i in idx:
                r = scans[i]["ranges"]
                if draw(st.booleans()):
                    r[:] = v
                else:
                    r[draw(st.integers(0, r.size - 1))] = v
        elif what == "length":
            n = draw(st.sampled_from([0, 1, 180, 182, 2000]))
            for i in idx:
                scans[i]["ranges"] = np.full(n, 2.0)
        elif what == "time":  # backwards, standing still, or jumping back once
            mode = draw(st.sampled_from(["reversed", "frozen", "jump-back"]))
            for k, s in enumerate(scans):
                s["time"] = {"reversed": 0.2 * (N_SCANS - k), "frozen": 0.0,
                             "jump-back": 0.2 * k - (1.5 if k > 2 else 0.0)}[mode]
        elif what == "future":  # far ahead of the others, or the whole log far ahead
            ahead = draw(st.sampled_from([1e9, 3e9, 1e7]))
            if which == "all":
                t0 = T0 + ahead
            else:
                for i in idx:
                    scans[i]["time"] += ahead
        elif what == "pose":
            v = draw(BAD_VALUES.filter(lambda x: not math.isfinite(x) or abs(x) >= 1e6))
            col = draw(st.integers(0, 2))
            for i in idx:
                poses[i, col] = v
        elif what == "command":
            v = draw(BAD_VALUES)
            for i in idx:
                cmds[i, draw(st.integers(0, 1))] = v
        else:  # a laser mounted upside down: the same beams listed the other way round
            for i in idx:
                s = scans[i]
                s["angle_min"], s["angle_max"] = s["angle_max"], s["angle_min"]
                s["angle_increment"] = -s["angle_increment"]
                s["ranges"] = s["ranges"][::-1].copy()
    return [LaserScan(**s) for s in scans], poses, cmds, t0


@pytest.mark.parametrize("variant", ["ros1", "ros2", "carmen"])
@settings(FUZZ, max_examples=30)
@given(data=st.data())
def test_hostile_fields(synthetic, cli, tmp_path_factory, variant, data):
    scans, poses, cmds, t0 = data.draw(hostile_recording(synthetic))
    case = _case_dir(tmp_path_factory)
    case.mkdir(parents=True)
    try:
        rec = _write(case / "rec", variant, scans, poses, cmds, t0=t0)
    except (ValueError, OverflowError, struct.error, TypeError) as e:
        # The writer refuses it (a stamp beyond ROS 1's 32-bit seconds, a NaN stamp): not a
        # recording any reader will meet in this form.
        shutil.rmtree(case)
        assume(False)
        raise AssertionError from e  # unreachable
    _check("hostile fields", cli, case, rec, plant=data.draw(st.booleans()))


# -- 3. hostile CARMEN tokens --------------------------------------------------------------------

TOKENS = st.sampled_from(["nan", "NaN", "inf", "-inf", "1e308", "-1e308", "1e6", "-1", "0",
                          "-0", "99999999999999999999", "361", "100000000", "x", "", "0x10",
                          "1_000", "5e-324", "\x00", "é"])
_NUMBER = re.compile(rb"-?\d+(?:\.\d*)?(?:e[-+]?\d+)?")


@pytest.mark.parametrize("variant", ["carmen", "carmen-robotlaser"])
@settings(FUZZ, max_examples=15)
@given(data=st.data())
def test_hostile_carmen_tokens(recordings, cli, tmp_path_factory, variant, data):
    case = _case_dir(tmp_path_factory)
    rec = _copy(recordings[variant], case)
    text = rec.read_bytes()
    spans = [m.span() for m in _NUMBER.finditer(text)]
    for _ in range(data.draw(st.integers(1, 3))):
        a, b = data.draw(st.sampled_from(spans))
        tok = data.draw(TOKENS).encode()
        text = text[:a] + tok + text[b:]
        spans = [m.span() for m in _NUMBER.finditer(text)]
    rec.write_bytes(text)
    _check("carmen tokens", cli, case, rec, plant=data.draw(st.booleans()))


# -- 4. quaternions of norm 0 ------------------------------------------------------------------

def _zero_quaternions(data: bytes, poses: np.ndarray) -> bytes:
    """The bytes with every odometry orientation (0, 0, sin(yaw/2), cos(yaw/2)) zeroed."""
    n = 0
    for yaw in poses[:, 2]:
        q = struct.pack("<4d", 0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))
        n += data.count(q)
        data = data.replace(q, bytes(32))
    assert n >= len(poses), "the orientations were not found in the bag's bytes"
    return data


@pytest.mark.parametrize("variant", ["ros1", "ros2", "ros1-joy-tf"])
@pytest.mark.parametrize("which", ["all", "first", "last"])
def test_quaternions_of_norm_zero(recordings, synthetic, cli, tmp_path_factory, variant, which):
    """Odometry (or /tf) whose orientations are the zero quaternion: no rotation at all."""
    _, poses, _ = synthetic
    case = _case_dir(tmp_path_factory)
    rec = _copy(recordings[variant], case)
    target = next(rec.glob("*.db3")) if rec.is_dir() else rec
    sel = {"all": poses, "first": poses[:1], "last": poses[-1:]}[which]
    target.write_bytes(_zero_quaternions(target.read_bytes(), sel))
    _check("zero quaternions", cli, case, rec, plant=which == "first")


def test_recordings_harness_ran_enough_cases():
    # Runs after the generated tests (file order); fails if they were cut short.
    if sum(CASES.values()) == 0:
        pytest.skip("run with the recordings harness's tests (this checks their count)")
    assert sum(CASES.values()) >= MIN_CASES, CASES
    print(f"\nrecordings hostile harness: {sum(CASES.values())} cases: {CASES}")
