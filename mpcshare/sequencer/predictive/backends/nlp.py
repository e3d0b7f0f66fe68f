r"""``casadi.nlpsol`` on the whole problem, built once per (N, dt, K): IPOPT or sqpmethod.

The same problem as :mod:`.sqp` (single shooting: the plan u is the only variable), written
in CasADi symbols with the step's data as parameters: X(0), u(-1), X_m, u_h, the weights,
and the K points per stage with their faces (chosen from the guess by
:meth:`PredictiveProblem.select_points`, once per call: the NLP solver does not re-choose
them). Warm started from the guess and the previous multipliers.
"""

from __future__ import annotations

import time

import casadi as ca
import numpy as np

from mpcshare.sequencer.predictive.backends.base import (
    PredictiveSolver,
    casadi_rollout,
    face_data,
)
from mpcshare.sequencer.predictive.problem import PredictiveProblem
from mpcshare.sequencer.predictive.solution import SOLVED, PredictiveSolution


def build_nlp(N: int, dt: float, K: int, ramp=None):
    """(nlp dict, parameter layout) of the predictive problem in CasADi symbols."""
    u = ca.SX.sym("u", 2, N)
    x0 = ca.SX.sym("x0", 3)
    u0 = ca.SX.sym("u0", 2)
    xr = ca.SX.sym("xr", 3, N)
    ur = ca.SX.sym("ur", 2, N)
    w = ca.SX.sym("w", 7)  # q (3), r (2), smooth (2)
    P = ca.SX.sym("p", 2, N * K)
    F = ca.SX.sym("n", 2, N * K)
    E = ca.SX.sym("h", N * K)
    X = casadi_rollout(u, x0, N, dt, u0, ramp)
    d = u - ur
    J = 0
    prev_d = ca.DM.zeros(2)
    prev_u = u0
    g = []
    for j in range(N):
        e = X[:, j] - xr[:, j]
        J += 0.5 * (w[0] * e[0] ** 2 + w[1] * e[1] ** 2 + w[2] * e[2] ** 2)
        J += 0.5 * (w[3] * d[0, j] ** 2 + w[4] * d[1, j] ** 2)
        dd = d[:, j] - prev_d
        J += 0.5 * (w[5] * dd[0] ** 2 + w[6] * dd[1] ** 2)
        prev_d = d[:, j]
        g.append(u[:, j] - prev_u)
        prev_u = u[:, j]
    for j in range(N):
        ct, st = ca.cos(X[2, j]), ca.sin(X[2, j])
        for k in range(K):
            i = j * K + k
            dx, dy = P[0, i] - X[0, j], P[1, i] - X[1, j]
            g.append(F[0, i] * (ct * dx + st * dy) + F[1, i] * (ct * dy - st * dx) - E[i])
    p = ca.vertcat(x0, u0, ca.vec(xr), ca.vec(ur), w, ca.vec(P), ca.vec(F), E)
    return {"x": ca.vec(u), "p": p, "f": J, "g": ca.vertcat(*g)}


def parameters(pr: PredictiveProblem, pts, nrm, ext) -> np.ndarray:
    """The parameter vector of :func:`build_nlp` for one problem."""
    return np.concatenate([pr.x0, pr.u0, pr.x_ref.ravel(), pr.u_ref.ravel(), pr.q, pr.r,
                           pr.smooth, pts.ravel(), nrm.ravel(), ext.ravel()])


def bounds(pr: PredictiveProblem, lower: np.ndarray):
    """(lbx, ubx, lbg, ubg) of :func:`build_nlp` for one problem."""
    N = pr.N
    lo, hi = pr.bounds()
    rate = np.tile(pr.rate_limits(), N)
    low = lower.ravel()
    lbg = np.concatenate([-rate, np.where(np.isfinite(low), low, -np.inf)])
    ubg = np.concatenate([rate, np.full(low.size, np.inf)])
    return lo.ravel(), hi.ravel(), lbg, ubg


class NlpSolver(PredictiveSolver):
    """``nlpsol`` (IPOPT, or sqpmethod with qrqp) built once, warm started.

    Parameters
    ----------
    N, dt, K : int, float, int
        Stages, stage length [s], points per stage.
    plugin : {"ipopt", "sqpmethod"}
        The NLP solver.
    max_iter : int
        Its iteration cap.
    tol : float
        Its tolerance.
    ramp : (float, float, int), optional
        The plant's acceleration ramp in the model (:func:`~.base.casadi_rollout`).
    """

    def __init__(self, N: int, dt: float, K: int, plugin: str = "ipopt", max_iter: int = 50,
                 tol: float = 1e-6, ramp: tuple[float, float, int] | None = None) -> None:
        self.N, self.dt, self.K = int(N), float(dt), int(K)
        self.name = plugin
        nlp = build_nlp(self.N, self.dt, self.K, ramp)
        if plugin == "ipopt":
            opts = {"ipopt": {"print_level": 0, "max_iter": max(int(max_iter), 50),
                              "tol": 1e-6, "warm_start_init_point": "yes", "sb": "yes",
                              "mu_strategy": "adaptive"},
                    "print_time": False, "error_on_fail": False}
        elif plugin == "sqpmethod":
            opts = {"qpsol": "qrqp", "qpsol_options": {"print_iter": False,
                                                       "print_header": False,
                                                       "print_info": False,
                                                       "max_iter": 200,
                                                       "error_on_fail": False},
                    "print_time": False, "print_header": False, "print_iteration": False,
                    "print_status": False, "error_on_fail": False,
                    "max_iter": max(int(max_iter), 10), "hessian_approximation": "exact",
                    "max_iter_ls": 5}
        else:
            raise ValueError(f"plugin: unknown {plugin!r} (ipopt, sqpmethod)")
        self.solver = ca.nlpsol(f"predictive_{plugin}", plugin, nlp, opts)
        self._lam_g = None

    def solve(self, pr: PredictiveProblem, guess: np.ndarray) -> PredictiveSolution:
        """One nlpsol call from ``guess`` with the faces chosen at it."""
        t0 = time.perf_counter()
        guess = np.asarray(guess, dtype=float).reshape(self.N, 2)
        pts, faces, lower = pr.select_points(pr.rollout(guess)[1:], self.K)
        nrm, ext = face_data(pr, pts, faces)
        lbx, ubx, lbg, ubg = bounds(pr, lower)
        args = {"x0": guess.ravel(), "p": parameters(pr, pts, nrm, ext), "lbx": lbx,
                "ubx": ubx, "lbg": lbg, "ubg": ubg}
        if self._lam_g is not None:
            args["lam_g0"] = self._lam_g
        res = self.solver(**args)
        st = self.solver.stats()
        ok = bool(st.get("success"))
        self._lam_g = np.asarray(res["lam_g"]).ravel() if ok else None
        u = np.asarray(res["x"]).reshape(self.N, 2)
        status = SOLVED if ok else str(st.get("return_status", "failed")).lower()
        return PredictiveSolution(u, pr.rollout(u), status, int(st.get("iter_count", 0)),
                                  time.perf_counter() - t0, self.name)

    def reset(self) -> None:
        """Forget the multipliers."""
        self._lam_g = None
