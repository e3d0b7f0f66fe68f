r"""The predictive mediator (issue 14): non-collision indices along predicted paths.

The paper's free distance looks down a straight corridor in the direction of one step
(:func:`~mpcshare.deliberative.mediator.free_distance`); a platform that turns does not
drive down it, and a footprint that turns swings its corners out of it. Here each signal's
path is predicted over the look-ahead and the footprint is swept along it:

- the human's: their command (v_h, omega_h) held, an arc of curvature omega_h / v_h
  (:func:`arc_path`); a stick pushed sideways, which turns the platform on the spot, is
  read as the way the person wants to go: the path heads toward the stick's direction
  theta + atan2(omega_h / omega_max, v_h / v_max) (:func:`heading_path`);
- the ANM's: the heading turning toward the VFH direction theta_c at ``anm_gain`` per
  metre, within the turn-rate limit (:func:`heading_path`).

d is the length travelled along the path before the footprint, widened by ``margin``, first
meets a perceived point (:func:`swept_free_distance`), capped at the look-ahead; P = exp(-C/d)
as eqs. 2-4. The weight is eq. 5's made continuous and slewed:

.. math::

    \alpha^*(k) = \mathrm{clip}\left(\frac{P_0 - P_h}{b}, 0, 1\right) \frac{P_c}{P_h + P_c},
    \qquad -r_{down} T \le \alpha(k) - \alpha(k-1) \le r_{up} T,

so alpha has no jump where eq. 5 switches phase (P_h = P0) and no step faster than the
slew rates: the person does not feel the chair jerk between the two signals. It falls
slower than it rises (``alpha_release`` < ``alpha_rate``), only once the target has stayed
below it for ``alpha_hold`` seconds (a release delay), and while the person's stick
is at rest (no path to judge, P = 1 in the paper) the target is held, so that a pause in
front of a danger does not hand the chair back to them for a moment. ``phase`` is eq. 5's
(``correction`` where P_h <= P0).

The ANM's signal goes forward toward theta_c. Where the footprint swept toward theta_c is
blocked within ``escape_release`` (VFH's valley is one for a disc narrower than the
platform), the directions up to ``anm_search`` degrees either side are swept too and the
nearest free one is the ANM's (:meth:`PredictiveMediator._search`). Where its forward path
is blocked at once (free for less than one ``path_step``, or VFH finds no valley), or the
platform has stood still for ``escape_stall`` seconds, while the person asks to move, no
forward plan leaves the spot, and a plan that tracks forward references and ends at rest
stays at rest: the chair would freeze with its nose at the obstacle. There the ANM backs
out (:class:`Escape`): its signal reverses at ``escape_speed``, turning toward theta_c,
until its forward path is free for ``escape_release`` and it has backed two ``path_step``
(or ``escape_max`` has been backed), as a driver backs out of a dead end; the sequencer
keeps the footprint off every point behind as ahead. Backing out and going forward again
are the ANM's manoeuvre: while it lasts (and until the platform has gone ``escape_max``
forward after it), alpha's target in the correction phase is 1. (With eq. 5's blend, two
paths blocked alike give alpha = 1/2, and the blend of a person turning one way and an ANM
turning the other drives straight back into the obstacle: measured, the platform shuttled
back and forth.)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mpcshare.deliberative.mediator import non_collision_index
from mpcshare.deliberative.params import MediatorParams
from mpcshare.execution.params import PlatformParams
from mpcshare.footprint import box_clearances
from mpcshare.predictive_params import PredictiveParams

#: A stick deflection (|(v_h / v_max, omega_h / omega_max)|) below this is at rest.
STICK_AT_REST = 0.02
#: A human speed below this [m/s] is turning on the spot (judged by the stick's direction).
STILL_SPEED = 0.05
#: Spacing in [deg] of the directions swept when VFH's is blocked for the footprint.
SEARCH_STEP = 15.0


def arc_path(pose, v: float, omega: float, length: float, step: float) -> np.ndarray:
    """Poses (S, 3) every ``step`` [m] along the arc of (v, omega) from ``pose``, to ``length``.

    Backwards for v < 0; row i is after (i + 1) * step of travel.
    """
    n = max(1, int(math.ceil(length / step)))
    s = step * np.arange(1, n + 1)
    kappa = omega / abs(v) if abs(v) > 1e-9 else 0.0
    sign = 1.0 if v >= 0 else -1.0
    th0 = float(pose[2])
    dth = kappa * s
    # chord of an arc of length s and turn dth: s sinc(dth / 2), along th0 + dth / 2
    half = 0.5 * dth
    sinc = np.where(np.abs(half) > 1e-6, np.sin(half) / np.where(half == 0, 1, half), 1.0)
    chord = sign * s * sinc
    phi = th0 + half
    return np.column_stack([pose[0] + chord * np.cos(phi), pose[1] + chord * np.sin(phi),
                            th0 + sign * dth])


def heading_path(pose, direction: float, gain: float, kappa_max: float, length: float,
                 step: float) -> np.ndarray:
    """Poses (S, 3) every ``step`` [m] forward, the heading turning toward ``direction``.

    The turn per metre is gain * wrap(direction - theta), at most ``kappa_max`` [1/m].
    """
    n = max(1, int(math.ceil(length / step)))
    out = np.empty((n, 3))
    x, y, th = float(pose[0]), float(pose[1]), float(pose[2])
    for i in range(n):
        k = min(max(gain * math.remainder(direction - th, math.tau), -kappa_max), kappa_max)
        dth = k * step
        phi = th + 0.5 * dth
        x += step * math.cos(phi)
        y += step * math.sin(phi)
        th += dth
        out[i] = (x, y, th)
    return out


def swept_free_distance(path: np.ndarray, points: np.ndarray, step: float, half_length: float,
                        half_width: float, margin: float, lookahead: float,
                        pose=None) -> float:
    """Length in [m] along ``path`` (S, 3; sampled every ``step``) before contact, <= lookahead.

    Contact: a point within ``margin`` of the footprint at a sample. A point already within
    the margin of the footprint at ``pose`` (if given) does not count (it would stop every
    path, including the way out); one inside the footprint there gives 0.
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    if pts.shape[0] == 0 or path.shape[0] == 0:
        return float(lookahead)
    x, y = float(path[0, 0]), float(path[0, 1])
    reach = lookahead + math.hypot(half_length, half_width) + margin + step
    pts = pts[np.hypot(pts[:, 0] - x, pts[:, 1] - y) <= reach]
    if pose is not None and pts.shape[0]:
        now = box_clearances(np.asarray(pose, dtype=float)[None, :3], pts, half_length,
                             half_width)[0]
        if np.any(now <= 0.0):
            return 0.0
        pts = pts[now > margin]
    if pts.shape[0] == 0:
        return float(lookahead)
    c = box_clearances(path, pts, half_length, half_width).min(axis=1)
    hit = np.flatnonzero(c <= margin)
    if hit.size == 0:
        return float(lookahead)
    return float(min(lookahead, hit[0] * step))


class Escape:
    """When the ANM's signal backs out (module docstring): ``step(...) -> bool``.

    Parameters
    ----------
    predictive : PredictiveParams
        ``escape_speed`` (0: never), ``escape_release``, ``escape_max``, ``path_step``.
    T : float
        Control period in [s].
    """

    def __init__(self, predictive: PredictiveParams, T: float) -> None:
        self.params = predictive
        self.T = float(T)
        self.reset()

    def reset(self) -> None:
        """Not backing out; armed."""
        self.active = False
        self.backed = 0.0  # distance backed in this escape [m]
        self.time = 0.0  # time in this escape [s]
        self.armed = True  # False after an escape that ended by its cap
        self.forward = 0.0  # distance gone forward since it ended so [m]
        self.still = 0.0  # time the platform has stood still while asked to move [s]
        self.commit = False  # going forward after backing out (the ANM's manoeuvre)
        self.committed = 0.0  # distance gone forward in it [m]
        self._last: np.ndarray | None = None

    def step(self, pose, vel, d_c: float, blocked: bool, asked: bool) -> bool:
        """Whether the ANM backs out this step.

        ``vel``: the platform's (v, omega) [m/s, rad/s]; ``d_c``: the free length of its
        forward path [m]; ``blocked``: VFH found no valley; ``asked``: the person's stick
        is deflected.
        """
        q = self.params
        pose = np.asarray(pose, dtype=float)
        still = abs(float(vel[0])) < 0.03 and abs(float(vel[1])) < 0.1
        self.still = self.still + self.T if (asked and still) else 0.0
        if self._last is not None:
            th = float(pose[2])
            moved = ((pose[0] - self._last[0]) * math.cos(th)
                     + (pose[1] - self._last[1]) * math.sin(th))
            if self.active:
                self.backed += max(0.0, -moved)
            elif self.commit:
                self.committed += max(0.0, moved)
                self.commit = self.committed < q.escape_max
            elif not self.armed:
                self.forward += max(0.0, moved)
                self.armed = self.forward >= q.escape_release
        self._last = pose[:3].copy()
        if q.escape_speed <= 0.0:
            return False
        if self.active:
            self.time += self.T
            done = not asked or (not blocked and d_c >= q.escape_release
                                 and self.backed >= 2.0 * q.path_step)
            capped = (self.backed >= q.escape_max
                      or self.time >= 2.0 * q.escape_max / q.escape_speed)
            if done or capped:
                self.active = False
                self.armed = not capped
                self.forward = 0.0
                self.commit, self.committed = asked, 0.0
        elif asked and self.armed and (blocked or d_c < q.path_step
                                       or self.still >= q.escape_stall - 1e-9):
            self.active, self.backed, self.time = True, 0.0, 0.0
            self.commit = False
        if not asked:
            self.commit = False
        return self.active

    @property
    def floor(self) -> float:
        """The least alpha target in the correction phase: 1 during the manoeuvre."""
        return 1.0 if (self.active or self.commit) else 0.0


@dataclass(slots=True)
class PredictiveMediatorOutput:
    """One step of the predictive mediator (a record: read it only).

    Attributes
    ----------
    alpha : float
        The ANM's weight in [0, 1] (slewed).
    alpha_target : float
        The continuous eq. 5 value it follows.
    phase : str
        ``"supervision"`` (P_h > P0) or ``"correction"``.
    p_h, p_c : float
        Non-collision indices along the human's and the ANM's predicted paths.
    d_h, d_c : float
        Their free lengths in [m].
    path_h, path_c : array (S, 3)
        The predicted paths (for figures).
    direction : float
        The ANM's direction in [rad] that ``path_c`` heads to: VFH's, or, where the
        footprint swept toward it is blocked, the searched one (NaN when blocked).
    """

    alpha: float
    alpha_target: float
    phase: str
    p_h: float
    p_c: float
    d_h: float
    d_c: float
    path_h: np.ndarray
    path_c: np.ndarray
    direction: float = math.nan


class PredictiveMediator:
    """Indices along predicted paths and a continuous, slewed alpha (module docstring).

    Parameters
    ----------
    mediator : MediatorParams
        C, P0, look-ahead and margin (as the paper's mediator).
    predictive : PredictiveParams
        ``alpha_band``, ``alpha_rate``, ``anm_gain``, ``path_step``.
    platform : PlatformParams
        Footprint and limits.
    T : float
        Control period in [s].
    """

    def __init__(self, mediator: MediatorParams, predictive: PredictiveParams,
                 platform: PlatformParams, T: float) -> None:
        self.params = mediator
        self.predictive = predictive
        self.platform = platform
        self.T = float(T)
        self.reset()

    def reset(self) -> None:
        """Put alpha back to 0."""
        self.alpha = 0.0
        self._below = 0.0  # time the target has been below alpha [s]

    def step(self, pose, human: tuple[float, float], direction: float,
             points, floor: float = 0.0, release: bool = False) -> PredictiveMediatorOutput:
        """One step from the human's command (v_h, omega_h) and the ANM's direction [rad].

        ``floor``: the least target in the correction phase (:attr:`Escape.floor`).
        ``release``: alpha falls toward its target without the hold and as fast as it
        rises (the collaborative scheme, while the person steers away: it yields).

        ``direction`` NaN: the ANM is blocked (its path has no free length).
        """
        p, q, pl = self.params, self.predictive, self.platform
        hl, hw = 0.5 * pl.length, 0.5 * pl.width
        v, w = float(human[0]), float(human[1])
        step, look = q.path_step, p.lookahead
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        empty = np.zeros((0, 3))
        stick = math.hypot(v / pl.v_max, w / pl.omega_max)
        if stick < STICK_AT_REST:  # standing: P = 1 (paper), nothing to judge
            path_h, d_h, p_h = empty, float(look), 1.0
            path_c, d_c, p_c = empty, float(look), 1.0
        else:
            if abs(v) >= STILL_SPEED:
                path_h = arc_path(pose, v, w, look, step)
            else:  # turning on the spot: toward where the stick points
                kmax = pl.omega_max / STILL_SPEED
                toward = float(pose[2]) + math.atan2(w / pl.omega_max, v / pl.v_max)
                path_h = heading_path(pose, toward, q.anm_gain, kmax, look, step)
            d_h = swept_free_distance(path_h, pts, step, hl, hw, p.margin, look, pose)
            if math.isfinite(direction):
                kmax = pl.omega_max / max(abs(v), STILL_SPEED)
                path_c = heading_path(pose, direction, q.anm_gain, kmax, look, step)
                d_c = swept_free_distance(path_c, pts, step, hl, hw, p.margin, look, pose)
                if d_c < q.escape_release and q.anm_search > 0.0:
                    direction, path_c, d_c = self._search(pose, direction, path_c, d_c, pts,
                                                          kmax)
            else:
                path_c, d_c = empty, 0.0
            p_h = non_collision_index(d_h, p.C)
            p_c = non_collision_index(d_c, p.C)
        if path_h.shape[0] == 0:
            target = self.alpha  # standing: no path to judge, hold
        elif p_h > p.P0:
            target = 0.0
        else:
            eq5 = p_c / (p_h + p_c) if p_h + p_c > 0.0 else 1.0
            target = max(min(1.0, (p.P0 - p_h) / q.alpha_band) * eq5, floor)
        if target < self.alpha and not release:
            self._below += self.T
            if self._below < q.alpha_hold - 1e-9:
                target = self.alpha
        else:
            self._below = 0.0
        fall = q.alpha_rate if release else q.alpha_release
        self.alpha = min(max(target, self.alpha - fall * self.T),
                         self.alpha + q.alpha_rate * self.T)
        phase = "supervision" if p_h > p.P0 else "correction"
        return PredictiveMediatorOutput(self.alpha, target, phase, p_h, p_c, d_h, d_c,
                                        path_h, path_c, direction)

    def _search(self, pose, direction, path_c, d_c, pts, kmax):
        """(direction, path, free length) of the ANM's signal, its footprint's way.

        VFH's direction is a free valley for a disc of ``robot_radius`` (less than the
        footprint's half width, on purpose: a doorway must show a valley); the footprint
        swept toward it can be blocked, e.g. into a gap narrower than the platform. Then the
        directions ``direction`` +- 15, 30, .. ``anm_search`` degrees are swept too, nearest
        first, and the first whose path is free for twice ``escape_release`` is taken (the
        nearest way round: the freest would lead the platform away from where VFH, i.e.
        the person, was heading), else the freest if it is free longer than VFH's by at
        least one ``path_step``.
        """
        p, q, pl = self.params, self.predictive, self.platform
        hl, hw = 0.5 * pl.length, 0.5 * pl.width
        step, look = q.path_step, p.lookahead
        best = (d_c, direction, path_c)
        n = int(q.anm_search // SEARCH_STEP)
        for i in range(1, n + 1):
            for sign in (1.0, -1.0):
                cand = direction + sign * math.radians(i * SEARCH_STEP)
                path = heading_path(pose, cand, q.anm_gain, kmax, look, step)
                d = swept_free_distance(path, pts, step, hl, hw, p.margin, look, pose)
                if d >= min(look, 2.0 * q.escape_release):
                    return math.remainder(cand, math.tau), path, d
                if d > best[0] + 1e-9:
                    best = (d, cand, path)
        if best[0] >= d_c + step - 1e-9:
            return math.remainder(best[1], math.tau), best[2], best[0]
        return direction, path_c, d_c
