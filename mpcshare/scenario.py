"""Scenario files: TOML, validated at load, overridable by dotted keys.

A scenario is a built-in name (``mpcshare scenarios`` lists them; the files live in
``mpcshare/scenarios/``) or a path to a TOML file. Every section maps onto one layer's
frozen parameter dataclass, so a file's keys are exactly the dataclasses' fields. Bad
input raises :class:`~mpcshare.errors.InputError` naming the file and the dotted key.

``--set KEY=VALUE`` overrides (:func:`apply_overrides`) address the same dotted keys;
an obstacle is addressed by its id (``obstacles.C.radius=0.3``) or its index; ids are
never numbers, so the two cannot name different obstacles.

Types are strict, as TOML writes them: a boolean is ``true``/``false``, not ``"yes"``; a
count is an integer (``2``, not ``2.0``); a string is quoted; a number where a float is
meant may be written as an integer (``t_max = 5``). Every number is finite (but a fault's
``duration = inf``), every coordinate and length at most :data:`MAX_COORDINATE` in size,
every other number at most :data:`MAX_MAGNITUDE`.
"""

from __future__ import annotations

import copy
import datetime as dt
import functools
import json
import math
import re
import tomllib
from collections.abc import Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ConfigDict, Field, PrivateAttr, ValidationError, model_validator

from mpcshare.deliberative.params import ANMParams, MediatorParams
from mpcshare.errors import InputError
from mpcshare.execution.params import ControllerParams, PlatformParams
from mpcshare.human.params import HumanParams
from mpcshare.inputs import LIMITS, describe_size, read_input
from mpcshare.laser_preset import apply_laser_preset
from mpcshare.param_types import NonNeg, Pos
from mpcshare.predictive_params import PredictiveParams
from mpcshare.safety.faults import FaultKind
from mpcshare.safety.params import SafetyParams
from mpcshare.schemes import DEFAULT as DEFAULT_SCHEME
from mpcshare.schemes import SCHEMES, scheme_of, settings_of
from mpcshare.sequencer.params import SequencerParams
from mpcshare.sim_params import SimParams
from mpcshare.toml_writer import toml_value
from mpcshare.world.obstacles import Obstacle, id_problem, shape_problem
from mpcshare.world.params import MAX_COORDINATE, LaserParams
from mpcshare.world.world import World

Pose = tuple[float, float, float]


@dataclass(frozen=True)
class FaultSpec:
    """A fault injected into a run (see the safety layer of the loop).

    Attributes
    ----------
    kind : str
        Which fault: one of :data:`mpcshare.safety.faults.FAULT_KINDS`.
    start : float
        Onset time in [s].
    duration : float
        Duration in [s] (``inf`` for the rest of the run).
    """

    __pydantic_config__ = ConfigDict(extra="forbid")
    kind: FaultKind
    start: NonNeg = 0.0
    duration: Pos = math.inf


#: Largest |value| of any other number in a scenario: far above every meaningful gain,
#: weight or count, far below where products overflow.
MAX_MAGNITUDE = 1e9

#: Sections whose numbers are coordinates or lengths in [m] (or angles, time and speeds of
#: the same size), bounded by :data:`MAX_COORDINATE`.
_LENGTH_SECTIONS = ("start", "goal", "obstacles", "human", "platform", "laser", "sim")

#: Most obstacles, faults and items of any other list in one scenario.
MAX_OBSTACLES = 1000
MAX_FAULTS = 100
MAX_LIST_ITEMS = 10_000

#: Largest scenario file in bytes (a scenario is a page of TOML; maps are separate files).
MAX_FILE_BYTES = LIMITS["scenario"]

#: Longest ``--set KEY=VALUE`` item in characters.
MAX_OVERRIDE_CHARS = 100_000


def _walk_numbers(node: Any, prefix: str) -> Any:
    if isinstance(node, bool):
        return
    if isinstance(node, float | int):
        yield prefix.rstrip("."), float(node)
    elif isinstance(node, dict):
        for k, v in node.items():
            yield from _walk_numbers(v, f"{prefix}{k}.")
    elif isinstance(node, list | tuple):
        for i, v in enumerate(node):
            yield from _walk_numbers(v, f"{prefix}{i}.")


class Scenario(BaseModel):
    """One scenario: the world, the agents and every layer's parameters.

    Sizes the paper leaves open are chosen in the scenario file and said there.
    """

    model_config = ConfigDict(extra="forbid", frozen=True)

    name: str
    description: str = ""
    scheme: str = DEFAULT_SCHEME
    start: Pose = (0.0, 0.0, 0.0)
    goal: Pose
    sim: SimParams = SimParams()
    platform: PlatformParams = PlatformParams()
    controller: ControllerParams = ControllerParams()
    laser: LaserParams = LaserParams()
    obstacles: list[Obstacle] = Field(default_factory=list, max_length=MAX_OBSTACLES)
    human: HumanParams = HumanParams()
    anm: ANMParams = ANMParams()
    mediator: MediatorParams = MediatorParams()
    sequencer: SequencerParams = SequencerParams()
    predictive: PredictiveParams = PredictiveParams()
    safety: SafetyParams = SafetyParams()
    faults: list[FaultSpec] = Field(default_factory=list, max_length=MAX_FAULTS)

    _source: str = PrivateAttr(default="<memory>")

    @model_validator(mode="after")
    def _numbers_finite(self) -> Scenario:
        for key, v in _walk_numbers(self.model_dump(), ""):
            if key.startswith("faults.") and key.endswith(".duration"):
                continue  # inf: for the rest of the run
            if not math.isfinite(v):
                raise ValueError(f"{key}: must be a finite number, got {v}")
            if key.split(".")[0] in _LENGTH_SECTIONS:
                if abs(v) > MAX_COORDINATE:
                    raise ValueError(f"{key}: |{v:g}| exceeds {MAX_COORDINATE:g} (m)")
            elif abs(v) > MAX_MAGNITUDE:
                raise ValueError(f"{key}: |{v:g}| exceeds {MAX_MAGNITUDE:g}")
        return self

    @model_validator(mode="after")
    def _scheme_known(self) -> Scenario:
        if not isinstance(self.scheme, str) or self.scheme not in SCHEMES:
            raise ValueError(f"scheme: unknown scheme {self.scheme!r} (known: "
                             f"{', '.join(SCHEMES)})")
        return self

    @model_validator(mode="after")
    def _ids_unique(self) -> Scenario:
        seen: set[str] = set()
        for i, ob in enumerate(self.obstacles):
            problem = id_problem(ob.id)
            if problem is not None:
                raise ValueError(f"obstacles.{i}.id: {problem}")
            shape = shape_problem(ob)
            if shape is not None:
                raise ValueError(f"obstacles.{i}.{shape[0]}: {shape[1]}")
            if ob.id in seen:
                raise ValueError(f"obstacles.{i}.id: duplicate obstacle id {ob.id!r}")
            seen.add(ob.id)
        return self

    @property
    def source(self) -> str:
        """The file this scenario was read from (``<memory>`` if built in code)."""
        return self._source

    @property
    def base_dir(self) -> Path:
        """Folder that relative paths in the file (maps) are resolved against."""
        return Path(self._source).parent if self._source != "<memory>" else Path.cwd()

    def build_world(self) -> World:
        """The world of this scenario (maps relative to its file's folder)."""
        return World(self.obstacles, self.base_dir)


def builtin_scenarios() -> dict[str, Path]:
    """Map each built-in scenario's name to its TOML file inside the package."""
    root = resources.files("mpcshare") / "scenarios"
    out: dict[str, Path] = {}
    for entry in sorted(root.iterdir(), key=lambda p: p.name):
        if entry.name.endswith(".toml"):
            out[entry.name[: -len(".toml")]] = Path(str(entry))
    return out


def _format_loc(loc: tuple[Any, ...]) -> str:
    parts = [str(p) for p in loc if not (isinstance(p, str) and p in _UNION_TAGS)]
    return ".".join(parts) or "(top)"


_UNION_TAGS = {"circle", "polygon", "wall", "doorway", "hole", "map"}


def _raw_at(doc: Any, loc: tuple[Any, ...]) -> tuple[bool, Any]:
    """The value at a validation error's location in the document as read, if found."""
    node = doc
    for part in loc:
        if isinstance(node, dict) and part in node:
            node = node[part]
        elif isinstance(node, list) and isinstance(part, int) and 0 <= part < len(node):
            node = node[part]
        elif isinstance(part, str) and part in _UNION_TAGS:
            continue
        else:
            return False, None
    return True, node


def _describe_raw(value: Any) -> str | None:
    """The message for a value no key takes, whatever its type: non-finite, a date."""
    if isinstance(value, float) and not math.isfinite(value):
        return f"must be a finite number, got {value}"
    if isinstance(value, dt.date | dt.time):
        return f"a date or time ({value.isoformat()}) is not a value any key takes"
    return None


def _toml_type(value: Any) -> str:
    for tp, name in ((bool, "a boolean"), (int, "an integer"), (float, "a float"),
                     (str, "a string"), (list, "an array"), (dict, "a table")):
        if isinstance(value, tp):
            return name
    return f"a {type(value).__name__}"


def _short(value: Any) -> str:
    text = repr(value) if not isinstance(value, bool) else str(value).lower()
    return text if len(text) <= 40 else text[:37] + "..."


def validation_to_input_error(
    file: str, err: ValidationError, doc: Any = None
) -> InputError:
    """Turn pydantic's first error into one ``FILE: KEY: message`` error.

    ``doc``, the document as read, lets a non-finite number or a date be said as such
    (rather than as the range or type the field wants).
    """
    first = err.errors()[0]
    loc = tuple(first.get("loc", ()))
    key = _format_loc(loc)
    msg = first.get("msg", "invalid value")
    if doc is not None and first.get("type") not in ("extra_forbidden",
                                                      "unexpected_keyword_argument"):
        found, raw = _raw_at(doc, loc)
        said = _describe_raw(raw) if found else None
        if said is not None:
            return InputError(file, key, said)
        if found and str(first.get("type", "")).endswith("_type"):
            msg = f"{msg}, got {_toml_type(raw)} {_short(raw)}"
    if first.get("type") == "unexpected_keyword_argument" or first.get("type") == "extra_forbidden":
        msg = "unknown key"
    elif first.get("type") == "missing":
        loc = tuple(first.get("loc", ()))
        msg = "missing item" if loc and isinstance(loc[-1], int) else "missing required key"
    elif first.get("type") in ("union_tag_invalid", "union_tag_not_found"):
        key = f"{key}.type"
        msg = "unknown obstacle type (circle, polygon, wall, doorway, hole, map)"
    elif msg.startswith("Value error, "):
        text = msg[len("Value error, ") :]
        # Validators name their field first ("tremor_band: need ..."): fold it into the key.
        m = re.match(r"([A-Za-z_][\w.]*): (.*)", text, re.S)
        if m:
            key = m.group(1) if key == "(top)" else f"{key}.{m.group(1)}"
            text = m.group(2)
        msg = text
    return InputError(file, key, msg)


def read_toml(path: str | Path, max_bytes: int = MAX_FILE_BYTES) -> dict[str, Any]:
    """Read a TOML file; an unreadable, malformed or oversized file is an :class:`InputError`."""
    return _parse_toml(str(path), _read_bytes(path, max_bytes))


@functools.lru_cache(maxsize=32)
def _read_scenario(path: str, raw: bytes) -> tuple[dict[str, Any], Scenario]:
    """A scenario file's document and its validation, once per content (sweeps ask often).

    The document is shared: callers copy it before changing it (:func:`apply_overrides`).
    """
    doc = _parse_toml(path, raw)
    return doc, scenario_from_dict(doc, path)


def _read_bytes(path: str | Path, max_bytes: int = MAX_FILE_BYTES) -> bytes:
    """A scenario file's or sweep spec's bytes (:func:`mpcshare.inputs.read_input`)."""
    raw = read_input(path, "scenario", str(path))
    if len(raw) > max_bytes:  # a caller's own bound, below the format's
        raise InputError(str(path), "(file)", f"larger than {describe_size(max_bytes)}")
    return raw


def _parse_toml(path: str, raw: bytes) -> dict[str, Any]:
    try:
        return tomllib.loads(raw.decode("utf-8"))
    except UnicodeDecodeError:
        raise InputError(str(path), "(file)", "not UTF-8 text") from None
    except tomllib.TOMLDecodeError as e:
        raise InputError(str(path), "(toml)", str(e)) from None


def resolve_scenario_path(name_or_path: str | Path) -> Path:
    """A built-in name or a path; an unknown name is an :class:`InputError`."""
    s = str(name_or_path)
    builtins = builtin_scenarios()
    if s in builtins:
        return builtins[s]
    p = Path(s)
    if p.suffix == ".toml" or p.exists() or "/" in s:
        return p
    names = ", ".join(builtins)
    raise InputError(s, "(scenario)", f"not a built-in scenario ({names}) nor a file")


def parse_value(text: str) -> Any:
    """Parse an override's VALUE as a TOML value; a bare word stays a string."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def list_index(items: list[Any], part: str) -> int | None:
    """The index a dotted key's ``part`` names in a list: a number is an index, a name an id.

    Obstacle ids are never numbers (:func:`mpcshare.world.obstacles.id_problem`), so the
    two cannot disagree; None if there is no such item.
    """
    if part.isdigit():
        idx = int(part)
        return idx if idx < len(items) else None
    for j, item in enumerate(items):
        if isinstance(item, dict) and item.get("id") == part:
            return j
    return None


def _no_item(parts: list[str], items: list[Any]) -> str:
    what = parts[-2] if len(parts) > 1 else "items"
    n = len(items)
    if what == "obstacles":
        ids = [str(it.get("id")) for it in items if isinstance(it, dict)][:8]
        return (f"no such item: no obstacle with id or index {parts[-1]!r} (the scenario has {n}"
                f"{': ' + ', '.join(ids) if ids else ''})")
    if what == "faults":
        return (f"no such item: no fault {parts[-1]!r}: the scenario has {n} fault{'s' * (n != 1)} "
                "(faults are numbered from 0; add a [[faults]] table to the file first)")
    return f"no such item {parts[-1]!r} (the list has {n}; items are numbered from 0)"


def _set_dotted(doc: dict[str, Any], key: str, value: Any) -> None:
    parts = key.split(".")
    if not key or any(not p for p in parts):
        raise InputError("--set", key or "(empty)", "empty key")
    node: Any = doc
    for i, part in enumerate(parts):
        last = i == len(parts) - 1
        where = ".".join(parts[: i + 1])
        if isinstance(node, list):
            idx = list_index(node, part)
            if idx is None:
                raise InputError("--set", where, _no_item(parts[: i + 1], node))
            if last:
                node[idx] = value
                return
            node = node[idx]
            continue
        if not isinstance(node, dict):
            raise InputError("--set", where, "not a table: cannot set a key inside it")
        if last:
            node[part] = value
            return
        if part not in node:
            if parts[i + 1].isdigit():  # an item of a list the document does not have
                raise InputError("--set", f"{where}.{parts[i + 1]}",
                                 _no_item(parts[: i + 2], []))
            node[part] = {}
        node = node[part]


def override_error_key(key: str, doc: dict[str, Any], overrides: Sequence[str]) -> str:
    """An error's key as the ``--set`` items wrote it: ``obstacles.door.width``, not ``.0.``.

    Validation names list items by index; where an override addressed the obstacle by its
    id, the error says the id, so that the key is the one the user typed.
    """
    parts = key.split(".")
    if len(parts) < 2 or parts[0] != "obstacles" or not parts[1].isdigit():
        return key
    items = doc.get("obstacles")
    i = int(parts[1])
    if not isinstance(items, list) or i >= len(items) or not isinstance(items[i], dict):
        return key
    oid = str(items[i].get("id", ""))
    typed = {o.split("=", 1)[0].strip() for o in overrides}
    if oid and any(t == f"obstacles.{oid}" or t.startswith(f"obstacles.{oid}.") for t in typed):
        return ".".join(["obstacles", oid, *parts[2:]])
    return key


def apply_overrides(doc: dict[str, Any], overrides: list[str] | tuple[str, ...]) -> dict[str, Any]:
    """Return a copy of a scenario document with ``KEY=VALUE`` overrides applied.

    Unknown keys are caught when the result is validated (:func:`scenario_from_dict`),
    which names them.
    """
    out = copy.deepcopy(doc)
    for item in overrides:
        if len(item) > MAX_OVERRIDE_CHARS:
            raise InputError("--set", item[:40] + "...",
                             f"longer than {MAX_OVERRIDE_CHARS} characters")
        if "=" not in item:
            raise InputError("--set", item, "expected KEY=VALUE")
        key, text = item.split("=", 1)
        _set_dotted(out, key.strip(), parse_value(text.strip()))
    return out


def _json_default(obj: Any) -> Any:
    if isinstance(obj, dt.date | dt.time):
        # No key takes a date: a table nothing accepts, said by validation_to_input_error.
        return {"(date)": obj.isoformat()}
    if hasattr(obj, "item"):  # numpy scalars from code
        return obj.item()
    raise TypeError(f"a {type(obj).__name__} is not a TOML value")


def validate_scenario(doc: dict[str, Any]) -> Scenario:
    """Validate a scenario document strictly (TOML's types); raises ``ValidationError``.

    The document goes through JSON so that pydantic's strict mode reads arrays as the
    tuples poses are, and accepts an integer where a float is meant (and nothing else).
    """
    text = json.dumps(doc, default=_json_default, allow_nan=True)
    return Scenario.model_validate_json(text, strict=True)


def _validate(doc: dict[str, Any], source: str) -> Scenario:
    list_problem = _long_list(doc, "")
    if list_problem is not None:
        raise InputError(source, *list_problem)
    doc = apply_laser_preset(doc, source)
    try:
        return validate_scenario(doc)
    except ValidationError as e:
        raise validation_to_input_error(source, e, doc) from None


def _long_list(node: Any, prefix: str) -> tuple[str, str] | None:
    if isinstance(node, list):
        if len(node) > MAX_LIST_ITEMS:
            return prefix.rstrip(".") or "(top)", f"at most {MAX_LIST_ITEMS} items"
        items: Any = enumerate(node)
    elif isinstance(node, dict):
        items = node.items()
    else:
        return None
    for k, v in items:
        if isinstance(v, list | dict):
            found = _long_list(v, f"{prefix}{k}.")
            if found is not None:
                return found
    return None


def scenario_from_dict(doc: dict[str, Any], source: str = "<memory>") -> Scenario:
    """Validate a scenario document; errors name ``source`` and the dotted key.

    Its scheme (the document's ``scheme``, or the default) sets its keys over the
    document's own values, as :func:`load_scenario` does for a file.
    """
    settings = scheme_items(doc) if isinstance(doc, dict) else ()
    if settings:
        try:
            doc = apply_overrides(doc, settings)
        except InputError:
            pass  # a key's table is no table: validating the document says where
    sc = _validate(doc, source)
    sc._source = source
    return sc


def load_scenario(
    name_or_path: str | Path, overrides: list[str] | tuple[str, ...] = ()
) -> Scenario:
    """Load a built-in or file scenario, apply ``--set`` overrides, validate.

    Parameters
    ----------
    name_or_path : str or Path
        A built-in name (``paper-obstacles``) or a TOML file.
    overrides : sequence of str
        ``KEY=VALUE`` items, VALUE in TOML syntax (a bare word is a string).

    The scenario's scheme (:mod:`mpcshare.schemes`: the last ``scheme=NAME`` override, the
    file's ``scheme`` key, or the default) sets its keys over the file's own values and
    under the overrides: file < scheme < ``--set``.

    Raises
    ------
    InputError
        With the file and the dotted key of the first problem.
    """
    path = resolve_scenario_path(name_or_path)
    doc, base = _read_scenario(str(path), _read_bytes(path))
    if not overrides:
        return base  # the file's own errors name the file (its scheme's keys are in)
    settings = scheme_items(doc, overrides)
    doc = apply_overrides(apply_overrides(doc, settings), overrides)
    try:
        sc = _validate(doc, str(path))
    except InputError as e:
        raise InputError("--set", override_error_key(e.key, doc, overrides), e.message) \
            from None
    sc._source = str(path)
    return sc


def scheme_items(doc: dict[str, Any], overrides: list[str] | tuple[str, ...] = ()
                 ) -> tuple[str, ...]:
    """The ``KEY=VALUE`` items the scheme a document runs sets (file < scheme < ``--set``).

    The scheme's settings (:func:`mpcshare.schemes.scheme_of`: the last ``scheme=``
    override, the document's key, or the default). Where an override switches the
    document from one scheme to another, the old scheme's keys that the new one does not
    set go back to their defaults first: a scene written under the collaborative scheme
    (``predictive.yield_person = true``) runs the predictive one as it is when asked to.
    """
    new = scheme_of(doc, overrides)
    old = doc.get("scheme", DEFAULT_SCHEME)
    items: list[str] = []
    if old != new:
        mine = {item.partition("=")[0].strip() for item in settings_of(new)}
        for item in settings_of(old):
            key = item.partition("=")[0].strip()
            if key not in mine:
                items.append(f"{key}={json.dumps(_default_of(key))}")
    return (*items, *settings_of(new))


def _default_of(key: str) -> Any:
    """The default value of a dotted scenario key (one a scheme sets)."""
    first, *rest = key.split(".")
    value = Scenario.model_fields[first].default
    for part in rest:
        value = getattr(value, part)
    return value


def scenario_to_dict(sc: Scenario) -> dict[str, Any]:
    """The validated scenario as plain data (for summaries and sweep stores)."""
    return sc.model_dump(mode="json")


def scenario_to_toml(sc: Scenario, defaults: bool = False) -> str:
    """The validated scenario as a scenario file: :func:`load_scenario` reads it back equal.

    Parameters
    ----------
    sc : Scenario
        The scenario.
    defaults : bool
        Write every key, defaults included (the file then pins today's defaults); by
        default only the keys that differ from their defaults are written (obstacles and
        faults whole), so that whatever supplies the defaults (a scheme, a newer version)
        still does. A key whose value is None (an optional limit that is off) is left out
        either way, which is what its default means.

    Tables come as ``[section]``, obstacles and faults as ``[[obstacles]]`` / ``[[faults]]``.
    """
    lines = [f"# Written by mpcshare (scenario_to_toml) from scenario {sc.name!r}."]

    def scalars(node: dict[str, Any]) -> None:
        for k, v in node.items():
            if v is None or isinstance(v, dict) or _is_table_list(v):
                continue
            lines.append(f"{k} = {toml_value(v)}")

    def tables(node: dict[str, Any], prefix: str) -> None:
        for k, v in node.items():
            if isinstance(v, dict):
                lines.extend(["", f"[{prefix}{k}]"])
                scalars(v)
                tables(v, f"{prefix}{k}.")
            elif _is_table_list(v):
                for item in v:
                    lines.extend(["", f"[[{prefix}{k}]]"])
                    scalars(item)
                    tables(item, f"{prefix}{k}.")

    doc = sc.model_dump(mode="json")
    if not defaults:
        full = doc
        doc = sc.model_dump(mode="json", exclude_defaults=True)
        for key in ("name", "goal", "obstacles", "faults"):
            if full[key] != []:
                doc[key] = full[key]
    scalars(doc)
    tables(doc, "")
    return "\n".join(lines) + "\n"


def _is_table_list(v: Any) -> bool:
    return isinstance(v, list) and bool(v) and all(isinstance(x, dict) for x in v)


def override_keys() -> list[tuple[str, str]]:
    """Every dotted key ``--set`` accepts, with its type, derived from the dataclasses.

    Obstacles are addressed as ``obstacles.ID.FIELD`` (or by index); faults as
    ``faults.N.FIELD``.
    """
    import dataclasses
    import typing

    out: list[tuple[str, str]] = []

    def type_name(tp: Any) -> str:
        s = str(tp).replace("typing.", "")
        return getattr(tp, "__name__", s) if not typing.get_args(tp) else s

    def walk(prefix: str, cls: Any) -> None:
        hints = typing.get_type_hints(cls, include_extras=False)
        for f in dataclasses.fields(cls):
            tp = hints.get(f.name, f.type)
            if dataclasses.is_dataclass(tp):
                walk(f"{prefix}{f.name}.", tp)
            else:
                out.append((f"{prefix}{f.name}", type_name(tp)))

    for name, info in Scenario.model_fields.items():
        tp = info.annotation
        if dataclasses.is_dataclass(tp):
            walk(f"{name}.", tp)
        elif name == "obstacles":
            out.append(("obstacles.ID.FIELD", "see the obstacle types"))
        elif name == "faults":
            walk("faults.N.", FaultSpec)
        else:
            out.append((name, type_name(tp)))
    return out


def keys_markdown() -> str:
    """The ``--set`` keys as the Markdown table the README shows, grouped by section."""
    groups: dict[str, list[str]] = {}
    for key, _ in override_keys():
        sec, _, rest = key.partition(".")
        groups.setdefault(sec if rest else "(top)", []).append(rest or key)
    from mpcshare.markdown import md_table

    rows = ([f"`{sec}`", ", ".join(f"`{k}`" for k in keys)] for sec, keys in groups.items())
    return md_table(["section", "keys"], rows, cell=str)
