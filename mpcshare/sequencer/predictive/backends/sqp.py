r"""SQP on the model written once in CasADi: one dense QP per iteration (DAQP or OSQP).

Gauss-Newton SQP in the plan u (2N), condensed (the poses are functions of u). At the
iterate u: CasADi's function (built once per (N, dt), SX) gives the rollout X(u) and its
Jacobian dX/du; the footprint rows are the chosen faces' values c and their gradients
through dX/du; the QP in the step d is

.. math::

    \min_d \tfrac12 d^T H d + g^T d, \quad
    H = J^T \bar Q J + \bar R + D^T \bar S D, \quad
    g = J^T \bar Q (X - X_m) + \bar R (u - u_h) + D^T \bar S D (u - u_h),

subject to the bounds (the terminal rest among them), the rate rows on u + d and
c + G d >= lower. DAQP (a dual active-set method: exact on the active set, cheap at this
size) or OSQP solves it; u += d until |d|_inf < tol or ``max_iter`` QPs (``max_iter = 1``:
a real-time iteration). The faces and the K points per stage are re-chosen at every
iterate (:meth:`PredictiveProblem.select_points`).
"""

from __future__ import annotations

import time

import casadi as ca
import numpy as np

from mpcshare.sequencer.predictive.backends.base import PredictiveSolver, casadi_rollout
from mpcshare.sequencer.predictive.problem import PredictiveProblem, face_rows
from mpcshare.sequencer.predictive.solution import SOLVED, PredictiveSolution

_INF = 1e30
#: OpenBLAS runs a product m x k x n above 4 x 65536 multiply-adds on all its threads; on a
#: loaded 2-core machine those threads wait on each other: J^T Q J at N = 40 (80 x 120 x 80)
#: took 33 ms instead of 0.2 ms (load 8). Products above this are summed in row blocks below
#: it, each single-threaded (the same value, to rounding).
_GEMM_SERIAL = 4 * 65536


def _gram(JQ: np.ndarray, J: np.ndarray) -> np.ndarray:
    """JQ @ J (JQ = J^T Q), in row blocks of J small enough for one BLAS thread each."""
    n, m = JQ.shape
    if n * m * J.shape[1] <= _GEMM_SERIAL:
        return JQ @ J
    rows = max(1, _GEMM_SERIAL // (n * J.shape[1]))
    out = JQ[:, :rows] @ J[:rows]
    for i in range(rows, m, rows):
        out += JQ[:, i:i + rows] @ J[i:i + rows]
    return out


class SqpSolver(PredictiveSolver):
    """Gauss-Newton SQP with CasADi's rollout Jacobian and a dense QP per iteration.

    Parameters
    ----------
    N : int
        Stages.
    dt : float
        Stage length in [s].
    K : int
        Points constrained per stage.
    qp : {"daqp", "osqp"}
        The QP solver.
    max_iter : int
        QPs per solve.
    tol : float
        Stop when |d|_inf is below this.
    reselect : bool
        Re-choose the points and faces at every iterate (default); False holds those of
        the guess, the NLP that :mod:`.nlp` solves (to compare the two).
    ramp : (float, float, int), optional
        (a_max dt, alpha_max dt, plant substeps): the model's stages as the plant drives
        them (:func:`~.base.casadi_rollout`); None: the command's arc from the stage start.
    plant_poses : bool
        Take the poses (residuals and face values) from the problem's exact plant rollout
        (:meth:`PredictiveProblem.rollout`, the default: the check's and the execution's
        motion, and the human's command exactly optimal with nothing near), the Jacobian
        from the CasADi model; False: both from the model (the NLP :mod:`.nlp` solves).
    trust : (float, float), optional
        Largest change of each (v(j), omega(j)) in one iteration in [m/s, rad/s] (a box
        trust region on the QP's step); None: only the problem's bounds.
    """

    name = "sqp"

    def __init__(self, N: int, dt: float, K: int, qp: str = "daqp", max_iter: int = 3,
                 tol: float = 1e-3, reselect: bool = True,
                 ramp: tuple[float, float, int] | None = None,
                 plant_poses: bool = True, trust: tuple[float, float] | None = None) -> None:
        self.trust = trust
        self._trust = None if trust is None else np.tile(np.asarray(trust, dtype=float), N)
        self.reselect = bool(reselect)
        self.plant_poses = bool(plant_poses)
        self.N, self.dt, self.K = int(N), float(dt), int(K)
        self.qp = qp
        self.max_iter = int(max_iter)
        self.tol = float(tol)
        self.name = f"sqp+{qp}"
        u = ca.SX.sym("u", 2, N)
        x0 = ca.SX.sym("x0", 3)
        u0 = ca.SX.sym("u0", 2)
        X = ca.vec(casadi_rollout(u, x0, N, dt, u0, ramp))
        uv = ca.vec(u)
        self._f = ca.Function("rollout_jacobian", [uv, x0, u0],
                              [X, ca.densify(ca.jacobian(X, uv))])
        # Called through its buffer on numpy arrays in place (no DM conversion per call).
        self._u = np.zeros(2 * N)
        self._x0 = np.zeros(3)
        self._u0 = np.zeros(2)
        self._X = np.zeros(3 * N)
        self._J = np.zeros(6 * N * N)
        buf, self._eval = self._f.buffer()
        for i, a in enumerate((self._u, self._x0, self._u0)):
            buf.set_arg(i, memoryview(a))
        for i, a in enumerate((self._X, self._J)):
            buf.set_res(i, memoryview(a))
        self._buf = buf
        n = 2 * N
        # rate rows: (D u)_j = u_j - u_{j-1}, row 0 against u0 (the offset goes in the bounds)
        D = np.eye(n) - np.eye(n, k=-2)
        self._D = D
        self._Ds = D  # smoothness of the correction, its first change from u0's too
        self._m = n + N * K  # general rows: rates, then faces
        self._A = np.zeros((self._m, n))
        self._A[:n] = D
        self._sense = np.zeros(n + self._m, dtype=np.intc)
        if qp == "osqp":
            import osqp  # noqa: F401 - fail early if missing
        elif qp != "daqp":
            raise ValueError(f"qp: unknown {qp!r} (daqp, osqp)")

    def _linearise(self, u: np.ndarray, x0: np.ndarray, u0: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray]:
        """X(1..N) (N, 3) and dX/du (3N, 2N) at u (CasADi's function, through its buffer)."""
        self._u[:] = u.ravel()
        self._x0[:] = x0
        self._u0[:] = u0
        self._eval()
        N = self.N
        return self._X.reshape(N, 3).copy(), self._J.reshape(3 * N, 2 * N, order="F")

    def _qp(self, H, g, lb, ub, A, lo, hi):
        if self.qp == "daqp":
            import daqp

            bu = np.concatenate([ub, hi])
            bl = np.concatenate([lb, lo])
            np.clip(bu, -_INF, _INF, out=bu)
            np.clip(bl, -_INF, _INF, out=bl)
            d, _, flag, info = daqp.solve(H, g, A, bu, bl, self._sense)
            return d, int(flag) in (1, 2), f"daqp_{int(flag)}"
        import osqp
        import scipy.sparse as sp

        n = H.shape[0]
        Af = sp.csc_matrix(np.vstack([np.eye(n), A]))
        solver = osqp.OSQP()
        solver.setup(sp.csc_matrix(np.triu(H)), g, Af, np.concatenate([lb, lo]),
                     np.concatenate([ub, hi]), verbose=False, eps_abs=1e-6, eps_rel=1e-6,
                     polishing=True, max_iter=4000)
        res = solver.solve()
        return res.x, res.info.status_val in (1, 2), f"osqp_{res.info.status}"

    def solve(self, pr: PredictiveProblem, guess: np.ndarray) -> PredictiveSolution:
        """SQP from ``guess`` (N, 2); status ``solved`` when |d| < tol or after an RTI."""
        t0 = time.perf_counter()
        N, K = self.N, self.K
        u = np.array(guess, dtype=float).reshape(N, 2)
        n = 2 * N
        q = np.tile(np.asarray(pr.q, dtype=float), N)
        r = np.tile(np.asarray(pr.r, dtype=float), N)
        s = np.tile(np.asarray(pr.smooth, dtype=float), N)
        Ds = self._Ds
        H0 = np.diag(r) + _gram(Ds.T * s, Ds)
        lo_u, hi_u = pr.bounds()
        lo_u, hi_u = lo_u.ravel(), hi_u.ravel()
        rate = np.tile(pr.rate_limits(), N)
        off = np.zeros(n)
        off[:2] = pr.u0
        A = self._A
        ur = pr.u_ref.ravel()
        lo = np.empty(self._m)
        hi = np.full(self._m, _INF)
        guess_X = pr.rollout(u)[1:]
        status, iters = "max_iter", 0
        for it in range(1, self.max_iter + 1):
            iters = it
            X, J = self._linearise(u, pr.x0, pr.u0)
            if self.plant_poses:
                # the poses as the plant drives them (the model, of the ramp's mean
                # velocities, is within 1 mm of them over 25 stages): the human's command
                # stays exactly optimal, and the face values are the check's
                X = guess_X
            # faces chosen at the iterate; their values and gradients through dX/du
            if self.reselect or it == 1:
                pts, faces, lower = pr.select_points(guess_X, K)
            c, grad = face_rows(X, pts, faces, pr.half_length, pr.half_width)
            c = c.ravel()
            G = np.matmul(grad, J.reshape(N, 3, n))  # (N, K, 2N)
            e = (X - pr.x_ref).ravel()
            uf = u.ravel()
            JQ = J.T * q
            H = _gram(JQ, J) + H0
            du = uf - ur
            g = JQ @ e + r * du + Ds.T @ (s * (Ds @ du))
            low = lower.ravel()
            used = np.isfinite(low)
            A[n:] = G.reshape(N * K, n)
            A[n:][~used] = 0.0
            Du = self._D @ uf - off
            np.subtract(-rate, Du, out=lo[:n])
            np.subtract(rate, Du, out=hi[:n])
            lo[n:] = np.where(used, low - c, -_INF)
            lb, ub = lo_u - uf, hi_u - uf
            if self.trust is not None:  # the step kept where the linearisation holds
                np.maximum(lb, -self._trust, out=lb)
                np.minimum(ub, self._trust, out=ub)
            d, ok, st = self._qp(H, g, lb, ub, A, lo, hi)
            if not ok or d is None or not np.isfinite(d).all():
                status = "qp_infeasible" if st in ("daqp_-1", "osqp_primal infeasible") else st
                break
            u = (uf + d).reshape(N, 2)
            guess_X = pr.rollout(u)[1:]
            if float(np.abs(d).max()) < self.tol or self.max_iter == 1:
                status = SOLVED
                break
        else:
            status = "max_iter"
        x = np.vstack([pr.x0[None, :], guess_X])
        return PredictiveSolution(u, x, status, iters, time.perf_counter() - t0, self.name)
