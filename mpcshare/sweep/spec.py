"""Sweep specs: TOML files naming a base scenario, the values to sweep, modes and seeds.

A spec expands into trials, the product ``grid x random samples x modes x seeds``; each
trial is one call of the trial function (``mpcshare.runner.run_trial``) with ``--set``-style
overrides, and has a stable key: a hash of its canonical parameters.

A complete spec::

    scenario = "paper-doorway"          # built-in name, or a path relative to this file
    description = "door width x C"      # optional
    modes = ["human", "anm", "collaborative"]
    seeds = 10                          # 10 seeds: seed_base .. seed_base + 9, or a list
    seed_base = 0
    sample_seed = 1                     # seeds the Generator that draws [random]
    backend = "riccati"                 # optional: the runner's --sequencer
    horizon = 1                         # optional: the runner's --horizon

    [set]                               # fixed overrides, every trial (or a list "k=v")
    "human.tremor_amplitude" = 0.1

    [grid]                              # dotted key -> list of values: cartesian product
    "obstacles.door.width" = [0.6, 0.7, 0.8]
    "mediator.C" = [0.5, 1.0]

    [random]                            # dotted key -> range: n joint samples
    "mediator.P0" = { low = 0.4, high = 0.9, n = 4 }
    "human.lapse_rate" = { low = 0.01, high = 1.0, n = 4, log = true }

Keys are the scenario's dotted keys, as ``mpcshare run --set`` takes them (TOML dotted keys,
quoted or not, mean the same). Every key and value is validated against the base scenario
before any trial runs (:func:`load_spec`). ``[random]`` ranges are sampled jointly: all
have the same ``n``, and sample ``i`` takes the ``i``-th draw of every key (uniform on
``[low, high)``, or log-uniform with ``log = true``) from
``numpy.random.default_rng(sample_seed)``. The same seeds run in every cell (common random
numbers across cells).

The order of the draws, ``sample_order``:

- ``"key"`` (the default): key by key in sorted order, all ``n`` draws of one key
  (``rng.uniform(low, high, size=n)``) before the next key's;
- ``"trial"``: sample by sample, and within a sample the keys in the order the file writes
  them (one ``rng.uniform(low, high)`` each). The first ``m`` samples are then the same
  whatever ``n`` is, and a script that drew ``for i in range(n): for key in keys`` is
  reproduced exactly.

Draw variables and derived keys: a ``[random]`` key without a dot is a *variable*, drawn
like the others but not a scenario key (the scenario has no top-level number). A
``[derived]`` table computes scenario keys from the variables, one expression per key
(:mod:`mpcshare.sweep.derived`: numbers, the variables, ``+ - * /``, lists, ``round``,
``min``, ``max``, ``abs``, ``sqrt``, ``exp``, ``log``, ``sin``, ``cos``, ``floor``,
``ceil``; nothing else parses)::

    sample_order = "trial"
    seeds = "sample"                    # sample i runs with seed seed_base + i

    [random]
    edge = { low = 0.35, high = 0.80, n = 200 }
    turn = { low = 0.3, high = 1.0, n = 200 }

    [derived]
    "human.avoid_turn" = "round(turn, 4)"
    "goal" = "[5.0, round(edge, 4), 0.0]"        # a list of numbers

Every variable must be used by a derived key; the variables' values are recorded with each
trial (:attr:`Trial.draws`, a store column each) and enter its key. ``seeds = "sample"``
gives each sample its own seed instead of running every seed in every sample (it needs
``[random]``; ``seed_base`` is the first seed).

A spec expands into at most ``max_trials`` trials (default :data:`MAX_TRIALS`; a spec may
raise it up to :data:`HARD_MAX_TRIALS`, beyond which the trial list does not fit in memory):
the count is taken from the sizes before anything is built or validated. Each swept value is
validated alone, then every pair of values of two swept keys (or a grid value and a random
sample) together; a clash of three or more swept keys that no pair shows is reported by the
trial that meets it (a failed row naming the key).

A hidden key ``trial = "module:function"`` replaces the trial function: the studies' ones
(:mod:`mpcshare.sweep.trials`, the closed loop plus what its trace says), or stand-ins for
tests and benchmarks (:mod:`mpcshare.sweep.testing`); the default, the real closed loop, is
``mpcshare.runner:run_trial``. Only functions of this package's modules may be named
(``mpcshare.``...), so a spec file cannot make a sweep import arbitrary code.
"""

from __future__ import annotations

import datetime as dt
import hashlib
import itertools
import json
import math
import re
from collections.abc import Iterator
from dataclasses import dataclass, field, replace
from functools import cached_property
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from mpcshare.errors import InputError
from mpcshare.modes import Mode
from mpcshare.runspec import RunSpec
from mpcshare.scenario import (
    builtin_scenarios,
    load_scenario,
    parse_value,
    read_toml,
    validation_to_input_error,
)
from mpcshare.sweep.derived import FUNCTIONS, Expression, compile_expression
from mpcshare.sweep.trialfn import resolve_trial_fn
from mpcshare.toml_writer import toml_value

#: The trial function a spec runs unless it names another (``module:function``).
DEFAULT_TRIAL = "mpcshare.runner:run_trial"

_TRIAL_RE = re.compile(r"^mpcshare(\.[A-Za-z_]\w*)*:[A-Za-z]\w*$")

#: Default and largest number of trials of one spec (``max_trials`` raises the first).
MAX_TRIALS = 100_000
HARD_MAX_TRIALS = 1_000_000
_RANGE_KEYS = frozenset({"low", "high", "n", "log"})
_VARIABLE_RE = re.compile(r"^[A-Za-z_]\w*$", re.ASCII)


class RandomRange(BaseModel):
    """A range of one ``[random]`` key.

    Attributes
    ----------
    low, high : float
        Bounds of the draw, in the key's own unit; ``low < high``.
    n : int
        Number of samples (the same for every ``[random]`` key).
    log : bool
        Draw log-uniformly (needs ``low > 0``).
    """

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)
    low: float
    high: float
    n: int = Field(ge=1)
    log: bool = False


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


@dataclass(frozen=True)
class Trial:
    """One run of the trial function: a point of the sweep.

    Attributes
    ----------
    key : str
        Stable hash of the canonical parameters (32 hex digits).
    index : int
        Position in the spec's enumeration (grid, then samples, then modes, then seeds).
    scenario : str
        What the trial function is given: a built-in name or an absolute path.
    mode : str
        ``collaborative``, ``human`` or ``anm``.
    seed : int
        The run's seed.
    params : dict
        Every override, dotted key -> value: the ``set`` ones and the swept ones.
    backend : str or None
        Sequencer backend passed to the trial function (None: the scenario's).
    horizon : int or None
        Sequencer horizon M passed to the trial function (None: the scenario's).
    draws : dict
        The sample's draw variables (``[random]`` keys without a dot), name -> value:
        not overrides, but what the derived keys were computed from.
    sample : int or None
        Index of the trial's ``[random]`` sample (None without ``[random]``).
    """

    key: str
    index: int
    scenario: str
    mode: str
    seed: int
    params: dict[str, Any]
    backend: str | None = None
    horizon: int | None = None
    draws: dict[str, float] = field(default_factory=dict)
    sample: int | None = None

    @property
    def overrides(self) -> list[str]:
        """The ``--set``-style ``KEY=VALUE`` strings, in sorted key order."""
        return [f"{k}={toml_value(v)}" for k, v in sorted(self.params.items())]

    def run_spec(self) -> RunSpec:
        """The :class:`~mpcshare.runspec.RunSpec` the trial function is given."""
        return RunSpec(self.scenario, mode=self.mode, seed=self.seed,
                       overrides=tuple(self.overrides), backend=self.backend,
                       horizon=self.horizon)


@dataclass(frozen=True)
class Sweep:
    """A validated sweep spec, ready to expand into trials.

    Attributes
    ----------
    source : str
        The spec file (``<memory>`` if built in code).
    scenario : str
        The base scenario as the spec gives it.
    scenario_ref : str
        The base scenario for the trial function: a built-in name or an absolute path.
    scenario_sha256 : str
        Hash of the base scenario file's bytes (part of every trial key).
    modes : tuple of str
    seeds : tuple of int
    fixed : dict
        ``set`` overrides, dotted key -> value.
    grid : dict
        Dotted key -> tuple of values.
    random : dict
        Key -> :class:`RandomRange`, in the file's order: dotted scenario keys, and draw
        variables (no dot).
    derived : dict
        Dotted key -> :class:`~mpcshare.sweep.derived.Expression` over the variables.
    sample_seed : int
    sample_order : str
        ``"key"`` or ``"trial"`` (see the module docstring).
    seed_per_sample : bool
        ``seeds = "sample"``: sample ``i`` runs with seed ``seeds[0] + i`` only.
    backend : str or None
    horizon : int or None
    trial : str
        ``module:function`` of the trial function.
    description : str
    """

    source: str
    scenario: str
    scenario_ref: str
    scenario_sha256: str
    modes: tuple[str, ...]
    seeds: tuple[int, ...]
    fixed: dict[str, Any] = field(default_factory=dict)
    grid: dict[str, tuple[Any, ...]] = field(default_factory=dict)
    random: dict[str, RandomRange] = field(default_factory=dict)
    derived: dict[str, Expression] = field(default_factory=dict)
    sample_seed: int = 0
    sample_order: str = "key"
    seed_per_sample: bool = False
    backend: str | None = None
    horizon: int | None = None
    trial: str = DEFAULT_TRIAL
    description: str = ""

    @property
    def variables(self) -> tuple[str, ...]:
        """The draw variables: ``[random]`` keys without a dot, in the file's order."""
        return tuple(k for k in self.random if is_variable(k))

    @property
    def swept_keys(self) -> tuple[str, ...]:
        """The scenario keys a cell sets (grid, random and derived), sorted."""
        return tuple(sorted([*self.grid, *self._random_keys, *self.derived]))

    @property
    def param_keys(self) -> tuple[str, ...]:
        """Every overridden key (fixed, swept and derived), sorted."""
        return tuple(sorted([*self.fixed, *self.swept_keys]))

    @property
    def _random_keys(self) -> list[str]:
        return [k for k in self.random if not is_variable(k)]

    def canonical(self) -> dict[str, Any]:
        """The spec as canonical plain data: what :attr:`spec_hash` hashes."""
        return {
            "scenario": self.scenario,
            "scenario_sha256": self.scenario_sha256,
            "modes": list(self.modes),
            "seeds": list(self.seeds),
            "set": dict(sorted(self.fixed.items())),
            "grid": {k: list(v) for k, v in sorted(self.grid.items())},
            "random": {k: r.model_dump() for k, r in sorted(self.random.items())},
            "sample_seed": self.sample_seed,
            "backend": self.backend,
            "horizon": self.horizon,
            "trial": self.trial,
        } | self._canonical_extras()

    def _canonical_extras(self) -> dict[str, Any]:
        """The features a spec uses beyond the first format (absent: the old hash stays)."""
        out: dict[str, Any] = {}
        if self.sample_order != "key":
            out["sample_order"] = self.sample_order
            out["random_order"] = list(self.random)
        if self.derived:
            out["derived"] = {k: e.text for k, e in sorted(self.derived.items())}
        if self.seed_per_sample:
            out["seeds"] = "sample"
            out["seed_base"] = self.seeds[0]
        return out

    @cached_property
    def spec_hash(self) -> str:
        """Hash of :meth:`canonical` (32 hex digits): rows of a store carry it."""
        return _digest(self.canonical())

    @cached_property
    def draws(self) -> tuple[dict[str, float], ...]:
        """Every ``[random]`` key's draw (variables too): ``n`` dicts of key -> value.

        One empty dict if there is no ``[random]``.
        """
        return draw_samples(self.random, np.random.default_rng(self.sample_seed),
                            self.sample_order)

    @cached_property
    def samples(self) -> tuple[dict[str, Any], ...]:
        """The overrides each ``[random]`` sample adds: its dotted keys and derived keys."""
        return tuple(sample_overrides(d, self.derived) for d in self.draws)

    def cells(self) -> Iterator[dict[str, Any]]:
        """Every (grid point, random sample) as the overrides it adds, in a fixed order."""
        for _, cell, _ in self._cells():
            yield cell

    def _cells(self) -> Iterator[tuple[int, dict[str, Any], dict[str, float]]]:
        """(sample index, overrides, draw variables) of every cell, in a fixed order."""
        keys = sorted(self.grid)
        variables = self.variables
        for values in itertools.product(*(self.grid[k] for k in keys)):
            point = dict(zip(keys, values, strict=True))
            for i, (sample, drawn) in enumerate(zip(self.samples, self.draws, strict=True)):
                yield i, {**point, **sample}, {k: drawn[k] for k in variables}

    def n_trials(self) -> int:
        """Number of trials, without building them."""
        n_grid = math.prod(len(v) for v in self.grid.values())
        n_seeds = 1 if self.seed_per_sample else len(self.seeds)
        return n_grid * len(self.samples) * len(self.modes) * n_seeds

    def trials(self) -> list[Trial]:
        """The trials, product ``grid x samples x modes x seeds`` in that nesting order.

        With ``seeds = "sample"``: ``grid x samples x modes``, sample ``i`` on seed
        ``seeds[0] + i``.
        """
        out: list[Trial] = []
        for i, cell, drawn in self._cells():
            params = {**self.fixed, **cell}
            seeds = (self.seeds[0] + i,) if self.seed_per_sample else self.seeds
            sample = i if self.random else None
            for mode in self.modes:
                for seed in seeds:
                    key = trial_key(
                        self.scenario_sha256, mode, seed, params, self.backend, self.horizon,
                        self.trial, drawn,
                    )
                    out.append(
                        Trial(key, len(out), self.scenario_ref, mode, seed, dict(params),
                              self.backend, self.horizon, dict(drawn), sample)
                    )
        return out

    def with_trial(self, trial: str) -> Sweep:
        """The same sweep run by another trial function (a ``module:function`` name)."""
        return replace(self, trial=trial)


def canonical_json(obj: Any) -> str:
    """Sorted-key, compact JSON with exact floats: the text that keys and hashes are of."""
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), ensure_ascii=False)


def _digest(obj: Any) -> str:
    return hashlib.sha256(canonical_json(obj).encode("utf-8")).hexdigest()[:32]


def trial_key(
    scenario_sha256: str,
    mode: str,
    seed: int,
    params: dict[str, Any],
    backend: str | None,
    horizon: int | None,
    trial: str = DEFAULT_TRIAL,
    draws: dict[str, float] | None = None,
) -> str:
    """Stable key of a trial: a hash of everything that determines its outcome.

    The base scenario enters by the hash of its file, so editing the file gives new keys;
    the code does not (rows record the package version and git revision instead). Draw
    variables (``draws``) enter too, so that two samples whose derived keys round to the
    same values stay two trials; without them the key is what it always was.
    """
    fields: dict[str, Any] = {
        "scenario_sha256": scenario_sha256,
        "mode": mode,
        "seed": int(seed),
        "params": params,
        "backend": backend,
        "horizon": horizon,
        "trial": trial,
    }
    if draws:
        fields["draws"] = draws
    return _digest(fields)


def is_variable(key: str) -> bool:
    """A ``[random]`` key without a dot: a draw variable for ``[derived]``, not a scenario key."""
    return "." not in key


def sample_overrides(drawn: dict[str, float], derived: dict[str, Expression]) -> dict[str, Any]:
    """The overrides of one sample: its dotted ``[random]`` keys, then its derived keys.

    Raises
    ------
    ValueError
        ``KEY: message`` if a derived expression cannot be computed for this sample.
    """
    out: dict[str, Any] = {k: v for k, v in drawn.items() if not is_variable(k)}
    for key, expr in derived.items():
        try:
            out[key] = expr.evaluate(drawn)
        except ValueError as e:
            raise ValueError(f"{key}: {e}") from None
    return out


def draw_samples(
    ranges: dict[str, RandomRange], rng: np.random.Generator, order: str = "key"
) -> tuple[dict[str, float], ...]:
    """Draw the joint ``[random]`` samples.

    Parameters
    ----------
    ranges : dict
        Key -> range; every range has the same ``n``.
    rng : numpy.random.Generator
        The source of randomness.
    order : {"key", "trial"}
        ``"key"``: keys in sorted order, ``n`` values each (``rng.uniform(size=n)``);
        ``"trial"``: sample by sample, the keys in ``ranges``' order, one value each.

    Returns
    -------
    tuple of dict
        ``n`` samples (key -> float); one empty sample if ``ranges`` is empty.
    """
    if not ranges:
        return ({},)
    if order == "trial":
        n = next(iter(ranges.values())).n
        return tuple({k: _draw_one(r, rng) for k, r in ranges.items()} for _ in range(n))
    if order != "key":
        raise ValueError(f"unknown sample order {order!r}")
    columns: dict[str, list[float]] = {}
    for key in sorted(ranges):
        r = ranges[key]
        if r.log:
            draws = np.exp(rng.uniform(math.log(r.low), math.log(r.high), size=r.n))
        else:
            draws = rng.uniform(r.low, r.high, size=r.n)
        columns[key] = [float(x) for x in draws]
    n = len(next(iter(columns.values())))
    return tuple({k: columns[k][i] for k in columns} for i in range(n))


def _draw_one(r: RandomRange, rng: np.random.Generator) -> float:
    """One draw of a range (``sample_order = "trial"``)."""
    if r.log:
        return float(np.exp(rng.uniform(math.log(r.low), math.log(r.high))))
    return float(rng.uniform(r.low, r.high))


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


def _check_disjoint(file: str, sections: dict[str, dict[str, Any]]) -> None:
    """A key may be set once: not in two sections, nor inside another key's value."""
    owner: dict[str, str] = {}
    for section, keys in sections.items():
        for key in keys:
            if key in owner:
                raise InputError(file, f"{section}.{key}",
                                 f"also given in [{owner[key]}]: set each key in one place")
            owner[key] = section
    for key in owner:
        parts = key.split(".")
        for i in range(1, len(parts)):
            outer = ".".join(parts[:i])
            if outer in owner:
                raise InputError(file, f"{owner[key]}.{key}",
                                 f"inside {outer!r}, which [{owner[outer]}] sets as a whole")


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


def _validate_overrides(
    file: str, ref: str, base_items: list[str], extra: dict[str, Any], owners: dict[str, str]
) -> None:
    """Load the base scenario with ``base_items`` and ``extra``; blame the spec's key.

    ``owners`` maps each key of ``extra`` to its section (``set``, ``grid``, ``random``).
    """
    items = [f"{k}={toml_value(v)}" for k, v in extra.items()]
    try:
        load_scenario(ref, [*base_items, *items])
    except InputError as e:
        if e.file != "--set":
            raise InputError(file, "scenario", f"{e.file}: {e.key}: {e.message}") from None
        doc = read_toml(ref if Path(ref).is_file() else builtin_scenarios()[ref])
        for k in extra:
            for form in dict.fromkeys((k, _index_form(doc, k))):
                if e.key == form or e.key.startswith(form + "."):
                    # The key itself, or a key inside the value it sets.
                    tail = e.key[len(form):]
                    raise InputError(file, f"{owners[k]}.{k}{tail}", e.message) from None
                if form.startswith(e.key + "."):
                    # A table or list item on the way to the key does not exist.
                    raise InputError(file, f"{owners[k]}.{k}",
                                     f"{e.key}: {e.message}") from None
        together = ", ".join(items)
        raise InputError(file, e.key, f"{e.message} (with {together})") from None


def _check_backend(file: str, key: str, name: Any) -> None:
    """A sequencer backend must be one this installation has (it is the same everywhere)."""
    if name is None or not isinstance(name, str):
        return
    try:
        from mpcshare.sequencer import available_backends
    except ImportError:  # the sequencer layer predates its registry: the runner will tell
        return
    names = available_backends()
    if name not in names:
        raise InputError(file, key, f"backend {name!r} is unknown or not installed "
                         f"(available: {', '.join(names)})")


def _index_form(doc: dict[str, Any], key: str) -> str:
    """A dotted key with list items named by index (``obstacles.door.x`` -> ``obstacles.0.x``).

    The scenario's validation errors name list items by index; a spec names them by id.
    """
    node: Any = doc
    out: list[str] = []
    for part in key.split("."):
        if isinstance(node, list):
            idx = next((i for i, item in enumerate(node)
                        if isinstance(item, dict) and item.get("id") == part), None)
            if idx is None and part.isdigit() and int(part) < len(node):
                idx = int(part)
            if idx is None:
                return ".".join([*out, *key.split(".")[len(out):]])
            out.append(str(idx))
            node = node[idx]
        else:
            out.append(part)
            node = node.get(part) if isinstance(node, dict) else None
    return ".".join(out)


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
    _check_trial_name(file, raw.trial)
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
        raise InputError(file, "max_trials", _too_many(n_trials, raw.max_trials))

    keys = {"set": fixed, "grid": grid,
            "random": {k: r for k, r in random.items() if not is_variable(k)},
            "derived": derived}
    _check_disjoint(file, keys)
    _check_aliases(file, ref, keys)
    owners = {k: section for section, ks in keys.items() for k in ks}
    fixed_items = _validate_keys(file, ref, raw, fixed, grid, keys["random"], owners)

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
    samples = _computed_samples(file, sweep) if random else ()
    # Combinations: values valid alone may clash together; check every pair of factors.
    for cell in _pairs(grid, samples, every_sample=bool(derived)):
        _validate_overrides(file, ref, fixed_items, cell, owners)
    return sweep


def _seeds(file: str, raw: SweepFile) -> tuple[int, ...]:
    """The seeds: a count from ``seed_base``, a list, or ``"sample"`` (the first seed)."""
    if raw.seeds == "sample":
        seeds: tuple[int, ...] = (raw.seed_base or 0,)
    elif isinstance(raw.seeds, int):
        if raw.seeds < 1:
            raise InputError(file, "seeds", "a count of seeds must be at least 1")
        if raw.seeds * len(raw.modes) > raw.max_trials:
            raise InputError(file, "seeds", _too_many(raw.seeds * len(raw.modes), raw.max_trials))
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


def _check_trial_name(file: str, trial: str | None) -> None:
    """A ``trial`` function must be this package's, and importable before a store is opened."""
    if trial is None:
        return
    if not _TRIAL_RE.match(trial):
        raise InputError(file, "trial", "expected module:function, a trial function of this "
                         "package (mpcshare.MODULE:function)")
    try:
        resolve_trial_fn(trial)
    except (ImportError, AttributeError, TypeError) as e:
        raise InputError(file, "trial", f"cannot import the trial function: {e}") from None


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
        _check_plain(file, f"set.{k}", v)
    return fixed


def _grid(file: str, table: dict[str, Any]) -> dict[str, tuple[Any, ...]]:
    """``[grid]``: dotted key -> a non-empty list of distinct values."""
    grid: dict[str, tuple[Any, ...]] = {}
    for k, values in _flatten(table, file, "grid", lambda v: isinstance(v, list)).items():
        _check_plain(file, f"grid.{k}", values)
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


def _validate_keys(file: str, ref: str, raw: SweepFile, fixed: dict[str, Any],
                   grid: dict[str, tuple[Any, ...]], random: dict[str, RandomRange],
                   owners: dict[str, str]) -> list[str]:
    """Check the scenario keys, and return the fixed set as ``KEY=VALUE`` items.

    The fixed set once, each grid value, each range's ends, the backend and horizon.
    """
    fixed_items = [f"{k}={toml_value(v)}" for k, v in fixed.items()]
    _validate_overrides(file, ref, [], fixed, owners)
    for k, values in sorted(grid.items()):
        for v in values:
            _validate_overrides(file, ref, fixed_items, {k: v}, owners)
    for k, r in sorted(random.items()):
        for v in (r.low, r.high):
            _validate_overrides(file, ref, fixed_items, {k: v}, owners)
    for top, inner in (("backend", "sequencer.backend"), ("horizon", "sequencer.horizon")):
        if getattr(raw, top) is not None and inner in owners:
            raise InputError(file, f"{owners[inner]}.{inner}",
                             f"the top-level {top} would override it: give one of the two")
    _check_backend(file, "backend", raw.backend)
    for k, v in fixed.items():
        if k == "sequencer.backend":
            _check_backend(file, "set.sequencer.backend", v)
    for v in grid.get("sequencer.backend", ()):
        _check_backend(file, "grid.sequencer.backend", v)
    if raw.horizon is not None:
        try:
            load_scenario(ref, [*fixed_items, f"sequencer.horizon={raw.horizon}"])
        except InputError as e:
            raise InputError(file, "horizon", e.message) from None
    return fixed_items


def _computed_samples(file: str, sweep: Sweep) -> tuple[dict[str, Any], ...]:
    """The sweep's samples, a derived key that cannot be computed blamed on the spec."""
    try:
        return sweep.samples
    except ValueError as e:
        key, _, message = str(e).partition(": ")
        i = next(i for i, d in enumerate(sweep.draws)
                 if _fails(d, sweep.derived))
        drawn = ", ".join(f"{k} = {sweep.draws[i][k]!r}" for k in sweep.variables)
        raise InputError(file, f"derived.{key}", f"{message} (sample {i}: {drawn})") from None


def _fails(drawn: dict[str, float], derived: dict[str, Expression]) -> bool:
    try:
        sample_overrides(drawn, derived)
    except ValueError:
        return True
    return False


def _check_plain(file: str, key: str, value: Any) -> None:
    """A value no scenario key takes, whatever the key: a TOML date or time."""
    if isinstance(value, dt.date | dt.time):
        raise InputError(file, key, f"a date or time ({value.isoformat()}) is not a value "
                         "any scenario key takes")
    if isinstance(value, list | tuple):
        for v in value:
            _check_plain(file, key, v)
    elif isinstance(value, dict):
        for k, v in value.items():
            _check_plain(file, f"{key}.{k}", v)


def _too_many(n: int, limit: int) -> str:
    return (f"the spec expands to {n:,} trials, above the limit of {limit:,} (give "
            f"max_trials = N to run more, at most {HARD_MAX_TRIALS:,})")


def _pairs(
    grid: dict[str, tuple[Any, ...]], samples: tuple[dict[str, Any], ...],
    every_sample: bool = False,
) -> Iterator[dict[str, Any]]:
    """Every pair of values of two factors (grid keys, and the random samples as one).

    A cell is the product of all factors; two values that clash do so in every cell that
    holds both, so the pairs find each two-way clash in far fewer validations than cells.
    ``every_sample``: each sample is checked even if it sets one key (a derived value was
    never checked alone).
    """
    factors: list[list[dict[str, Any]]] = [[{k: v} for v in vals]
                                           for k, vals in sorted(grid.items())]
    if samples:
        factors.append([dict(s) for s in samples])
    for a, b in itertools.combinations(range(len(factors)), 2):
        for va in factors[a]:
            for vb in factors[b]:
                yield {**va, **vb}
    if len(factors) == 1 and samples:  # samples are joint: each is a combination itself
        yield from (dict(s) for s in samples if len(s) > 1 or every_sample)


def _check_aliases(file: str, ref: str, sections: dict[str, dict[str, Any]]) -> None:
    """Two keys that name one field (``obstacles.door.width`` and ``obstacles.0.width``).

    Each key is put in one form (list items by index) before keys are compared.
    """
    doc = read_toml(ref if Path(ref).is_file() else builtin_scenarios()[ref])
    owner: dict[str, str] = {}
    for section, keys in sections.items():
        for key in keys:
            form = _index_form(doc, key)
            for other_form, other in owner.items():
                same = form == other_form
                inside = form.startswith(other_form + ".") or other_form.startswith(form + ".")
                if same or inside:
                    rel = "the same field as" if same else "overlaps"
                    raise InputError(file, f"{section}.{key}",
                                     f"{rel} {other} ({form}): set each field once")
            owner[form] = f"{section}.{key}"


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
