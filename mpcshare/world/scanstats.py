"""What a recording's laser returns, set against the simulated LMS200's assumptions.

The simulator (:mod:`mpcshare.world.laser`) assumes: 361 beams over 180 deg at 0.5 deg; a
return for every beam that meets a surface within ``range_max`` (8.191 m), ``+inf`` only
beyond it, ``-inf`` only below ``range_min`` (0.05 m), never NaN; the exact range plus
independent Gaussian noise of 5 mm; continuous (unquantised) ranges; and a beam reads the
nearest surface it crosses, nothing between two (no mixed pixels). :func:`scan_statistics`
measures each of these on real scans:

- beam count, span, increment and the stated range limits;
- fractions of the beams that are no-returns (``+inf``), NaN, ``-inf``, and finite
  readings below the stated ``range_min`` (or 0.05 m, the simulator's, when none is
  stated);
- *dropouts*: no-returns whose two neighbours are returns nearer than ``DROPOUT_NEAR``
  (a beam that met a surface and read nothing: glass, black, a grazing angle);
- *mixed pixels*: returns lying between their two neighbours with both jumps above
  ``EDGE_JUMP`` (a reading in the gap between a foreground and a background edge);
- quantisation: the finest step the ranges come in (the smallest positive difference of
  sorted distinct values, over a sample);
- noise on static scenes: over pairs of consecutive scans taken at the same pose (within
  1 mm and 0.1 mrad), the robust standard deviation 1.4826 MAD(r_{k+1} - r_k) / sqrt(2) of
  the beams valid in both with a change under ``STATIC_GATE`` (so a person walking by does
  not count), and the fraction of those differences beyond 5 of those deviations (a
  Gaussian gives 4e-4 %).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from mpcshare.world.recordings import Recording

DROPOUT_NEAR = 3.0  # [m]
EDGE_JUMP = 0.3  # [m]
STATIC_GATE = 0.2  # [m]
SIM_RANGE_MIN = 0.05  # [m]


def scan_statistics(rec: Recording, max_scans: int = 2000) -> dict[str, Any]:
    """The measures of the module docstring over (up to ``max_scans`` evenly spaced) scans."""
    scans = rec.scans
    idx = np.unique(np.linspace(0, len(scans) - 1, min(len(scans), max_scans)).astype(int))
    beams = sorted({len(scans[i].ranges) for i in idx})
    s0 = scans[0]
    n = inf = nan = ninf = below = 0
    drop = mixed = valid = 0
    values = []
    for i in idx:
        s = scans[i]
        r = np.asarray(s.ranges, dtype=float)
        n += len(r)
        pinf = np.isposinf(r)
        inf += int(pinf.sum())
        nan += int(np.isnan(r).sum())
        ninf += int(np.isneginf(r).sum())
        fin = np.isfinite(r)
        rmin = s.range_min if s.range_min > 0 else SIM_RANGE_MIN
        below += int(np.count_nonzero(fin & (r < rmin)))
        ok = s.valid() & (r >= rmin)
        valid += int(ok.sum())
        if len(r) >= 3:
            left, mid, right = r[:-2], r[1:-1], r[2:]
            near = (np.isfinite(left) & np.isfinite(right) & (left < DROPOUT_NEAR)
                    & (right < DROPOUT_NEAR))
            drop += int(np.count_nonzero(pinf[1:-1] & near))
            ok3 = ok[:-2] & ok[1:-1] & ok[2:]
            between = (np.minimum(left, right) + EDGE_JUMP < mid) & \
                (mid + EDGE_JUMP < np.maximum(left, right))
            mixed += int(np.count_nonzero(ok3 & between))
        if len(values) < 200_000:
            values.append(r[ok][:: max(1, len(r) // 60)])
    vals = np.unique(np.round(np.concatenate(values) if values else np.zeros(0), 6))
    steps = np.diff(vals)
    quantum = float(np.min(steps[steps > 5e-7])) if np.any(steps > 5e-7) else math.nan
    noise, outliers, pairs = _static_noise(rec)
    return {
        "source": rec.source,
        "scans": len(scans),
        "beams": beams,
        "span_deg": math.degrees(s0.angle_max - s0.angle_min),
        "increment_deg": math.degrees(s0.angle_increment),
        "range_min": float(s0.range_min),
        "range_max": float(s0.range_max),
        "no_return_fraction": inf / n if n else math.nan,
        "nan_fraction": nan / n if n else math.nan,
        "neg_inf_fraction": ninf / n if n else math.nan,
        "below_range_min_fraction": below / n if n else math.nan,
        "dropout_fraction": drop / n if n else math.nan,
        "mixed_pixel_fraction": mixed / valid if valid else math.nan,
        "quantum_m": quantum,
        "static_noise_m": noise,
        "static_outlier_fraction": outliers,
        "static_pairs": pairs,
    }


def static_pair_differences(rec: Recording) -> list[np.ndarray]:
    """The range changes of each static pair, gated (module docstring); pairs with none left out.

    A static pair is two consecutive scans whose poses differ by at most 1 mm and 1e-4 rad
    and whose beams agree in number; its changes are those of the beams valid in both,
    below ``STATIC_GATE`` in size.
    """
    p = rec.poses
    diffs = []
    for k in range(len(rec) - 1):
        if (math.hypot(p[k + 1, 0] - p[k, 0], p[k + 1, 1] - p[k, 1]) > 1e-3
                or abs(math.remainder(p[k + 1, 2] - p[k, 2], 2 * math.pi)) > 1e-4):
            continue
        a, b = rec.scans[k], rec.scans[k + 1]
        if len(a.ranges) != len(b.ranges):
            continue
        ok = a.valid() & b.valid()
        d = b.ranges[ok] - a.ranges[ok]
        d = d[np.abs(d) < STATIC_GATE]
        if len(d):
            diffs.append(d)
    return diffs


def static_noise_stats(d: np.ndarray) -> tuple[float, float]:
    """(robust sigma [m], fraction beyond 5 sigma) of static changes ``d`` [m].

    Changes at or above ``STATIC_GATE`` are left out; no change left: (nan, nan).
    """
    d = d[np.abs(d) < STATIC_GATE]
    if not d.size:
        return math.nan, math.nan
    mad = float(np.median(np.abs(d - np.median(d))))
    sigma = 1.4826 * mad / math.sqrt(2.0)
    if sigma <= 0:  # quantised ranges: most pairs identical; fall back to the plain std
        sigma = float(np.std(d)) / math.sqrt(2.0)
    out = float(np.mean(np.abs(d) > 5.0 * math.sqrt(2.0) * sigma)) if sigma > 0 else math.nan
    return sigma, out


def _static_noise(rec: Recording) -> tuple[float, float, int]:
    """(robust sigma [m], fraction beyond 5 sigma, pairs used) over scans at one pose."""
    diffs = static_pair_differences(rec)
    if not diffs:
        return math.nan, math.nan, 0
    sigma, out = static_noise_stats(np.concatenate(diffs))
    return sigma, out, len(diffs)
