"""The predictive sequencer (issue 14): a horizon-N MPC over the unicycle's (v, omega).

Build apart from solve, as the rest of the sequencer layer: a :class:`PredictiveProblem`
holds one step's data (the module docstring of :mod:`.problem` writes the problem);
:mod:`.backends` solves it (``sqp``: CasADi's model Jacobians and a dense QP per
iteration; ``ipopt`` / ``sqpmethod``: ``casadi.nlpsol`` built once; ``naive``:
``casadi.Opti`` rebuilt per call); :class:`PredictiveSequencer` is the receding-horizon
layer with the status discipline (a failed or late solve falls back in the same step).
"""

from mpcshare.predictive_params import PredictiveParams
from mpcshare.sequencer.predictive.problem import (
    PredictiveProblem,
    command_profile,
    heading_profile,
    rollout,
)
from mpcshare.sequencer.predictive.solution import SOLVED, PredictiveSolution

__all__ = [
    "SOLVED",
    "PredictiveParams",
    "PredictiveProblem",
    "PredictiveSolution",
    "command_profile",
    "heading_profile",
    "rollout",
]
