"""The execution layer (paper sec. 3.3): unicycle plant and position controller.

One :meth:`ExecutionLayer.step` per control period: the position controller
(:mod:`mpcshare.execution.controller`) drives the plant (:mod:`mpcshare.execution.plant`)
toward the set point ``X(k) + U(k)`` in an inner loop of ``ControllerParams.substeps``.
A real robot would replace only this layer.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from mpcshare.execution.controller import PositionController
from mpcshare.execution.params import ControllerParams, PlatformParams
from mpcshare.execution.plant import (
    Unicycle,
    UnicycleState,
    WorldLike,
    _advance,
    arc_displacement,
    footprint_corners,
    sinc,
)

__all__ = [
    "ControllerParams",
    "ExecutionLayer",
    "ExecutionOutput",
    "PlatformParams",
    "PositionController",
    "Unicycle",
    "UnicycleState",
    "WorldLike",
    "arc_displacement",
    "footprint_corners",
    "sinc",
]


@dataclass(frozen=True, slots=True)
class ExecutionOutput:
    """Result of one execution step.

    Attributes
    ----------
    state : UnicycleState
        Plant state at the end of the period.
    v_cmd : float
        Mean commanded forward speed over the period in [m/s] (after speed saturation,
        before the plant's acceleration limits).
    omega_cmd : float
        Mean commanded turn rate over the period in [rad/s] (likewise).
    law : str
        Which law drove the period: "tracking" (Kanayama) or "polar" (sideways fallback);
        "hold" (:meth:`ExecutionLayer.hold`, a velocity command) or "brake".
    """

    state: UnicycleState
    v_cmd: float
    omega_cmd: float
    law: str = "tracking"


class ExecutionLayer:
    """Position controller and plant: reach ``X(k) + U(k)`` in one period T.

    Parameters
    ----------
    platform : PlatformParams
        The plant's limits and geometry.
    controller : ControllerParams
        The controller's gains and inner-loop substeps.

    Attributes
    ----------
    plant : Unicycle
        The plant (footprint, wheel points, collision and fall checks).
    controller : PositionController
        The inner loop.
    """

    def __init__(self, platform: PlatformParams, controller: ControllerParams) -> None:
        self.platform = platform
        self.plant = Unicycle(platform)
        self.controller = PositionController(platform, controller)

    def step(self, state: UnicycleState, setpoint: Any, T: float,
             trajectory: list[tuple[float, float, float, float, float]] | None = None,
             ) -> ExecutionOutput:
        """Drive the plant from ``state`` toward ``setpoint`` over one period.

        Parameters
        ----------
        state : UnicycleState
            Plant state X(k) with its velocities.
        setpoint : array_like
            (3,) target pose ``X(k) + U(k)`` in [m, m, rad] (heading may be unwrapped).
        T : float
            Control period in [s].
        trajectory : list, optional
            Receives ``(x, y, theta, v, omega)`` after every substep (for plots and tests).

        Returns
        -------
        ExecutionOutput
            The state at the end of the period and the mean commands.
        """
        st, v, w, law = self.controller.run(state, setpoint, T, trajectory)
        return ExecutionOutput(st, v, w, law)

    def hold(self, state: UnicycleState, v: float, omega: float, T: float,
             trajectory: list[tuple[float, float, float, float, float]] | None = None,
             ) -> ExecutionOutput:
        """Hold the command ``(v, omega)`` over one period: the plant, no position controller.

        The plant's substeps reach the command within the acceleration limits, as a
        velocity-commanded base does (a ``cmd_vel``): the predictive sequencer plans in
        exactly this motion (:func:`mpcshare.sequencer.predictive.problem.plant_rollout`),
        so what it checked is what is driven.
        """
        n = self.controller.params.substeps
        dt = T / n
        st = state
        for _ in range(n):
            st = self.plant.step(st, v, omega, dt)
            if trajectory is not None:
                trajectory.append((st.x, st.y, st.theta, st.v, st.omega))
        return ExecutionOutput(st, float(v), float(omega), "hold")

    def brake(self, state: UnicycleState, T: float) -> ExecutionOutput:
        """Decelerate toward rest over one period, within the acceleration limits.

        The safe response to a fault: (v, omega) are commanded to zero and the plant's
        ``a_max`` / ``alpha_max`` shape the stop, so from speed v the platform stops within
        v^2 / (2 a_max) (plus the rounding of one substep).
        """
        return replace(self.hold(state, 0.0, 0.0, T), law="brake")

    def braking_path(self, state: UnicycleState, T: float, every: int = 2) -> np.ndarray:
        """The poses of a full stop from ``state``, as :meth:`brake` would drive it.

        (v, omega) are commanded to zero, period after period, until the plant is at rest;
        the pose is sampled every ``every`` substeps of ``T / substeps`` and at rest.

        Parameters
        ----------
        state : UnicycleState
            Where the stop starts (pose and velocities).
        T : float
            Control period in [s].
        every : int
            Substeps between samples (>= 1).

        Returns
        -------
        numpy.ndarray
            (P, 3) poses [m, m, rad] after ``state``, the last one at rest; (0, 3) if
            ``state`` is at rest.
        """
        p = self.platform
        dt = T / self.controller.params.substeps
        dv, dw = p.a_max * dt, p.alpha_max * dt
        x, y, th, v, w = state.x, state.y, state.theta, state.v, state.omega
        out = []
        i = 0
        # The plant's own substeps with (v, omega) commanded to zero: each takes dv (dw) off
        # |v| (|omega|) and clips at 0, so the loop ends (plain floats: a numpy version of
        # these ~50 scalar steps was three times slower).
        while v != 0.0 or w != 0.0:
            x, y, th, v, w = _advance(x, y, th, v, w, 0.0, 0.0, dt, dv, dw, p.v_max,
                                      p.omega_max)
            i += 1
            if i % every == 0 or (v == 0.0 and w == 0.0):
                out.append((x, y, th))
        return np.array(out, dtype=float).reshape(-1, 3)
