r"""The predictive sequencer's problem at one step, built apart from any solver.

With the pose X(0) = ``x0`` and the velocities (v, omega)(-1) = ``u0`` at the start of the
step, choose the plan u(j) = (v(j), omega(j)), j = 0..N-1, each held one period dt, to
minimise

.. math::

    J = \tfrac12 \sum_{j=1}^{N} \|X(j) - X_m(j)\|^2_{Q}
      + \tfrac12 \sum_{j=0}^{N-1} \|u(j) - u_h(j)\|^2_{R}
      + \tfrac12 \sum_{j=0}^{N-1} \|\Delta u(j) - \Delta u_h(j)\|^2_{S}

subject to the plant's motion (:func:`plant_rollout`: each (v(j), omega(j)) is the command
held over the stage, reached from the one before within the acceleration limits as the
execution layer's plant reaches it, substep by substep), the platform's
limits |v| <= v_max, |omega| <= omega_max, |v(j) - v(j-1)| <= a_max dt,
|omega(j) - omega(j-1)| <= alpha_max dt (with u(-1) = ``u0``), the terminal safe stop
u(N-1) = 0 (the plan ends at rest, so the platform never commits to a motion it cannot stop
from), and, at every stage j = 1..N, the rectangular footprint at X(j) kept ``margin`` off
every perceived point (where it is closer already at X(0), no closer than it is: inside
the margin the clearance of a point never decreases along the plan, so a platform that is
already closer cannot creep in, step after step).

The footprint constraint, per point p and stage j, is a separating face: with
b = R(theta_j)^T (p - [x_j, y_j]) the point in the body frame, one of the rectangle's four
faces f (normal n_f, half extent h_f) is chosen at the current guess (the face the point is
farthest outside of) and n_f . b - h_f >= margin is required. A point outside a face's
half-plane is outside the rectangle, so the constraint never says free where the exact
distance says contact; it is smooth in the pose, so a turning footprint's corners count,
and it is exact on the side the point lies (the box distance, which differs from the
Euclidean distance only within ``margin`` of a corner, on the safe side). The exact check
(:meth:`PredictiveProblem.verify`) measures the Euclidean distance of every point within
reach along the whole plan, between stages too.

``X_m(j)`` and ``u_h(j)`` are given: built by :func:`command_profile` and
:func:`rollout` from the human's and the ANM's commands and blended by alpha (see
:mod:`mpcshare.sequencer.predictive.sequencer`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from mpcshare.execution.params import PlatformParams
from mpcshare.footprint import body_frame, box_clearances

#: Points farther than this [m] beyond the footprint's circumcircle (and the margin) from
#: every pose of the guess and of the reference are not constrained in that step's QPs (the
#: exact check, :meth:`PredictiveProblem.verify`, sees every point).
SELECT_RANGE = 0.3

#: Body-frame outward normals and half extents' index (0: half length, 1: half width) of
#: the footprint's faces: front, rear, left, right.
FACE_NORMALS = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
FACE_EXTENT = np.array([0, 0, 1, 1])


def unicycle_step(x: np.ndarray, v: np.ndarray, w: np.ndarray, dt: float) -> np.ndarray:
    """Poses after holding (v, omega) for dt along the exact arc; x (..., 3) [m, m, rad].

    The chord is v dt sinc(omega dt / 2) in the direction theta + omega dt / 2; sinc by its
    series to h^4 (|h| = |omega| dt / 2 <= 0.06 rad at the platform's limits: error < 1e-11).
    """
    h = 0.5 * w * dt
    h2 = h * h
    chord = v * dt * (1.0 - h2 / 6.0 + h2 * h2 / 120.0)
    phi = x[..., 2] + h
    return np.stack([x[..., 0] + chord * np.cos(phi), x[..., 1] + chord * np.sin(phi),
                     x[..., 2] + 2.0 * h], axis=-1)


def rollout(x0: np.ndarray, u: np.ndarray, dt: float, substeps: int = 1) -> np.ndarray:
    """Poses of the plan u (N, 2) from x0 (3,): (N * substeps + 1, 3), row 0 is x0.

    Each (v, omega) held ``dt`` is ``substeps`` arcs of ``dt / substeps`` (the same poses as
    :func:`unicycle_step` applied in turn, summed at once).
    """
    x0 = np.asarray(x0, dtype=float)
    u = np.asarray(u, dtype=float).reshape(-1, 2)
    if substeps > 1:
        u = np.repeat(u, substeps, axis=0)
    h = dt / substeps
    half = 0.5 * u[:, 1] * h
    h2 = half * half
    chord = u[:, 0] * h * (1.0 - h2 / 6.0 + h2 * h2 / 120.0)
    th = np.empty(u.shape[0] + 1)
    th[0] = x0[2]
    np.cumsum(2.0 * half, out=th[1:])
    th[1:] += x0[2]
    phi = th[:-1] + half
    out = np.empty((u.shape[0] + 1, 3))
    out[0] = x0
    np.cumsum(chord * np.cos(phi), out=out[1:, 0])
    np.cumsum(chord * np.sin(phi), out=out[1:, 1])
    out[1:, 0] += x0[0]
    out[1:, 1] += x0[1]
    out[:, 2] = th
    return out


def ramp_mean(u, u_prev, step: float, sub: float):
    """Mean over a stage of a velocity that goes from ``u_prev`` to the command ``u``.

    The plant (:func:`mpcshare.execution.plant._advance`) moves its velocity toward the
    command by at most ``sub`` per substep (``step`` = ``sub`` x substeps per stage, the
    largest change in a stage); the mean over the stage's substeps of a change
    Delta = u - u_prev within the limit is u - Delta (|Delta| - sub) / (2 step), exact when
    |Delta| is a whole number of ``sub`` and within sub^2 / (8 step) otherwise. Works on
    numpy arrays and CasADi symbols alike; |Delta| is smoothed to sqrt(Delta^2 + 1e-8) (a
    change of < 1e-7 m/s) so that an exact Hessian has no kink at Delta = 0.
    """
    d = u - u_prev
    return u - d * ((d * d + 1e-8) ** 0.5 - sub) / (2.0 * step)


def plant_velocities(u0: np.ndarray, u: np.ndarray, substeps: int, step: np.ndarray
                     ) -> np.ndarray:
    """(N * substeps, 2) the plant's (v, omega) in each substep of plan u (N, 2) from u0.

    Each substep takes the velocity at most ``step / substeps`` (per component) toward the
    stage's command, as the execution layer's plant does; a plan within the rate limits
    ends every stage at its command (one beyond them, where the plant got to).
    """
    u = np.asarray(u, dtype=float).reshape(-1, 2)
    step = np.asarray(step, dtype=float)
    prev = np.empty_like(u)
    prev[0] = np.asarray(u0, dtype=float).reshape(2)
    d = u - np.vstack([prev[:1], u[:-1]])
    if np.any(np.abs(d) > step + 1e-12):  # beyond the rates: follow the plant along
        at = prev[0].copy()
        for j in range(u.shape[0]):
            prev[j] = at
            at = at + np.clip(u[j] - at, -step, step)
        d = u - prev
    else:
        prev[1:] = u[:-1]
    i = np.arange(1, substeps + 1, dtype=float)[None, :, None] * (step / substeps)
    return (prev[:, None, :] + np.clip(d[:, None, :], -i, i)).reshape(-1, 2)


def plant_rollout(x0: np.ndarray, u0: np.ndarray, u: np.ndarray, dt: float, substeps: int,
                  step: np.ndarray, samples: int = 1) -> np.ndarray:
    """Poses of plan u (N, 2) as the plant drives it: (N * samples + 1, 3), row 0 is x0.

    The plant holds each stage's command for ``dt`` in ``substeps`` substeps of
    ``dt / substeps``, its velocity reaching the command within the acceleration limits
    (:func:`plant_velocities`), along the exact arc of each substep's velocity: the
    execution layer's motion when it is given the command (``ExecutionLayer.hold``).
    ``samples`` poses per stage are returned (the stage's end last).
    """
    vel = plant_velocities(u0, u, substeps, step)
    return sample_stages(rollout(x0, vel, dt / substeps), substeps, samples)


def sample_stages(poses: np.ndarray, substeps: int, samples: int) -> np.ndarray:
    """Of every substep's pose (N * substeps + 1, 3), ``samples`` per stage and row 0."""
    if samples == substeps:
        return poses
    n = (poses.shape[0] - 1) // substeps
    at = np.rint(np.arange(1, samples + 1) * (substeps / samples)).astype(np.int64)
    idx = (np.arange(n)[:, None] * substeps + at[None, :]).ravel()
    return np.vstack([poses[:1], poses[idx]])


def command_profile(cmd: tuple[float, float], u0: tuple[float, float], N: int, dt: float,
                    platform: PlatformParams) -> np.ndarray:
    """A command held over the horizon, reachable from u0 and ending at rest: (N, 2).

    u(j) is ``cmd`` clipped to what the acceleration limits allow from ``u0`` after j + 1
    periods and to what still stops by stage N - 1 (|v(j)| <= a_max dt (N - 1 - j)), and to
    the speed limits: so a plan that follows it meets every constraint but the obstacles'.
    """
    j = np.arange(N, dtype=float)
    out = np.empty((N, 2))
    for i, (c, c0, acc, top) in enumerate(((cmd[0], u0[0], platform.a_max, platform.v_max),
                                           (cmd[1], u0[1], platform.alpha_max,
                                            platform.omega_max))):
        step = acc * dt
        tail = step * (N - 1 - j)
        lo = np.maximum(np.maximum(c0 - step * (j + 1), -tail), -top)
        hi = np.minimum(np.minimum(c0 + step * (j + 1), tail), top)
        out[:, i] = np.minimum(np.maximum(c, lo), np.maximum(hi, lo))
    return out


def heading_profile(x0: np.ndarray, speed: float, direction: float, u0: tuple[float, float],
                    N: int, dt: float, platform: PlatformParams,
                    gain: float = 2.0) -> np.ndarray:
    """The ANM's signal over the horizon: go at ``speed`` toward the world ``direction``.

    omega(j) = gain * wrap(direction - theta(j)) [1/s], within the limits as in
    :func:`command_profile` (reachable from u0, at rest at stage N - 1). Returns (N, 2).
    """
    prof = command_profile((speed, 0.0), u0, N, dt, platform)
    step = platform.alpha_max * dt
    th = float(x0[2])  # only the heading matters to the law
    w_prev = float(u0[1])
    w_max = platform.omega_max
    for j in range(N):
        err = math.remainder(direction - th, math.tau)
        tail = step * (N - 1 - j)
        lo = max(w_prev - step, -tail, -w_max)
        hi = min(w_prev + step, tail, w_max)
        w = min(max(gain * err, lo), max(hi, lo))
        prof[j, 1] = w
        w_prev = w
        th += w * dt
    return prof


def face_values(poses: np.ndarray, points: np.ndarray, half_length: float,
                half_width: float) -> np.ndarray:
    """(P, n, 4) signed distances of every point beyond each face's line, per pose."""
    bx, by = body_frame(poses, points)
    return np.stack([bx - half_length, -bx - half_length, by - half_width, -by - half_width],
                    axis=-1)


def face_rows(poses: np.ndarray, points: np.ndarray, faces: np.ndarray, half_length: float,
              half_width: float) -> tuple[np.ndarray, np.ndarray]:
    """The footprint constraint's rows: values (N, K) and gradients (N, K, 3) in the pose.

    Row (j, k) is n_f . R(theta_j)^T (p_jk - [x_j, y_j]) - h_f for the face f = faces[j, k]
    (:data:`FACE_NORMALS`), required >= the margin; its gradient is with respect to
    (x_j, y_j, theta_j). ``poses`` (N, 3), ``points`` (N, K, 2).
    """
    nrm = FACE_NORMALS[faces]
    ext = np.array([half_length, half_width])[FACE_EXTENT[faces]]
    ct = np.cos(poses[:, 2])[:, None]
    st = np.sin(poses[:, 2])[:, None]
    dx = points[..., 0] - poses[:, 0:1]
    dy = points[..., 1] - poses[:, 1:2]
    nx, ny = nrm[..., 0], nrm[..., 1]
    bx = ct * dx + st * dy
    by = ct * dy - st * dx
    c = nx * bx + ny * by - ext
    grad = np.stack([ny * st - nx * ct, -(nx * st + ny * ct), nx * by - ny * bx], axis=-1)
    return c, grad


@dataclass(frozen=True, eq=False)
class PredictiveProblem:
    """One step's data (see the module docstring for the problem posed).

    Parameters
    ----------
    x0 : array (3,)
        Pose X(0) in [m, m, rad].
    u0 : array (2,)
        Velocities (v, omega) at the start of the step in [m/s, rad/s].
    x_ref : array (N, 3)
        The mediated reference X_m(1..N).
    u_ref : array (N, 2)
        The human's command over the horizon, u_h(0..N-1) (the correction is measured
        from it).
    points : array (n, 2)
        Perceived points in the world frame [m] (the current scan's and the remembered).
    dt : float
        Stage length in [s].
    platform : PlatformParams
        Footprint and limits.
    q, r, smooth : tuple
        Weights (:class:`~mpcshare.sequencer.predictive.PredictiveParams`).
    margin, verify_margin : float
        Clearances in [m].
    verify_substeps : int
        Poses per stage of the exact check.
    plant_substeps : int
        Substeps per stage of the plant that executes the plan (the execution layer's
        ``controller.substeps``): the model's velocities reach each stage's command as the
        plant's do (:func:`plant_rollout`), so the plan checked is the motion executed;
        0: each command's arc from its stage's start (a plant without acceleration lag).
    """

    x0: np.ndarray
    u0: np.ndarray
    x_ref: np.ndarray
    u_ref: np.ndarray
    points: np.ndarray
    dt: float
    platform: PlatformParams
    q: tuple[float, float, float] = (1.0, 1.0, 0.1)
    r: tuple[float, float] = (0.05, 0.01)
    smooth: tuple[float, float] = (0.5, 0.05)
    margin: float = 0.03
    verify_margin: float = 0.01
    verify_substeps: int = 2
    plant_substeps: int = 10
    near: np.ndarray = field(init=False, repr=False)
    """(m, 2) the points within reach of the plan (the only ones that can matter)."""
    clear0: np.ndarray = field(init=False, repr=False)
    """(m,) each near point's exact clearance to the footprint at X(0) in [m]."""
    box0: np.ndarray = field(init=False, repr=False)
    """(m,) each near point's largest face value at X(0) in [m] (<= ``clear0`` outside)."""
    _memo: dict = field(init=False, repr=False)
    _step: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        s = object.__setattr__
        for name, shape in (("x0", (3,)), ("u0", (2,))):
            a = np.asarray(getattr(self, name), dtype=float).reshape(-1)
            if a.shape != shape or not np.isfinite(a).all():
                raise ValueError(f"{name}: expected {shape} finite, got {a}")
            s(self, name, a)
        xr = np.asarray(self.x_ref, dtype=float)
        N = xr.shape[0] if xr.ndim == 2 else -1
        if N < 2 or xr.shape != (N, 3) or not np.isfinite(xr).all():
            raise ValueError(f"x_ref: expected (N, 3) finite with N >= 2, got {xr.shape}")
        ur = np.asarray(self.u_ref, dtype=float)
        if ur.shape != (N, 2) or not np.isfinite(ur).all():
            raise ValueError(f"u_ref: expected ({N}, 2) finite, got {ur.shape}")
        pts = np.asarray(self.points, dtype=float).reshape(-1, 2)
        pts = pts[np.isfinite(pts).all(axis=1)]
        s(self, "x_ref", xr)
        s(self, "u_ref", ur)
        s(self, "points", pts)
        pl = self.platform
        hl, hw = 0.5 * pl.length, 0.5 * pl.width
        reach = pl.v_max * N * self.dt + math.hypot(hl, hw) + self.margin + 0.05
        d = np.hypot(pts[:, 0] - self.x0[0], pts[:, 1] - self.x0[1])
        near = pts[d <= reach]
        s(self, "near", near)
        s(self, "clear0", box_clearances(self.x0[None, :], near, hl, hw)[0]
          if near.shape[0] else np.zeros(0))
        s(self, "box0", face_values(self.x0[None, :], near, hl, hw)[0].max(axis=1)
          if near.shape[0] else np.zeros(0))
        s(self, "_memo", {})
        s(self, "_step", self.rate_limits())

    @property
    def N(self) -> int:
        """Stages of the plan."""
        return self.x_ref.shape[0]

    @property
    def half_length(self) -> float:
        """Half the footprint's length in [m]."""
        return 0.5 * self.platform.length

    @property
    def half_width(self) -> float:
        """Half the footprint's width in [m]."""
        return 0.5 * self.platform.width

    # -- evaluation ------------------------------------------------------------------

    def rollout(self, u: np.ndarray, substeps: int = 1) -> np.ndarray:
        """Poses X(0..N) of plan u (N, 2) as the plant drives it (``substeps`` per stage)."""
        if self.plant_substeps == 0:  # the command's arc from each stage's start
            return rollout(self.x0, u, self.dt, substeps)
        # A step asks for the same plan's motion several times (its cost, its check, the
        # solver's iterate): every substep's poses are kept for the last few plans.
        u = np.ascontiguousarray(u, dtype=float).reshape(self.N, 2)
        key = u.tobytes()
        memo = self._memo
        poses = memo.get(key)
        if poses is None:
            n = self.plant_substeps
            poses = rollout(self.x0, plant_velocities(self.u0, u, n, self._step),
                            self.dt / n)
            if len(memo) >= 8:
                memo.pop(next(iter(memo)))
            memo[key] = poses
        out = sample_stages(poses, self.plant_substeps, substeps)
        return out.copy() if out is poses else out

    def cost(self, u: np.ndarray) -> float:
        """J of the module docstring for plan u (N, 2)."""
        u = np.asarray(u, dtype=float).reshape(self.N, 2)
        e = self.rollout(u)[1:] - self.x_ref
        c = np.asarray(self.q) * e * e
        d = u - self.u_ref
        du = np.diff(np.vstack([np.zeros((1, 2)), d]), axis=0)
        return 0.5 * float(c.sum() + (np.asarray(self.r) * d * d).sum()
                           + (np.asarray(self.smooth) * du * du).sum())

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(lo, hi) of u (N, 2) from the speed limits and the terminal rest."""
        pl = self.platform
        hi = np.tile([pl.v_max, pl.omega_max], (self.N, 1))
        hi[-1] = 0.0
        return -hi, hi

    def rate_limits(self) -> np.ndarray:
        """(2,) largest change of (v, omega) per stage: (a_max dt, alpha_max dt)."""
        return np.array([self.platform.a_max, self.platform.alpha_max]) * self.dt

    def violation(self, u: np.ndarray) -> float:
        """Largest violation of the bounds, rates and terminal rest by u (N, 2)."""
        u = np.asarray(u, dtype=float).reshape(self.N, 2)
        lo, hi = self.bounds()
        rate = np.abs(np.diff(np.vstack([self.u0, u]), axis=0)) - self.rate_limits()
        return float(max(0.0, np.max(lo - u), np.max(u - hi), np.max(rate)))

    def clearance(self, u: np.ndarray) -> float:
        """Least exact footprint-to-point distance in [m] along the plan (stages and between).

        ``+inf`` with no point in reach.
        """
        if self.near.shape[0] == 0:
            return math.inf
        poses = self.rollout(u, self.verify_substeps)[1:]
        return float(box_clearances(poses, self.near, self.half_length,
                                    self.half_width).min())

    def verify(self, u: np.ndarray, tol: float = 1e-6) -> bool:
        """Whether plan u is safe: within the limits, at rest at its end, and clear.

        Clear: along the whole plan (``verify_substeps`` poses per stage, as the plant drives
        it) every point within reach keeps ``verify_margin`` from the footprint, or, one
        already closer at X(0), no less than its clearance there: inside the margin a plan
        may hold its distance or move away, never come closer. (An allowance here, even
        1 mm, is a ratchet: the next step measures from the closer pose and allows as much
        again; it let a platform wedged in a 0.60 m door creep into the jamb.)
        """
        u = np.asarray(u, dtype=float).reshape(self.N, 2)
        if not np.isfinite(u).all() or self.violation(u) > tol:
            return False
        if self.near.shape[0] == 0:
            return True
        poses = self.rollout(u, self.verify_substeps)[1:]
        # Only points that the footprint's circumcircle, widened by the margin, reaches
        # somewhere along the plan can be within the margin (centres first: cheap).
        r = math.hypot(self.half_length, self.half_width) + self.verify_margin
        near = self.near
        d2 = ((near[None, :, 0] - poses[:, 0:1]) ** 2
              + (near[None, :, 1] - poses[:, 1:2]) ** 2).min(axis=0)
        keep = d2 <= r * r
        if not keep.any():
            return True
        c = box_clearances(poses, near[keep], self.half_length, self.half_width).min(axis=0)
        need = np.minimum(self.verify_margin, self.clear0[keep] - 1e-9)
        return bool(np.all(c >= need))

    def braking_plan(self) -> np.ndarray:
        """(N, 2) the stop from u0 at the acceleration limits (the last fallback)."""
        return command_profile((0.0, 0.0), tuple(self.u0), self.N, self.dt, self.platform)

    def select_points(self, guess_poses: np.ndarray, K: int) -> tuple[np.ndarray, np.ndarray,
                                                                        np.ndarray]:
        """The K points per stage that the plan's constraints hold off, and their faces.

        For each stage j = 1..N, the footprint's surroundings at the guess X(j) are cut into
        K sectors of bearing from its centre (K = 8: ahead, the four corners' directions,
        the sides, behind), and the point of least box distance in each is taken: spread
        round the footprint, so that a footprint turning against a wall finds the points
        its corners swing toward, not only the nearest cluster. The face of a point is the
        one it lies farthest beyond at X(j), or, from the guess's first contact with it on,
        at the pose before that contact: the face through which the footprint would meet
        it. (A guess that passes through a wall would otherwise pick the wall's far side,
        which no step can reach.)

        Returns
        -------
        (points (N, K, 2), faces (N, K) int, lower (N, K))
            ``lower`` is the face value each must keep: the margin, or less where X(0) or
            the guess (where clear) is closer; ``-inf`` marks an empty sector.
        """
        N = self.N
        pts = np.zeros((N, K, 2))
        faces = np.zeros((N, K), dtype=np.int64)
        lower = np.full((N, K), -np.inf)
        poses = np.vstack([self.x0[None, :], guess_poses])
        # Only points within SELECT_RANGE of the footprint's circumcircle somewhere along
        # the guess or the reference (the step goes from the one toward the other) can be
        # active after a step (the exact check sees every point).
        r = math.hypot(self.half_length, self.half_width) + self.margin + SELECT_RANGE
        near = self.near
        if near.shape[0]:
            around = np.vstack([poses, self.x_ref])
            d2 = ((near[None, :, 0] - around[:, 0:1]) ** 2
                  + (near[None, :, 1] - around[:, 1:2]) ** 2).min(axis=0)
            keep = np.flatnonzero(d2 <= r * r)
            near = near[keep]
        m = near.shape[0]
        if m == 0:
            return pts, faces, lower
        box0 = self.box0[keep]
        hl, hw = self.half_length, self.half_width
        bx, by = body_frame(poses, near)
        ex = np.abs(bx) - hl
        ey = np.abs(by) - hw
        lateral = ey > ex
        best = np.where(lateral, ey, ex)  # the largest face value (box distance)
        # face index: 0 front, 1 rear, 2 left, 3 right (FACE_NORMALS)
        face_all = np.where(lateral, np.where(by >= 0.0, 2, 3), np.where(bx >= 0.0, 0, 1))
        # Per point, the first pose of the guess in contact with it; from there on, the
        # face is the one at the pose before (X(0)'s if the first contact is at X(0)).
        contact = best <= 0.0
        stage = np.arange(N + 1)[:, None]
        first = np.where(contact.any(axis=0), np.argmax(contact, axis=0), N + 1)[None, :]
        last = np.where(stage < first, stage, np.maximum(first - 1, 0))
        cols = np.arange(m)[None, :]
        face_at = face_all[last, cols][1:]  # (N, m)
        b = best[1:]  # (N, m)
        sector = (np.floor((np.arctan2(by[1:], bx[1:]) + math.pi) * (K / math.tau))
                  .astype(np.int64) % K)  # (N, m)
        # the least b per (stage, sector): sort each stage's points by sector, then b
        # (b is bounded by the reach, so sector * span + b orders both at once)
        span = 2.0 * (float(np.abs(b).max()) + 1.0)
        order = np.argsort(sector * span + b, axis=1)
        srt = np.take_along_axis(sector, order, axis=1)
        head = np.ones_like(srt, dtype=bool)
        head[:, 1:] = srt[:, 1:] != srt[:, :-1]
        r_i, c_i = np.nonzero(head)
        idx = np.zeros((N, K), dtype=np.int64)
        have = np.zeros((N, K), dtype=bool)
        idx[r_i, srt[r_i, c_i]] = order[r_i, c_i]
        have[r_i, srt[r_i, c_i]] = True
        rows = np.arange(N)[:, None]
        pts[:] = near[idx]
        faces[:] = face_at[rows, idx]
        # A row asks for the margin, or no more than X(0) has, or than the guess has where it
        # is closer but clear (a guess that is safe is then feasible: the SQP starts there).
        c_guess, _ = face_rows(guess_poses, pts, faces, self.half_length, self.half_width)
        need = np.minimum(self.margin, box0[idx])
        need = np.where(c_guess > 0.0, np.minimum(need, c_guess - 1e-4), need)
        lower[:] = np.where(have, need, -np.inf)
        return pts, faces, lower
