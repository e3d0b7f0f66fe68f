r"""``casadi.nlpsol("fatrop")`` on the same problem, in FATROP's stage-wise form, built once.

FATROP (an interior-point solver exploiting the optimal-control structure, bundled with
CasADi) needs the problem as a multiple-shooting OCP: the variables in stage order
s(0), u(0), s(1), u(1), .., s(N), the dynamics as gap-closing equalities
s(k+1) = f(s(k), u(k)), every other constraint on one stage's (s(k), u(k)). The plant's
model (:func:`~mpcshare.sequencer.predictive.problem.ramp_mean`) depends on the last stage's
command, so the state is s = (x, y, theta, v_prev, omega_prev); s(0) is fixed to
(X(0), u(-1)) by its bounds. The cost, the bounds, the rate limits, the terminal rest and the
footprint rows (one separating face per point, chosen at the guess as for every solver) are
those of :mod:`.nlp`, term for term, so the optimum is the same problem's
(``structure_detection = "auto"`` finds the stages).
"""

from __future__ import annotations

import time

import casadi as ca
import numpy as np

from mpcshare.sequencer.predictive.backends.base import (
    PredictiveSolver,
    casadi_step,
    face_data,
)
from mpcshare.sequencer.predictive.backends.nlp import parameters
from mpcshare.sequencer.predictive.problem import PredictiveProblem, ramp_mean
from mpcshare.sequencer.predictive.solution import SOLVED, PredictiveSolution


def build_ocp(N: int, dt: float, K: int, ramp):
    """(nlp dict, (index of every u(k) in the variables)) of the stage-wise problem."""
    x0 = ca.SX.sym("x0", 3)
    u0 = ca.SX.sym("u0", 2)
    xr = ca.SX.sym("xr", 3, N)
    ur = ca.SX.sym("ur", 2, N)
    w = ca.SX.sym("w", 7)
    P = ca.SX.sym("p", 2, N * K)
    F = ca.SX.sym("n", 2, N * K)
    E = ca.SX.sym("h", N * K)
    p = ca.vertcat(x0, u0, ca.vec(xr), ca.vec(ur), w, ca.vec(P), ca.vec(F), E)
    s = [ca.SX.sym(f"s{k}", 5) for k in range(N + 1)]
    u = [ca.SX.sym(f"u{k}", 2) for k in range(N)]
    J = 0
    g: list = []
    kinds: list[str] = []  # "rate", "face" or "dyn", per row, to set the bounds
    for k in range(N + 1):
        if k < N:  # the gap-closing rows of stage k first (FATROP's stage order)
            prev = s[k][3:5]
            v, om = u[k][0], u[k][1]
            if ramp is not None:  # the plant's mean velocities over the stage
                sv, sw, n = ramp
                v, om = ramp_mean(v, prev[0], sv, sv / n), ramp_mean(om, prev[1], sw, sw / n)
            g.append(s[k + 1] - ca.vertcat(casadi_step(s[k][0:3], v, om, dt), u[k]))
            kinds += ["dyn"] * 5
            g.append(u[k] - prev)
            kinds += ["rate", "rate"]
            d = u[k] - ur[:, k]
            dd = d if k == 0 else d - (prev - ur[:, k - 1])
            J += 0.5 * (w[3] * d[0] ** 2 + w[4] * d[1] ** 2)
            J += 0.5 * (w[5] * dd[0] ** 2 + w[6] * dd[1] ** 2)
        if k >= 1:  # footprint rows at X(k) = s(k)[0:3]
            ct, st = ca.cos(s[k][2]), ca.sin(s[k][2])
            for i in range(K):
                m = (k - 1) * K + i
                dx, dy = P[0, m] - s[k][0], P[1, m] - s[k][1]
                g.append(F[0, m] * (ct * dx + st * dy) + F[1, m] * (ct * dy - st * dx)
                         - E[m])
                kinds.append("face")
            e = s[k][0:3] - xr[:, k - 1]
            J += 0.5 * (w[0] * e[0] ** 2 + w[1] * e[1] ** 2 + w[2] * e[2] ** 2)
    x = ca.vertcat(*[ca.vertcat(s[k], u[k]) for k in range(N)], s[N])
    return {"x": x, "p": p, "f": J, "g": ca.vertcat(*g)}, kinds


class FatropSolver(PredictiveSolver):
    """``nlpsol("fatrop")`` of the stage-wise problem, built once (module docstring).

    Parameters
    ----------
    N, dt, K : int, float, int
        Stages, stage length [s], points per stage.
    ramp : (float, float, int), optional
        The plant's acceleration ramp (a_max dt, alpha_max dt, substeps) in the model;
        without, the arc of the command held from the stage's start.
    max_iter : int
        Its iteration cap (at least 50: an interior point needs several).
    jit : bool
        Compile the problem's functions (needs a C compiler; off: CasADi's virtual machine).
    """

    name = "fatrop"

    def __init__(self, N: int, dt: float, K: int, ramp=None, max_iter: int = 50,
                 jit: bool = False, **_options) -> None:
        self.N, self.dt, self.K = int(N), float(dt), int(K)
        nlp, kinds = build_ocp(self.N, self.dt, self.K, ramp)
        self._kinds = np.array(kinds)
        opts = {"structure_detection": "auto", "equality": [k == "dyn" for k in kinds],
                "expand": True, "print_time": False,
                "error_on_fail": False,
                "fatrop": {"print_level": 0, "max_iter": max(int(max_iter), 50),
                           "tol": 1e-6}}
        if jit:
            opts.update({"jit": True, "jit_options": {"flags": ["-O2"]},
                         "compiler": "shell"})
        self.solver = ca.nlpsol("predictive_fatrop", "fatrop", nlp, opts)

    def _layout(self, pr: PredictiveProblem, guess: np.ndarray):
        N = self.N
        lo, hi = pr.bounds()
        x = np.empty((N, 7))
        poses = pr.rollout(guess)
        prev = np.vstack([pr.u0[None, :], guess[:-1]])
        x[:, 0:3], x[:, 3:5], x[:, 5:7] = poses[:-1], prev, guess
        xN = np.concatenate([poses[-1], guess[-1]])
        lbx = np.full((N, 7), -np.inf)
        ubx = np.full((N, 7), np.inf)
        lbx[:, 5:7], ubx[:, 5:7] = lo, hi
        lbx[0, 0:5] = ubx[0, 0:5] = np.concatenate([pr.x0, pr.u0])
        return (np.concatenate([x.ravel(), xN]),
                np.concatenate([lbx.ravel(), np.full(5, -np.inf)]),
                np.concatenate([ubx.ravel(), np.full(5, np.inf)]))

    def solve(self, pr: PredictiveProblem, guess: np.ndarray) -> PredictiveSolution:
        """One nlpsol call from ``guess`` with the faces chosen at it."""
        t0 = time.perf_counter()
        guess = np.asarray(guess, dtype=float).reshape(self.N, 2)
        pts, faces, lower = pr.select_points(pr.rollout(guess)[1:], self.K)
        nrm, ext = face_data(pr, pts, faces)
        x0, lbx, ubx = self._layout(pr, guess)
        rate = pr.rate_limits()
        kinds = self._kinds
        lbg = np.zeros(kinds.size)
        ubg = np.zeros(kinds.size)
        low = lower.ravel()
        lbg[kinds == "face"] = np.where(np.isfinite(low), low, -1e20)
        ubg[kinds == "face"] = 1e20
        lbg[kinds == "rate"] = -np.tile(rate, self.N)
        ubg[kinds == "rate"] = np.tile(rate, self.N)
        res = self.solver(x0=x0, p=parameters(pr, pts, nrm, ext), lbx=lbx, ubx=ubx,
                          lbg=lbg, ubg=ubg)
        st = self.solver.stats()
        ok = bool(st.get("success"))
        xs = np.asarray(res["x"]).ravel()
        u = xs[: self.N * 7].reshape(self.N, 7)[:, 5:7].copy()
        status = SOLVED if ok else str(st.get("return_status", "failed")).lower()
        return PredictiveSolution(u, pr.rollout(u), status, int(st.get("iter_count", 0)),
                                  time.perf_counter() - t0, self.name)
