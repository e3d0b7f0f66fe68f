"""The result of one predictive solve (a record: read it only)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mpcshare.sequencer.solution import SOLVED  # the one status that means optimal


@dataclass(frozen=True, eq=False)
class PredictiveSolution:
    """A plan and how it was found.

    Attributes
    ----------
    u : array (N, 2)
        The plan (v(j), omega(j)) in [m/s, rad/s].
    x : array (N + 1, 3)
        Its poses X(0..N) in [m, m, rad].
    status : str
        ``"solved"`` (converged, or the last iterate of a real-time iteration) or the
        solver's reason otherwise (``"max_iter"``, ``"qp_infeasible"``, ...).
    iterations : int
        SQP iterations (QPs) or the NLP solver's iterations.
    solve_time_s : float
        Wall time of the solve in [s].
    backend : str
        The solver's name.
    cost : float
        J at u.
    """

    u: np.ndarray
    x: np.ndarray
    status: str
    iterations: int
    solve_time_s: float
    backend: str
    cost: float = float("nan")

    @property
    def solved(self) -> bool:
        """Whether ``status`` is ``"solved"``."""
        return self.status == SOLVED
