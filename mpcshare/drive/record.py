r"""Session recordings: one self-contained file per driven session, and its replay.

File format (``format = "mpcshare-session"``, ``format_version = 1``): JSON Lines, UTF-8,
one JSON object per line, written whole or not at all at the end of a session. Floats are
written with Python's ``json`` (shortest repr, so every float reads back bit for bit;
``Infinity`` and ``NaN`` may appear, as Python's ``json`` allows).

1. **Header** (first line)::

       {"format": "mpcshare-session", "format_version": 1, "mpcshare_version": "0.1.0",
        "recorded_at": "2025-01-01T12:00:00Z", "scenario": "paper-obstacles",
        "scenario_file": ".../paper-obstacles.toml", "overrides": ["sim.t_max=30"],
        "mode": "collaborative", "seed": 0, "T": 0.1, "backend": "riccati", "horizon": 1,
        "source": "keyboard", "input_fields": ["t", "v_axis", "omega_axis", "valid"],
        "scenario_doc": {...}}

   ``scenario_doc`` is the validated scenario (overrides applied) as plain data: a replay
   uses it, so a recording stays replayable when the scenario file changes or moves. A
   scenario with map obstacles also has ``maps``: each map's YAML text and image bytes
   (base64, with its SHA-256), by obstacle id, so the recording replays from any folder.
   ``scenario``, ``scenario_file`` and ``overrides`` say where it came from.

2. **One line per step k** (the raw human input the loop received at step k)::

       {"k": 0, "t": 0.0, "v_axis": 0.0, "omega_axis": 0.0, "valid": true}

   ``t`` in [s]; ``v_axis``, ``omega_axis`` the joystick deflections in [-1, 1] (forward
   and counter-clockwise positive); ``valid`` false when the device gave no usable reading.

3. **End** (last line)::

       {"end": {"termination": "stopped", "hit": null, "steps": 412,
                "summary": {...}, "trace_csv": "k,t,x,...\n0,0.0,...\n", "realtime": {...}}}

   ``summary`` is exactly ``summary.json`` of ``mpcshare run`` and ``trace_csv`` exactly its
   ``trace.csv`` text; ``termination`` is ``stopped`` when the driver quit (Esc, window
   closed) before the run ended by itself.

A replay (:func:`replay_session`) rebuilds the loop from the header, feeds it the recorded
inputs step by step (:class:`ReplaySource`) and stops where the session stopped; the loop
is deterministic given the seed, so the replayed trace equals the recorded one in every
column but ``solve_us`` (a measured solver time) — :func:`compare_traces` checks it.
"""

from __future__ import annotations

import csv
import io
import json
import math
import tempfile
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from mpcshare.atomic import atomic_write_text
from mpcshare.errors import InputError
from mpcshare.human import HumanInput
from mpcshare.inputs import read_input
from mpcshare.loop import Loop, RunResult
from mpcshare.runner import summarize, trace_csv
from mpcshare.runspec import RunSpec
from mpcshare.scenario import Scenario, scenario_from_dict

SESSION_FORMAT = "mpcshare-session"
FORMAT_VERSION = 1

#: Trace columns that measure the computer, not the run: not compared by a replay.
TIMING_COLUMNS = ("solve_us",)


class ReplaySource:
    """A human source that gives back recorded inputs, one per step, in order.

    Implements the :class:`~mpcshare.human.HumanSource` interface. Step k returns the k-th
    recorded :class:`~mpcshare.human.HumanInput` unchanged (its own ``t`` included), whatever
    ``t`` and ``pose`` the loop passes; past the end it returns a released, invalid stick
    (``v_axis = omega_axis = 0``, ``valid = False``).

    Parameters
    ----------
    inputs : sequence of HumanInput
        The recorded inputs, step 0 first.
    """

    def __init__(self, inputs: Sequence[HumanInput]) -> None:
        self.inputs = list(inputs)
        self._i = 0

    def reset(self, rng: np.random.Generator) -> None:
        """Rewind to the first input (``rng`` is unused: a replay draws nothing)."""
        self._i = 0

    @property
    def exhausted(self) -> bool:
        """True once every recorded input has been given out."""
        return self._i >= len(self.inputs)

    def step(self, t: float, pose: np.ndarray) -> HumanInput:
        """The next recorded input (``t`` in [s] and ``pose`` are ignored)."""
        if self.exhausted:
            return HumanInput(t=float(t), v_axis=0.0, omega_axis=0.0, valid=False)
        inp = self.inputs[self._i]
        self._i += 1
        return inp


def input_to_dict(k: int, inp: HumanInput) -> dict[str, Any]:
    """One step line of a recording: ``{"k": k, <HumanInput fields>}``."""
    d: dict[str, Any] = {"k": int(k)}
    for name, v in asdict(inp).items():
        d[name] = bool(v) if isinstance(v, bool | np.bool_) else (
            float(v) if isinstance(v, float | np.floating) else v
        )
    return d


def input_from_dict(d: dict[str, Any]) -> HumanInput:
    """A :class:`~mpcshare.human.HumanInput` from one step line (``k`` dropped)."""
    names = {f.name for f in fields(HumanInput)}
    kw = {k: v for k, v in d.items() if k in names}
    return HumanInput(**kw)


@dataclass(frozen=True)
class Session:
    """A recorded session, as read back from its file.

    Attributes
    ----------
    header : dict
        The first line (scenario, overrides, mode, seed, T, backend, horizon, ...).
    inputs : list of HumanInput
        The raw human input the loop received at each step k.
    termination : str
        How the session ended (``stopped`` if the driver quit first).
    hit : str or None
        The obstacle hit or fallen into, if any.
    trace_csv : str
        The session's trace, exactly as ``mpcshare run`` writes ``trace.csv``.
    summary : dict
        The session's summary, exactly as ``mpcshare run`` writes ``summary.json``.
    end : dict
        The whole end line (with extras such as real-time statistics).
    """

    header: dict[str, Any]
    inputs: list[HumanInput]
    termination: str
    hit: str | None
    trace_csv: str
    summary: dict[str, Any]
    end: dict[str, Any] = field(default_factory=dict)

    @property
    def mode(self) -> str:
        """Who drove: collaborative, human or anm."""
        return str(self.header["mode"])

    @property
    def seed(self) -> int:
        """The loop's seed."""
        return int(self.header["seed"])

    @property
    def steps(self) -> int:
        """Number of recorded steps."""
        return len(self.inputs)


def session_header(
    loop: Loop,
    scenario_ref: str,
    overrides: Sequence[str] = (),
    source_label: str = "",
) -> dict[str, Any]:
    """The header line of a recording of ``loop`` (see the module docstring)."""
    from mpcshare import __version__

    sc = loop.scenario
    header = {
        "format": SESSION_FORMAT,
        "format_version": FORMAT_VERSION,
        "mpcshare_version": __version__,
        "recorded_at": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "scenario": str(scenario_ref),
        "scenario_file": sc.source,
        "overrides": [str(o) for o in overrides],
        "mode": loop.mode,
        "seed": int(loop.seed),
        "T": float(sc.sim.T),
        "backend": sc.sequencer.backend,
        "horizon": int(sc.sequencer.horizon),
        "source": source_label,
        "input_fields": [f.name for f in fields(HumanInput)],
        "scenario_doc": sc.model_dump(mode="python"),
    }
    maps = embedded_maps(sc)
    if maps:
        header["maps"] = maps
    _dumps(header)  # fail now, not after a long session, if something is not JSON
    return header


def embedded_maps(sc: Scenario) -> dict[str, dict[str, str]]:
    """The map files of a scenario's map obstacles, by obstacle id, to embed in a recording.

    Each is ``{"yaml_name", "yaml", "image_name", "image_base64", "sha256"}``: the YAML
    text and the image's bytes (base64) as they were when the session ran, so the recording
    replays from any folder (:func:`replay_session` writes them to a temporary folder).
    """
    import base64
    import hashlib

    from mpcshare.world.maps import read_map_files
    from mpcshare.world.obstacles import GridMap
    from mpcshare.world.world import resolve_map_path

    out: dict[str, dict[str, str]] = {}
    for ob in sc.obstacles:
        if isinstance(ob, GridMap):
            ypath = resolve_map_path(ob.yaml, sc.base_dir)
            text, image_name, data = read_map_files(ypath)
            out[ob.id] = {"yaml_name": ypath.name, "yaml": text, "image_name": image_name,
                          "image_base64": base64.b64encode(data).decode("ascii"),
                          "sha256": hashlib.sha256(data).hexdigest()}
    return out


def _json_default(o: Any) -> Any:
    """JSON for the few non-JSON types a scenario or record may hold (numpy, paths)."""
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, Path):
        return str(o)
    raise TypeError(f"{type(o).__name__} is not JSON serialisable")


def _dumps(obj: Any) -> str:
    return json.dumps(obj, separators=(",", ":"), default=_json_default)


def session_text(
    header: dict[str, Any],
    res: RunResult,
    summary: dict[str, Any],
    extra: dict[str, Any] | None = None,
) -> str:
    """The whole recording as JSON Lines text (header, one line per step, end)."""
    lines = [_dumps(header)]
    lines += [_dumps(input_to_dict(k, inp)) for k, inp in enumerate(res.inputs)]
    end = {
        "termination": res.termination,
        "hit": res.hit,
        "steps": len(res.records),
        "summary": summary,
        "trace_csv": trace_csv(res),
    }
    if extra:
        end.update(extra)
    lines.append(_dumps({"end": end}))
    return "\n".join(lines) + "\n"


def check_writable(path: str | Path, key: str = "--record") -> Path:
    """Fail early (before a session starts) if ``path`` cannot be written."""
    p = Path(path)
    parent = p.parent if str(p.parent) else Path(".")
    if p.is_dir():
        raise InputError(str(path), key, "is a directory, not a file")
    if not parent.is_dir():
        raise InputError(str(path), key, f"folder {parent} does not exist")
    import os

    if not os.access(parent, os.W_OK):
        raise InputError(str(path), key, f"folder {parent} is not writable")
    return p


def write_session(
    path: str | Path,
    header: dict[str, Any],
    res: RunResult,
    summary: dict[str, Any],
    extra: dict[str, Any] | None = None,
) -> None:
    """Write a recording whole or not at all (see the module docstring for the format).

    A write that fails after the session (a full disk) does not lose it: the recording is
    written to the system's temporary folder instead, and the error line says where.
    """
    p = check_writable(path)
    text = session_text(header, res, summary, extra)
    try:
        atomic_write_text(p, text)
    except OSError as e:
        why = e.strerror or str(e)
        import os

        spare = Path(tempfile.gettempdir()) / (
            f"mpcshare-session-{time.strftime('%Y%m%dT%H%M%S')}-{os.getpid()}.jsonl")
        try:
            atomic_write_text(spare, text)
        except OSError as e2:
            raise InputError(str(path), "--record", f"cannot write: {why}; the recording could "
                             f"not be saved elsewhere either ({e2.strerror or e2})") from None
        raise InputError(str(path), "--record", f"cannot write: {why}; the recording was "
                         f"saved to {spare} instead") from None


#: The fields of a step line and their JSON types (a boolean is not a number here).
_STEP_FIELDS = {"k": (int,), "t": (int, float), "v_axis": (int, float),
                "omega_axis": (int, float), "valid": (bool,)}


def _check_step(name: str, line: int, obj: dict[str, Any]) -> None:
    """One step line, type by type: ``"valid": "false"`` is not a stick reading."""
    extra = sorted(set(obj) - set(_STEP_FIELDS))
    if extra:
        raise InputError(name, f"line {line}", f"unknown key {extra[0]!r} in a step line")
    for key, tps in _STEP_FIELDS.items():
        if key not in obj:
            raise InputError(name, f"line {line}.{key}", "missing from the step line")
        v = obj[key]
        ok = isinstance(v, bool) if tps == (bool,) else (
            isinstance(v, tps) and not isinstance(v, bool))
        if not ok:
            want = "true or false" if tps == (bool,) else "a number"
            raise InputError(name, f"line {line}.{key}", f"must be {want}, got {v!r}"[:200])


def read_session(path: str | Path) -> Session:
    """Read a recording; a missing, truncated or foreign file is an :class:`InputError`."""
    name = str(path)
    try:
        text = read_input(path, "session", name).decode("utf-8")
    except UnicodeDecodeError:
        raise InputError(name, "(file)", "not UTF-8 text: not a session recording") from None
    lines = [ln for ln in text.splitlines() if ln.strip()]
    if not lines:
        raise InputError(name, "(file)", "empty file: not a session recording")
    objs = []
    for i, ln in enumerate(lines, start=1):
        try:
            obj = json.loads(ln)
        except json.JSONDecodeError as e:
            raise InputError(name, f"line {i}", f"not JSON: {e.msg}") from None
        if not isinstance(obj, dict):
            raise InputError(name, f"line {i}", "expected a JSON object")
        objs.append(obj)
    header = objs[0]
    if header.get("format") != SESSION_FORMAT:
        raise InputError(name, "format", f"not an {SESSION_FORMAT} recording")
    if header.get("format_version") != FORMAT_VERSION:
        raise InputError(name, "format_version",
                         f"version {header.get('format_version')!r} is not supported "
                         f"(this mpcshare reads version {FORMAT_VERSION})")
    for key in ("mode", "seed", "T", "scenario_doc"):
        if key not in header:
            raise InputError(name, key, "missing from the header line")
    for key, tps, what in (("mode", (str,), "a string"), ("seed", (int,), "an integer"),
                           ("T", (int, float), "a number"), ("scenario_doc", (dict,), "a table"),
                           ("maps", (dict,), "a table")):
        if key in header and (isinstance(header[key], bool) or not isinstance(header[key], tps)):
            raise InputError(name, key, f"must be {what}, got {header[key]!r}"[:200])
    if len(objs) < 2 or "end" not in objs[-1]:
        raise InputError(name, "end", "no end line: the recording is incomplete")
    end = objs[-1]["end"]
    inputs = []
    for i, obj in enumerate(objs[1:-1], start=2):
        if obj.get("k") != i - 2:
            raise InputError(name, f"line {i}", f"expected step k = {i - 2}, got {obj.get('k')!r}")
        _check_step(name, i, obj)
        inputs.append(input_from_dict(obj))
    if not isinstance(end, dict) or "termination" not in end or "trace_csv" not in end:
        raise InputError(name, "end", "the end line lacks termination or trace_csv")
    for key in ("termination", "trace_csv"):
        if not isinstance(end[key], str):
            raise InputError(name, f"end.{key}", f"must be a string, got {end[key]!r}"[:200])
    if not isinstance(end.get("summary", {}), dict):
        raise InputError(name, "end.summary", "must be a table")
    return Session(
        header=header, inputs=inputs, termination=str(end["termination"]),
        hit=end.get("hit"), trace_csv=str(end["trace_csv"]), summary=dict(end.get("summary", {})),
        end=end,
    )


def session_scenario(
    session: Session, file: str = "(session)", maps_dir: Path | None = None
) -> Scenario:
    """The scenario a session ran, rebuilt from its header's ``scenario_doc``.

    With ``maps_dir``, the header's embedded maps are written there and the map obstacles
    point at them (the scenario then loads from any folder).
    """
    src = str(session.header.get("scenario_file") or "<memory>")
    doc = session.header["scenario_doc"]
    if maps_dir is not None and session.header.get("maps"):
        doc = _with_embedded_maps(doc, session.header["maps"], maps_dir, file)
    try:
        sc = scenario_from_dict(doc, src)
    except InputError as e:
        raise InputError(file, f"scenario_doc.{e.key}", e.message) from None
    if not math.isclose(sc.sim.T, float(session.header["T"]), rel_tol=0, abs_tol=1e-12):
        raise InputError(file, "T", f"header T = {session.header['T']} but the scenario's "
                         f"sim.T = {sc.sim.T}")
    return sc


def replay_session(
    session: Session, file: str = "(session)"
) -> tuple[RunResult, dict[str, Any]]:
    """Re-run the loop on a session's recorded inputs; return the result and its summary.

    The loop is rebuilt from the header (scenario, mode, seed; the sequencer's backend and
    horizon are inside ``scenario_doc``) by a :class:`~mpcshare.runspec.RunSpec` and run
    (:meth:`~mpcshare.loop.Loop.run`) for as many steps as were recorded, stopping earlier
    only if the run ends by itself sooner: the summary is the one ``mpcshare run`` writes.
    """
    src = ReplaySource(session.inputs)
    with tempfile.TemporaryDirectory(prefix="mpcshare-maps-") as maps_dir:
        sc = session_scenario(session, file, Path(maps_dir))
        try:
            loop = RunSpec(sc, mode=session.mode, seed=session.seed).make_loop(human=src)
        except InputError as e:
            if e.file != sc.source:
                raise
            # The scenario came from the recording: its errors name the recording's key.
            raise InputError(file, f"scenario_doc.{e.key}", e.message) from None
    n = session.steps
    res = loop.run(stop=lambda done: done >= n)
    return res, summarize(res)


def _with_embedded_maps(
    doc: dict[str, Any], maps: dict[str, Any], folder: Path, file: str
) -> dict[str, Any]:
    """``doc`` with each embedded map written into ``folder`` and its obstacle pointed there."""
    import base64
    import binascii
    import copy
    import hashlib

    doc = copy.deepcopy(doc)
    for i, ob in enumerate(doc.get("obstacles") or []):
        if not isinstance(ob, dict) or ob.get("type") != "map" or ob.get("id") not in maps:
            continue
        m = maps[ob["id"]]
        where = f"maps.{ob['id']}"
        try:
            ymlname, imgname = Path(str(m["yaml_name"])).name, Path(str(m["image_name"])).name
            data = base64.b64decode(str(m["image_base64"]), validate=True)
            text = str(m["yaml"])
        except (KeyError, TypeError, binascii.Error) as e:
            raise InputError(file, where, f"bad embedded map: {e}") from None
        if hashlib.sha256(data).hexdigest() != m.get("sha256"):
            raise InputError(file, f"{where}.sha256", "the embedded image does not match its hash")
        if not ymlname or not imgname or ymlname == imgname:
            raise InputError(file, where, "bad embedded map file names")
        sub = folder / str(i)
        sub.mkdir()
        (sub / imgname).write_bytes(data)
        (sub / ymlname).write_text(text, encoding="utf-8")
        doc["obstacles"][i] = {**ob, "yaml": str(sub / ymlname)}
    return doc


def compare_traces(
    recorded: str, replayed: str, ignore: Sequence[str] = TIMING_COLUMNS
) -> str | None:
    """Compare two ``trace.csv`` texts cell by cell (exact text, so floats bit for bit).

    Returns None when they agree in every row and every column but ``ignore``; otherwise
    one line saying where they first differ.
    """
    a = list(csv.reader(io.StringIO(recorded)))
    b = list(csv.reader(io.StringIO(replayed)))
    if not a or not b:
        return "a trace is empty (no header)"
    if a[0] != b[0]:
        return f"columns differ: {a[0]} vs {b[0]}"
    cols = [i for i, c in enumerate(a[0]) if c not in set(ignore)]
    for k, (ra, rb) in enumerate(zip(a[1:], b[1:], strict=False)):
        for i in cols:
            if ra[i] != rb[i]:
                return (f"step {k}, column {a[0][i]}: recorded {ra[i]}, replayed {rb[i]}")
    if len(a) != len(b):
        return f"recorded {len(a) - 1} steps, replayed {len(b) - 1}"
    return None
