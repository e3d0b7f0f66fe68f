r"""The predictive sequencer the loop steps: plan, check, apply, or fall back (issue 14).

Each step k, from the pose X(k), the velocities (v, omega) at its start, the human's
command (v_h, omega_h), the ANM's (its speed and direction) and the mediator's alpha:

1. the references over the horizon: the human's command held (:func:`command_profile`,
   reachable from the current velocities and ending at rest), its poses X_h(j), the ANM's
   path X_c(j) (:func:`heading_profile`), both as the plant would drive them, and the
   mediated X_m(j) = (1 - alpha) X_h(j) + alpha X_c(j) (eq. 1 along the horizon);
2. the perceived points: the scan's returns within reach and those remembered after they
   left the laser's view (:class:`~mpcshare.safety.protective.ProtectiveField`'s memory);
3. the problem (:class:`PredictiveProblem`), solved from a safe start: the cheaper of the
   human's command and the previous plan shifted one stage (a real-time warm start) that
   passes the exact check, else the stop;
4. the status discipline: a plan is applied only when the solver returned it within
   ``deadline`` and the exact check passes (:meth:`PredictiveProblem.verify`: limits,
   rest at the end, clearance of every point along the whole plan). A solved plan that
   fails the check (the linearisation's error, a real-time iteration from far) is cut back
   toward the safe start (half, a quarter of the step: the first that passes is applied,
   status ``partial_step``), else solved again from it, up to ``recover_iter`` times.
   Otherwise, in the same step, the previous plan shifted one stage (if it still passes
   the check against the current points), else the stop at the acceleration limits; each
   such step is counted in :attr:`PredictiveSequencer.fallbacks`. The output is never None nor NaN.

The plan's model is the plant's motion (:func:`~mpcshare.sequencer.predictive.problem.
plant_rollout`: each stage's command reached within the acceleration limits, substep by
substep), and the execution layer is given the plan's first command (v(0), omega(0)) to
hold over the period (:attr:`PredictiveStep.command`, ``ExecutionLayer.hold``), not a set
point for its position controller: so the motion executed is the motion checked, to the
last bit. (Through the position controller, the plant's lag behind a stage's step in
velocity put the platform up to 4.5 mm beyond the checked pose each braking period.)
U(k) is the arc of that command held over T, as U_h(k) is of the human's (both go through
the same plant: U - U_h is the sequencer's correction, not the plant's lag).

With alpha = 0 and nothing near, the human's command is feasible and costs 0: the plan is
the human's command and U(k) = U_h(k) exactly (minimal intervention).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from mpcshare.execution.params import PlatformParams
from mpcshare.execution.plant import arc_displacement
from mpcshare.predictive_params import PredictiveParams
from mpcshare.safety.protective import ProtectiveField
from mpcshare.sequencer.predictive.backends import make_solver
from mpcshare.sequencer.predictive.problem import (
    PredictiveProblem,
    command_profile,
    heading_profile,
    plant_rollout,
    rollout,
)
from mpcshare.sequencer.predictive.solution import SOLVED, PredictiveSolution

#: Statuses of a step whose plan did not come from this step's solve.
SHIFTED, BRAKE = "fallback_shifted", "fallback_brake"
#: Status of a step that applied part of the solver's step from its safe start.
PARTIAL = "partial_step"
#: The parts of an unsafe step tried, from the safe start.
BACKTRACK = (0.5, 0.25)


@dataclass(frozen=True, eq=False)
class PredictiveStep:
    """One step of the predictive sequencer (a record: read it only).

    Attributes
    ----------
    u : array (3,)
        U(k), the arc of the plan's first command held over T in [m, m, rad] (the plant
        drives it from the velocities it has: :attr:`x` [1] is where it gets to).
    command : (float, float)
        (v(0), omega(0)), the plan's first command in [m/s, rad/s]: what the execution
        layer holds over the period.
    u_h : array (3,)
        U_h(k), the human's increment (the arc of their command).
    plan : array (N, 2)
        The plan applied, (v(j), omega(j)) in [m/s, rad/s].
    x : array (N + 1, 3)
        Its poses X(0..N).
    x_ref : array (N, 3)
        The mediated reference X_m(1..N).
    status : str
        ``solved``, the solver's status if it returned a verified plan otherwise
        (``max_iter``), or why it fell back, then ``+fallback_shifted`` /
        ``+fallback_brake``.
    fallback : bool
        Whether the plan came from a fallback.
    solve_us : float
        Wall time of the whole step in [us].
    iterations : int
        The solver's iterations.
    """

    u: np.ndarray
    command: tuple[float, float]
    u_h: np.ndarray
    plan: np.ndarray
    x: np.ndarray
    x_ref: np.ndarray
    status: str
    fallback: bool
    solve_us: float
    iterations: int


class PredictiveSequencer:
    """Receding-horizon MPC on the unicycle: ``step(...) -> PredictiveStep``.

    Parameters
    ----------
    params : PredictiveParams
        Horizon, weights, margins, solver.
    platform : PlatformParams
        Footprint and limits.
    T : float
        Control period in [s] (each stage is one period).
    substeps : int
        Substeps per period of the plant that executes the plan (the execution layer's
        ``controller.substeps``): the plan's model drives as it does.
    """

    def __init__(self, params: PredictiveParams, platform: PlatformParams, T: float,
                 substeps: int = 10) -> None:
        self.params = params
        self.platform = platform
        self.T = float(T)
        self.N = int(params.horizon)
        self.substeps = int(substeps)
        opts = {"max_iter": params.max_iter, "tol": params.tol,
                "ramp": (platform.a_max * self.T, platform.alpha_max * self.T,
                         self.substeps)}
        if params.solver == "sqp":
            opts["qp"] = params.qp
            opts["trust"] = params.trust
        self.solver = make_solver(params.solver, self.N, self.T, params.points_per_stage,
                                  **opts)
        hl, hw = 0.5 * platform.length, 0.5 * platform.width
        reach = platform.v_max * self.N * self.T + math.hypot(hl, hw) + params.margin + 0.05
        self.memory = ProtectiveField(hl, hw, params.margin, params.memory, reach,
                                      params.memory_support, params.memory_clear_close,
                                      params.memory_lone)
        self.reset()

    def reset(self) -> None:
        """Forget the plan, the memory and the counters."""
        self.plan: np.ndarray | None = None
        self.fallbacks = 0
        self.statuses: dict[str, int] = {}
        self.last: PredictiveStep | None = None
        self.last_problem: PredictiveProblem | None = None
        self.memory.reset()
        self.solver.reset()

    def references(self, pose, vel, human, anm, alpha: float
                   ) -> tuple[np.ndarray, np.ndarray]:
        """(u_h profile (N, 2), X_m(1..N) (N, 3)) of one step (see the module docstring)."""
        pl, N, T = self.platform, self.N, self.T
        step = np.array([pl.a_max * T, pl.alpha_max * T])

        def poses(u):  # as the plant would drive them (the plan's model)
            return plant_rollout(pose, vel, u, T, self.substeps, step)[1:]

        u_h = command_profile(human, vel, N, T, pl)
        x_ref = poses(u_h)
        if alpha > 0.0 and anm is not None:
            speed, direction = anm
            if math.isfinite(direction):
                gain = self.params.anm_gain * max(abs(speed), 0.05)
                u_c = heading_profile(pose, speed, direction, vel, N, T, pl, gain)
            else:  # blocked: the ANM stops
                u_c = command_profile((0.0, 0.0), vel, N, T, pl)
            x_c = poses(u_c)
            x_ref = (1.0 - alpha) * x_ref + alpha * x_c
        return u_h, x_ref

    def problem(self, pose, vel, human, anm, alpha: float, points) -> PredictiveProblem:
        """The step's :class:`PredictiveProblem` (what :meth:`step` solves)."""
        p = self.params
        u_h, x_ref = self.references(pose, vel, human, anm, alpha)
        return PredictiveProblem(np.asarray(pose, dtype=float), np.asarray(vel, dtype=float),
                                 x_ref, u_h, points, self.T, self.platform, q=p.q, r=p.r,
                                 smooth=p.smooth, margin=p.margin,
                                 verify_margin=p.verify_margin,
                                 verify_substeps=p.verify_substeps,
                                 plant_substeps=self.substeps)

    def _shifted(self) -> np.ndarray | None:
        if self.plan is None:
            return None
        return np.vstack([self.plan[1:], np.zeros((1, 2))])

    def step(self, pose, vel, human, anm=None, alpha: float = 0.0, *, scan=None,
             points=None, fail: str | None = None) -> PredictiveStep:
        """One receding-horizon step.

        Parameters
        ----------
        pose : array (3,)
            X(k) in [m, m, rad].
        vel : (float, float)
            (v, omega) of the platform at the start of the step in [m/s, rad/s].
        human : (float, float)
            The human's command (v_h, omega_h).
        anm : (float, float), optional
            The ANM's (speed [m/s], world direction [rad]; NaN when blocked).
        alpha : float
            The mediator's weight of the ANM in [0, 1].
        scan : LaserScan, optional
            This step's scan (None: none, or rejected by the supervisor): its returns are
            remembered once out of view.
        points : array (n, 2), optional
            Perceived points in the world frame [m], instead of the scan and the memory.
        fail : str, optional
            Fault injection: treat this step's solve as failed with this status.
        """
        t0 = time.perf_counter()
        pose = np.asarray(pose, dtype=float).reshape(3)
        vel = np.asarray(vel, dtype=float).reshape(2)
        human = np.asarray(human, dtype=float).reshape(2)
        a = float(alpha)
        if points is None:
            self.memory.observe(pose, scan)
            points = self.memory.points
        finite = bool(np.isfinite(pose).all() and np.isfinite(vel).all()
                      and np.isfinite(human).all() and math.isfinite(a))
        if not finite:
            return self._finish(t0, None, "nonfinite_input", pose, vel, human, 0)
        a = min(1.0, max(0.0, a))
        pr = self.problem(pose, vel, tuple(human), anm, a, points)
        self.last_problem = pr
        if fail is not None:
            return self._finish(t0, pr, fail, pose, vel, human, 0)
        # Start from a safe plan: the cheapest of the human's command, the previous plan
        # shifted and the stop that passes the exact check (the stop if none does).
        shifted = self._shifted()
        cands = [pr.u_ref] + ([shifted] if shifted is not None else [])
        cands.sort(key=pr.cost)
        guess = next((c for c in cands if pr.verify(c, tol=0.05)), None)
        if guess is None:
            guess = pr.braking_plan()
            safe_start = pr.verify(guess)
        else:  # clear (just checked): safe if also within the limits to verify's own tol
            safe_start = pr.violation(guess) <= 1e-6
        status, iters = "unsolved", 0
        cur = guess
        for _attempt in range(1 + self.params.recover_iter):
            try:
                sol: PredictiveSolution | None = self.solver.solve(pr, cur)
            except Exception as e:  # a solver's crash is a status, not the loop's end
                sol, status = None, f"error: {type(e).__name__}"
                break
            status = sol.status
            iters += sol.iterations
            if self.params.deadline > 0 and time.perf_counter() - t0 > self.params.deadline:
                status = "late"
                break
            if status not in (SOLVED, "max_iter"):
                break
            if pr.verify(sol.u):
                return self._apply(t0, pr, sol.u, status, False, pose, human, iters)
            # Not safe as it stands (the linearisation's error): the largest part of the
            # step from the safe start that is, else on from this iterate.
            if safe_start:
                for tau in BACKTRACK:
                    cand = guess + tau * (sol.u - guess)
                    if pr.verify(cand):
                        return self._apply(t0, pr, cand, PARTIAL, False, pose, human, iters)
            status = "unverified"
            cur = sol.u
        return self._finish(t0, pr, status, pose, vel, human, iters)

    def _finish(self, t0, pr, status, pose, vel, human, iters) -> PredictiveStep:
        """The fallback of a failed step: the previous plan shifted, else the stop."""
        self.fallbacks += 1
        shifted = self._shifted()
        if pr is not None and shifted is not None and pr.verify(shifted, tol=0.05):
            return self._apply(t0, pr, shifted, f"{status}+{SHIFTED}", True, pose, human,
                               iters)
        plan = command_profile((0.0, 0.0), vel if np.isfinite(vel).all() else (0.0, 0.0),
                               self.N, self.T, self.platform)
        # Neither passes the check (a point a hair closer than the check asks, the laser's
        # noise, the tracking's error): of the two motions the platform can still make,
        # the one that keeps farther from every point. (The stop brakes straight on; the
        # plan shifted was safe a step ago and may turn away: braking instead of it drove
        # the platform into a box it was steering round.)
        if (pr is not None and shifted is not None and pr.violation(shifted) <= 0.05
                and pr.clearance(shifted) > pr.clearance(plan)):
            return self._apply(t0, pr, shifted, f"{status}+{SHIFTED}", True, pose, human,
                               iters)
        if pr is None:
            pose = np.where(np.isfinite(pose), pose, 0.0)
        return self._apply(t0, pr, plan, f"{status}+{BRAKE}", True, pose, human, iters)

    def _apply(self, t0, pr, plan, status, fallback, pose, human, iters) -> PredictiveStep:
        # onto the bounds (a solver meets them to its tolerance): the end exactly at rest
        pl = self.platform
        plan = np.clip(plan, [-pl.v_max, -pl.omega_max], [pl.v_max, pl.omega_max])
        plan[-1] = 0.0
        self.plan = plan
        self.statuses[status] = self.statuses.get(status, 0) + 1
        th = float(pose[2])
        hv = human if np.isfinite(human).all() else np.zeros(2)
        u_h = np.array(arc_displacement(th, float(hv[0]), float(hv[1]), self.T))
        u = np.array(arc_displacement(th, float(plan[0, 0]), float(plan[0, 1]), self.T))
        if pr is not None:
            x = pr.rollout(plan)
        else:  # bad input: the stop from rest
            x = rollout(pose, plan, self.T)
        x_ref = pr.x_ref if pr is not None else x[1:]
        out = PredictiveStep(u, (float(plan[0, 0]), float(plan[0, 1])), u_h, plan, x, x_ref,
                             status, fallback,
                             (time.perf_counter() - t0) * 1e6, int(iters))
        self.last = out
        return out
