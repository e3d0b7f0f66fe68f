r"""The sequencer problem as a QP, in the two forms the QP backends take.

**Sparse (multiple shooting)**, for OSQP and CasADi: variables w = [U_a(0..M-1), X(1..M)]
(n = 6M),

.. math::

    \min_w \tfrac12 w^T P w + q^T w \quad \text{s.t.} \quad l \le A w \le u,

    P = \mathrm{blkdiag}(R_a(0..M-1), Q_a(1..M)), \quad
    q = [0;\ -Q_a(j) X_m(j)], \quad J = \tfrac12 w^T P w + q^T w
        + \tfrac12 \sum_j X_m(j)^T Q_a(j) X_m(j),

with the rows of A, in order: the model X(j+1) - X(j) - U_a(j) = U_h(j) (eq. 11, X(0) known;
l = u), the bounds u_min - U_h <= U_a <= u_max - U_h, the rate bounds
|U_a(j) - U_a(j-1) + U_h(j) - U_h(j-1)| <= du_max(j) (j = 0 against U(-1) when given),
and the half-planes a . [x, y](j) >= b.

**Condensed**, for dense solvers (DAQP and qpsolvers): variables U_a only (n = 3M), with
X = 1 X(0) + L (U_a + U_h), L = tril(1) (x) I_3, c = X_m - 1 X(0) - L U_h:

.. math::

    \min_{U_a} \tfrac12 U_a^T H U_a + f^T U_a
    \quad \text{s.t.} \quad lb \le U_a \le ub, \quad c_{lo} \le C U_a \le c_{hi},

    H = \mathrm{blkdiag}(R_a) + L^T \mathrm{blkdiag}(Q_a) L, \quad
    f = -L^T \mathrm{blkdiag}(Q_a) c, \quad J = \tfrac12 U_a^T H U_a + f^T U_a
        + \tfrac12 c^T \mathrm{blkdiag}(Q_a) c.

Both are built once per :attr:`~mpcshare.sequencer.SequencerProblem.structure` and then only
their vectors (and, when Q, R or the half-planes change, their matrix values) are refreshed.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from mpcshare.sequencer.problem import SequencerProblem

# Upper triangle of a 3x3 block, column by column (CSC order).
_TRI_R = np.array([0, 0, 1, 0, 1, 2])
_TRI_C = np.array([0, 1, 1, 2, 2, 2])


class SparseQP:
    """The sparse QP of a problem structure; vectors and values refreshed per problem.

    Attributes
    ----------
    n, m : int
        Variables (6M) and rows of A.
    P : scipy.sparse.csc_matrix
        Upper triangle of P (OSQP's convention), fixed pattern (every 3x3 block's upper
        triangle, explicit zeros kept).
    A : scipy.sparse.csc_matrix
        The constraint matrix, fixed pattern.
    q, l, u : arrays
        Refreshed in place by :meth:`update`.
    """

    def __init__(self, problem: SequencerProblem) -> None:
        M = problem.M
        self.structure = problem.structure
        self.M = M
        n = 6 * M
        self.n = n
        nu = 3 * M
        # P: 2M blocks (R_a then Q_a) of the upper triangle.
        cols_per_block = np.array([1, 2, 3])
        counts = np.tile(cols_per_block, 2 * M)
        indptr = np.concatenate([[0], np.cumsum(counts)])
        rows = (np.arange(2 * M)[:, None] * 3 + _TRI_R[None, :]).ravel()
        self.P = sp.csc_matrix((np.zeros(12 * M), rows, indptr), shape=(n, n))
        # A in COO, each entry an id, then CSC with the permutation kept.
        r: list[np.ndarray] = []
        c: list[np.ndarray] = []
        v: list[np.ndarray] = []
        row = 0
        i3 = np.arange(3)
        jj = np.arange(M)
        # dynamics rows: x(j+1) - x(j) - u_a(j) = u_h(j)
        dyn = (jj[:, None] * 3 + i3).ravel()
        r += [dyn, dyn, dyn[3:]]
        c += [nu + dyn, dyn, nu + dyn[:-3]]
        v += [np.ones(nu), -np.ones(nu), -np.ones(nu - 3)]
        row += nu
        self.rows_dyn = slice(0, nu)
        _, has_lo, has_hi, has_du, has_prev, K = self.structure
        self.rows_box = None
        if has_lo or has_hi:
            r.append(row + np.arange(nu))
            c.append(np.arange(nu))
            v.append(np.ones(nu))
            self.rows_box = slice(row, row + nu)
            row += nu
        self.rows_du = None
        self.du_first = 0
        if has_du:
            j0 = 0 if has_prev else 1
            self.du_first = j0
            k = np.arange(3 * j0, nu)
            nr = k.size
            r.append(row + np.arange(nr))
            c.append(k)
            v.append(np.ones(nr))
            kk = k[k >= 3]
            r.append(row + np.searchsorted(k, kk))
            c.append(kk - 3)
            v.append(-np.ones(kk.size))
            self.rows_du = slice(row, row + nr)
            row += nr
        self.rows_clear = None
        self._clear_pos = None
        n_before = sum(len(x) for x in r)
        if K:
            # row (j, k) for X(j+1), j = 0..M-1: a_x x + a_y y
            rr = row + np.arange(M * K)
            jx = np.repeat(jj, K)
            r += [rr, rr]
            c += [nu + 3 * jx, nu + 3 * jx + 1]
            v += [np.zeros(M * K), np.zeros(M * K)]
            self.rows_clear = slice(row, row + M * K)
            row += M * K
        self.m = row
        rows_all = np.concatenate(r)
        cols_all = np.concatenate(c)
        vals = np.concatenate(v)
        nnz = rows_all.size
        ids = np.arange(1, nnz + 1, dtype=float)
        A = sp.coo_matrix((ids, (rows_all, cols_all)), shape=(row, n)).tocsc()
        A.sort_indices()
        perm = A.data.astype(np.int64) - 1  # csc position -> entry
        inv = np.empty(nnz, dtype=np.int64)
        inv[perm] = np.arange(nnz)
        A.data = vals[perm]
        self.A = A
        if K:
            mk = M * K
            self._clear_pos = (inv[n_before:n_before + mk], inv[n_before + mk:n_before + 2 * mk])
        self.q = np.zeros(n)
        self.l = np.zeros(row)
        self.u = np.zeros(row)
        self._weights_key: bytes | None = None
        self._clear_key: bytes | None = None

    def P_values(self, problem: SequencerProblem) -> np.ndarray:
        """P's CSC data (upper triangle) for ``problem``'s R_a and Q_a."""
        W = np.concatenate([problem.R, problem.Q])
        return W[:, _TRI_R, _TRI_C].ravel()

    def P_full(self) -> sp.csc_matrix:
        """The symmetric P (both triangles)."""
        P = self.P
        return (P + P.T - sp.diags(P.diagonal())).tocsc()

    def update(self, problem: SequencerProblem) -> tuple[bool, bool]:
        """Refresh q, l, u (and P, A values if changed); return (P changed, A changed)."""
        M = self.M
        nu = 3 * M
        h = problem.u_h
        # q = [0; -Q_a(j) X_m(j)]
        if problem.diag is not None:
            np.multiply(problem.diag[0], problem.x_ref, out=self.q[nu:].reshape(M, 3))
        else:
            np.einsum("mij,mj->mi", problem.Q, problem.x_ref,
                      out=self.q[nu:].reshape(M, 3))
        np.negative(self.q[nu:], out=self.q[nu:])
        ld, ud = self.l, self.u
        dyn = ld[:nu]
        dyn[:] = h.ravel()
        dyn[:3] += problem.x0
        ud[:nu] = dyn
        if self.rows_box is not None:
            sl = self.rows_box
            hr = h.ravel()
            if problem.u_min is not None:
                np.subtract(problem.u_min.ravel(), hr, out=ld[sl])
            else:
                ld[sl] = -np.inf
            if problem.u_max is not None:
                np.subtract(problem.u_max.ravel(), hr, out=ud[sl])
            else:
                ud[sl] = np.inf
        if self.rows_du is not None:
            sl = self.rows_du
            j0 = self.du_first
            dh = _step_offsets(h, problem.u_prev, j0)
            du = problem.du_max[j0:]
            np.subtract(-du, dh, out=ld[sl].reshape(-1, 3))
            np.subtract(du, dh, out=ud[sl].reshape(-1, 3))
        P_changed = A_changed = False
        if problem.weights_key != self._weights_key:
            self.P.data[:] = self.P_values(problem)
            self._weights_key = problem.weights_key
            P_changed = True
        if self.rows_clear is not None:
            sl = self.rows_clear
            ld[sl] = problem.clearance_b.ravel()
            ud[sl] = np.inf
            a = problem.clearance_a
            key = a.tobytes()
            if key != self._clear_key:
                px, py = self._clear_pos
                self.A.data[px] = a[:, :, 0].ravel()
                self.A.data[py] = a[:, :, 1].ravel()
                self._clear_key = key
                A_changed = True
        return P_changed, A_changed

    def unpack(self, w: np.ndarray) -> np.ndarray:
        """U_a (M, 3) from a solution vector w."""
        return w[: 3 * self.M].reshape(self.M, 3)


def _step_offsets(h: np.ndarray, u_prev: np.ndarray, j0: int) -> np.ndarray:
    """(M - j0, 3) the changes between consecutive offsets ``h`` (rows j0..M-1).

    Row j is ``h[j] - h[j-1]``, and ``h[0] - u_prev`` for j = 0 (when ``j0`` is 0): what the
    increment-rate bounds are shifted by, in both QP layouts.
    """
    M = h.shape[0]
    dh = np.empty((M - j0, 3))
    dh[1 - j0:] = h[1:] - h[:-1]
    if j0 == 0:
        dh[0] = h[0] - u_prev
    return dh


def _lower_ones(M: int) -> np.ndarray:
    return np.kron(np.tril(np.ones((M, M))), np.eye(3))


class CondensedQP:
    """The condensed QP of a problem structure (dense), refreshed per problem.

    Attributes
    ----------
    H : array (3M, 3M)
        Hessian, rebuilt only when (Q, R) change.
    f : array (3M,)
    lb, ub : arrays (3M,) or None
        Bounds on U_a (``-inf`` / ``inf`` where unbounded).
    C : array (m, 3M)
        General rows (rates, then half-planes); ``c_lo``, ``c_hi`` their bounds.
    """

    def __init__(self, problem: SequencerProblem) -> None:
        M = problem.M
        self.M = M
        self.structure = problem.structure
        _, has_lo, has_hi, has_du, has_prev, K = self.structure
        n = 3 * M
        self.n = n
        self.L = _lower_ones(M)
        self.H = np.zeros((n, n))
        self.f = np.zeros(n)
        self._weights_key: bytes | None = None
        self.has_box = has_lo or has_hi
        self.lb = np.full(n, -np.inf) if self.has_box else None
        self.ub = np.full(n, np.inf) if self.has_box else None
        rows: list[np.ndarray] = []
        self.du_first = 0 if has_prev else 1
        if has_du:
            j0 = self.du_first
            D = np.eye(n)[3 * j0:] - np.eye(n, k=-3)[3 * j0:]
            rows.append(D)
        self.n_du = rows[0].shape[0] if has_du else 0
        self.K = K
        n_clear = M * K
        self.m = self.n_du + n_clear
        self.C = np.zeros((self.m, n))
        if has_du:
            self.C[: self.n_du] = rows[0]
        self.c_lo = np.full(self.m, -np.inf)
        self.c_hi = np.full(self.m, np.inf)
        # mask[j, l] = l < j + 1: X(j+1) contains U_a(l)
        self._mask = np.tril(np.ones((M, M)))
        self.c = np.zeros((M, 3))
        self._clear_key: bytes | None = None

    def update(self, problem: SequencerProblem) -> bool:
        """Refresh f, bounds and rows (and H if Q, R changed); return whether H changed."""
        M = self.M
        h = problem.u_h
        ch = np.cumsum(h, axis=0)
        # c(j) = X_m(j) - X(0) - sum_{l<j} U_h(l)
        c = self.c
        np.subtract(problem.x_ref, ch, out=c)
        c -= problem.x0
        if problem.diag is not None:
            y = problem.diag[0] * c
        else:
            y = np.einsum("mij,mj->mi", problem.Q, c)
        # f = -L^T y: reverse cumulative sum over the steps
        np.negative(np.cumsum(y[::-1], axis=0)[::-1], out=self.f.reshape(M, 3))
        H_changed = False
        if problem.weights_key != self._weights_key:
            Qb = np.zeros((self.n, self.n))
            Rb = np.zeros((self.n, self.n))
            for j in range(M):
                Qb[3 * j:3 * j + 3, 3 * j:3 * j + 3] = problem.Q[j]
                Rb[3 * j:3 * j + 3, 3 * j:3 * j + 3] = problem.R[j]
            H = Rb + self.L.T @ Qb @ self.L
            self.H[:] = 0.5 * (H + H.T)
            self._weights_key = problem.weights_key
            H_changed = True
        if self.has_box:
            hr = h.ravel()
            if problem.u_min is not None:
                np.subtract(problem.u_min.ravel(), hr, out=self.lb)
            if problem.u_max is not None:
                np.subtract(problem.u_max.ravel(), hr, out=self.ub)
        if self.n_du:
            j0 = self.du_first
            dh = _step_offsets(h, problem.u_prev, j0)
            du = problem.du_max[j0:]
            np.subtract(-du, dh, out=self.c_lo[: self.n_du].reshape(-1, 3))
            np.subtract(du, dh, out=self.c_hi[: self.n_du].reshape(-1, 3))
        if self.K:
            a = problem.clearance_a  # (M, K, 2)
            key = a.tobytes()
            if key != self._clear_key:
                # row (j, k) = a_x on U_a(l).x and a_y on U_a(l).y for l <= j
                blk = np.zeros((M, self.K, M, 3))
                blk[:, :, :, :2] = a[:, :, None, :] * self._mask[:, None, :, None]
                self.C[self.n_du:] = blk.reshape(M * self.K, 3 * M)
                self._clear_key = key
            # positions of the human-only poses X(0) + sum_{l<j} U_h(l), j = 1..M
            ph = problem.x0[:2] + ch[:, :2]
            off = np.einsum("mkc,mc->mk", a, ph)
            self.c_lo[self.n_du:] = (problem.clearance_b - off).ravel()
        return H_changed

    def unpack(self, z: np.ndarray) -> np.ndarray:
        """U_a (M, 3) from a solution vector."""
        return np.asarray(z, dtype=float).reshape(self.M, 3)
