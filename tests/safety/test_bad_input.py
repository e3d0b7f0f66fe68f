"""Bad input never gives a traceback: one line ``error: FILE: KEY: message`` and exit 2.

Scenario files, map files (YAML + PGM), sweep specs and command-line arguments, through
``mpcshare.cli.main`` in-process (and twice through a subprocess); then a fuzz test:
hypothesis writes random TOML documents and mutates the shipped scenarios (a key deleted,
a value's type changed, a number negated, the text truncated), >= 500 cases in all, each
run as ``mpcshare run FILE --set sim.t_max=0.3``.
"""

from __future__ import annotations

import contextlib
import datetime as dt
import io
import itertools
import json
import math
import subprocess
import sys
import tomllib
from pathlib import Path
from typing import Any

import pytest
from _toml import parsed, to_toml, value_paths  # tests/_toml.py
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mpcshare.cli import main
from mpcshare.scenario import builtin_scenarios

SHIPPED = builtin_scenarios()
OBSTACLES = SHIPPED["paper-obstacles"].read_text(encoding="utf-8")



# -- the TOML writer (tests/_toml.py), enough for any document tomllib returns -----------

def test_toml_writer_round_trips():
    doc = tomllib.loads(OBSTACLES)
    doc["weird"] = {"": [math.inf, -0.0, "a\"b\\c\x7f\n\u00e9", dt.date(2024, 1, 2), [[], {}]]}
    back = tomllib.loads(to_toml(doc))
    assert json.dumps(back, default=str) == json.dumps(doc, default=str)


# -- running the CLI ---------------------------------------------------------------------------

def run_main(capsys, argv: list[str]) -> tuple[int, str, str]:
    rc = main(argv)
    cap = capsys.readouterr()
    return rc, cap.out, cap.err


def one_error_line(err: str) -> str:
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("error: "), err
    assert "Traceback" not in err
    return lines[0]


def run_file(capsys, path: Path, out: Path, *extra: str) -> tuple[int, str]:
    rc, _, err = run_main(capsys, ["run", str(path), "--set", "sim.t_max=0.3", *extra,
                                   "--out", str(out)])
    return rc, err


def _edit(text: str, old: str, new: str) -> str:
    assert old in text, old
    return text.replace(old, new, 1)


SCENARIO_CASES = {
    # name: (text, key the error line must name)
    "missing key": (_edit(OBSTACLES, "goal = [7.0, 0.0, 0.0]", ""), "goal"),
    "wrong type": (_edit(OBSTACLES, "T = 0.1 ", 'T = "fast" '), "sim.T"),
    "negative size": (_edit(OBSTACLES, "width = 0.55", "width = -0.55"), "platform.width"),
    "zero size": (_edit(OBSTACLES, "width = 0.65", "width = 0.0"), "obstacles.2"),
    "unknown obstacle type": (_edit(OBSTACLES, 'type = "polygon"', 'type = "trampoline"'),
                              "obstacles.1"),
    "unknown key": (_edit(OBSTACLES, "[sim]", "[sim]\ncolour = 1"), "sim.colour"),
    "unknown section": (OBSTACLES + "\n[robot]\nx = 1\n", "robot"),
    "too few vertices": (_edit(OBSTACLES, "vertices = [[3.3, -0.2], [3.7, -0.2], ",
                               "vertices = ["), "obstacles.1.vertices"),
    "pose of two numbers": (_edit(OBSTACLES, "start = [0.0, 0.0, 0.0]", "start = [0.0, 0.0]"),
                            "start"),
    "duplicate obstacle id": (_edit(OBSTACLES, 'id = "C"', 'id = "B"'), "obstacles.1.id"),
    "malformed TOML": (OBSTACLES.replace("[sim]", "[sim"), "(toml)"),
    "truncated": (OBSTACLES[: len(OBSTACLES) // 3] + "\n[[obstacles]\n", "(toml)"),
}


@pytest.mark.parametrize("case", [
    c
    for c in sorted(SCENARIO_CASES)
])
def test_bad_scenario_file_is_one_line_naming_file_and_key(capsys, tmp_path, case):
    text, key = SCENARIO_CASES[case]
    path = tmp_path / "bad.toml"
    path.write_text(text, encoding="utf-8")
    rc, err = run_file(capsys, path, tmp_path / "out")
    line = one_error_line(err)
    assert rc == 2
    assert line.startswith(f"error: {path}: {key}"), line
    assert not (tmp_path / "out" / "summary.json").exists()


def _written(path: Path, data: bytes) -> Path:
    path.write_bytes(data)
    return path


@pytest.mark.parametrize(
    "make, key",
    [
        (lambda d: d / "nowhere" / "x.toml", "(file)"),
        (lambda d: d, "(file)"),  # a folder
        (lambda d: _written(d / "bin.toml", b"\xff\xfe\x00name"), "(file)"),
        (lambda d: _written(d / "empty.toml", b""), "name"),
    ],
    ids=["missing", "a folder", "not UTF-8", "empty"],
)
def test_unreadable_scenario_file_is_one_line(capsys, tmp_path, make, key):
    path = make(tmp_path)
    rc, err = run_file(capsys, path, tmp_path / "out")
    assert rc == 2 and one_error_line(err).startswith(f"error: {path}: {key}")


def test_unknown_fault_kind_is_an_error_naming_the_key(capsys, tmp_path):
    from mpcshare.errors import InputError
    from mpcshare.scenario import scenario_from_dict

    with pytest.raises(InputError):
        scenario_from_dict({"name": "x", "goal": [1, 0, 0], "faults": [{"kind": "bogus"}]})
    path = tmp_path / "f.toml"
    path.write_text(OBSTACLES + '\n[[faults]]\nkind = "joystick_typo"\nstart = 1.0\n')
    rc, err = run_file(capsys, path, tmp_path / "out")
    assert rc == 2 and one_error_line(err).startswith(f"error: {path}: faults.0.kind")


# -- map files ---------------------------------------------------------------------------------

GOOD_YAML = "image: room.pgm\nresolution: 0.05\norigin: [8.0, -1.0, 0.0]\n" \
            "occupied_thresh: 0.65\nfree_thresh: 0.196\nnegate: 0\n"
GOOD_PGM = b"P5\n4 3\n255\n" + bytes([0, 254, 254, 0] * 3)


def _map_case(tmp: Path, yaml_text: str | None, pgm: bytes | None | str) -> Path:
    """A scenario with one map obstacle, its YAML and its image (None: not written)."""
    if yaml_text is not None:
        (tmp / "room.yaml").write_text(yaml_text)
    if pgm == "dir":
        (tmp / "room.pgm").mkdir()
    elif pgm is not None:
        (tmp / "room.pgm").write_bytes(pgm)  # type: ignore[arg-type]
    sc = tmp / "with_map.toml"
    sc.write_text(OBSTACLES + '\n[[obstacles]]\nid = "M"\ntype = "map"\nyaml = "room.yaml"\n')
    return sc


MAP_CASES = {
    "good map runs": (GOOD_YAML, GOOD_PGM, None),
    "yaml is not a map": ("- 1\n- 2\n", GOOD_PGM, "(top)"),
    "yaml is a scalar": ("hello\n", GOOD_PGM, "(top)"),
    "malformed yaml": ("image: [room.pgm\n", GOOD_PGM, "(yaml)"),
    "missing key": (GOOD_YAML.replace("resolution: 0.05\n", ""), GOOD_PGM, "resolution"),
    "wrong type": (GOOD_YAML.replace("0.05", "fine"), GOOD_PGM, "resolution"),
    "negative resolution": (GOOD_YAML.replace("0.05", "-0.05"), GOOD_PGM, "resolution"),
    "origin of two numbers": (GOOD_YAML.replace("[8.0, -1.0, 0.0]", "[8.0, -1.0]"), GOOD_PGM,
                              "origin"),
    "truncated PGM": (GOOD_YAML, GOOD_PGM[:-5], "image"),
    "PGM header only": (GOOD_YAML, b"P5\n4 3\n", "image"),
    "not an image": (GOOD_YAML, b"hello, world", "image"),
    "image is a folder": (GOOD_YAML, "dir", "image"),
    "image missing": (GOOD_YAML, None, "image"),
    "yaml missing": (None, GOOD_PGM, "(file)"),
}


@pytest.mark.parametrize("case", sorted(MAP_CASES))
def test_bad_map_is_one_line_naming_the_map_file(capsys, tmp_path, case):
    yaml_text, pgm, key = MAP_CASES[case]
    sc = _map_case(tmp_path, yaml_text, pgm)
    rc, err = run_file(capsys, sc, tmp_path / "out")
    if key is None:  # the control: the same scenario with a good map runs
        assert rc == 0 and err == "", err
        return
    line = one_error_line(err)
    assert rc == 2
    assert line.startswith(f"error: {tmp_path / 'room.yaml'}: {key}"), line


# -- sweep specs -------------------------------------------------------------------------------

GOOD_SPEC = 'scenario = "paper-obstacles"\nmodes = ["human"]\nseeds = 1\n' \
            '[set]\n"sim.t_max" = 0.3\n'

SWEEP_CASES = {
    "missing key": (GOOD_SPEC.replace('scenario = "paper-obstacles"\n', ""), "scenario"),
    "wrong type": (GOOD_SPEC.replace("seeds = 1", 'seeds = "ten"'), "seeds"),
    "negative count": (GOOD_SPEC.replace("seeds = 1", "seeds = -1"), "seeds"),
    "unknown key": ('colour = "red"\n' + GOOD_SPEC, "colour"),
    "unknown mode": (GOOD_SPEC.replace('"human"', '"robot"'), "modes"),
    "unknown scenario key": (GOOD_SPEC + '[grid]\n"mediator.nope" = [1, 2]\n', "grid"),
    "negative size in grid": (GOOD_SPEC + '[grid]\n"platform.width" = [0.5, -0.5]\n', "grid"),
    "missing base scenario": (GOOD_SPEC.replace("paper-obstacles", "nosuch.toml"), "scenario"),
    "malformed TOML": (GOOD_SPEC.replace("[set]", "[set"), "(toml)"),
}


@pytest.mark.parametrize("case", sorted(SWEEP_CASES))
def test_bad_sweep_spec_is_one_line_naming_file_and_key(capsys, tmp_path, case):
    text, key = SWEEP_CASES[case]
    spec = tmp_path / "spec.toml"
    spec.write_text(text)
    rc, _, err = run_main(capsys, ["sweep", str(spec), "--store", str(tmp_path / "s.sqlite")])
    line = one_error_line(err)
    assert rc == 2 and line.startswith(f"error: {spec}: {key}"), line


def test_sweep_spec_that_does_not_exist(capsys, tmp_path):
    spec = tmp_path / "none.toml"
    rc, _, err = run_main(capsys, ["sweep", str(spec), "--store", str(tmp_path / "s.sqlite")])
    assert rc == 2 and one_error_line(err).startswith(f"error: {spec}: ")


# -- command-line arguments --------------------------------------------------------------------

ARG_CASES = [
    ["run", "paper-obstacles"],
    ["run", "nosuch-scenario", "--out", "{out}"],
    ["run", "paper-obstacles", "--mode", "robot", "--out", "{out}"],
    ["run", "paper-obstacles", "--seed", "abc", "--out", "{out}"],
    ["run", "paper-obstacles", "--horizon", "0", "--out", "{out}"],
    ["run", "paper-obstacles", "--horizon", "x", "--out", "{out}"],
    ["run", "paper-obstacles", "--sequencer", "nosuch", "--out", "{out}"],
    ["run", "paper-obstacles", "--set", "sim.t_max", "--out", "{out}"],
    ["run", "paper-obstacles", "--set", "=1", "--out", "{out}"],
    ["run", "paper-obstacles", "--set", "sim..T=1", "--out", "{out}"],
    ["run", "paper-obstacles", "--set", "sim.nope=1", "--out", "{out}"],
    ["run", "paper-obstacles", "--set", "sim.T=-1", "--out", "{out}"],
    ["run", "paper-obstacles", "--set", "sim.T=[1,", "--out", "{out}"],
    ["run", "paper-obstacles", "--set", "obstacles.Z.radius=1", "--out", "{out}"],
    ["run", "paper-obstacles", "--set", "obstacles.99.radius=1", "--out", "{out}"],
    ["run", "paper-obstacles", "--set", "name.x=1", "--out", "{out}"],
    ["run", "paper-obstacles", "--set", "faults.0.kind=joystick_nan", "--out", "{out}"],
    ["run", "paper-obstacles", "--set", "sim.t_max=0.3", "--out", "{file}"],
    ["run", "paper-obstacles", "--set", "sim.t_max=0.3", "--out", "{file}/sub"],
    ["run", "--out", "{out}"],
    ["frobnicate"],
    [],
    ["--nope"],
    ["scenarios", "--nope"],
    ["figures", "--only", "nosuch", "--out", "{out}"],
]


@pytest.mark.parametrize("argv", ARG_CASES, ids=[" ".join(a) or "(none)" for a in ARG_CASES])
def test_bad_arguments_are_one_line_exit_2(capsys, tmp_path, argv):
    afile = tmp_path / "a-file"
    afile.write_text("x")
    args = [a.format(out=tmp_path / "out", file=afile) for a in argv]
    rc, _, err = run_main(capsys, args)
    assert rc == 2, err
    one_error_line(err)
    assert not (tmp_path / "out" / "summary.json").exists()


def test_subprocess_bad_scenario_and_bad_map_print_one_line(tmp_path):
    sc = _map_case(tmp_path, GOOD_YAML, GOOD_PGM[:-5])
    for argv in (["run", str(tmp_path / "missing.toml"), "--out", str(tmp_path / "o")],
                 ["run", str(sc), "--set", "sim.t_max=0.3", "--out", str(tmp_path / "o")]):
        p = subprocess.run([sys.executable, "-m", "mpcshare", *argv], capture_output=True,
                           text=True, timeout=120)
        assert p.returncode == 2, p.stderr
        assert p.stderr.count("\n") == 1 and p.stderr.startswith("error: "), p.stderr
        assert "Traceback" not in p.stderr


# -- the fuzz test -----------------------------------------------------------------------------

_counter = itertools.count()
CASES_RUN = {"random": 0, "mutated": 0}
RC_SEEN: dict[int, int] = {}

SECTION_NAMES = ["name", "description", "start", "goal", "sim", "platform", "controller",
                 "laser", "obstacles", "human", "anm", "mediator", "sequencer", "safety",
                 "faults"]
FIELD_NAMES = ["T", "t_max", "width", "length", "v_max", "type", "id", "vertices", "radius",
               "center", "pose", "route", "speed", "C", "P0", "backend", "horizon", "kind",
               "start", "duration", "yaml", "angle_increment", "range_max", "substeps"]

keys = st.one_of(st.sampled_from(SECTION_NAMES + FIELD_NAMES), st.text(max_size=6))
scalars = st.one_of(
    st.booleans(),
    st.integers(-(2**63), 2**63 - 1),
    st.sampled_from([0.0, -0.0, 0.3, -1.0, 2.5, 1e9, -1e9, math.nan, math.inf, -math.inf]),
    st.text(max_size=8),
    st.sampled_from(["circle", "polygon", "wall", "doorway", "hole", "map", "riccati",
                     "joystick_nan", "scan_empty", "paper-obstacles"]),
    st.dates(),
)
values = st.recursive(
    scalars,
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(keys, inner, max_size=4),
    max_leaves=12,
)
random_docs = st.dictionaries(keys, values, max_size=7)


def _parent(doc: Any, path: tuple) -> Any:
    node = doc
    for k in path[:-1]:
        node = node[k]
    return node


OTHER_TYPES = ["text", True, 7, 2.5, [1, 2], {"a": 1}, [], {}, dt.date(2024, 1, 1)]


@st.composite
def mutated_scenarios(draw) -> str:
    name = draw(st.sampled_from(sorted(SHIPPED)))
    text = SHIPPED[name].read_text(encoding="utf-8")
    op = draw(st.sampled_from(["delete", "retype", "negate", "truncate"]))
    if op == "truncate":
        return text[: draw(st.integers(0, len(text)))]
    doc = parsed(text)
    paths = value_paths(doc)
    if op == "negate":
        paths = [p for p in paths if isinstance(_parent(doc, p)[p[-1]], int | float)
                 and not isinstance(_parent(doc, p)[p[-1]], bool)]
    n_edits = draw(st.integers(1, 3))
    for _ in range(n_edits):
        paths = [p for p in paths if _exists(doc, p)]
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        parent, key = _parent(doc, path), path[-1]
        if op == "delete":
            del parent[key]
        elif op == "negate":
            parent[key] = -parent[key]
        else:
            old = parent[key]
            parent[key] = draw(st.sampled_from(
                [v for v in OTHER_TYPES if type(v) is not type(old)]))
    return to_toml(doc)


def _exists(doc: Any, path: tuple) -> bool:
    node = doc
    for k in path:  # only through tables and arrays (a string can be indexed too)
        if not isinstance(node, dict | list):
            return False
        try:
            node = node[k]
        except (KeyError, IndexError, TypeError):
            return False
    return True


def _run_fuzz_case(tmp_dir: Path, text: str) -> None:
    i = next(_counter)
    path = tmp_dir / f"case{i}.toml"
    path.write_text(text, encoding="utf-8")
    out = tmp_dir / f"out{i}"
    err, std = io.StringIO(), io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(std):
        rc = main(["run", str(path), "--set", "sim.t_max=0.3", "--out", str(out)])
    e = err.getvalue()
    RC_SEEN[rc] = RC_SEEN.get(rc, 0) + 1
    assert rc in (0, 2), (rc, e, text)
    if rc == 0:
        assert e == "", (e, text)
        assert (out / "summary.json").exists() and (out / "trace.csv").exists()
    else:
        lines = e.splitlines()
        assert len(lines) == 1 and lines[0].startswith("error: "), (e, text)
        assert not (out / "summary.json").exists()


@pytest.fixture(scope="module")
def fuzz_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("fuzz")


FUZZ = settings(deadline=None, database=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


@settings(FUZZ, max_examples=200)
@given(doc=random_docs)
def test_fuzz_random_toml_documents(fuzz_dir, doc):
    _run_fuzz_case(fuzz_dir, to_toml(doc))
    CASES_RUN["random"] += 1


@settings(FUZZ, max_examples=320)
@given(text=mutated_scenarios())
def test_fuzz_mutated_shipped_scenarios(fuzz_dir, text):
    _run_fuzz_case(fuzz_dir, text)
    CASES_RUN["mutated"] += 1


def test_fuzz_ran_at_least_500_cases():
    # Runs after the two fuzz tests (file order); fails if they were cut short or skipped.
    if CASES_RUN["random"] == 0 or CASES_RUN["mutated"] == 0:
        pytest.skip("run with the fuzz tests (this checks their count)")
    assert CASES_RUN["random"] + CASES_RUN["mutated"] >= 500, CASES_RUN
    # Both outcomes occur: the fuzz reaches runs (exit 0), not only validation errors.
    assert RC_SEEN.get(0, 0) >= 50 and RC_SEEN.get(2, 0) >= 50, RC_SEEN


# -- numbers no scenario can mean: rejected at load, never a traceback or a hang -------------

class _Overtime(Exception):
    pass


@contextlib.contextmanager
def _time_budget(seconds: float):
    import signal

    def _raise(signum, frame):
        raise _Overtime(f"still running after {seconds} s")

    old = signal.signal(signal.SIGALRM, _raise)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


NON_FINITE = [
    ("start=[nan, 0.0, 0.0]", "start"),
    ("goal=[inf, 0.0, 0.0]", "goal"),
    ("obstacles.D.pose=[nan, 0.0, 0.0]", "obstacles"),
    ("obstacles.C.vertices=[[nan, 0.0], [1.0, 0.0], [1.0, 1.0]]", "obstacles"),
    ("human.route=[[nan, 0.0]]", "human.route"),
    ("laser.mount_x=nan", "laser.mount_x"),
    ("laser.angle_min=nan", "laser.angle_min"),
    ("laser.angle_max=inf", "laser.angle_max"),
    ("mediator.C=inf", "mediator.C"),
    ("platform.v_max=inf", "platform.v_max"),
]


@pytest.mark.parametrize("override, key", [pytest.param(*c, id=c[0])
                                           for c in NON_FINITE])
def test_non_finite_numbers_are_rejected_naming_the_key(capsys, tmp_path, override, key):
    with _time_budget(3):
        rc, _, err = run_main(capsys, ["run", "paper-obstacles", "--set", "sim.t_max=0.3",
                                       "--set", override, "--out", str(tmp_path / "o")])
    assert rc == 2, f"accepted {override}"
    line = one_error_line(err)
    assert f": {key}" in line, line


EXTREME = [
    "start=[1e300, 0.0, 0.0]",
    "sim.T=1e-7",
    "laser.angle_increment=1e-7",
    "anm.vfh.cell_size=1e-300",
    "laser.range_max=1e300",
    "platform.a_max=1e-300",
]


@pytest.mark.parametrize("override", EXTREME)
def test_extreme_numbers_run_briefly_or_are_rejected(capsys, tmp_path, override):
    with _time_budget(3):
        rc, _, err = run_main(capsys, ["run", "paper-obstacles", "--set", "sim.t_max=0.3",
                                       "--set", override, "--out", str(tmp_path / "o")])
    assert rc in (0, 2)
    if rc == 2:
        one_error_line(err)
    else:
        assert err == ""
