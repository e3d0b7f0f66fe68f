"""Scenario files: TOML, validated at load, overridable by dotted keys.

A scenario is a built-in name (``mpcshare scenarios`` lists them; the files live in
``mpcshare/scenarios/``) or a path to a TOML file. Every section maps onto one layer's
frozen parameter dataclass, so a file's keys are exactly the dataclasses' fields. Bad
input raises :class:`~mpcshare.errors.InputError` naming the file and the dotted key.

``--set KEY=VALUE`` overrides (:func:`apply_overrides`) address the same dotted keys;
an obstacle is addressed by its id (``obstacles.C.radius=0.3``) or its index.
"""

from __future__ import annotations

import copy
import math
import re
import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Annotated, Any

from pydantic import BaseModel, ConfigDict, Field, PrivateAttr, ValidationError, model_validator

from mpcshare.deliberative.params import ANMParams, MediatorParams
from mpcshare.errors import InputError
from mpcshare.execution.params import ControllerParams, PlatformParams
from mpcshare.human.params import HumanParams
from mpcshare.safety.faults import FaultKind
from mpcshare.safety.params import SafetyParams
from mpcshare.sequencer.params import SequencerParams
from mpcshare.sequencer.predictive.params import PredictiveParams
from mpcshare.sim_params import SimParams
from mpcshare.world.obstacles import Obstacle
from mpcshare.world.params import LaserParams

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
    start: Annotated[float, Field(ge=0)] = 0.0
    duration: Annotated[float, Field(gt=0)] = math.inf


#: Largest |coordinate| of a start or goal pose in [m]: beyond, float rounding eats the
#: centimetres that collisions are decided by.
MAX_COORDINATE = 1e5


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
    start: Pose = (0.0, 0.0, 0.0)
    goal: Pose
    sim: SimParams = SimParams()
    platform: PlatformParams = PlatformParams()
    controller: ControllerParams = ControllerParams()
    laser: LaserParams = LaserParams()
    obstacles: list[Obstacle] = Field(default_factory=list)
    human: HumanParams = HumanParams()
    anm: ANMParams = ANMParams()
    mediator: MediatorParams = MediatorParams()
    sequencer: SequencerParams = SequencerParams()
    predictive: PredictiveParams = PredictiveParams()
    safety: SafetyParams = SafetyParams()
    faults: list[FaultSpec] = Field(default_factory=list)

    _source: str = PrivateAttr(default="<memory>")

    @model_validator(mode="after")
    def _numbers_finite(self) -> Scenario:
        for key, v in _walk_numbers(self.model_dump(), ""):
            if key.startswith("faults.") and key.endswith(".duration"):
                continue  # inf: for the rest of the run
            if not math.isfinite(v):
                raise ValueError(f"{key}: must be a finite number, got {v}")
        for name in ("start", "goal"):
            for i, v in enumerate(getattr(self, name)):
                if abs(v) > MAX_COORDINATE:
                    raise ValueError(f"{name}.{i}: |{v}| exceeds {MAX_COORDINATE:g} m")
        return self

    @model_validator(mode="after")
    def _ids_unique(self) -> Scenario:
        seen: set[str] = set()
        for i, ob in enumerate(self.obstacles):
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


def validation_to_input_error(file: str, err: ValidationError) -> InputError:
    """Turn pydantic's first error into one ``FILE: KEY: message`` error."""
    first = err.errors()[0]
    key = _format_loc(tuple(first.get("loc", ())))
    msg = first.get("msg", "invalid value")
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


def read_toml(path: str | Path) -> dict[str, Any]:
    """Read a TOML file; an unreadable or malformed file is an :class:`InputError`."""
    p = Path(path)
    try:
        raw = p.read_bytes()
    except FileNotFoundError:
        raise InputError(str(path), "(file)", "no such file") from None
    except IsADirectoryError:
        raise InputError(str(path), "(file)", "is a directory, not a TOML file") from None
    except OSError as e:
        raise InputError(str(path), "(file)", f"cannot read: {e.strerror}") from None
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


def _set_dotted(doc: dict[str, Any], key: str, value: Any) -> None:
    parts = key.split(".")
    if not key or any(not p for p in parts):
        raise InputError("--set", key or "(empty)", "empty key")
    node: Any = doc
    for i, part in enumerate(parts):
        last = i == len(parts) - 1
        where = ".".join(parts[: i + 1])
        if isinstance(node, list):
            idx = None
            if part.isdigit():
                idx = int(part)
            else:
                for j, item in enumerate(node):
                    if isinstance(item, dict) and item.get("id") == part:
                        idx = j
                        break
            if idx is None or idx >= len(node):
                raise InputError("--set", where, "no such item (use an index or an obstacle id)")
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
            node[part] = {}
        node = node[part]


def apply_overrides(doc: dict[str, Any], overrides: list[str] | tuple[str, ...]) -> dict[str, Any]:
    """Return a copy of a scenario document with ``KEY=VALUE`` overrides applied.

    Unknown keys are caught when the result is validated (:func:`scenario_from_dict`),
    which names them.
    """
    out = copy.deepcopy(doc)
    for item in overrides:
        if "=" not in item:
            raise InputError("--set", item, "expected KEY=VALUE")
        key, text = item.split("=", 1)
        _set_dotted(out, key.strip(), parse_value(text.strip()))
    return out


def scenario_from_dict(doc: dict[str, Any], source: str = "<memory>") -> Scenario:
    """Validate a scenario document; errors name ``source`` and the dotted key."""
    try:
        sc = Scenario.model_validate(doc)
    except ValidationError as e:
        raise validation_to_input_error(source, e) from None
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

    Raises
    ------
    InputError
        With the file and the dotted key of the first problem.
    """
    path = resolve_scenario_path(name_or_path)
    doc = read_toml(path)
    if not overrides:
        return scenario_from_dict(doc, str(path))
    scenario_from_dict(doc, str(path))  # the file's own errors name the file
    doc = apply_overrides(doc, overrides)
    try:
        Scenario.model_validate(doc)
    except ValidationError as e:
        err = validation_to_input_error(str(path), e)
        raise InputError("--set", err.key, err.message) from None
    return scenario_from_dict(doc, str(path))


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
    from mpcshare.sweep.spec import toml_value  # the sweep layer builds on this module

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
