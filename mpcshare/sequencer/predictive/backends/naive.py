"""``casadi.Opti`` + IPOPT written and solved anew per call: the benchmark's baseline.

What a new user writes first: the same problem as :mod:`.nlp` (the same objective,
constraints and faces), declared in ``Opti`` every call, solved cold by IPOPT. Kept only
for ``mpcshare bench``'s ``predictive naive`` row.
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
from mpcshare.sequencer.predictive.problem import PredictiveProblem, ramp_mean
from mpcshare.sequencer.predictive.solution import SOLVED, PredictiveSolution


class NaiveOptiSolver(PredictiveSolver):
    """``Opti()`` with IPOPT, rebuilt every call (no warm start)."""

    name = "naive"

    def __init__(self, N: int, dt: float, K: int, ramp=None, **_options) -> None:
        self.N, self.dt, self.K = int(N), float(dt), int(K)
        self.ramp = ramp

    def solve(self, pr: PredictiveProblem, guess: np.ndarray) -> PredictiveSolution:
        """Declare the problem in Opti and solve it with IPOPT."""
        t0 = time.perf_counter()
        N, K, dt = self.N, self.K, self.dt
        guess = np.asarray(guess, dtype=float).reshape(N, 2)
        pts, faces, lower = pr.select_points(pr.rollout(guess)[1:], K)
        nrm, ext = face_data(pr, pts, faces)
        opti = ca.Opti()
        U = opti.variable(2, N)
        x = ca.DM(pr.x0)
        J = 0
        prev = ca.DM(pr.u0)
        prev_d = ca.DM.zeros(2)
        q, r, s = pr.q, pr.r, pr.smooth
        lo, hi = pr.bounds()
        rate = pr.rate_limits()
        for j in range(N):
            v, w = U[0, j], U[1, j]
            if self.ramp is not None:  # the plant's mean velocities over the stage
                sv, sw, n = self.ramp
                v = ramp_mean(v, prev[0], sv, sv / n)
                w = ramp_mean(w, prev[1], sw, sw / n)
            x = casadi_step(x, v, w, dt)
            e = x - ca.DM(pr.x_ref[j])
            d = U[:, j] - ca.DM(pr.u_ref[j])
            dd = d - prev_d
            J += 0.5 * (q[0] * e[0] ** 2 + q[1] * e[1] ** 2 + q[2] * e[2] ** 2
                        + r[0] * d[0] ** 2 + r[1] * d[1] ** 2 + s[0] * dd[0] ** 2
                        + s[1] * dd[1] ** 2)
            prev_d = d
            opti.subject_to(opti.bounded(lo[j], U[:, j], hi[j]))
            opti.subject_to(opti.bounded(-rate, U[:, j] - prev, rate))
            prev = U[:, j]
            ct, st = ca.cos(x[2]), ca.sin(x[2])
            for k in range(K):
                if not np.isfinite(lower[j, k]):
                    continue
                dx, dy = pts[j, k, 0] - x[0], pts[j, k, 1] - x[1]
                c = nrm[j, k, 0] * (ct * dx + st * dy) + nrm[j, k, 1] * (ct * dy - st * dx)
                opti.subject_to(c - ext[j, k] >= lower[j, k])
        opti.minimize(J)
        opti.set_initial(U, guess.T)
        opti.solver("ipopt", {"print_time": False}, {"print_level": 0, "sb": "yes"})
        try:
            sol = opti.solve()
            u = np.asarray(sol.value(U)).T.reshape(N, 2)
            status = SOLVED
        except RuntimeError:
            u = np.asarray(opti.debug.value(U)).T.reshape(N, 2)
            status = "failed"
        return PredictiveSolution(u, pr.rollout(u), status, 0, time.perf_counter() - t0,
                                  self.name)
