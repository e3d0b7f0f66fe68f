"""What every predictive solver implements, and the CasADi model they share."""

from __future__ import annotations

from abc import ABC, abstractmethod

import casadi as ca
import numpy as np

from mpcshare.sequencer.predictive.problem import (
    FACE_EXTENT,
    FACE_NORMALS,
    PredictiveProblem,
    ramp_mean,
)
from mpcshare.sequencer.predictive.solution import PredictiveSolution


def casadi_step(x, v, w, dt: float):
    """:func:`~mpcshare.sequencer.predictive.problem.unicycle_step` in CasADi symbols."""
    h = 0.5 * w * dt
    h2 = h * h
    chord = v * dt * (1.0 - h2 / 6.0 + h2 * h2 / 120.0)
    phi = x[2] + h
    return ca.vertcat(x[0] + chord * ca.cos(phi), x[1] + chord * ca.sin(phi), x[2] + 2.0 * h)


def casadi_rollout(u, x0, N: int, dt: float, u0=None, ramp=None):
    """X(1..N) as a 3 x N matrix of the plan u (2 x N) from x0 (3,).

    With ``u0`` (2,) and ``ramp`` = (a_max dt, alpha_max dt, plant substeps), each stage is
    the arc of the plant's mean velocities over it (:func:`ramp_mean`: the plant reaches
    the stage's command from the last one within its acceleration limits, as
    :func:`~mpcshare.sequencer.predictive.problem.plant_rollout` has it exactly); without,
    the arc of the command held from the stage's start.
    """
    xs = []
    x = x0
    prev = u0
    for j in range(N):
        v, w = u[0, j], u[1, j]
        if ramp is not None:
            sv, sw, n = ramp
            v, w = ramp_mean(v, prev[0], sv, sv / n), ramp_mean(w, prev[1], sw, sw / n)
            prev = u[:, j]
        x = casadi_step(x, v, w, dt)
        xs.append(x)
    return ca.horzcat(*xs)


def face_data(pr: PredictiveProblem, pts: np.ndarray, faces: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray]:
    """Body-frame normals (N, K, 2) and half extents (N, K) of the chosen faces."""
    ext = np.array([pr.half_length, pr.half_width])
    return FACE_NORMALS[faces], ext[FACE_EXTENT[faces]]


class PredictiveSolver(ABC):
    """A solver of the predictive problem; a failure is a status, never an exception."""

    name = ""

    @abstractmethod
    def solve(self, problem: PredictiveProblem, guess: np.ndarray) -> PredictiveSolution:
        """Solve from the initial plan ``guess`` (N, 2)."""

    def reset(self) -> None:  # noqa: B027 - optional hook
        """Forget warm starts."""
