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
before any trial runs (:func:`~mpcshare.sweep.read.load_spec`). ``[random]`` ranges are
sampled jointly: all have the same ``n``, and sample ``i`` takes the ``i``-th draw of every
key (uniform on ``[low, high)``, or log-uniform with ``log = true``) from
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

One module per concern: this one holds what a spec *is* (:class:`Sweep`, :class:`Trial`,
their keys); :mod:`.read` reads a file into one, :mod:`.validate` checks its keys and values
against the base scenario, :mod:`.draws` draws the ``[random]`` samples, and
:mod:`.derived` computes the derived keys.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from collections.abc import Iterator
from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import Any

import numpy as np

from mpcshare.runspec import RunSpec
from mpcshare.sweep.derived import Expression, is_variable, sample_overrides
from mpcshare.sweep.draws import RandomRange, draw_samples
from mpcshare.toml_writer import toml_value

#: The trial function a spec runs unless it names another (``module:function``).
DEFAULT_TRIAL = "mpcshare.runner:run_trial"


#: Default and largest number of trials of one spec (``max_trials`` raises the first).
MAX_TRIALS = 100_000


HARD_MAX_TRIALS = 1_000_000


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
        return digest(self.canonical())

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


def digest(obj: Any) -> str:
    """32 hex digits of the SHA-256 of an object's canonical JSON."""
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
    return digest(fields)
