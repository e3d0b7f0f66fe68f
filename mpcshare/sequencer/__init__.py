"""The sequencer layer (paper sec. 3.2): the finite-horizon LQ problem and its solvers.

Build apart from solve: a :class:`SequencerProblem` holds one step's data (eqs. 11-14);
:func:`solve` solves it with a backend (``riccati``: the paper's eqs. 15-21; ``casadi``,
``osqp``, ``qpsolvers:NAME``: the same problem as a QP, with constraints);
:class:`Sequencer` is the receding-horizon layer the loop steps.
"""

from mpcshare.sequencer.errors import BackendNotFound, UnsupportedProblem
from mpcshare.sequencer.params import SequencerParams
from mpcshare.sequencer.problem import SequencerProblem, clearance_halfplanes
from mpcshare.sequencer.sequencer import Sequencer, SequencerStep, first_step_gain
from mpcshare.sequencer.solution import SOLVED, SequencerSolution
from mpcshare.sequencer.solve import available_backends, make_backend, solve

__all__ = [
    "SOLVED",
    "BackendNotFound",
    "SequencerParams",
    "Sequencer",
    "SequencerProblem",
    "SequencerStep",
    "SequencerSolution",
    "UnsupportedProblem",
    "available_backends",
    "first_step_gain",
    "clearance_halfplanes",
    "make_backend",
    "solve",
]
