"""The simulated planar laser range finder (the paper's SICK LMS200), by vectorised raycasting.

Beam i leaves the scanner at angle ``angle_min + i * angle_increment`` in the scanner frame;
the scanner sits ``mount_x`` [m] ahead of the platform's reference point, facing its heading.
The true range of a beam is the nearest intersection with a surface that crosses the scan
plane (an obstacle of ``height`` above the laser's ``height``): circles, segments (walls,
polygon edges, doorway walls) and the boundaries of occupied grid cells. Holes are never
seen. Ranges follow REP 117: ``+inf`` where nothing is within ``range_max``, ``-inf`` for a
reading below ``range_min``. Gaussian noise of ``noise_std`` [m] is added when a
``numpy.random.Generator`` is passed (it draws one normal variate per beam, every scan).
A real scanner's artefacts (beam layouts, quantisation, heavy tails, NaN and no-return
codes, dropouts in bursts and on dark or glass surfaces, mixed pixels, time jitter) are
:mod:`mpcshare.world.laser_model`'s, each off by default.

Two exact methods give the same ranges (a test checks it): ``dense`` intersects every beam
with every segment; ``span`` first finds, for each segment, the beams within the angle it
subtends, and intersects only those pairs. ``span`` is as fast from 2 segments on and scales
with the beams' crossings rather than beams x segments (a map's thousands of cell-boundary
segments), so ``auto`` uses ``dense`` only for one or two segments.
"""

from __future__ import annotations

import functools
import math
from typing import Any, Literal

import numpy as np
from pydantic import TypeAdapter

from mpcshare.world.laser_model import (
    apply_artefacts,
    beam_angles,
    beam_increment,
    scan_age,
    surface_dropouts,
)
from mpcshare.world.params import LaserParams
from mpcshare.world.scan import LaserScan
from mpcshare.world.world import World

Method = Literal["auto", "dense", "span"]
_U_TOL = 1e-9  # segment parameter slack, so that a beam through a shared vertex never leaks
_DENSE_MAX_SEGMENTS = 2  # auto: dense for at most this many segments (measured crossover)
_PRUNE_MIN = 24  # prune segments and circles out of range only when there are this many
_TWO_PI = 2.0 * math.pi


def lms200(**overrides: Any) -> LaserParams:
    """The SICK LMS200 preset: 180 deg field, 0.5 deg steps (361 beams), 8.191 m range.

    Parameters
    ----------
    **overrides
        Any :class:`LaserParams` field (e.g. ``noise_std=0.01``, ``mount_x=0.3``).

    Returns
    -------
    LaserParams
        Validated (a bad value raises ``pydantic.ValidationError``, a ``ValueError``).
    """
    base: dict[str, Any] = {
        "angle_min": -math.pi / 2,
        "angle_max": math.pi / 2,
        "angle_increment": math.radians(0.5),
        "range_max": 8.191,
    }
    base.update(overrides)
    return laser_params(base)


@functools.cache
def _adapter() -> TypeAdapter[LaserParams]:
    return TypeAdapter(LaserParams)


def laser_params(values: dict[str, Any]) -> LaserParams:
    """Validated :class:`LaserParams` from a dict.

    One adapter, built once: a new one costs about 4 ms, far more than a validation.
    """
    return _adapter().validate_python(values)


def beam_count(params: LaserParams) -> int:
    """Number of beams: ``floor((angle_max - angle_min) / angle_increment) + 1``.

    Or ``beams``, or the length of ``angles``, where the scenario gives them
    (:func:`~mpcshare.world.laser_model.beam_angles`).
    """
    if params.angles:
        return len(params.angles)
    if params.beams:
        return params.beams
    span = params.angle_max - params.angle_min
    return int(math.floor(span / params.angle_increment + 1e-6)) + 1


class Laser:
    """A planar laser scanner in a world.

    Parameters
    ----------
    params : LaserParams
        Field of view, resolution, range, noise, scan-plane height and mount offset.
    world : World
        The world; only the obstacles crossing the scan plane are kept
        (:meth:`World.visible_to_laser`).
    method : {"auto", "dense", "span"}
        Raycasting method (all exact; see the module docstring).
    """

    def __init__(self, params: LaserParams, world: World, method: Method = "auto",
                 *, surfaces: bool = True) -> None:
        if method not in ("auto", "dense", "span"):
            raise ValueError(f"method: must be auto, dense or span, got {method!r}")
        self.params = params
        self.world = world.visible_to_laser(params.height)
        ang = beam_angles(params)
        ang.setflags(write=False)
        self._angles = ang
        self._increment = beam_increment(params, ang)
        # Per surface class, a laser of only its obstacles (a beam's return is on that
        # surface where its range equals the whole world's), and one of the world without
        # glass (what a beam through glass reads): only when a scenario has such obstacles.
        self._surfaces: list[tuple[float, Laser]] = []
        self._through: Laser | None = None
        for cls, prob in (surface_dropouts(params) if surfaces else {}).items():
            sub = self.world.subset(lambda ob, c=cls: getattr(ob, "laser_return", "") == c)
            if sub.obstacles:
                self._surfaces.append((prob, Laser(params, sub, method, surfaces=False)))
                if cls == "glass":
                    clear = self.world.subset(lambda ob: ob.laser_return != "glass")
                    self._through = Laser(params, clear, method, surfaces=False)
        # Beam offsets from the first beam, where the layout is not an even one.
        self._rel = (ang - ang[0]) if params.angles else None
        self._ca, self._sa = np.cos(ang), np.sin(ang)
        s = self.world.segments
        self._x0, self._y0 = s[:, 0].copy(), s[:, 1].copy()
        self._ex, self._ey = s[:, 2] - s[:, 0], s[:, 3] - s[:, 1]
        self._slo = np.minimum(s[:, :2], s[:, 2:])
        self._shi = np.maximum(s[:, :2], s[:, 2:])
        c = self.world.circles
        self._cx, self._cy, self._cr = c[:, 0].copy(), c[:, 1].copy(), c[:, 2].copy()
        self._crr = self._cr * self._cr
        if method == "auto":
            method = "dense" if len(s) <= _DENSE_MAX_SEGMENTS else "span"
        self.method: str = method

    @property
    def n_beams(self) -> int:
        """Number of beams per scan."""
        return len(self._angles)

    @property
    def angles(self) -> np.ndarray:
        """(n,) read-only beam angles in the scanner frame in [rad]."""
        return self._angles

    def scanner_pose(self, pose: Any) -> tuple[float, float, float]:
        """The scanner's world pose (x, y, theta) for a platform pose, in [m, m, rad]."""
        x, y, th = (float(v) for v in pose)
        m = self.params.mount_x
        return (x + m * math.cos(th), y + m * math.sin(th), th)

    def true_ranges(self, scanner_pose: tuple[float, float, float]) -> np.ndarray:
        """(n,) exact ranges in [m] from a scanner pose, ``inf`` where a beam hits nothing.

        No range limits and no noise: the geometry alone.
        """
        ox, oy, th = scanner_pose
        ct, st = math.cos(th), math.sin(th)
        dx = self._ca * ct - self._sa * st
        dy = self._sa * ct + self._ca * st
        rmax = self.params.range_max
        with np.errstate(divide="ignore", invalid="ignore"):
            if not len(self._x0):  # only then is there no segment pass to fill r
                r = np.full(len(dx), np.inf)
            else:
                idx = None
                if len(self._x0) >= _PRUNE_MIN:
                    idx = np.flatnonzero(
                        (self._slo[:, 0] <= ox + rmax) & (self._shi[:, 0] >= ox - rmax)
                        & (self._slo[:, 1] <= oy + rmax) & (self._shi[:, 1] >= oy - rmax)
                    )
                if self.method == "dense":
                    r = self._segments_dense(ox, oy, dx, dy, idx)
                else:
                    r = self._segments_span(ox, oy, th, dx, dy, idx)
            if len(self._cx):
                r = np.minimum(r, self._circles(ox, oy, dx, dy, rmax))
        return r

    def _segments_dense(self, ox, oy, dx, dy, idx) -> np.ndarray:
        """Every beam against every segment: t = (w x e)/(d x e), u = (w x d)/(d x e)."""
        x0, y0, ex, ey = self._x0, self._y0, self._ex, self._ey
        if idx is not None:
            if idx.size == 0:
                return np.full(len(dx), np.inf)
            x0, y0, ex, ey = x0[idx], y0[idx], ex[idx], ey[idx]
        wx, wy = x0 - ox, y0 - oy
        dxc, dyc = dx[:, None], dy[:, None]
        den = dxc * ey - dyc * ex
        t = (wx * ey - wy * ex) / den
        u = (wx * dyc - wy * dxc) / den
        hit = (t >= 0.0) & (u >= -_U_TOL) & (u <= 1.0 + _U_TOL)
        return np.where(hit, t, np.inf).min(axis=1)

    def _segments_span(self, ox, oy, th, dx, dy, idx) -> np.ndarray:
        """Only the beams within each segment's angular span (plus one beam each side).

        A segment seen from the scanner subtends the arc from one end's bearing to the
        other's (the shorter way round, < pi); relative to the first beam the arc starts at
        s in [0, 2 pi) and sweeps w, so beams ceil(s / inc) - 1 .. floor((s + w) / inc) + 1
        can meet it; an arc running past 2 pi wraps to the first beams too.
        """
        n = len(dx)
        x0, y0, ex, ey = self._x0, self._y0, self._ex, self._ey
        if idx is not None:
            x0, y0, ex, ey = x0[idx], y0[idx], ex[idx], ey[idx]
        out = np.empty(n)  # empty + fill: np.full's result, with less call overhead
        out.fill(np.inf)
        m = len(x0)
        if m == 0:
            return out
        wx, wy = x0 - ox, y0 - oy
        a0 = np.arctan2(wy, wx)
        a1 = np.arctan2(wy + ey, wx + ex)
        w = np.mod(a1 - a0 + math.pi, _TWO_PI) - math.pi
        s = np.mod(np.where(w >= 0.0, a0, a1) - (th + self._angles[0]), _TWO_PI)
        w = np.abs(w)
        inc = self._increment
        lo, hi = self._beam_window(s, w, inc)
        own = None
        wrap = s + w >= _TWO_PI - 2.0 * inc
        if np.count_nonzero(wrap):  # as wrap.any(), without the method's wrapper cost
            wi = np.flatnonzero(wrap)
            lo2, hi2 = self._beam_window(s[wi] - _TWO_PI, w[wi], inc)
            lo = np.concatenate((lo, lo2))
            hi = np.concatenate((hi, hi2))
            own = np.concatenate((np.arange(m), wi))
        lo = np.maximum(lo, 0.0).astype(np.intp)
        cnt = np.maximum(np.minimum(hi, n - 1.0).astype(np.intp) - lo + 1, 0)
        total = int(np.add.reduce(cnt))  # cnt.sum() without the method's wrapper
        if total == 0:
            return out
        k = np.repeat(np.arange(m) if own is None else own, cnt)
        beam = np.arange(total) - np.repeat(np.cumsum(cnt) - cnt - lo, cnt)
        bdx, bdy = dx[beam], dy[beam]
        kwx, kwy, kex, key = wx[k], wy[k], ex[k], ey[k]
        inv = 1.0 / (bdx * key - bdy * kex)
        t = (kwx * key - kwy * kex) * inv
        u = (kwx * bdy - kwy * bdx) * inv
        hit = (t >= 0.0) & (u >= -_U_TOL) & (u <= 1.0 + _U_TOL)
        np.minimum.at(out, beam[hit], t[hit])
        return out

    def _beam_window(self, s: np.ndarray, w: np.ndarray, inc: float) -> tuple[np.ndarray, ...]:
        """First and last beam (as floats, one beyond each side) of arcs [s, s + w] [rad]."""
        if self._rel is None:
            return np.ceil(s / inc) - 1.0, np.floor((s + w) / inc) + 1.0
        rel = self._rel  # an explicit list: the beams by search, not by division
        lo = np.searchsorted(rel, s, side="left") - 1.0
        hi = np.searchsorted(rel, s + w, side="right") * 1.0
        return lo, hi

    def _circles(self, ox, oy, dx, dy, rmax) -> np.ndarray:
        """Nearest non-negative root of |o + t d - c| = r for every beam and circle."""
        cx, cy, crr = self._cx, self._cy, self._crr
        wx, wy = cx - ox, cy - oy
        if len(cx) >= _PRUNE_MIN:
            keep = np.hypot(wx, wy) - self._cr <= rmax
            wx, wy, crr = wx[keep], wy[keep], crr[keep]
            if not keep.any():
                return np.full(len(dx), np.inf)
        b = dx[:, None] * wx + dy[:, None] * wy
        disc = b * b - (wx * wx + wy * wy - crr)
        root = np.sqrt(disc)  # NaN where the beam's line misses the circle
        t0 = b - root
        t = np.where(t0 >= 0.0, t0, b + root)  # inside a circle: the far side
        return np.where(t >= 0.0, t, np.inf).min(axis=1)

    def surface_effects(self, r: np.ndarray, scanner_pose: tuple[float, float, float]
                        ) -> tuple[np.ndarray, np.ndarray] | None:
        """Each beam's chance to be lost to its surface, and what it reads then.

        Both (n,): the probability for the surface the exact range ``r`` meets, and the
        range read when lost (``inf`` for dark, the surface behind for glass). None when
        the world has no dark or glass obstacle (every beam diffuse).
        """
        if not self._surfaces:
            return None
        prob = np.zeros(len(r))
        fin = np.isfinite(r)
        for p, sub in self._surfaces:
            on = fin & (sub.true_ranges(scanner_pose) <= r * (1.0 + 1e-12) + 1e-12)
            prob[on] = p
        behind = np.full(len(r), np.inf)
        if self._through is not None:
            glass = self._surfaces[-1][1].true_ranges(scanner_pose)
            through = fin & (glass <= r * (1.0 + 1e-12) + 1e-12)
            behind[through] = self._through.true_ranges(scanner_pose)[through]
        return prob, behind

    def scan(
        self, pose: Any, rng: np.random.Generator | None = None, t: float = 0.0,
        twist: tuple[float, float] | None = None,
    ) -> LaserScan:
        """One scan from a platform pose.

        Parameters
        ----------
        pose : array_like
            The platform's pose (x, y, theta) in [m, m, rad]; the scanner is ``mount_x``
            ahead of it.
        rng : numpy.random.Generator, optional
            Source of the range noise and every random artefact
            (:func:`~mpcshare.world.laser_model.apply_artefacts`); None: none of them.
        t : float
            Time stamp in [s].
        twist : (float, float), optional
            The platform's (v [m/s], omega [rad/s]) at ``t``: with ``time_jitter``, the
            scan is taken an age before ``t``, at the pose the arc back along this twist
            gives, and stamped then (without a twist the pose is ``pose``).

        Returns
        -------
        LaserScan
            ``ranges`` in [m]: ``+inf`` beyond ``range_max`` (no return), ``-inf`` below
            ``range_min`` (REP 117), or as ``no_return`` says; ``pose`` is the scanner's.
        """
        p = self.params
        age = scan_age(p, rng)
        if age > 0.0 and twist is not None:
            pose = _arc_back(pose, twist, age)
        sp = self.scanner_pose(pose)
        r = self.true_ranges(sp)
        r = apply_artefacts(r, p, rng, self.surface_effects(r, sp)
                            if rng is not None else None)
        n = len(r)
        return LaserScan(
            angle_min=float(self._angles[0]),
            angle_max=float(self._angles[0]) + (n - 1) * self._increment,
            angle_increment=self._increment,
            range_min=p.range_min,
            range_max=p.range_max,
            ranges=r,
            pose=sp,
            time=float(t) - age,
            _angles=self._angles,
        )


def _arc_back(pose: Any, twist: tuple[float, float], age: float) -> tuple[float, float, float]:
    """The pose ``age`` [s] before ``pose`` along the unicycle arc of ``twist`` (v, omega)."""
    x, y, th = (float(v) for v in pose)
    v, w = float(twist[0]), float(twist[1])
    th0 = th - w * age
    if abs(w) < 1e-9:
        return (x - v * age * math.cos(th), y - v * age * math.sin(th), th0)
    rad = v / w
    return (x - rad * (math.sin(th) - math.sin(th0)), y + rad * (math.cos(th) - math.cos(th0)),
            th0)
