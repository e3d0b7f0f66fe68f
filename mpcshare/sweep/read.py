"""Reading a sweep spec: the file's schema, its sections, and the validated :class:`Sweep`.

The format is in :mod:`mpcshare.sweep.spec`'s docstring.
"""

from __future__ import annotations

import hashlib
import math
import re
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from mpcshare.errors import InputError
from mpcshare.modes import Mode
from mpcshare.scenario import (
    builtin_scenarios,
    parse_value,
    read_toml,
    validation_to_input_error,
)
from mpcshare.sweep.derived import FUNCTIONS, Expression, compile_expression, is_variable
from mpcshare.sweep.draws import RandomRange
from mpcshare.sweep.spec import DEFAULT_TRIAL, HARD_MAX_TRIALS, MAX_TRIALS, Sweep, canonical_json
from mpcshare.sweep.validate import (
    check_aliases,
    check_disjoint,
    check_plain,
    check_trial_name,
    computed_samples,
    pairs,
    too_many,
    validate_keys,
    validate_overrides,
)
from mpcshare.toml_writer import toml_value

_RANGE_KEYS = frozenset({"low", "high", "n", "log"})


_VARIABLE_RE = re.compile(r"^[A-Za-z_]\w*$", re.ASCII)


class SweepFile(BaseModel):
    """The schema of a sweep spec file, checked at the file boundary (strict TOML types)."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)
    scenario: str
    description: str = ""
    modes: list[Mode] = Field(default_factory=lambda: ["collaborative"], min_length=1)
    seeds: int | list[int] | Literal["sample"] = 1
    seed_base: int | None = None
    sample_seed: int = Field(default=0, ge=0)
    sample_order: Literal["key", "trial"] = "key"
    backend: str | None = None
    horizon: int | None = Field(default=None, ge=1)
    set: dict[str, Any] | list[str] = Field(default_factory=dict)
    grid: dict[str, Any] = Field(default_factory=dict)
    random: dict[str, Any] = Field(default_factory=dict)
    derived: dict[str, Any] = Field(default_factory=dict)
    trial: str | None = None
    max_trials: int = Field(default=MAX_TRIALS, ge=1, le=HARD_MAX_TRIALS)


def load_spec(path: str | Path) -> Sweep:
    """Read and validate a sweep spec file (see the module's docstring for the format).

    Raises
    ------
    InputError
        ``FILE: KEY: message`` for the first problem.
    """
    p = Path(path)
    doc = read_toml(p)
    return spec_from_dict(doc, str(path), p.parent)


def spec_from_dict(
    doc: dict[str, Any], source: str = "<memory>", base_dir: str | Path | None = None
) -> Sweep:
    """Validate a spec document and the scenario keys it names.

    Parameters
    ----------
    doc : dict
        The parsed TOML.
    source : str
        The file's name, for errors.
    base_dir : str or Path, optional
        Folder that a scenario path is relative to (the spec's folder; default: cwd).

    Raises
    ------
    InputError
        Naming ``source`` and the dotted key of the first problem: an unknown key (in the
        spec or the scenario), an empty or non-list grid entry, a value of the wrong type,
        an unknown mode, a bad range, a derived expression that does not parse or cannot
        be computed for a sample.
    """
    file = source
    try:
        raw = SweepFile.model_validate(doc)
    except ValidationError as e:
        err = validation_to_input_error(file, e)
        key = re.sub(r"\.(int|list\[int\]|dict\[str,any\]|list\[str\]|literal\[[^\]]*\])"
                     r"(?=\.|$)", "", err.key, flags=re.IGNORECASE)
        raise InputError(file, key, err.message) from None

    bdir = Path(base_dir) if base_dir is not None else Path.cwd()
    ref, scenario_path = _resolve_base(raw.scenario, bdir, file)
    if len(set(raw.modes)) != len(raw.modes):
        raise InputError(file, "modes", "a mode is listed twice")
    seeds = _seeds(file, raw)
    check_trial_name(file, raw.trial)
    fixed = _fixed(file, raw.set)
    grid = _grid(file, raw.grid)
    random = _random(file, raw.random)
    derived = _derived(file, raw.derived, random)
    if raw.seeds == "sample" and not random:
        raise InputError(file, "seeds", '"sample" gives each [random] sample its seed: '
                         "the spec has no [random]")

    n_samples = next(iter(random.values())).n if random else 1
    n_seeds = 1 if raw.seeds == "sample" else len(seeds)
    n_trials = math.prod(len(v) for v in grid.values()) * n_samples * len(raw.modes) * n_seeds
    if n_trials > raw.max_trials:
        raise InputError(file, "max_trials", too_many(n_trials, raw.max_trials))

    keys = {"set": fixed, "grid": grid,
            "random": {k: r for k, r in random.items() if not is_variable(k)},
            "derived": derived}
    check_disjoint(file, keys)
    check_aliases(file, ref, keys)
    owners = {k: section for section, ks in keys.items() for k in ks}
    fixed_items = validate_keys(file, ref, raw.backend, raw.horizon, fixed, grid,
                                keys["random"], owners)

    sweep = Sweep(
        source=file,
        scenario=raw.scenario,
        scenario_ref=ref,
        scenario_sha256=_hash_file(scenario_path),
        modes=tuple(raw.modes),
        seeds=seeds,
        fixed=fixed,
        grid=grid,
        random=random,
        derived=derived,
        sample_seed=raw.sample_seed,
        sample_order=raw.sample_order,
        seed_per_sample=raw.seeds == "sample",
        backend=raw.backend,
        horizon=raw.horizon,
        trial=raw.trial or DEFAULT_TRIAL,
        description=raw.description,
    )
    samples = computed_samples(file, sweep) if random else ()
    # Combinations: values valid alone may clash together; check every pair of factors.
    for cell in pairs(grid, samples, every_sample=bool(derived)):
        validate_overrides(file, ref, fixed_items, cell, owners)
    return sweep


def _seeds(file: str, raw: SweepFile) -> tuple[int, ...]:
    """The seeds: a count from ``seed_base``, a list, or ``"sample"`` (the first seed)."""
    if raw.seeds == "sample":
        seeds: tuple[int, ...] = (raw.seed_base or 0,)
    elif isinstance(raw.seeds, int):
        if raw.seeds < 1:
            raise InputError(file, "seeds", "a count of seeds must be at least 1")
        if raw.seeds * len(raw.modes) > raw.max_trials:
            raise InputError(file, "seeds", too_many(raw.seeds * len(raw.modes), raw.max_trials))
        base = raw.seed_base or 0
        seeds = tuple(range(base, base + raw.seeds))
    else:
        if raw.seed_base is not None:
            raise InputError(file, "seed_base", "applies to a count of seeds, not a list")
        if not raw.seeds:
            raise InputError(file, "seeds", "empty list: give at least one seed")
        if len(set(raw.seeds)) != len(raw.seeds):
            raise InputError(file, "seeds", "a seed is listed twice")
        seeds = tuple(raw.seeds)
    if any(s < 0 for s in seeds):
        raise InputError(file, "seed_base" if raw.seeds == "sample" else "seeds",
                         "seeds must be >= 0")
    return seeds


def _fixed(file: str, table: dict[str, Any] | list[str]) -> dict[str, Any]:
    """``[set]``: a table of dotted keys, or a list of ``KEY=VALUE`` strings."""
    if isinstance(table, list):
        fixed: dict[str, Any] = {}
        for i, item in enumerate(table):
            if "=" not in item:
                raise InputError(file, f"set.{i}", "expected KEY=VALUE")
            k, text = item.split("=", 1)
            k = k.strip()
            if not k or any(not p for p in k.split(".")):
                raise InputError(file, f"set.{i}", "empty part in a dotted key")
            if k in fixed:
                raise InputError(file, f"set.{k}", "set twice")
            fixed[k] = parse_value(text.strip())
    else:
        fixed = _flatten(table, file, "set", lambda v: not isinstance(v, dict))
    for k, v in fixed.items():
        check_plain(file, f"set.{k}", v)
    return fixed


def _grid(file: str, table: dict[str, Any]) -> dict[str, tuple[Any, ...]]:
    """``[grid]``: dotted key -> a non-empty list of distinct values."""
    grid: dict[str, tuple[Any, ...]] = {}
    for k, values in _flatten(table, file, "grid", lambda v: isinstance(v, list)).items():
        check_plain(file, f"grid.{k}", values)
        if not isinstance(values, list):
            raise InputError(file, f"grid.{k}",
                             f"expected a list of values, got {type(values).__name__}")
        if not values:
            raise InputError(file, f"grid.{k}", "empty list: give at least one value")
        seen: list[str] = []
        for v in values:
            c = canonical_json(v)
            if c in seen:
                raise InputError(file, f"grid.{k}", f"value {toml_value(v)} is listed twice")
            seen.append(c)
        grid[k] = tuple(values)
    return grid


def _random(file: str, table: dict[str, Any]) -> dict[str, RandomRange]:
    """``[random]``: key -> range, in the file's order, every range with the same ``n``."""
    flat = _flatten(table, file, "random",
                    lambda v: isinstance(v, dict) and bool(_RANGE_KEYS & set(v)))
    random: dict[str, RandomRange] = {}
    for k, spec in flat.items():
        if not isinstance(spec, dict):
            raise InputError(file, f"random.{k}",
                             "expected a range table {low = ..., high = ..., n = ...}")
        try:
            r = RandomRange.model_validate(spec)
        except ValidationError as e:
            err = validation_to_input_error(file, e)
            raise InputError(file, f"random.{k}.{err.key}", err.message) from None
        if not (math.isfinite(r.low) and math.isfinite(r.high)) or not r.low < r.high:
            raise InputError(file, f"random.{k}", "needs finite low < high")
        if r.log and r.low <= 0:
            raise InputError(file, f"random.{k}.low", "a log range needs low > 0")
        if is_variable(k) and not _VARIABLE_RE.match(k):
            raise InputError(file, f"random.{k}", "a draw variable (a key without a dot) "
                             "must be a name: letters, digits and _, not first a digit")
        if is_variable(k) and k in FUNCTIONS:
            raise InputError(file, f"random.{k}", f"{k!r} is a function of [derived]: "
                             "name the variable otherwise")
        random[k] = r
    if len({r.n for r in random.values()}) > 1:
        k = sorted(random)[-1]
        raise InputError(file, f"random.{k}.n",
                         "[random] keys are sampled jointly: give every range the same n")
    return random


def _derived(file: str, table: dict[str, Any], random: dict[str, RandomRange]
             ) -> dict[str, Expression]:
    """``[derived]``: dotted key -> expression over the draw variables; each variable used."""
    variables = [k for k in random if is_variable(k)]
    derived: dict[str, Expression] = {}
    for k, text in _flatten(table, file, "derived", lambda v: not isinstance(v, dict)).items():
        try:
            derived[k] = compile_expression(text, variables)
        except ValueError as e:
            raise InputError(file, f"derived.{k}", str(e)) from None
    used = {n for e in derived.values() for n in e.names}
    for k in variables:
        if k not in used:
            raise InputError(file, f"random.{k}",
                             "a key without a dot is a draw variable, and no [derived] key "
                             "uses it (a scenario key is dotted: section.key)")
    return derived


def _flatten(
    table: dict[str, Any], file: str, section: str, is_leaf: Any, prefix: str = ""
) -> dict[str, Any]:
    """Flatten nested TOML tables into dotted keys, stopping at what ``is_leaf`` accepts."""
    out: dict[str, Any] = {}
    for k, v in table.items():
        key = f"{prefix}{k}"
        if not k or any(not part.strip() for part in str(k).split(".")):
            raise InputError(file, f"{section}.{key}", "empty part in a dotted key")
        flat = _flatten(v, file, section, is_leaf, key + ".") \
            if isinstance(v, dict) and not is_leaf(v) else {key: v}
        for fk, fv in flat.items():
            if fk in out:  # "a.b" = ... and a.b = ... (or [section.a] b = ...)
                raise InputError(file, f"{section}.{fk}", "given twice")
            out[fk] = fv
    return out


def _hash_file(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _resolve_base(scenario: str, base_dir: Path, file: str) -> tuple[str, Path]:
    """The trial function's scenario argument and the file behind it."""
    builtins = builtin_scenarios()
    if scenario in builtins:
        return scenario, builtins[scenario]
    p = Path(scenario).expanduser()
    if not p.is_absolute():
        p = base_dir / p
    if not p.is_file():
        names = ", ".join(builtins)
        raise InputError(file, "scenario",
                         f"{scenario!r} is neither a built-in scenario ({names}) nor a file")
    return str(p.resolve()), p
