r"""The receding-horizon sequencer the loop steps (paper sec. 3.2, eqs. 7, 12-21).

Each step k, given the pose X(k), the human's increment U_h(k) and the mediated increment
u_m (X_m(k+1) = X(k) + u_m):

1. predict U_h(0..M-1) (held constant by default, or a given sequence) and the references
   X_m(j) = X(k) + j u_m, j = 1..M (constant-increment extrapolation, heading unwrapped),
   or both from a ``rollout`` callable;
2. solve the horizon-M problem with the configured backend;
3. apply U(k) = U_h(k) + U_a(0) (eq. 7).

With the riccati backend and constant prediction the whole solve is affine in the data and
collapses, per axis, to U_a(0) = g (u_m - U_h) with g = sum_j j K[0, j-1] from the cached gains
(:class:`~mpcshare.sequencer.backends.riccati.DiagonalGains`); for M = 1,
g = Q (Q + R)^-1, the paper's U_a = (R + Q)^-1 Q (X_m - X - U_h).

A solved QP's U is clipped onto the bounds (removing an iterative solver's eps-level
violations). A QP status other than ``solved`` (or an exception, or a non-finite U_a)
falls back in the same step to the Riccati solution of the unconstrained problem projected
onto the bounds; it is counted in :attr:`Sequencer.fallbacks`, and after
``params.max_failures`` consecutive failures the backend's warm start is reset. The output
is never None nor NaN: non-finite inputs give U = 0 (hold the pose), counted as a fallback.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from mpcshare.sequencer.backends.base import Backend
from mpcshare.sequencer.backends.riccati import RiccatiBackend
from mpcshare.sequencer.params import SequencerParams
from mpcshare.sequencer.problem import SequencerProblem, clearance_halfplanes
from mpcshare.sequencer.solution import SOLVED, SequencerSolution
from mpcshare.sequencer.solve import make_backend

Rollout = Callable[[np.ndarray, np.ndarray, np.ndarray, int], tuple[np.ndarray, np.ndarray]]
"""``rollout(x, u_h, u_m, M) -> (u_h_pred (M, 3), x_ref (M, 3))``: U_h(0..M-1), X_m(1..M).

The applied increment is U = u_h_pred[0] + U_a(0), the move the problem planned (and
bounded), so a rollout normally returns u_h_pred[0] = u_h.
"""

PROJECTED = "projected"
"""Status of a riccati step whose U was projected onto configured bounds (by design)."""


@dataclass(frozen=True, eq=False)
class SequencerStep:
    """One step of the sequencer.

    Attributes
    ----------
    u : array (3,)
        U(k) = U_h(k) + U_a(0) in [m, m, rad] (eq. 7), the increment to apply.
    u_a : array (3,)
        U_a(0), the sequencer's correction.
    status : str
        The backend's status (``solved``; ``projected`` for riccati with bounds), or the
        failed status when ``fallback`` is set.
    solve_us : float
        Wall time of the whole step in [us] (prediction, solve, fallback).
    fallback : bool
        Whether U came from the projected Riccati fallback (or U = 0 on bad input).
    command : (float, float) or None
        (v, omega) for the execution layer to hold over the period, whose motion U is (the
        predictive sequencer's); None (the paper's sequencers): U is a set point for the
        position controller.
    """

    u: np.ndarray
    u_a: np.ndarray
    status: str
    solve_us: float
    fallback: bool
    command: tuple[float, float] | None = None


def _backend_options(name: str, params: SequencerParams) -> dict:
    if name in ("osqp", "casadi", "qpsolvers:osqp"):
        return {"eps_abs": params.eps, "eps_rel": params.eps, "max_iter": params.max_iter}
    if name in ("daqp", "qpsolvers:daqp"):
        return {"iter_limit": params.max_iter}
    return {}


class Sequencer:
    """Receding-horizon sequencer: ``step(x, u_h, u_m) -> SequencerStep``.

    Parameters
    ----------
    params : SequencerParams
        Backend, horizon M, diagonals of Q_a and R_a, bounds, prediction.
    rollout : callable, optional
        Required when ``params.prediction == "rollout"``; see :data:`Rollout`.
    backend : Backend, optional
        A backend instance to use instead of ``make_backend(params.backend)``.
    **options
        Backend options overriding those derived from ``params``.

    Raises
    ------
    BackendNotFound
        An unknown or uninstalled backend (the message names the pip requirement).
    ValueError
        Bad weights or bounds, or a rollout prediction without a callable.
    """

    def __init__(self, params: SequencerParams, *, rollout: Rollout | None = None,
                 backend: Backend | None = None, **options) -> None:
        self.params = params
        M = int(params.horizon)
        self.M = M
        if params.prediction == "rollout" and rollout is None:
            raise ValueError("sequencer.prediction: 'rollout' needs a rollout callable")
        self.rollout = rollout
        if backend is None:
            backend = make_backend(params.backend, **{**_backend_options(params.backend, params),
                                                      **options})
        self.backend = backend
        self._riccati = backend if isinstance(backend, RiccatiBackend) else RiccatiBackend()
        q = np.asarray(params.q, dtype=float)
        r = np.asarray(params.r, dtype=float)
        u_max = None if params.u_max is None else np.asarray(params.u_max, dtype=float)
        du_max = None if params.du_max is None else np.asarray(params.du_max, dtype=float)
        self._clearance = params.clearance
        K = int(params.clearance_points)
        if self._clearance is not None and isinstance(backend, RiccatiBackend):
            raise ValueError("sequencer.clearance: half-planes need a QP backend"
                             " (casadi, osqp, daqp, qpsolvers:NAME), not riccati")
        try:
            self.template = SequencerProblem(
                np.zeros(3), np.zeros((M, 3)), np.zeros((M, 3)), np.diag(q), np.diag(r),
                u_min=None if u_max is None else -u_max, u_max=u_max, du_max=du_max,
                clearance_a=None if self._clearance is None else np.zeros((M, K, 2)),
                clearance_b=None if self._clearance is None else np.full((M, K), -np.inf))
        except ValueError as e:
            raise ValueError(f"sequencer.{e}") from None
        self._free = self.template.unconstrained()
        self._u_max = u_max
        self._du_max = du_max
        gains = self._riccati.gains(self._free)
        self._g = gains.first_gain.copy()  # U_a(0) = g (u_m - u_h) under constant prediction
        self._is_riccati = isinstance(backend, RiccatiBackend)
        self._fast = self._is_riccati and params.prediction == "constant"
        self._steps = np.arange(1, M + 1, dtype=float)[:, None]
        self.reset()

    def reset(self) -> None:
        """Forget the previous increment, the failure counters and the warm starts."""
        self.fallbacks = 0
        self.consecutive_failures = 0
        self.last_solution: SequencerSolution | None = None
        self._u_prev: np.ndarray | None = None
        self.backend.reset()

    # -- helpers -------------------------------------------------------------------------

    def _project(self, u: np.ndarray, u_prev: np.ndarray | None) -> np.ndarray:
        """U clipped to the rate box around U(-1), then to the bounds (bounds win)."""
        if self._du_max is not None and u_prev is not None:
            u = np.clip(u, u_prev - self._du_max, u_prev + self._du_max)
        if self._u_max is not None:
            u = np.clip(u, -self._u_max, self._u_max)
        return u

    def predict(self, x: np.ndarray, u_h: np.ndarray, u_m: np.ndarray,
                u_h_future: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """U_h(0..M-1) and X_m(1..M) as (M, 3) arrays for this step."""
        if self.rollout is not None and self.params.prediction == "rollout":
            uh, xr = self.rollout(x, u_h, u_m, self.M)
            return np.asarray(uh, dtype=float).reshape(self.M, 3), np.asarray(
                xr, dtype=float).reshape(self.M, 3)
        if u_h_future is not None:
            uh = np.asarray(u_h_future, dtype=float).reshape(self.M, 3)
        else:
            uh = np.broadcast_to(u_h, (self.M, 3))
        return uh, x + self._steps * u_m

    def problem(self, x, u_h, u_m, u_prev=None, *, u_h_future=None,
                obstacle_points=None) -> SequencerProblem:
        """The horizon-M problem of one step (what :meth:`step` solves).

        With ``params.clearance`` set, the half-planes come from ``obstacle_points``
        (N, 2) in the world frame [m]: the points nearest each reference, with normals from
        the current position (:func:`~mpcshare.sequencer.clearance_halfplanes`), so the
        current position is always feasible; none given, none bind.
        """
        x = np.asarray(x, dtype=float)
        uh, xr = self.predict(x, np.asarray(u_h, dtype=float), np.asarray(u_m, dtype=float),
                              u_h_future)
        up = self._u_prev if u_prev is None else np.asarray(u_prev, dtype=float)
        a = b = None
        if self._clearance is not None:
            pts = np.zeros((0, 2)) if obstacle_points is None else obstacle_points
            a, b = clearance_halfplanes(xr[:, :2], pts, self._clearance,
                                        self.params.clearance_points, normals_from=x[:2])
        return self.template.with_data(x, xr, np.ascontiguousarray(uh), up, a, b)

    def _fail(self, t0: float, status: str, u_h: np.ndarray, u_a0: np.ndarray | None,
              u_prev: np.ndarray | None) -> SequencerStep:
        self.fallbacks += 1
        self.consecutive_failures += 1
        if self.consecutive_failures >= self.params.max_failures:
            self.backend.reset()
            self.consecutive_failures = 0
        if u_a0 is None or not np.isfinite(u_a0).all() or not np.isfinite(u_h).all():
            u = np.zeros(3)
            u_a0 = np.zeros(3) if not np.isfinite(u_h).all() else -u_h
        else:
            u = self._project(u_h + u_a0, u_prev)
            u_a0 = u - u_h
        self._u_prev = u
        return SequencerStep(u, u_a0, status, (time.perf_counter() - t0) * 1e6, True)

    # -- the step --------------------------------------------------------------------------

    @property
    def first_step_gain(self) -> np.ndarray:
        """The (3,) Riccati first-step gain g per axis (x, y, theta).

        U_a(0) = g (u_m - U_h) under constant prediction with no bound active, so
        U(k) = (1 - g) U_h(k) + g u_m (eqs. 15-21); see :func:`first_step_gain`.
        """
        return self._g.copy()

    def step(self, x, u_h, u_m, u_prev=None, *, u_h_future=None,
             obstacle_points=None, fail: str | None = None) -> SequencerStep:
        """One receding-horizon step: U(k) = U_h(k) + U_a(0).

        Parameters
        ----------
        x : array (3,)
            Pose X(k) in [m, m, rad].
        u_h : array (3,)
            The human's increment U_h(k).
        u_m : array (3,)
            Mediated increment: X_m(k+1) = X(k) + u_m (heading difference unwrapped).
        u_prev : array (3,), optional
            U(k-1) for the rate bound (default: this sequencer's previous output).
        u_h_future : array (M, 3), optional
            A known sequence U_h(0..M-1) instead of holding U_h(k).
        obstacle_points : array (N, 2), optional
            Perceived obstacle points in the world frame [m] for ``params.clearance``
            (the fallback's projection does not honour the half-planes).
        fail : str, optional
            Fault injection: treat this step's solve as failed with this status (the
            counted fallback to the projected Riccati solution runs as for a real failure).
        """
        t0 = time.perf_counter()
        x = np.asarray(x, dtype=float)
        u_h = np.asarray(u_h, dtype=float)
        u_m = np.asarray(u_m, dtype=float)
        up = self._u_prev if u_prev is None else np.asarray(u_prev, dtype=float)
        if not (np.isfinite(x).all() and np.isfinite(u_h).all() and np.isfinite(u_m).all()):
            return self._fail(t0, "nonfinite_input", u_h, None, up)
        if fail is not None:
            pr = self.problem(x, u_h, u_m, up, u_h_future=u_h_future,
                              obstacle_points=obstacle_points)
            ric = self._riccati.solve(pr.unconstrained())
            return self._fail(t0, fail, pr.u_h[0], ric.u_a[0], up)
        if self._fast and u_h_future is None:
            u_a = self._g * (u_m - u_h)
            u = u_h + u_a
            status = SOLVED
            if self._u_max is not None or self._du_max is not None:
                u = self._project(u, up)
                u_a = u - u_h
                status = PROJECTED
            self._u_prev = u
            return SequencerStep(u, u_a, status, (time.perf_counter() - t0) * 1e6, False)
        pr = self.problem(x, u_h, u_m, up, u_h_future=u_h_future,
                          obstacle_points=obstacle_points)
        u_h = pr.u_h[0]  # U_h(0) as the problem predicts it (= U_h(k) unless a rollout says)
        if self._is_riccati:
            free = pr.unconstrained()
            sol = self.backend.solve(free)
            self.last_solution = sol
            u = u_h + sol.u_a[0]
            status = SOLVED
            if pr.constrained:
                u = self._project(u, up)
                status = PROJECTED
            self._u_prev = u
            return SequencerStep(u, u - u_h, status, (time.perf_counter() - t0) * 1e6, False)
        try:
            sol = self.backend.solve(pr)
            status = sol.status
            ok = status == SOLVED and np.isfinite(sol.u_a[0]).all()
        except Exception as e:  # a backend's crash is a failure status, not the loop's end
            sol, ok = None, False
            status = f"error: {type(e).__name__}"
        self.last_solution = sol
        if not ok:
            ric = self._riccati.solve(pr.unconstrained())
            return self._fail(t0, status if status != SOLVED else "nonfinite_solution",
                              u_h, ric.u_a[0], up)
        self.consecutive_failures = 0
        u = u_h + sol.u_a[0]
        if self._u_max is not None or self._du_max is not None:
            # an iterative solver meets the bounds to its eps only: make them hard
            u = self._project(u, up)
        self._u_prev = u
        return SequencerStep(u, u - u_h, status, (time.perf_counter() - t0) * 1e6, False)


def first_step_gain(params: SequencerParams) -> np.ndarray:
    """The sequencer's first-step gain g per axis: U_a(0) = g (u_m - U_h) (eqs. 15-21).

    Under constant prediction and with no bound active, the first correction is this
    diagonal gain times the gap between the mediated increment and the human's, so the
    applied U(k) = (1 - g) U_h(k) + g u_m. ``g = q / (q + r)`` per axis at M = 1 (Q_a =
    diag(q), R_a = diag(r)); g grows toward 1 with M. Measured on a fresh sequencer of
    ``params`` (one step from rest with U_h = 0 and u_m = 1), so its backend's own solution.

    Returns
    -------
    numpy.ndarray
        (3,) g for (x, y, theta), each in (0, 1] (1 to rounding when r << q or M is long).
    """
    return np.asarray(Sequencer(params).step(np.zeros(3), np.zeros(3), np.ones(3)).u_a,
                      dtype=float)
