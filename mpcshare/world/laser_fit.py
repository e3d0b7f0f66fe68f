"""Fit the laser model (:mod:`mpcshare.world.laser_model`) to a recording's scans.

:func:`fit_laser` estimates every key of ``[laser]`` that a recording can tell, each by the
measurement of :func:`mpcshare.world.scanstats.scan_statistics` it is to reproduce:

- **layout and limits**, as the scans state them: the most common beam count, the first
  angle, the increment (``angle_max`` = first + (n - 1) increment), ``range_min`` and
  ``range_max``;
- **no-return encoding**: ``"inf"`` when any beam reads +inf; else the most common finite
  reading outside [range_min, range_max] (a driver's code); else ``"nan"`` when beams read
  NaN (the MbICP log's convention);
- **quantisation**: the finest step between distinct ranges, rounded to 0.1 mm (0 below);
- **NaN**: the fraction of the beams that are not no-returns reading NaN;
- **dropouts**: no-return runs of at most :data:`MAX_DROPOUT_RUN` beams between two returns
  nearer than ``DROPOUT_NEAR`` (a surface was there: the beams lost it); the fraction of
  such beams among the beams in that context, and the runs' mean length (``dropout_burst``);
- **mixed pixels**: the readings between their neighbours with both jumps above
  ``EDGE_JUMP``, over the discontinuities that could show one (a mixed pixel on an edge of
  gap g shows as one with probability 1 - 2 EDGE_JUMP / g for u uniform);
- **noise**: on static pairs (scans at the same pose), the core ``noise_std`` and the
  contaminated normal's ``tail_fraction`` and ``tail_std`` whose simulated range changes
  (quantised as the recording's) match the recorded changes' robust deviation and their
  fractions beyond 2, 5 and 10 deviations (:func:`fit_noise`); without static pairs (every
  pose differs) none of the three can be told from the scene's own shape (along-scan
  residuals measure the walls' roughness as much as the noise: 3.8 mm on the laserazos log
  whose static noise is 1.05 mm), and the fit keeps the idealised LMS200's 5 mm and no
  tail, and says so;
- **time jitter**: 1.4826 MAD of the intervals between scan stamps (0, and said, without
  stamps or where the median interval shows a logger's subsampling, not a scanner's
  cadence: :func:`_jitter`).

Then the method of simulated moments: the model is run on the recording's own geometry
(:func:`replay`: each scan's returns, with its measured artefacts taken out, as the exact
ranges; scans at a repeated pose share the first's), the same statistics are measured, and
the rates (NaN, dropout, mixed pixel, tail) are scaled by the square root of measured over
simulated, up to :data:`CALIBRATION_ROUNDS` times while the worst mismatch shrinks.
Surfaces (``dark_dropout``, ``glass_dropout``) need labelled surfaces, which no recording
has: they stay at their defaults.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from mpcshare.world.laser import laser_params
from mpcshare.world.laser_model import apply_artefacts
from mpcshare.world.params import LaserParams
from mpcshare.world.recordings import Recording
from mpcshare.world.scan import LaserScan
from mpcshare.world.scanstats import (
    DROPOUT_NEAR,
    EDGE_JUMP,
    STATIC_GATE,
    scan_statistics,
    static_noise_stats,
    static_pair_differences,
)

MAX_DROPOUT_RUN = 8  # [beams] longer no-return runs between near returns: open space
CALIBRATION_ROUNDS = 4
REPLAYS = 4  # replays averaged per simulated statistic
MAX_SCAN_PERIOD = 0.15  # [s] a scanner's cadence is 10 Hz or faster
#: The statistics the fitted model is to reproduce, by the key that drives each.
MATCHED = (("nan_fraction", "nan_fraction"), ("dropout", "dropout_fraction"),
           ("mixed_pixel", "mixed_pixel_fraction"), ("noise_std", "static_noise_m"),
           ("tail_fraction", "static_outlier_fraction"))
#: Keys a fit writes (the mount, the scan plane's height and the surfaces are not the
#: scanner's to tell).
FITTED_KEYS = ("angle_min", "angle_max", "angle_increment", "beams", "range_min",
               "range_max", "no_return", "quantum", "noise_std", "tail_fraction", "tail_std",
               "nan_fraction", "dropout", "dropout_burst", "mixed_pixel", "mixed_jump",
               "time_jitter")


@dataclass
class LaserFit:
    """A fit: the ``[laser]`` values, the recording's statistics and the fitted model's.

    Attributes
    ----------
    values : dict
        The fitted keys (:data:`FITTED_KEYS`), ready for a ``[laser]`` table.
    measured, simulated : dict
        :func:`~mpcshare.world.scanstats.scan_statistics` of the recording, and of the
        fitted model replayed on its geometry (:func:`replay`).
    notes : dict
        Per key, what could not be estimated and why.
    """

    values: dict[str, Any]
    measured: dict[str, Any]
    simulated: dict[str, Any] = field(default_factory=dict)
    notes: dict[str, str] = field(default_factory=dict)

    @property
    def params(self) -> LaserParams:
        """The fitted values as validated :class:`LaserParams` (mount and height default)."""
        return laser_params(self.values)

    def ratios(self) -> dict[str, float]:
        """Simulated over measured, per matched statistic (NaN where either is 0 or NaN)."""
        out = {}
        for _, stat in MATCHED:
            m, s = self.measured.get(stat, math.nan), self.simulated.get(stat, math.nan)
            out[stat] = s / m if _pos(m) and _finite(s) else math.nan
        return out


def _pos(v: Any) -> bool:
    return v is not None and math.isfinite(v) and v > 0


def _finite(v: Any) -> bool:
    return v is not None and math.isfinite(v)


def _selected(rec: Recording, max_scans: int) -> Recording:
    """Up to ``max_scans`` evenly spaced scans of the most common beam count (as scanstats)."""
    n = np.array([len(s.ranges) for s in rec.scans])
    common = int(np.bincount(n).argmax())
    keep = np.flatnonzero(n == common)
    if len(keep) > max_scans:  # evenly spaced runs of two, so static pairs survive
        starts = np.unique(np.linspace(0, len(keep) - 2, max_scans // 2).astype(int))
        keep = keep[np.unique(np.r_[starts, starts + 1])]
    return replace(rec, scans=[rec.scans[i] for i in keep], poses=rec.poses[keep],
                   commands=None if rec.commands is None else rec.commands[keep])


def _ranges(rec: Recording) -> np.ndarray:
    return np.array([np.asarray(s.ranges, dtype=float) for s in rec.scans])


def _no_return(R: np.ndarray, rmin: float, rmax: float) -> tuple[Any, np.ndarray]:
    """(encoding, mask of the no-return beams) of ranges R (scans x beams)."""
    if np.isposinf(R).any():
        return "inf", np.isposinf(R)
    fin = np.isfinite(R)
    out = fin & ((R < rmin) | (R > rmax))
    if out.any():
        vals, cnt = np.unique(R[out], return_counts=True)
        code = float(vals[cnt.argmax()])
        return code, fin & (R == code)
    if np.isnan(R).any():
        return "nan", np.isnan(R)
    return "inf", np.zeros(R.shape, dtype=bool)


def _quantum(R: np.ndarray, valid: np.ndarray) -> float:
    vals = np.unique(np.round(R[valid][:: max(1, valid.sum() // 200_000)], 6))
    steps = np.diff(vals)
    steps = steps[steps > 5e-7]
    if not steps.size:
        return 0.0
    q = round(float(steps.min()), 4)
    return q if q >= 1e-4 else 0.0


def _runs(mask_row: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(starts, ends exclusive) of the True runs of a 1-D mask."""
    e = np.diff(np.r_[0, mask_row.astype(np.int8), 0])
    return np.flatnonzero(e == 1), np.flatnonzero(e == -1)


def dropout_runs(R: np.ndarray, valid: np.ndarray, nr: np.ndarray) -> tuple[int, int, list[int]]:
    """(beams in bounded runs, beams in their context, the runs' lengths) of scans R.

    A bounded run is at most :data:`MAX_DROPOUT_RUN` no-return beams with a return nearer
    than ``DROPOUT_NEAR`` on either side; the context is those runs plus every return that
    is nearer than it with both neighbours returns nearer than it.
    """
    near = valid & (R < DROPOUT_NEAR)
    lengths: list[int] = []
    for i in range(R.shape[0]):
        s, e = _runs(nr[i])
        ok = (s > 0) & (e < R.shape[1])
        s, e = s[ok], e[ok]
        ok = near[i, s - 1] & near[i, e] & (e - s <= MAX_DROPOUT_RUN)
        lengths.extend((e - s)[ok].tolist())
    ctx = int(np.count_nonzero(near[:, 1:-1] & near[:, :-2] & near[:, 2:]))
    return int(sum(lengths)), ctx + int(sum(lengths)), lengths


def mixed_estimate(R: np.ndarray, valid: np.ndarray) -> float:
    """Mixed pixels over the discontinuities that could show one (module docstring)."""
    a, m, b = R[:, :-2], R[:, 1:-1], R[:, 2:]
    ok = valid[:, :-2] & valid[:, 1:-1] & valid[:, 2:]
    with np.errstate(invalid="ignore"):
        lo, hi = np.minimum(a, b), np.maximum(a, b)
        mixed = ok & (lo + EDGE_JUMP < m) & (m + EDGE_JUMP < hi)
        # An edge between neighbours (both returns) with a gap above 2 EDGE_JUMP, or a
        # mixed reading's two neighbours: the discontinuities a mixed pixel could show on.
        pair = valid[:, :-1] & valid[:, 1:]
        gap = np.abs(np.diff(R, axis=1))
    clean = pair & (gap > 2 * EDGE_JUMP)
    chance = np.sum(1.0 - 2 * EDGE_JUMP / gap[clean])
    gm = hi[mixed] - lo[mixed]
    chance += np.sum(1.0 - 2 * EDGE_JUMP / gm)
    # Each mixed reading also left two jumps (to each neighbour) counted as clean edges
    # when above 2 EDGE_JUMP: remove those from the chances.
    for j in (a, b):
        g2 = np.abs(m[mixed] - j[mixed])
        chance -= np.sum(np.where(g2 > 2 * EDGE_JUMP, 1.0 - 2 * EDGE_JUMP / np.maximum(
            g2, 1e-9), 0.0))
    n = int(np.count_nonzero(mixed))
    return min(1.0, n / chance) if chance > 0 else 0.0


def static_differences(rec: Recording) -> np.ndarray:
    """The range changes over static pairs [m], gated as scanstats does (see there)."""
    out = static_pair_differences(rec)
    return np.concatenate(out) if out else np.zeros(0)


def fit_noise(d: np.ndarray, quantum: float, rng: np.random.Generator,
              n: int = 20_000) -> tuple[float, float, float]:
    """(noise_std, tail_fraction, tail_std) [m, -, m] whose static changes look like ``d``.

    The change of a static pair is Q(g + e1) - Q(g + e2), Q the quantisation, g the scene on
    the quantisation grid, e a contaminated normal: sigma N(0, 1) plus, with probability
    eps, tail_std N(0, 1). Over a grid of (sigma, eps, tail_std) round the direct
    estimates, ``n`` simulated changes (the same draws for every candidate) are compared
    with ``d`` by the robust deviation and the fraction beyond 5 of the recording's
    deviations (squared log ratios), and, with a tenth of the weight, the fractions beyond 2
    and 10 (the shape of the tail); the best candidate wins.
    """
    s0, _ = static_noise_stats(d)
    if not (math.isfinite(s0) and s0 > 0):
        return 0.0, 0.0, 0.0  # the static ranges never change: no noise to tell
    a = np.abs(d[np.abs(d) < STATIC_GATE])
    levels = math.sqrt(2.0) * s0 * np.array([2.0, 5.0, 10.0])
    weight = np.array([0.1, 1.0, 0.1])
    want = np.array([np.mean(a > x) for x in levels])
    z = rng.standard_normal((4, n))
    u = rng.random((2, n))

    def q(x: np.ndarray) -> np.ndarray:
        return np.round(x / quantum) * quantum if quantum > 0 else x

    best, arg = math.inf, (s0, 0.0, 0.0)
    for sig in s0 * np.array([0.4, 0.55, 0.7, 0.85, 1.0, 1.15, 1.3]):
        core = sig * z[:2]
        for eps in (0.0, 0.002, 0.005, 0.01, 0.02, 0.04, 0.07, 0.1, 0.15, 0.2, 0.25, 0.3, 0.4):
            for ts in (s0 * np.array([3.0, 5.0, 7.0, 10.0, 14.0, 20.0, 35.0, 60.0])
                       if eps > 0 else (0.0,)):
                e = core + np.where(u < eps, ts * z[2:], 0.0)
                sd = q(e[0]) - q(e[1])
                ss, _ = static_noise_stats(sd)
                sa = np.abs(sd[np.abs(sd) < STATIC_GATE])
                got = np.array([np.mean(sa > x) for x in levels])
                cost = math.log(ss / s0) ** 2 + float(np.sum(weight * np.log(
                    (got + 1e-4) / (want + 1e-4)) ** 2))
                if cost < best:
                    best, arg = cost, (float(sig), float(eps), float(ts))
    return arg


def _jitter(rec: Recording) -> tuple[float, str | None]:
    """(time_jitter [s], why not measured): 1.4826 MAD of the scan intervals.

    Not measured (0) without stamps, or when the median interval is above
    :data:`MAX_SCAN_PERIOD`: such stamps are a logger's subsampling (the Radish logs keep a
    scan every metre or so), not a scanner's cadence.
    """
    if rec.synthetic_time or len(rec) < 3:
        return 0.0, "the recording has no time stamps"
    dt = np.diff(rec.times)
    dt = dt[dt > 0]
    if dt.size < 2:
        return 0.0, "fewer than two intervals"
    med = float(np.median(dt))
    if med > MAX_SCAN_PERIOD:
        return 0.0, (f"median interval {med:.2f} s: the stamps are a logger's subsampling, "
                     "not the scanner's cadence")
    dt = dt[dt < 3.0 * med]
    return float(min(1.0, 1.4826 * np.median(np.abs(dt - np.median(dt))))), None


def initial_fit(rec: Recording, seed: int = 0) -> tuple[dict[str, Any], dict[str, str]]:
    """The direct estimates of the module docstring (before the replays' moments).

    The noise is fitted here by its own simulated moments (:func:`fit_noise`).
    """
    s0 = rec.scans[0]
    R = _ranges(rec)
    n = R.shape[1]
    rmin, rmax = float(s0.range_min), float(s0.range_max)
    inc = float(s0.angle_increment)
    enc, nr = _no_return(R, rmin, rmax)
    valid = np.isfinite(R) & (R >= rmin) & (R <= rmax)
    notes: dict[str, str] = {}
    lost, ctx, lengths = dropout_runs(R, valid, nr)
    nan = np.isnan(R) & ~nr
    v: dict[str, Any] = {
        "angle_min": float(s0.angle_min), "angle_max": float(s0.angle_min) + (n - 1) * inc,
        "angle_increment": inc, "beams": n, "range_min": rmin, "range_max": rmax,
        "no_return": enc, "quantum": _quantum(R, valid),
        "nan_fraction": float(nan.sum() / max(1, (~nr).sum())),
        "dropout": float(lost / ctx) if ctx else 0.0,
        "dropout_burst": float(np.mean(lengths)) if lengths else 1.0,
        "mixed_pixel": mixed_estimate(R, valid), "mixed_jump": EDGE_JUMP,
    }
    d = static_differences(rec)
    if d.size >= 100:
        v["noise_std"], v["tail_fraction"], v["tail_std"] = fit_noise(
            d, v["quantum"], np.random.default_rng(seed))
    else:
        v.update(noise_std=0.005, tail_fraction=0.0, tail_std=0.0)
        notes["noise_std"] = ("no static pairs (every pose differs): noise and tail cannot be "
                              "told from the scene's shape; the LMS200's 5 mm, no tail, kept")
    v["time_jitter"], why = _jitter(rec)
    if why is not None:
        notes["time_jitter"] = why + ": 0"
    if enc == "nan":
        notes["nan_fraction"] = "no-returns are NaN here: the two cannot be told apart"
    return v, notes


def replay_geometry(rec: Recording, params: LaserParams) -> np.ndarray:
    """(scans x beams) exact ranges standing for the recording's scene (see :func:`replay`).

    Returns as recorded; a detected mixed pixel takes its nearer neighbour's range; a
    bounded dropout run and a NaN beam between two returns the nearer bound's; every other
    no-return or invalid beam no surface (inf); a reading below range_min stays below it.
    Scans at a repeated pose (within 1 mm, 0.1 mrad) share the first's.
    """
    R = _ranges(rec)
    rmin, rmax = params.range_min, params.range_max
    valid = np.isfinite(R) & (R >= rmin) & (R <= rmax)
    G = np.where(valid, R, np.inf)
    G[np.isneginf(R) | (np.isfinite(R) & (R < rmin) & (R != params.no_return))] = 0.5 * rmin
    a, m, b = R[:, :-2], R[:, 1:-1], R[:, 2:]
    ok3 = valid[:, :-2] & valid[:, 1:-1] & valid[:, 2:]
    with np.errstate(invalid="ignore"):
        mixed = ok3 & (np.minimum(a, b) + EDGE_JUMP < m) & (m + EDGE_JUMP < np.maximum(a, b))
    G[:, 1:-1][mixed] = np.minimum(a, b)[mixed]
    for i in range(R.shape[0]):  # short gaps between returns: the nearer bound's range
        s, e = _runs(~valid[i])
        for j0, j1 in zip(s, e, strict=True):
            if j0 > 0 and j1 < R.shape[1] and j1 - j0 <= MAX_DROPOUT_RUN and \
                    (R[i, j0 - 1] < DROPOUT_NEAR or R[i, j1] < DROPOUT_NEAR or
                     np.isnan(R[i, j0:j1]).all()):
                G[i, j0:j1] = min(R[i, j0 - 1], R[i, j1])
    p = rec.poses
    for k in range(1, len(rec)):
        if (math.hypot(p[k, 0] - p[k - 1, 0], p[k, 1] - p[k - 1, 1]) <= 1e-3
                and abs(math.remainder(p[k, 2] - p[k - 1, 2], 2 * math.pi)) <= 1e-4):
            G[k] = G[k - 1]
    return G


def replay(rec: Recording, params: LaserParams, rng: np.random.Generator,
           geometry: np.ndarray | None = None) -> Recording:
    """The recording as the model ``params`` would have read its scene.

    Each scan's exact ranges are :func:`replay_geometry`'s; the model's artefacts
    (:func:`~mpcshare.world.laser_model.apply_artefacts`) are drawn from ``rng``; angles,
    poses and stamps stay the recording's.
    """
    G = replay_geometry(rec, params) if geometry is None else geometry
    scans = []
    for s, g in zip(rec.scans, G, strict=True):
        r = apply_artefacts(g.copy(), params, rng)
        scans.append(LaserScan(s.angle_min, s.angle_max, s.angle_increment, params.range_min,
                               params.range_max, r, pose=s.pose, time=s.time))
    return replace(rec, scans=scans)


def _miss(simulated: dict[str, Any], measured: dict[str, Any]) -> float:
    """The largest |log(simulated / measured)| over the matched statistics."""
    worst = 0.0
    for _, stat in MATCHED:
        m, s = measured.get(stat), simulated.get(stat)
        if _pos(m):
            worst = max(worst, abs(math.log(s / m)) if _pos(s) else math.inf)
    return worst


def replayed_statistics(rec: Recording, params: LaserParams, rng: np.random.Generator,
                        geometry: np.ndarray | None = None, replays: int = REPLAYS
                        ) -> dict[str, Any]:
    """The statistics (scanstats) of :func:`replay`, rates averaged over ``replays`` replays.

    Dropouts and mixed pixels are rare (a few per thousand scans): one replay's count is
    mostly its own Poisson noise, the mean of several is the model's expectation.
    """
    G = replay_geometry(rec, params) if geometry is None else geometry
    runs = [scan_statistics(replay(rec, params, rng, G), max_scans=len(rec))
            for _ in range(max(1, replays))]
    out = dict(runs[0])
    for _, stat in MATCHED:
        vals = [r[stat] for r in runs if _finite(r.get(stat))]
        out[stat] = float(np.mean(vals)) if vals else math.nan
    return out


def fit_laser(rec: Recording, max_scans: int = 2000, seed: int = 0,
              rounds: int = CALIBRATION_ROUNDS,
              progress: Callable[[int], Any] | None = None) -> LaserFit:
    """Fit every key the recording can tell (module docstring), then the simulated moments.

    Parameters
    ----------
    rec : Recording
        The recording (:func:`mpcshare.world.recordings.read_recording`).
    max_scans : int
        At most this many scans (evenly spaced, in consecutive pairs) are used.
    seed : int
        Seeds the replays' draws.
    rounds : int
        Rounds of scaling the five rates by measured over simulated.
    progress : callable, optional
        Called with 1 after each of the fit's ``rounds + 2`` stages (the direct estimates,
        the first replays, each round's replays; a fit that stops early calls it with the
        stages skipped), e.g. a tqdm bar's ``update``.
    """
    tick = progress if progress is not None else (lambda n: None)
    sub = _selected(rec, max_scans)
    values, notes = initial_fit(sub, seed)
    tick(1)
    measured = scan_statistics(sub, max_scans=len(sub))
    # noise_std is fitted on the static changes themselves (fit_noise); the tail's fraction
    # is refined here too, since mixed pixels and dropouts add to the changes' tail.
    fixed = {"noise_std"} | ({"tail_fraction"} if "noise_std" in notes else set())
    params = laser_params(values)
    geometry = replay_geometry(sub, params)
    rng = np.random.default_rng(seed)
    simulated = replayed_statistics(sub, params, rng, geometry)
    tick(1)
    for done in range(rounds):
        before = dict(values), dict(simulated)
        for key, stat in MATCHED:
            m, s = measured.get(stat), simulated.get(stat)
            if key in fixed or not (_pos(m) and _pos(s)) or not values[key] > 0:
                continue
            # Damped (the rates interact) and at most 2x a round.
            values[key] = float(values[key] * min(2.0, max(0.5, math.sqrt(m / s))))
        values["nan_fraction"] = min(values["nan_fraction"], 1.0)
        values["dropout"] = min(values["dropout"], 0.99)
        values["mixed_pixel"] = min(values["mixed_pixel"], 1.0)
        values["tail_fraction"] = min(values["tail_fraction"], 1.0)
        params = laser_params(values)
        simulated = replayed_statistics(sub, params, rng, geometry)
        tick(1)
        if _miss(simulated, measured) > _miss(before[1], measured):  # worse: keep the last
            values, simulated = before
            params = laser_params(values)
            tick(rounds - done - 1)
            break
    values = {k: v if isinstance(v, str) else (int(v) if k == "beams" else float(v))
              for k, v in values.items()}  # plain numbers (numpy's would not print as TOML)
    return LaserFit(values=values, measured=measured, simulated=simulated, notes=notes)


def compare_preset(rec: Recording, params: LaserParams, max_scans: int = 2000, seed: int = 1
                   ) -> tuple[dict[str, Any], dict[str, Any]]:
    """(the recording's statistics, a model's replayed on its geometry) over the same scans.

    The scans are those a fit uses (:func:`fit_laser`'s selection); ``seed`` should differ
    from the fit's, so the comparison is not the draws the fit was refined on.
    """
    sub = _selected(rec, max_scans)
    measured = scan_statistics(sub, max_scans=len(sub))
    return measured, replayed_statistics(sub, params, np.random.default_rng(seed))
