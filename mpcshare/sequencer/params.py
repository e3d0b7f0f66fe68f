"""Parameters of the receding-horizon sequencer as given in a scenario file."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, Literal

from pydantic import ConfigDict, Field

from mpcshare.param_types import NonNeg, Pos

Triple = tuple[float, float, float]
PosTriple = tuple[Pos, Pos, Pos]
NonNegTriple = tuple[NonNeg, NonNeg, NonNeg]


@dataclass(frozen=True)
class SequencerParams:
    """The sequencer of the loop (paper sec. 3.2, eqs. 12-21).

    Attributes
    ----------
    backend : str
        ``riccati``, ``casadi``, ``osqp`` or ``qpsolvers:NAME`` (see
        :func:`mpcshare.sequencer.available_backends`).
    horizon : int
        M, steps of the horizon (paper: 1).
    q : (float, float, float)
        Diagonal of Q_a(j), j = 1..M, for (x, y, theta) in [1/m^2, 1/m^2, 1/rad^2]
        (paper: identity). Non-negative.
    r : (float, float, float)
        Diagonal of R_a(j), j = 0..M-1 (paper: 1e-3). Positive.
    u_max : (float, float, float) or None
        Symmetric bound |U(j)| <= u_max on the applied increment U = U_h + U_a per axis
        in [m, m, rad] per step (QP backends only; riccati falls back to projection).
    du_max : (float, float, float) or None
        Bound |U(j) - U(j-1)| <= du_max in [m, m, rad] per step, U(-1) the increment
        applied at the previous step (QP backends only).
    prediction : {"constant", "rollout"}
        How U_h and the references are predicted over the horizon: ``constant`` holds
        U_h and extrapolates X_m(j) = X + j u_m; ``rollout`` calls the callable given to
        :class:`~mpcshare.sequencer.Sequencer`.
    max_failures : int
        Consecutive solver failures after which the backend's warm start is reset.
    eps : float
        Absolute and relative tolerance of the iterative QP backends (OSQP's
        ``eps_abs`` / ``eps_rel``), dimensionless.
    max_iter : int
        Iteration cap of the iterative QP backends.
    clearance : float or None
        Keep each predicted position X(1..M) at least this far in [m] from the nearest
        ``clearance_points`` obstacle points passed to ``Sequencer.step`` (linearised
        half-planes; QP backends only). None: no clearance constraints.
    clearance_points : int
        Half-planes per predicted position (nearest obstacle points).
    """

    __pydantic_config__ = ConfigDict(extra="forbid")
    backend: str = "riccati"
    horizon: Annotated[int, Field(ge=1, le=500)] = 1
    q: NonNegTriple = (1.0, 1.0, 1.0)
    r: PosTriple = (1e-3, 1e-3, 1e-3)
    u_max: NonNegTriple | None = None
    du_max: NonNegTriple | None = None
    prediction: Literal["constant", "rollout"] = "constant"
    max_failures: Annotated[int, Field(ge=1)] = 3
    eps: Annotated[float, Field(gt=0, lt=1)] = 1e-6
    max_iter: Annotated[int, Field(ge=1)] = 4000
    clearance: NonNeg | None = None
    clearance_points: Annotated[int, Field(ge=1, le=32)] = 3
