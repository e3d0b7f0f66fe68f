"""A sweep spec's keys and values checked against its base scenario, before any trial runs.

Each check raises :class:`~mpcshare.errors.InputError` naming the spec file and the spec's
own key (``grid.obstacles.door.width``), never the scenario's internal form of it.
"""

from __future__ import annotations

import datetime as dt
import itertools
import re
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from mpcshare.errors import InputError
from mpcshare.scenario import builtin_scenarios, load_scenario, read_toml
from mpcshare.sweep.derived import Expression, sample_overrides
from mpcshare.sweep.draws import RandomRange
from mpcshare.sweep.spec import HARD_MAX_TRIALS, Sweep
from mpcshare.sweep.trialfn import resolve_trial_fn
from mpcshare.toml_writer import toml_value

_TRIAL_RE = re.compile(r"^mpcshare(\.[A-Za-z_]\w*)*:[A-Za-z]\w*$")


def check_disjoint(file: str, sections: dict[str, dict[str, Any]]) -> None:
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


def validate_overrides(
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


def check_trial_name(file: str, trial: str | None) -> None:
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


def validate_keys(file: str, ref: str, backend: str | None, horizon: int | None,
                  fixed: dict[str, Any], grid: dict[str, tuple[Any, ...]],
                  random: dict[str, RandomRange], owners: dict[str, str]) -> list[str]:
    """Check the scenario keys, and return the fixed set as ``KEY=VALUE`` items.

    The fixed set once, each grid value, each range's ends, the backend and horizon.
    """
    fixed_items = [f"{k}={toml_value(v)}" for k, v in fixed.items()]
    validate_overrides(file, ref, [], fixed, owners)
    for k, values in sorted(grid.items()):
        for v in values:
            validate_overrides(file, ref, fixed_items, {k: v}, owners)
    for k, r in sorted(random.items()):
        for v in (r.low, r.high):
            validate_overrides(file, ref, fixed_items, {k: v}, owners)
    for top, value, inner in (("backend", backend, "sequencer.backend"),
                              ("horizon", horizon, "sequencer.horizon")):
        if value is not None and inner in owners:
            raise InputError(file, f"{owners[inner]}.{inner}",
                             f"the top-level {top} would override it: give one of the two")
    _check_backend(file, "backend", backend)
    for k, v in fixed.items():
        if k == "sequencer.backend":
            _check_backend(file, "set.sequencer.backend", v)
    for v in grid.get("sequencer.backend", ()):
        _check_backend(file, "grid.sequencer.backend", v)
    if horizon is not None:
        try:
            load_scenario(ref, [*fixed_items, f"sequencer.horizon={horizon}"])
        except InputError as e:
            raise InputError(file, "horizon", e.message) from None
    return fixed_items


def computed_samples(file: str, sweep: Sweep) -> tuple[dict[str, Any], ...]:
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


def check_plain(file: str, key: str, value: Any) -> None:
    """A value no scenario key takes, whatever the key: a TOML date or time."""
    if isinstance(value, dt.date | dt.time):
        raise InputError(file, key, f"a date or time ({value.isoformat()}) is not a value "
                         "any scenario key takes")
    if isinstance(value, list | tuple):
        for v in value:
            check_plain(file, key, v)
    elif isinstance(value, dict):
        for k, v in value.items():
            check_plain(file, f"{key}.{k}", v)


def too_many(n: int, limit: int) -> str:
    """The message of a spec that expands to more trials than its limit."""
    return (f"the spec expands to {n:,} trials, above the limit of {limit:,} (give "
            f"max_trials = N to run more, at most {HARD_MAX_TRIALS:,})")


def pairs(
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


def check_aliases(file: str, ref: str, sections: dict[str, dict[str, Any]]) -> None:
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
