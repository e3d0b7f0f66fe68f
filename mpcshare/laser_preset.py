"""Laser presets: a ``[laser]`` table in a TOML file, named by a scenario's ``laser.preset``.

A preset is what ``mpcshare laser fit`` writes (:mod:`mpcshare.world.laser_fit`): a file
whose only table is ``[laser]``, with the scanner's keys (layout, limits, artefacts; not the
mount or the scan plane's height, which are the platform's). ``laser.preset = "NAME"`` names
a built-in preset (``mpcshare/scenarios/lasers/NAME.toml``, listed by
:func:`preset_names`), ``laser.preset = "FILE.toml"`` a file (relative to the scenario's
folder, else the working folder). The preset's values fill the scenario's ``[laser]`` table
under the keys the scenario sets itself (file < scheme < ``--set``, all over the preset).
"""

from __future__ import annotations

import copy
import math
import tomllib
from importlib import resources
from pathlib import Path
from typing import Any

from mpcshare.errors import InputError

#: Keys a preset may not set: the platform's, and the preset key itself (no chains).
NOT_IN_PRESET = ("height", "mount_x", "preset")

#: Largest preset file in bytes (a preset is a dozen keys; an explicit beam list of 6284
#: angles fits easily).
MAX_PRESET_BYTES = 1 << 18


def _preset_dir() -> Path:
    return Path(str(resources.files("mpcshare") / "scenarios" / "lasers"))


def preset_names() -> list[str]:
    """The built-in presets' names, sorted."""
    d = _preset_dir()
    return sorted(p.stem for p in d.glob("*.toml")) if d.is_dir() else []


def preset_path(name: str, base_dir: Path | None = None) -> Path:
    """The file of a built-in preset name or a path; an unknown one is an InputError."""
    if name in preset_names():
        return _preset_dir() / f"{name}.toml"
    p = Path(name)
    if p.suffix != ".toml":
        raise InputError("laser.preset", name, "not a built-in preset "
                         f"({', '.join(preset_names())}) nor a .toml file")
    if not p.is_absolute() and base_dir is not None and (base_dir / p).exists():
        return base_dir / p
    return p


def read_preset(name: str, base_dir: Path | None = None) -> dict[str, Any]:
    """The ``[laser]`` table of a preset (checked: only that table, no platform keys)."""
    path = preset_path(name, base_dir)
    where = str(path)
    try:
        with path.open("rb") as f:
            raw = f.read(MAX_PRESET_BYTES + 1)
    except FileNotFoundError:
        raise InputError(where, "(file)", "no such laser preset file") from None
    except OSError as e:
        raise InputError(where, "(file)", f"cannot read: {e.strerror}") from None
    if len(raw) > MAX_PRESET_BYTES:
        raise InputError(where, "(file)", f"larger than {MAX_PRESET_BYTES >> 10} KiB: not a "
                         "laser preset")
    try:
        doc = tomllib.loads(raw.decode("utf-8"))
    except UnicodeDecodeError:
        raise InputError(where, "(file)", "not UTF-8 text") from None
    except tomllib.TOMLDecodeError as e:
        raise InputError(where, "(toml)", str(e)) from None
    extra = sorted(set(doc) - {"laser"})
    if extra or not isinstance(doc.get("laser"), dict):
        raise InputError(str(path), extra[0] if extra else "laser",
                         "a laser preset has one table, [laser], and nothing else")
    table = doc["laser"]
    for key in NOT_IN_PRESET:
        if key in table:
            raise InputError(str(path), f"laser.{key}", "not a scanner's key: set it in the "
                             "scenario, not in a preset")
    return table


def apply_laser_preset(doc: dict[str, Any], source: str) -> dict[str, Any]:
    """``doc`` with its ``laser.preset``'s values under its own ``[laser]`` keys.

    The document is returned as it is when it names no preset; errors name ``source`` and
    ``laser.preset``, or the preset's file and its key.
    """
    laser = doc.get("laser")
    if not isinstance(laser, dict) or not laser.get("preset"):
        return doc
    name = laser["preset"]
    if not isinstance(name, str):
        return doc  # validation says what the key takes
    base = Path(source).parent if source not in ("<memory>", "--set") else None
    try:
        table = read_preset(name, base)
    except InputError as e:
        if e.key == name:  # an unknown name: said against the scenario's key
            raise InputError(source, "laser.preset", e.message) from None
        raise
    out = copy.copy(doc)
    out["laser"] = {**table, **laser}
    return out


def _toml_scalar(v: Any) -> str:
    if hasattr(v, "item") and not isinstance(v, list | tuple):  # a numpy scalar
        v = v.item()
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if not math.isfinite(v):
            raise ValueError(f"a preset's numbers are finite, got {v}")
        return repr(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_toml_scalar(x) for x in v) + "]"
    raise TypeError(f"not a TOML value: {type(v).__name__}")


def preset_to_toml(values: dict[str, Any], comments: list[str]) -> str:
    """A preset file: ``comments`` (each a ``#`` line) and the ``[laser]`` table."""
    lines = [f"# {c}" if c else "#" for c in comments]
    lines += ["", "[laser]"]
    lines += [f"{k} = {_toml_scalar(v)}" for k, v in values.items()]
    return "\n".join(lines) + "\n"
