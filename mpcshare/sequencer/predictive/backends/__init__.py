"""Solvers of :class:`~mpcshare.sequencer.predictive.PredictiveProblem`, one per file.

========================  ==========================================================
name                      what
========================  ==========================================================
``sqp``                   SQP (Gauss-Newton) on the model's rollout and Jacobian written
                          once in CasADi; one dense QP per iteration (DAQP or OSQP)
``ipopt``                 ``casadi.nlpsol("ipopt")`` of the whole NLP, built once
``sqpmethod``             ``casadi.nlpsol("sqpmethod")`` with ``qrqp``, built once
``fatrop``                ``casadi.nlpsol("fatrop")`` of the same problem in stage-wise
                          (multiple-shooting) form, built once
``naive``                 ``casadi.Opti`` + IPOPT written and solved anew per call, as a
                          new user would (the benchmark's baseline)
========================  ==========================================================

Every solver poses the same problem: the separating faces of the footprint constraint are
chosen from the guess by :meth:`PredictiveProblem.select_points` before the call.
"""

from __future__ import annotations

from mpcshare.sequencer.predictive.backends.base import PredictiveSolver


def make_solver(name: str, N: int, dt: float, K: int, **options) -> PredictiveSolver:
    """A solver by name for horizon N, stage dt [s] and K points per stage."""
    if name == "sqp":
        from mpcshare.sequencer.predictive.backends.sqp import SqpSolver

        return SqpSolver(N, dt, K, **options)
    if name in ("ipopt", "sqpmethod"):
        from mpcshare.sequencer.predictive.backends.nlp import NlpSolver

        return NlpSolver(N, dt, K, plugin=name, **options)
    if name == "fatrop":
        from mpcshare.sequencer.predictive.backends.fatrop import FatropSolver

        return FatropSolver(N, dt, K, **options)
    if name == "naive":
        from mpcshare.sequencer.predictive.backends.naive import NaiveOptiSolver

        return NaiveOptiSolver(N, dt, K, **options)
    raise ValueError(f"solver: unknown {name!r} (sqp, ipopt, sqpmethod, fatrop, naive)")


__all__ = ["PredictiveSolver", "make_solver"]
