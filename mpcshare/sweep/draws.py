"""The ``[random]`` draws of a sweep spec: its ranges, drawn jointly by key or by sample."""

from __future__ import annotations

import math

import numpy as np
from pydantic import BaseModel, ConfigDict, Field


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
