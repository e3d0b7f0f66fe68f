r"""The safety guard: between the sequencer and the execution layer, it executes or refuses.

One step of shared control ends with a set point ``X(k) + U(k)`` from the sequencer. The
guard is the one object that decides what of it the platform does, and so holds every
safety concern that cuts across the layers (they used to sit inline in the loop's step):

1. **Observe** (:meth:`SafetyGuard.observe`): the step's scan, as the supervisor let it
   through, feeds the protective stop's memory of what the laser has seen.
2. **Points** (:meth:`SafetyGuard.obstacle_points`): the scan's returns as world points,
   computed once, when a layer needs them (the sequencer's clearance constraints, or the
   speed limit near obstacles); None otherwise.
3. **Execute** (:meth:`SafetyGuard.execute`): the increment is capped near obstacles
   (:func:`~mpcshare.safety.supervisor.limit_increment`, if the scenario sets
   ``safety.speed_limit_near_obstacles``); then the platform brakes if the supervisor said
   so, or the execution layer drives it toward the set point, unless the protective stop
   (``safety.protective_stop``) finds that the period and the full stop after it would
   come within its margin of a remembered point: then the command is refused and the
   platform brakes instead.

The guard knows nothing of a loop: it takes poses, states, scans and increments, so the
same object serves :class:`~mpcshare.loop.Loop` and a node fed by messages
(:mod:`mpcshare.node`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mpcshare.execution import ExecutionLayer, ExecutionOutput, PlatformParams, UnicycleState
from mpcshare.safety.params import SafetyParams
from mpcshare.safety.protective import SAMPLE_SUBSTEPS, ProtectiveField
from mpcshare.safety.supervisor import limit_increment
from mpcshare.world.scan import LaserScan

__all__ = ["GuardOutput", "SafetyGuard"]


@dataclass(frozen=True, slots=True)
class GuardOutput:
    """What the guard made of one step's increment.

    Attributes
    ----------
    u : numpy.ndarray
        (3,) the increment the set point was built from, after the speed limit near
        obstacles, in [m, m, rad] (the sequencer's U(k) when no limit applies).
    out : ExecutionOutput
        The execution layer's output: the state after the period and the commanded
        ``(v_cmd, omega_cmd)``.
    braked : bool
        The platform braked (the supervisor asked, or the protective stop refused).
    refused : bool
        The protective stop refused the command (so the platform braked instead).
    """

    u: np.ndarray
    out: ExecutionOutput
    braked: bool
    refused: bool


class SafetyGuard:
    """Executes a set point, or refuses it and brakes (see the module docstring).

    Parameters
    ----------
    safety : SafetyParams
        The scenario's ``[safety]``: the speed limit near obstacles and the protective stop.
    platform : PlatformParams
        The platform's limits (``a_max`` for the speed limit's zone) and footprint.
    T : float
        Control period in [s].
    execution : ExecutionLayer
        The layer that drives (or brakes) the plant.
    points_for_sequencer : bool
        The sequencer takes obstacle points (its ``clearance`` constraints), so
        :meth:`obstacle_points` computes them even without a speed limit.
    """

    def __init__(self, safety: SafetyParams, platform: PlatformParams, T: float,
                 execution: ExecutionLayer, points_for_sequencer: bool = False) -> None:
        self.params = safety
        self.platform = platform
        self.T = float(T)
        self.execution = execution
        self.points_for_sequencer = bool(points_for_sequencer)
        self.protective: ProtectiveField | None = None
        if safety.protective_stop:
            self.protective = ProtectiveField.for_platform(
                platform, self.T, safety.protective_margin, safety.protective_memory,
                safety.protective_support, safety.protective_clear_close,
                safety.protective_lone)

    @property
    def needs_points(self) -> bool:
        """Whether :meth:`obstacle_points` computes points (a layer uses them)."""
        return self.points_for_sequencer or self.params.speed_limit_near_obstacles is not None

    def reset(self) -> None:
        """Forget what the protective stop remembers."""
        if self.protective is not None:
            self.protective.reset()

    def observe(self, pose: np.ndarray, scan: LaserScan, accepted: bool) -> None:
        """Take the step's scan, seen from ``pose`` [m, m, rad], into the protective memory.

        ``accepted``: the supervisor let the scan through; a rejected one is not remembered
        (only the pose moves the memory's frame).
        """
        if self.protective is not None:
            self.protective.observe(pose, scan if accepted else None)

    def obstacle_points(self, scan: LaserScan) -> np.ndarray | None:
        """The scan's returns as (n, 2) world points [m] if a layer needs them, else None."""
        return scan.hit_points() if self.needs_points else None

    def execute(self, state: UnicycleState, u: np.ndarray, points: np.ndarray | None,
                brake: bool = False, command: tuple[float, float] | None = None
                ) -> GuardOutput:
        """Drive one period from ``state`` toward ``X(k) + u``, or brake.

        Parameters
        ----------
        state : UnicycleState
            The platform's state X(k) (pose and velocities).
        u : numpy.ndarray
            (3,) the sequencer's increment U(k) in [m, m, rad].
        points : numpy.ndarray or None
            What :meth:`obstacle_points` gave for this step's scan.
        brake : bool
            The supervisor's verdict asks for a stop (a fault): brake whatever ``u`` is.
        command : (float, float), optional
            (v, omega) to hold over the period instead of a set point for the position
            controller (the predictive sequencer's first command, whose motion ``u`` is):
            the plant drives exactly what the sequencer checked. A speed limit near
            obstacles that changes ``u`` hands the limited set point to the controller.

        Returns
        -------
        GuardOutput
        """
        pose = state.pose
        if self.params.speed_limit_near_obstacles is not None:
            limited = limit_increment(u, pose, points, self.params, self.T, speed=state.v,
                                      a_max=self.platform.a_max)
            if command is not None and not np.array_equal(limited, u):
                command = None
            u = limited
        ex, T = self.execution, self.T
        if brake:
            return GuardOutput(u, ex.brake(state, T), True, False)

        def drive(traj=None):
            if command is not None:
                return ex.hold(state, command[0], command[1], T, traj)
            return ex.step(state, pose + u, T, traj)

        if self.protective is None:
            return GuardOutput(u, drive(), False, False)
        traj: list[tuple[float, float, float, float, float]] = []
        out = drive(traj)
        every = SAMPLE_SUBSTEPS
        period = np.array([r[:3] for r in traj[every - 1::every]], dtype=float).reshape(-1, 3)
        path = np.concatenate([period, out.state.pose[None, :],
                               ex.braking_path(out.state, T, every)])
        if self.protective.allows(pose, path):
            return GuardOutput(u, out, False, False)
        return GuardOutput(u, ex.brake(state, T), True, True)
