"""The hostile-input harness: every verb of the CLI, driven with generated bad input.

Each verb is one entry of :data:`VERBS` (a :class:`Verb`): a quick valid call, the files it
reads (fuzzed byte by byte, and value by value when they are TOML), the targets it writes
(tried as files, folders, read-only and full), and the exit codes it documents besides 2.
A new verb (``assess``, ``map``, ``ros``...) is one more entry; its arguments are fuzzed from
its argparse parser without further code.

Every case checks one contract (:func:`check`):

* exit 0, a documented outcome (1: a sweep with failed trials, a replay that differs) or 2;
* on 2, exactly one stderr line ``error: ...``; never a traceback, never an exception;
* no partial file: no temporary file left anywhere in the case's folder, and a failed call
  leaves its outputs absent (or as they were);
* memory and time bounded: in-process cases run under an address-space limit
  (:data:`MEMORY_HEADROOM` above what the test process holds) and a per-case alarm
  (:data:`CASE_BUDGET_S`, far above the few hundred ms a case takes on a quiet machine).

Hypothesis draws the cases with a fixed seed (``derandomize=True``): the same cases every
run. :func:`test_harness_ran_enough_cases` checks that at least :data:`MIN_CASES` ran.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import resource
import shutil
import signal
import sqlite3
import subprocess
from dataclasses import dataclass, field
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")

from _corrupt import corrupted  # noqa: E402  (tests/_corrupt.py)
from _memory import MEMORY_HEADROOM, address_space  # noqa: E402  (tests/_memory.py)
from _toml import parsed, to_toml, toml_value, value_paths  # noqa: E402  (tests/_toml.py)

from mpcshare.cli import COMMANDS, build_parser, main  # noqa: E402
from mpcshare.scenario import builtin_scenarios, override_keys  # noqa: E402

MIN_CASES = 2000
CASE_BUDGET_S = 60.0
CASES: dict[str, int] = {}

FUZZ = settings(deadline=None, database=None, derandomize=True,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                       HealthCheck.function_scoped_fixture,
                                       HealthCheck.filter_too_much])

SCENARIO = builtin_scenarios()["paper-obstacles"].read_text(encoding="utf-8")
SHORT_SCENARIO = SCENARIO.replace("t_max = ", "t_max = 0.3 # ", 1)
SPEC = """scenario = "scenario.toml"
modes = ["human"]
seeds = 2
max_trials = 40
trial = "mpcshare.sweep.testing:fake_trial"

[grid]
"mediator.C" = [0.5, 1.0]
"""
MAP_YAML = ("image: room.pgm\nresolution: 0.05\norigin: [8.0, -1.0, 0.0]\n"
            "occupied_thresh: 0.65\nfree_thresh: 0.196\nnegate: 0\n")
MAP_PGM = b"P5\n4 3\n255\n" + bytes([0, 254, 254, 0] * 3)
MAP_SCENARIO = SHORT_SCENARIO + '\n[[obstacles]]\nid = "M"\ntype = "map"\nyaml = "room.yaml"\n'


# -- the verbs ---------------------------------------------------------------------------------

def _subparsers(parser) -> dict:
    """A parser's subcommands (name -> parser); {} if it has none."""
    for a in parser._actions:
        if a.__class__.__name__ == "_SubParsersAction":
            return dict(a.choices)
    return {}


#: The command line's parser, built once: the cases read their verb's options from it.
PARSER = build_parser()


def subcommand_path(argv: tuple[str, ...] | list[str]) -> tuple[str, ...]:
    """The subcommands that ``mpcshare ARGV`` calls: ``("sweep",)``, ``("ros", "node")``."""
    path: list[str] = []
    p = PARSER
    for a in argv:
        sub = _subparsers(p)
        if a not in sub:
            break
        path.append(a)
        p = sub[a]
    return tuple(path)


def parser_verbs() -> set[tuple[str, ...]]:
    """Every subcommand of the command line, nested ones by their path (``ros node``)."""
    out: set[tuple[str, ...]] = set()

    def walk(p, path: tuple[str, ...]) -> None:
        sub = _subparsers(p)
        if not sub and path:
            out.add(path)
        for name, q in sub.items():
            walk(q, (*path, name))

    walk(build_parser(), ())
    return out


@dataclass(frozen=True)
class Verb:
    """One verb as the harness drives it.

    Attributes
    ----------
    name : str
        The case family's name (``sweep export`` is a verb of its own).
    argv : list of str
        A quick valid call, run in the case's folder; ``{out}`` is its output target.
    reads : tuple of str
        Workspace files it reads (copied into each case's folder, then fuzzed).
    toml : str or None
        The one of ``reads`` that is TOML (fuzzed value by value too).
    writes : dict
        Output option -> ``"folder"`` or ``"file"`` (the kinds of target tried).
    produces : tuple of str
        Files a successful call leaves in ``{out}`` (a folder) or ``{out}`` itself.
    ok : frozenset of int
        Exit codes besides 2 it may give.
    quick : bool
        Whether a valid call takes well under a second (if not, only calls that fail before
        the work are generated: bad values and bad targets).
    """

    name: str
    argv: tuple[str, ...]
    reads: tuple[str, ...] = ()
    toml: str | None = None
    writes: dict[str, str] = field(default_factory=dict)
    produces: tuple[str, ...] = ()
    ok: frozenset[int] = frozenset({0})
    quick: bool = True

    @property
    def command(self) -> str:
        return self.argv[0]

    @property
    def path(self) -> tuple[str, ...]:
        """The subcommand it calls: ``("run",)``, ``("ros", "node")``."""
        return subcommand_path(self.argv)


VERBS: tuple[Verb, ...] = (
    Verb("scenarios", ("scenarios",)),
    Verb("run", ("run", "scenario.toml", "--out", "{out}"), reads=("scenario.toml",),
         toml="scenario.toml", writes={"--out": "folder"},
         produces=("trace.csv", "summary.json")),
    Verb("run-map", ("run", "map.toml", "--out", "{out}"),
         reads=("map.toml", "room.yaml", "room.pgm"), writes={"--out": "folder"},
         produces=("trace.csv", "summary.json")),
    Verb("sweep", ("sweep", "spec.toml", "--store", "{out}", "--workers", "0"),
         reads=("spec.toml", "scenario.toml"), toml="spec.toml", writes={"--store": "file"},
         produces=(), ok=frozenset({0, 1})),
    Verb("sweep-resume", ("sweep", "spec.toml", "--store", "store.sqlite", "--workers", "0"),
         reads=("spec.toml", "scenario.toml", "store.sqlite"), ok=frozenset({0, 1})),
    Verb("sweep export", ("sweep", "export", "store.sqlite", "--csv", "{out}"),
         reads=("store.sqlite",), writes={"--csv": "file"}, produces=()),
    Verb("replay", ("replay", "session.jsonl", "--out", "{out}"), reads=("session.jsonl",),
         writes={"--out": "folder"}, produces=("trace.csv", "summary.json"),
         ok=frozenset({0, 1})),
    Verb("drive", ("drive", "scenario.toml", "--keyboard", "--steps", "3", "--record", "{out}"),
         reads=("scenario.toml",), writes={"--record": "file"}, produces=()),
    Verb("map", ("map", "rec.bag", "--out", "{out}"), reads=("rec.bag",),
         writes={"--out": "file"}),
    Verb("assess", ("assess", "rec.bag", "--no-figure", "--out", "{out}"), reads=("rec.bag",),
         writes={"--out": "folder"}),
    # Issue 23's verbs: the predictive scheme from the command line, CARMEN logs as read.
    Verb("run-predictive", ("run", "scenario.toml", "--scheme", "predictive", "--out", "{out}"),
         reads=("scenario.toml",), writes={"--out": "folder"},
         produces=("trace.csv", "summary.json")),
    Verb("map-carmen", ("map", "rec.log", "--out", "{out}"), reads=("rec.log",),
         writes={"--out": "file"}),
    Verb("assess-carmen", ("assess", "rec.log", "--no-figure", "--out", "{out}"),
         reads=("rec.log",), writes={"--out": "folder"}),
    Verb("bench", ("bench", "--quick", "--only", "world", "--json", "{out}"),
         writes={"--json": "file"}, quick=False),
    Verb("figures", ("figures", "--quick", "--only", "fig6", "--out", "{out}"),
         writes={"--out": "folder"}, quick=False),
    # A valid call draws scenes (about 0.3 s of CPU each, and --count is the user's).
    Verb("generate", ("generate", "field", "--out", "{out}"), writes={"--out": "folder"},
         quick=False),
    # Without ROS 1 (the test venv) every call ends at rospy's import, after the checks that
    # come before it; with ROS 1 a valid call would run until shutdown.
    Verb("ros node", ("ros", "node", "scenario.toml"), reads=("scenario.toml",), quick=False),
    Verb("ros sim", ("ros", "sim", "scenario.toml", "--out", "{out}"),
         reads=("scenario.toml",), toml="scenario.toml", writes={"--out": "folder"},
         quick=False),
    Verb("ros latency", ("ros", "latency", "--json", "{out}"), writes={"--json": "file"},
         quick=False),
    # A fit reads every scan of the recording (the harness's 12 are too few to fit: exit 2).
    Verb("laser fit", ("laser", "fit", "rec.bag", "--out", "{out}"), reads=("rec.bag",),
         writes={"--out": "file"}, quick=False),
    Verb("laser presets", ("laser", "presets")),
    # Without the ros2 extra (the test venv) every call ends at cyclonedds' import.
    Verb("ros2 node", ("ros2", "node", "scenario.toml"), reads=("scenario.toml",),
         quick=False),
    Verb("ros2 sim", ("ros2", "sim", "scenario.toml", "--out", "{out}"),
         reads=("scenario.toml",), writes={"--out": "folder"}, quick=False),
    Verb("ros2 latency", ("ros2", "latency", "--json", "{out}"), writes={"--json": "file"},
         quick=False),
)
VERB = {v.name: v for v in VERBS}


# -- the workspace: one valid file of each kind, made once --------------------------------------

@pytest.fixture(scope="module")
def workspace(tmp_path_factory) -> Path:
    ws = tmp_path_factory.mktemp("hostile-ws")
    (ws / "scenario.toml").write_text(SHORT_SCENARIO)
    (ws / "map.toml").write_text(MAP_SCENARIO)
    (ws / "room.yaml").write_text(MAP_YAML)
    (ws / "room.pgm").write_bytes(MAP_PGM)
    (ws / "spec.toml").write_text(SPEC)
    from mpcshare.bench.recordings import synthetic_recording
    from mpcshare.world.recordings import write_bag

    scans, poses = synthetic_recording(12)
    write_bag(ws / "rec.bag", scans, poses)
    from mpcshare.world.recordings import carmen_text

    (ws / "rec.log").write_text(carmen_text(scans, poses))
    with _cwd(ws):
        r = _call(["sweep", "spec.toml", "--store", "store.sqlite", "--workers", "0"])
        assert r.rc == 0, r.err
        r = _call(["drive", "scenario.toml", "--keyboard", "--steps", "4",
                   "--record", "session.jsonl"])
        assert r.rc == 0, r.err
    return ws


@contextlib.contextmanager
def _cwd(path: Path):
    old = os.getcwd()
    os.chdir(path)
    try:
        yield
    finally:
        os.chdir(old)


_case_counter = iter(range(10**9))


def new_case(workspace: Path, verb: Verb) -> Path:
    """A fresh folder with copies of what the verb reads."""
    d = workspace / "cases" / f"case{next(_case_counter)}"
    d.mkdir(parents=True)
    for name in verb.reads:
        shutil.copy(workspace / name, d / name)
    return d


# -- calling and checking --------------------------------------------------------------------

@dataclass
class Outcome:
    rc: int
    out: str
    err: str


class _Overtime(Exception):
    pass


def _alarm(signum, frame):
    raise _Overtime(f"a case ran longer than {CASE_BUDGET_S} s")


def _call(argv: list[str]) -> Outcome:
    out, err = io.StringIO(), io.StringIO()
    old = signal.signal(signal.SIGALRM, _alarm)
    signal.setitimer(signal.ITIMER_REAL, CASE_BUDGET_S)
    escaped = None
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            rc = main([str(a) for a in argv])
    except BaseException as e:  # noqa: BLE001 - the contract: nothing escapes main
        escaped = f"{type(e).__name__}: {str(e)[:300]}"
        del e  # drop the frames (and what they hold: a failed allocation's neighbours)
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)
    assert escaped is None, f"{argv}: an exception escaped main: {escaped}\n{err.getvalue()}"
    return Outcome(rc, out.getvalue(), err.getvalue())


def _listing(d: Path) -> dict[str, bytes | None]:
    out = {}
    for p in sorted(d.rglob("*")):
        if p.is_file() and not p.is_symlink():
            out[str(p.relative_to(d))] = p.read_bytes() if p.stat().st_size < 1 << 20 else b"?"
    return out


def _temporaries(d: Path) -> list[str]:
    """Files an atomic writer would have renamed away: ``.NAME.xxxx`` (and SQLite journals)."""
    return [str(p) for p in d.rglob(".*") if p.is_file()]


def run_case(family: str, verb: Verb, case: Path, argv: list[str],
             out: Path | None = None) -> Outcome:
    """Call a verb in its case folder and check the contract."""
    before = _listing(case)
    with _cwd(case):
        r = _call(argv)
    check(verb, r, case, argv, out, before)
    CASES[family] = CASES.get(family, 0) + 1
    return r


def check(verb: Verb, r: Outcome, case: Path, argv: list[str], out: Path | None,
          before: dict[str, bytes | None]) -> None:
    """The contract of one call (see the module docstring)."""
    what = f"{verb.name}: {argv}: rc {r.rc}\nstdout: {r.out[-2000:]}\nstderr: {r.err[-2000:]}"
    assert r.rc in verb.ok | {2}, what
    assert "Traceback" not in r.err, what
    if r.rc == 2:
        lines = r.err.splitlines()
        assert len(lines) == 1 and lines[0].startswith("error: "), what
    else:
        assert not any(line.startswith("error: ") for line in r.err.splitlines()), what
    left = _temporaries(case)
    assert not left, f"{what}\ntemporary files left: {left}"
    if out is None:
        return
    if r.rc == 0 and verb.produces:
        for name in verb.produces:
            assert (out / name).is_file(), what
        summary = json.loads((out / "summary.json").read_text())
        rows = (out / "trace.csv").read_text().splitlines()
        assert len(rows) == summary["steps"] + 1, what
    if r.rc == 2:
        rel = out.relative_to(case) if out.is_relative_to(case) else None
        now = _listing(case)
        for name, data in now.items():
            if rel is not None and (name == str(rel) or name.startswith(f"{rel}/")):
                assert before.get(name) == data, f"{what}\n{name} written by a failed call"


# -- hostile values ---------------------------------------------------------------------------

NUMBERS = st.sampled_from([0, -1, 1, 2, 7, 10**6, 10**12, 2**63, -(2**63), 10**30, 0.0, -0.0,
                           0.5, 1e-300, 5e-324, 1e300, -1e300, 1e9, math.nan, math.inf,
                           -math.inf, 3.5, 1e5, 1e6])
STRINGS = st.sampled_from(["", " ", "x", "riccati", "circle", "human", "anm", "C",
                           "a\nb", "\x1b[31mred", "\u202egoal", "../../etc", "0", "1e3",
                           "true", "nan", "x" * 5000, "é", "\x00"])
scalars = st.one_of(NUMBERS, STRINGS, st.booleans(), st.integers(), st.floats(),
                    st.text(max_size=12), st.dates(),
                    st.times(), st.datetimes())
sizes = st.sampled_from([0, 1, 2, 3, 4, 50, 1001, 10_001]).map(lambda n: [0.5] * n)
values = st.one_of(
    scalars, sizes,
    st.recursive(scalars, lambda inner: st.lists(inner, max_size=4)
                 | st.dictionaries(st.text(max_size=5), inner, max_size=3), max_leaves=8),
)


@st.composite
def edited_toml(draw, text: str) -> str:
    """The document with one to three values replaced, deleted or added."""
    doc = parsed(text)
    for _ in range(draw(st.integers(1, 3))):
        paths = value_paths(doc)
        op = draw(st.sampled_from(["replace", "replace", "delete", "add"]))
        path = draw(st.sampled_from(paths))
        node = doc
        for k in path[:-1]:
            node = node[k]
        if op == "delete":
            del node[path[-1]]
        elif op == "add" and isinstance(node, dict):
            node[draw(st.sampled_from(["extra", "T", "id", "n", "trial", "max_trials"]))] = \
                draw(values)
        else:
            node[path[-1]] = draw(values)
        if not doc:
            break
    return to_toml(doc, unrepresentable="0")  # e.g. an integer beyond 64 bits


# -- memory bound for the in-process cases ---------------------------------------------------

@pytest.fixture(scope="module", autouse=True)
def memory_bound():
    """An address-space limit while the harness runs: a runaway allocation fails fast."""
    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    limit = address_space() + MEMORY_HEADROOM
    if hard != resource.RLIM_INFINITY:
        limit = min(limit, hard)
    resource.setrlimit(resource.RLIMIT_AS, (limit, hard))
    try:
        yield limit
    finally:
        resource.setrlimit(resource.RLIMIT_AS, (soft, hard))


# -- 1. values in scenario and spec files ---------------------------------------------------

TOML_VERBS = [v for v in VERBS if v.toml is not None]


@pytest.mark.parametrize("name", [v.name for v in TOML_VERBS])
@settings(FUZZ, max_examples=400)
@given(data=st.data())
def test_toml_values(workspace, name, data):
    verb = VERB[name]
    case = new_case(workspace, verb)
    text = (workspace / verb.toml).read_text()
    (case / verb.toml).write_text(data.draw(edited_toml(text)))
    out = case / "out"
    argv = [a.replace("{out}", str(out)) for a in verb.argv]
    run_case("toml values", verb, case, argv, out)


# -- 2. --set KEY=VALUE ----------------------------------------------------------------------

SET_KEYS = [k for k, _ in override_keys() if "ID" not in k and ".N." not in k] + [
    "obstacles.B.radius", "obstacles.C.vertices", "obstacles.0.height", "obstacles.9.x",
    "faults.0.kind", "faults.0.start", "obstacles", "faults", "laser", "sim.T.x", "nope"]


@settings(FUZZ, max_examples=700)
@given(key=st.sampled_from(SET_KEYS), value=values)
def test_set_values(workspace, key, value):
    verb = VERB["run"]
    case = new_case(workspace, verb)
    out = case / "out"
    try:
        text = toml_value(value)
    except TypeError:
        text = "0"
    argv = ["run", "scenario.toml", "--set", f"{key}={text}", "--out", str(out)]
    run_case("--set values", verb, case, argv, out)


# -- 3. argument values, from each verb's parser --------------------------------------------

def _options(path: tuple[str, ...]) -> list[str]:
    p = PARSER
    for name in path:
        p = _subparsers(p)[name]
    return [a.option_strings[-1] for a in p._actions
            if a.option_strings and a.nargs != 0 and a.dest != "help"]


ARG_VALUES = st.one_of(
    st.sampled_from(["", "-1", "0", "1", "501", "100000", "99999999999999999999", "nan",
                     "1.5", "x", "qpsolvers:nope", "riccati", "casadi", "tcp://", "local",
                     "/", "/dev/null", "/proc/self/mem", "a\nb", "\x1b[2J", "-", "--out",
                     "x" * 5000, "robot", "sim.T=1"]),
    st.integers(-(2**70), 2**70).map(str),
    st.text(max_size=8),
)


#: Values that a slow verb (``bench``, ``figures``) must refuse before any work: names no
#: section or figure has, and output targets no file can have.
FAIL_FIRST_NAMES = ["", "\x00", "robot\x00", "nope", "fig99", "a\nb", "x" * 5000, "-1",
                    "world,nope", "\x1b[2J"]
FAIL_FIRST_TARGETS = ["", "\x00", "out\x00.json", "x" * 5000]


@pytest.mark.parametrize("name", [v.name for v in VERBS if v.name not in ("run-map",)])
@settings(FUZZ, max_examples=60)
@given(data=st.data())
def test_argument_values(workspace, name, data):
    verb = VERB[name]
    options = _options(verb.path)
    if not options:
        options = ["--keys"]
    case = new_case(workspace, verb)
    out = case / "out"
    argv = [a.replace("{out}", str(out)) for a in verb.argv]
    opt = data.draw(st.sampled_from(options))
    value = data.draw(ARG_VALUES)
    if not verb.quick:
        # A valid value would start minutes of work: only values that fail first.
        value = "robot\x00" if opt in ("--only", "--sequencer") else "\x00"
    if opt in argv:
        argv[argv.index(opt) + 1] = value
    else:
        argv += [opt, value]
    if opt in verb.writes:
        out = case / value if value.strip() else None  # the value is the target now
    run_case("argument values", verb, case, argv, out)


SLOW_VALUES = [(v.name, opt, value) for v in VERBS if not v.quick
               for opt in _options(v.path)
               for value in (FAIL_FIRST_TARGETS if opt in v.writes else FAIL_FIRST_NAMES)]


@pytest.mark.parametrize("name, opt, value", SLOW_VALUES,
                         ids=[f"{n}{o}={v[:12]!r}" for n, o, v in SLOW_VALUES])
def test_slow_verbs_refuse_bad_values_before_any_work(workspace, name, opt, value):
    """``bench`` and ``figures`` (minutes when valid) refuse each bad value first: exit 2,
    one error line, nothing written. (Their rows of :func:`test_argument_values` only ever
    try a NUL byte, which a single check of every argument would catch.)"""
    verb = VERB[name]
    case = new_case(workspace, verb)
    argv = [a.replace("{out}", str(case / "out")) for a in verb.argv]
    if opt in argv:
        argv[argv.index(opt) + 1] = value
    else:
        argv += [opt, value]
    out = (case / value if value.strip() and "\x00" not in value else None) \
        if opt in verb.writes else case / "out"
    r = run_case("slow verbs' bad values", verb, case, argv, out)
    assert r.rc == 2, (argv, r.err)


# -- 4. corrupted bytes of every file a verb reads --------------------------------------------

CORRUPT = [(v.name, f) for v in VERBS for f in v.reads]


@pytest.mark.parametrize("name, file", CORRUPT, ids=[f"{n}:{f}" for n, f in CORRUPT])
@settings(FUZZ, max_examples=45)
@given(data=st.data())
def test_corrupted_inputs(workspace, name, file, data):
    verb = VERB[name]
    case = new_case(workspace, verb)
    raw = (workspace / file).read_bytes()
    (case / file).write_bytes(data.draw(corrupted(raw)))
    out = case / "out"
    argv = [a.replace("{out}", str(out)) for a in verb.argv]
    r = run_case("corrupted bytes", verb, case, argv, out)
    if file.endswith(".sqlite") and r.rc == 0:
        # Exit 0 on a store only if it is sound: a corrupt store is never read as done.
        con = sqlite3.connect(case / file)
        try:
            assert con.execute("PRAGMA integrity_check").fetchall() == [("ok",)]
        finally:
            con.close()


# -- 5. write targets ------------------------------------------------------------------------

TARGETS = ["a file", "a folder", "below a file", "empty path", "missing folder"]
WRITERS = [(v.name, opt, kind) for v in VERBS for opt, kind in v.writes.items()]


def _target(case: Path, what: str, kind: str) -> tuple[str, bool]:
    """A target of one kind, and whether the verb must refuse it (exit 2)."""
    (case / "a-file").write_text("not a folder\n")
    (case / "a-folder").mkdir()
    if what == "a file":
        return str(case / "a-file"), kind == "folder"
    if what == "a folder":
        return str(case / "a-folder"), kind == "file"
    if what == "below a file":
        return str(case / "a-file" / "x"), True
    if what == "empty path":
        return "", True
    return str(case / "no" / "such" / "x"), False


@pytest.mark.parametrize("name, opt, kind", WRITERS, ids=[f"{n}{o}" for n, o, _ in WRITERS])
@pytest.mark.parametrize("what", TARGETS)
def test_write_targets(workspace, name, opt, kind, what):
    verb = VERB[name]
    case = new_case(workspace, verb)
    target, refused = _target(case, what, kind)
    if not verb.quick and not refused:
        pytest.skip(f"{name}: a valid target would start minutes of work")
    argv = [a.replace("{out}", target) for a in verb.argv]
    r = run_case("write targets", verb, case, argv, Path(target) if target else None)
    if refused:
        assert r.rc == 2, (argv, r.err)
        assert f": {opt}: " in r.err, r.err
    # The file in the way is never overwritten (unless it is a file target, taken); a
    # refused call leaves the folder empty, and a folder target taken holds the outputs.
    # (This read "... or kind == 'folder'", always true for a folder verb: a refused folder
    # verb was never checked for leaving the folder empty.)
    if refused or what != "a file":
        assert (case / "a-file").read_text() == "not a folder\n"
    if refused:
        assert not any((case / "a-folder").iterdir()), (argv, r.err)
    elif what == "a folder":
        assert r.rc in {0} | verb.ok, (argv, r.err)
        if r.rc == 0:
            names = {q.name for q in (case / "a-folder").iterdir()}
            assert set(verb.produces) <= names, (argv, names)


def _mount(folder: Path, options: str) -> None:
    folder.mkdir()
    subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(folder)], check=True,
                   capture_output=True)


@pytest.fixture
def tiny_disks(tmp_path):
    """A read-only and a full tmpfs (root only), unmounted afterwards."""
    if os.geteuid() != 0:
        pytest.skip("mounting a tiny tmpfs (full and read-only targets) needs root; run the "
                    "harness as root to include these cases")
    ro, full = tmp_path / "ro", tmp_path / "full"
    mounted: list[Path] = []
    try:
        try:
            _mount(ro, "ro,size=64k")
            mounted.append(ro)
            _mount(full, "size=64k")
            mounted.append(full)
        except (OSError, subprocess.CalledProcessError) as e:
            pytest.skip(f"cannot mount a tmpfs here ({e}): full and read-only targets untested")
        fd = os.open(full / "filler", os.O_WRONLY | os.O_CREAT, 0o644)
        try:  # fill it: the next write gets ENOSPC
            with contextlib.suppress(OSError):
                while True:
                    os.write(fd, b"\0" * 4096)
            with contextlib.suppress(OSError):
                while True:
                    os.write(fd, b"\0")
        finally:
            os.close(fd)
        yield ro, full
    finally:
        for d in mounted:
            subprocess.run(["umount", "-l", str(d)], check=False, capture_output=True)


@pytest.mark.parametrize("name, opt, kind", WRITERS, ids=[f"{n}{o}" for n, o, _ in WRITERS])
@pytest.mark.parametrize("disk", ["read-only", "full"])
def test_write_targets_read_only_and_full(workspace, tiny_disks, name, opt, kind, disk):
    verb = VERB[name]
    ro, full = tiny_disks
    if disk == "full" and not verb.quick:
        pytest.skip(f"{name}: only a write after minutes of work would meet the full disk")
    case = new_case(workspace, verb)
    root = ro if disk == "read-only" else full
    target = root / ("out" if kind == "folder" else "out.file")
    argv = [a.replace("{out}", str(target)) for a in verb.argv]
    r = run_case("read-only and full targets", verb, case, argv, None)
    assert r.rc == 2, (argv, r.out, r.err)
    files = sorted(str(p.relative_to(root)) for p in root.rglob("*") if not p.is_dir())
    assert files == ([] if disk == "read-only" else ["filler"]), "partial output left"


# -- the table is the parser's ------------------------------------------------------------------

def test_every_verb_of_the_command_line_has_a_row_in_the_harness():
    """A verb added to ``mpcshare.cli.COMMANDS`` (or below one, as ``ros node``) without a
    row in :data:`VERBS` fails here, by name: the harness fuzzes only what its table lists.
    (Break: drop the ``generate`` row, or add a command to COMMANDS.)"""
    missing = sorted(" ".join(p) for p in parser_verbs() - {v.path for v in VERBS})
    assert not missing, f"verbs without a row in VERBS (tests/hostile/test_harness.py): {missing}"
    assert {p[0] for p in parser_verbs()} == set(COMMANDS)


def test_every_row_calls_a_verb_of_the_parser():
    """No row calls a verb that is gone (its cases would only test argparse's refusal)."""
    stale = [v.name for v in VERBS if v.path not in parser_verbs()]
    assert not stale, stale


# -- the count ---------------------------------------------------------------------------------

def test_harness_ran_enough_cases():
    # Runs after the generated tests (file order); fails if they were cut short.
    if sum(CASES.values()) == 0:
        pytest.skip("run with the harness's tests (this checks their count)")
    assert sum(CASES.values()) >= MIN_CASES, CASES
    print(f"\nhostile harness: {sum(CASES.values())} cases: {CASES}")

