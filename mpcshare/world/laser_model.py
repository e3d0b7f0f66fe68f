"""What a real laser scanner does to the exact ranges: the artefacts of ``[laser]``.

The raycaster (:mod:`mpcshare.world.laser`) gives each beam's exact range to the nearest
surface crossing the scan plane. A real scanner reports something else, and this module
turns the one into the other, beam by beam, in this order (each step is skipped, and draws
nothing from the generator, when its key is at its default):

0. **Surfaces**: a beam whose return lies on an obstacle with ``laser_return = "dark"`` is
   lost with probability ``dark_dropout`` (no return: absorbed); on ``"glass"`` with
   probability ``glass_dropout`` it passes through and reads the surface behind (or no
   return if there is none).
1. **Mixed pixels** (``mixed_pixel``, ``mixed_jump``): where two neighbouring beams' exact
   ranges differ by more than ``mixed_jump`` [m] (both finite), with probability
   ``mixed_pixel`` one of the two (either, equally likely) reads ``near + u (far - near)``,
   ``u ~ U(0, 1)``: the beam's footprint straddles the edge and the scanner averages the
   two echoes (Ye and Borenstein 2002; Tuley et al. 2005).
2. **Noise**: Gaussian of ``noise_std`` [m] (the draw of before, unchanged), plus, on a
   fraction ``tail_fraction`` of the beams, a second Gaussian of ``tail_std`` [m]: a
   contaminated normal, whose tail beyond 5 sigma is what real scanners show (issue 16).
3. **Quantisation** to ``quantum`` [m] (round half to even, as ``numpy.round``).
4. **Range limits** (REP 117): above ``range_max`` no return, below ``range_min`` ``-inf``.
5. **Dropouts** of beams that have a return: independent with probability ``dropout``, or in
   bursts along the scan (a two-state Markov chain over the beams with stationary fraction
   ``dropout`` and mean run length ``dropout_burst``). A lost beam reads as no return.
6. **Invalid readings**: a beam that still has a return reads NaN with probability
   ``nan_fraction``.
7. **Encoding** of no-returns (``no_return``): REP 117's ``+inf``, NaN, or a driver's code
   (a finite value outside [range_min, range_max], which REP 117 makes invalid).

``time_jitter`` [s] is the scan-to-scan interval's standard deviation: :func:`scan_age`
draws each scan's age (half-normal, never negative) with the scale that gives it.
"""

from __future__ import annotations

import math

import numpy as np

from mpcshare.world.params import LaserParams

#: Surface classes an obstacle's ``laser_return`` names; "diffuse" returns every beam.
SURFACES = ("diffuse", "dark", "glass")

#: Standard deviation of the difference of two independent half-normal variates of scale 1:
#: sqrt(2 (1 - 2 / pi)). An age of scale s gives scan-to-scan intervals of std s times this.
_HALF_NORMAL_DIFF_STD = math.sqrt(2.0 * (1.0 - 2.0 / math.pi))


def beam_angles(params: LaserParams) -> np.ndarray:
    """(n,) beam angles in the scanner frame in [rad] (see :class:`LaserParams`).

    An explicit ``angles`` list; else ``beams`` spread evenly over [angle_min, angle_max];
    else ``angle_min + i angle_increment`` for ``i = 0 .. floor(span / increment)``.
    """
    if params.angles:
        return np.asarray(params.angles, dtype=float)
    if params.beams:
        inc = (params.angle_max - params.angle_min) / (params.beams - 1)
        return params.angle_min + inc * np.arange(params.beams)
    span = params.angle_max - params.angle_min
    n = int(math.floor(span / params.angle_increment + 1e-6)) + 1
    return params.angle_min + params.angle_increment * np.arange(n)


def beam_increment(params: LaserParams, angles: np.ndarray) -> float:
    """The scan message's ``angle_increment`` in [rad] for these beams (mean spacing)."""
    if not params.angles and not params.beams:
        return params.angle_increment
    return float(angles[-1] - angles[0]) / (len(angles) - 1)


def surface_dropouts(params: LaserParams) -> dict[str, float]:
    """The dropout probability of each non-diffuse surface class."""
    return {"dark": params.dark_dropout, "glass": params.glass_dropout}


def has_range_artefacts(params: LaserParams) -> bool:
    """True when any artefact after the noise (steps 1, 3, 5-7) is on."""
    return bool(params.mixed_pixel > 0 or params.quantum > 0 or params.tail_fraction > 0
                or params.dropout > 0 or params.nan_fraction > 0
                or params.no_return != "inf")


def mixed_pixels(r: np.ndarray, params: LaserParams, rng: np.random.Generator) -> np.ndarray:
    """Step 1 on exact ranges ``r`` [m]: a copy with mixed pixels at discontinuities."""
    if params.mixed_pixel <= 0 or len(r) < 2:
        return r
    a, b = r[:-1], r[1:]
    with np.errstate(invalid="ignore"):
        edge = np.isfinite(a) & np.isfinite(b) & (np.abs(b - a) > params.mixed_jump)
    i = np.flatnonzero(edge)
    if i.size == 0:
        return r
    hit = rng.random(i.size) < params.mixed_pixel
    i = i[hit]
    side = rng.random(i.size) < 0.5
    u = rng.random(i.size)
    out = r.copy()
    near, far = np.minimum(a[i], b[i]), np.maximum(a[i], b[i])
    out[np.where(side, i, i + 1)] = near + u * (far - near)
    return out


def burst_mask(n: int, fraction: float, burst: float, rng: np.random.Generator) -> np.ndarray:
    """(n,) dropout mask: stationary ``fraction``, runs of mean length ``burst`` beams.

    A two-state Markov chain along the beams: P(drop | previous dropped) = f + rho (1 - f),
    P(drop | previous kept) = f (1 - rho), whose mean run of drops is 1 / ((1 - f)(1 - rho));
    ``rho = 1 - 1 / ((1 - f) burst)``, clipped at 0 (independent beams). Drawn as its
    alternating runs (geometric lengths), not beam by beam.
    """
    if fraction <= 0.0 or n == 0:
        return np.zeros(n, dtype=bool)
    rho = max(0.0, 1.0 - 1.0 / ((1.0 - fraction) * burst))
    if rho == 0.0:
        return rng.random(n) < fraction
    # The chain as alternating runs: drops of geometric length (exit 1 - stay), kept beams
    # of geometric length (enter), the first state from the stationary law.
    stay, enter = fraction + rho * (1.0 - fraction), fraction * (1.0 - rho)
    first = rng.random() < fraction
    pair = 1.0 / (1.0 - stay) + 1.0 / enter
    m = int(1.5 * n / pair) + 8
    runs = np.empty((0, 2), dtype=np.int64)
    while runs.sum() < n:
        more = np.column_stack((rng.geometric(1.0 - stay, m), rng.geometric(enter, m)))
        runs = np.vstack((runs, more))
    seq = runs.ravel() if first else np.r_[rng.geometric(enter), runs.ravel()]
    state = np.zeros(seq.size, dtype=bool)
    state[0 if first else 1::2] = True
    return np.repeat(state, seq)[:n]


def apply_artefacts(r: np.ndarray, params: LaserParams, rng: np.random.Generator | None,
                    surface: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray:
    """The scanner's reading (steps 1-7 of the module docstring) of exact ranges ``r``.

    Parameters
    ----------
    r : numpy.ndarray
        (n,) exact ranges in [m], ``inf`` where a beam meets nothing.
    params : LaserParams
        The scanner.
    rng : numpy.random.Generator or None
        The laser's random stream; None: the deterministic steps only (limits,
        quantisation, encoding): no noise, no dropouts, no mixed pixels.
    surface : (numpy.ndarray, numpy.ndarray), optional
        Step 0's (n,) probability that each beam is lost to the surface it meets (0 for
        diffuse) and (n,) the exact range it reads then (``inf`` for dark, the surface
        behind for glass).

    Returns
    -------
    numpy.ndarray
        (n,) the ranges as the scanner reports them.
    """
    p = params
    if rng is not None:
        if surface is not None and np.any(surface[0] > 0):
            lost = rng.random(len(r)) < surface[0]
            r = np.where(lost, surface[1], r)
        r = mixed_pixels(r, p, rng)
        if p.noise_std > 0.0:
            r = r + rng.normal(0.0, p.noise_std, len(r))
        if p.tail_fraction > 0.0 and p.tail_std > 0.0:
            tail = np.flatnonzero(rng.random(len(r)) < p.tail_fraction)
            r[tail] += rng.normal(0.0, p.tail_std, tail.size)
    if p.quantum > 0.0:
        r = np.round(r / p.quantum) * p.quantum
    r[r > p.range_max] = np.inf
    r[r < p.range_min] = -np.inf
    if rng is not None:
        ret = np.isfinite(r)
        r[burst_mask(len(r), p.dropout, p.dropout_burst, rng) & ret] = np.inf
        if p.nan_fraction > 0.0:
            r[np.isfinite(r) & (rng.random(len(r)) < p.nan_fraction)] = np.nan
    if p.no_return != "inf":
        r[np.isposinf(r)] = math.nan if p.no_return == "nan" else float(p.no_return)
    return r


def scan_age(params: LaserParams, rng: np.random.Generator | None) -> float:
    """A scan's age in [s] at the step's time: half-normal, scale from ``time_jitter``.

    Consecutive ages' differences then have the standard deviation ``time_jitter``; 0 (and
    no draw) without jitter or without a generator.
    """
    if rng is None or params.time_jitter <= 0.0:
        return 0.0
    return abs(float(rng.normal(0.0, params.time_jitter / _HALF_NORMAL_DIFF_STD)))
