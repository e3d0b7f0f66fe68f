r"""One step through the three layers, and the record of it.

What flows through one step k (DESIGN.md, "What flows through one step")::

    world --laser scan--> ANM (VFH) --U_c-->\\
    human source --U_h----------------------> mediator --alpha, X_m--> sequencer --U-->
    position controller --(v, omega)--> plant --X--> ...

Modes: ``collaborative`` (the paper's scheme), ``human`` (the human's signal alone: alpha = 0)
and ``anm`` (the ANM alone toward the destination, at its nominal speed). A run ends on goal
reached (the scenario's tolerance on (x, y)), collision (the footprint meets a positive
obstacle), fall (see :mod:`mpcshare.execution.plant`), timeout, or a safe stop after a fault.

Every step is recorded in a :class:`StepRecord`; figures are drawn from records only, and
nothing here plots.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

from mpcshare._angles import wrap_angle
from mpcshare.collaborative import CollaborativeLayer
from mpcshare.deliberative import DeliberativeLayer
from mpcshare.execution import ExecutionLayer, UnicycleState
from mpcshare.human import HumanInput, HumanModel, HumanSource, arc_increment, joystick_to_command
from mpcshare.modes import MODES
from mpcshare.predictive import PredictiveLayer
from mpcshare.safety.faults import FaultInjector
from mpcshare.safety.guard import GuardOutput, SafetyGuard
from mpcshare.safety.supervisor import SafetySupervisor
from mpcshare.scenario import Scenario
from mpcshare.schemes import get_scheme
from mpcshare.sequencer import Sequencer
from mpcshare.world import Laser


@dataclass(frozen=True)
class StepRecord:
    """Everything that flowed through one step k (one row of ``trace.csv``).

    Poses and increments in [m, m, rad]; v in [m/s], omega in [rad/s]; d in [m].
    ``x, y, theta`` is the pose X(k) at the start of the step; the increments are those
    computed at that pose. ``jv, jw`` is the stick as the human gave it (before fault
    injection and the safety supervisor); ``um_*`` is the mediated increment U_m of eq. 6,
    ``(1 - alpha) U_h + alpha U_c`` (X_m = X + U_m is what the sequencer tracks); ``fault``
    names the faults the supervisor saw this step ("" if none); ``protective`` is True when
    the protective stop refused the step's command and the platform braked instead
    (:mod:`mpcshare.safety.protective`).
    """

    k: int
    t: float
    x: float
    y: float
    theta: float
    jv: float
    jw: float
    uh_x: float
    uh_y: float
    uh_theta: float
    uc_x: float
    uc_y: float
    uc_theta: float
    um_x: float
    um_y: float
    um_theta: float
    ua_x: float
    ua_y: float
    ua_theta: float
    u_x: float
    u_y: float
    u_theta: float
    v: float
    omega: float
    p_h: float
    p_c: float
    d_h: float
    d_c: float
    alpha: float
    phase: str
    theta_c: float
    blocked: bool
    solver_status: str
    solve_us: float
    clearance: float
    fault: str
    protective: bool = False


TRACE_COLUMNS: tuple[str, ...] = tuple(f.name for f in fields(StepRecord))


@dataclass
class RunResult:
    """A finished run: its records, how it ended, and where the platform was left.

    Attributes
    ----------
    scenario : Scenario
        The scenario that ran (overrides, backend and horizon applied).
    mode, seed
        Who drove, and the seed.
    records : list of StepRecord
        One per step, step 0 first.
    termination : str
        ``goal``, ``collision``, ``fall``, ``timeout`` or ``stopped``.
    hit : str or None
        The obstacle hit or the hole fallen into.
    wall_time_s : float
        Wall-clock time of the run in [s].
    fallbacks : int
        Sequencer steps that fell back to the unconstrained solution.
    backend, horizon
        The sequencer that ran and its horizon (:attr:`Loop.sequencer_name`: the paper
        sequencer's backend and M, or ``predictive:SOLVER[+QP]`` and its N).
    final_state : UnicycleState
        The platform's state after the last step (pose in [m, m, rad], v, omega).
    fault : str or None
        The fault that ended a ``stopped`` run, if one did.
    inputs : list of HumanInput
        The raw human input of every step (what a recording stores).
    protective_stops : int or None
        Steps whose command the protective stop refused (the records' ``protective``
        column, summed); None when the protective stop is off.
    """

    scenario: Scenario
    mode: str
    seed: int
    records: list[StepRecord]
    termination: str
    hit: str | None
    wall_time_s: float
    fallbacks: int
    backend: str
    horizon: int
    final_state: UnicycleState
    fault: str | None = None
    inputs: list[HumanInput] = field(default_factory=list)
    protective_stops: int | None = None
    #: Steps whose plan came from the predictive sequencer's fallback (the previous plan
    #: shifted, or the stop); None when the scheme is not predictive.
    plan_fallbacks: int | None = None
    #: The predictive sequencer's applied plan at each step, its poses X(0..N) as (N + 1, 3)
    #: [m, m, rad]; None when the scheme is not predictive.
    plans: list[np.ndarray] | None = None

    @property
    def final_pose(self) -> np.ndarray:
        """The pose after the last step, (3,) [m, m, rad]."""
        s = self.final_state
        return np.array([s.x, s.y, s.theta])

    def column(self, name: str) -> np.ndarray:
        """One trace column as an array."""
        return np.array([getattr(r, name) for r in self.records])


def step_record(k: int, t: float, pose: np.ndarray, raw: HumanInput, u_h: np.ndarray, d: Any,
                s: Any, g: GuardOutput, fault: str, clearance: float) -> StepRecord:
    """The record of step k from what flowed through it (see :class:`StepRecord`).

    Parameters
    ----------
    k, t : int, float
        The step and its time [s]; ``pose`` X(k) [m, m, rad] at its start.
    raw : HumanInput
        The stick as the human gave it (before injection and the supervisor).
    u_h : numpy.ndarray
        (3,) U_h(k).
    d, s, g
        The deliberative layer's output, the sequencer's step and the guard's output.
    fault : str
        The faults named this step ("" if none).
    clearance : float
        Footprint-to-obstacle distance at X(k) [m] (NaN where no map is known).
    """
    u, out = g.u, g.out
    return StepRecord(
        k=k, t=t, x=pose[0], y=pose[1], theta=float(wrap_angle(float(pose[2]))),
        jv=raw.v_axis, jw=raw.omega_axis,
        uh_x=u_h[0], uh_y=u_h[1], uh_theta=u_h[2],
        uc_x=d.u_c[0], uc_y=d.u_c[1], uc_theta=d.u_c[2],
        um_x=d.u_m[0], um_y=d.u_m[1], um_theta=d.u_m[2],
        ua_x=s.u_a[0], ua_y=s.u_a[1], ua_theta=s.u_a[2],
        u_x=u[0], u_y=u[1], u_theta=u[2],
        v=out.v_cmd, omega=out.omega_cmd,
        p_h=d.p_h, p_c=d.p_c, d_h=d.d_h, d_c=d.d_c, alpha=d.alpha, phase=d.phase,
        theta_c=d.theta_c, blocked=bool(d.blocked),
        solver_status=s.status, solve_us=s.solve_us,
        clearance=clearance,
        fault=fault,
        protective=g.refused,
    )


def _child_rngs(seed: int, n: int) -> list[np.random.Generator]:
    return [np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(n)]


class Loop:
    """The closed loop of one scenario.

    Parameters
    ----------
    scenario : Scenario
        The validated scenario (world, agents and every layer's parameters).
    mode : {"collaborative", "human", "anm"}
        Who drives (see the module docstring).
    seed : int
        Seeds the laser's noise and the human model (independent child streams).
    human : HumanSource, optional
        Replaces the human model (a scripted, recorded or real joystick source).
    predictive : bool, optional
        Force the predictive layers on (True) or off (False) in collaborative mode; None
        (the default): the scenario's scheme decides (the flag predates the schemes).

    Notes
    -----
    The scenario's scheme (:mod:`mpcshare.schemes`) says which mediator and sequencer
    collaborative mode steps: the paper's, or the predictive ones
    (:class:`~mpcshare.predictive.PredictiveLayer`); the modes ``human`` and ``anm`` are the
    agents alone in every scheme.
    """

    def __init__(
        self,
        scenario: Scenario,
        mode: str = "collaborative",
        seed: int = 0,
        human: HumanSource | None = None,
        predictive: bool | None = None,
    ) -> None:
        if mode not in MODES:
            raise ValueError(f"mode: must be one of {MODES}, got {mode!r}")
        self.scenario = scenario
        self.mode = mode
        self.seed = int(seed)
        sc = scenario
        self.T = sc.sim.T
        self.world = sc.build_world()
        self.laser = Laser(sc.laser, self.world)
        self.human: HumanSource = human if human is not None else HumanModel(
            sc.human, sc.platform, self.T
        )
        self.deliberative = DeliberativeLayer(sc.anm, sc.mediator, sc.platform, self.T)
        self.sequencer = Sequencer(sc.sequencer)
        self.execution = ExecutionLayer(sc.platform, sc.controller)
        self.injector = FaultInjector(sc.faults, self.T)
        self.supervisor = SafetySupervisor(sc.safety, self.T)
        self.guard = SafetyGuard(sc.safety, sc.platform, self.T, self.execution,
                                 points_for_sequencer=sc.sequencer.clearance is not None)
        self.predictive: PredictiveLayer | None = None
        if predictive is None:  # the scheme says
            predictive = get_scheme(sc.scheme).layers == "predictive"
        if mode == "collaborative" and predictive:
            layer = CollaborativeLayer if sc.predictive.yield_person else PredictiveLayer
            self.predictive = layer(sc, self.T)
        self.goal = np.asarray(sc.goal, dtype=float)
        self.reset()

    def reset(self) -> None:
        """Put the platform at the start, at rest, and re-seed every random stream."""
        sc = self.scenario
        self._rng_laser, self._rng_human = _child_rngs(self.seed, 2)
        self.human.reset(self._rng_human)
        self.deliberative.reset()
        self.sequencer.reset()
        self.injector.reset()
        self.supervisor.reset()
        self.guard.reset()
        if self.predictive is not None:
            self.predictive.reset()
        self.fault: str | None = None
        x, y, th = sc.start
        self.state = UnicycleState(float(x), float(y), float(th), 0.0, 0.0)
        self.k = 0
        self.t = 0.0
        self._clear_k, self._clear = -1, math.inf
        self.inputs: list[HumanInput] = []

    @property
    def sequencer_name(self) -> str:
        """The sequencer that runs: the paper's backend, or ``predictive:SOLVER[+QP]``."""
        if self.predictive is None:
            return self.scenario.sequencer.backend
        p = self.scenario.predictive
        return f"predictive:{p.solver}" + (f"+{p.qp}" if p.solver == "sqp" else "")

    @property
    def sequencer_horizon(self) -> int:
        """The horizon of the sequencer that runs: M, or the predictive plan's N stages."""
        if self.predictive is None:
            return int(self.scenario.sequencer.horizon)
        return int(self.scenario.predictive.horizon)

    @property
    def pose(self) -> np.ndarray:
        """The platform's pose X(k) as (3,) [m, m, rad]."""
        s = self.state
        return np.array([s.x, s.y, s.theta])

    def step(self) -> StepRecord:
        """Advance one period T through the layers (the README's diagram); return its record.

        sense (laser, human, injected faults) -> supervise (the supervisor's verdict on both)
        -> human (U_h) -> deliberative (U_c, alpha, X_m) -> sequencer (U) -> guard (execute
        or refuse the set point X(k) + U(k)) -> record.
        """
        pose, t = self.pose, self.t
        # Sense, with any injected fault.
        scan = self.injector.scan(t, self.laser.scan(pose, self._rng_laser, t,
                                                    (self.state.v, self.state.omega)))
        self.last_scan = scan
        raw = self.human.step(t, pose)
        self.inputs.append(raw)  # recorded before injection: a replay re-injects
        if self.mode == "anm":  # no human at the stick
            raw = HumanInput(t, 0.0, 0.0, True)
        # Supervise: both inputs are checked before any layer uses them.
        verdict = self.supervisor.check(t, self.injector.human(t, raw), scan)
        # A substitute (blocked) scan is not a measurement: no memory takes it in (REP 117).
        measured = verdict.scan if verdict.scan is scan else None
        self.guard.observe(pose, scan, accepted=measured is not None)
        # Human: U_h(k), the joystick's (v, omega) along the exact arc over T.
        v_h, w_h = joystick_to_command(verdict.inp, self.scenario.platform)
        u_h = arc_increment(pose[2], v_h, w_h, self.T)
        # Deliberative: U_c, the indices, alpha, the mediated increment.
        d = self.deliberative.step(verdict.scan, pose, u_h, self.goal, mode=self.mode)
        # Sequencer: U(k) = U_h(k) + U_a(0) tracking X_m (or the predictive layer's plan).
        seq_fail = "injected_failure" if self.injector.sequencer_fails(t) else None
        points = self.guard.obstacle_points(verdict.scan)
        if self.predictive is not None:
            d, s = self.predictive.step(d, pose, (self.state.v, self.state.omega),
                                        (v_h, w_h), u_h, measured, seq_fail)
        else:
            s = self.sequencer.step(pose, u_h, d.u_m, fail=seq_fail, obstacle_points=(
                points if self.guard.points_for_sequencer else None))
        # Guard: execute X(k) + U(k), or brake (a fault, or the protective stop refusing).
        g = self.guard.execute(self.state, s.u, points, brake=verdict.brake,
                               command=s.command)
        fault = "+".join(f for f in (verdict.fault, "sequencer_fail" if seq_fail else "") if f)
        rec = step_record(self.k, self.t, pose, raw, u_h, d, s, g, fault, self._clearance())
        self.state = g.out.state
        self.k += 1
        self.t = self.k * self.T
        return rec

    def _clearance(self) -> float:
        """Footprint-to-obstacle distance at X(k) in [m], computed once per step k."""
        if self._clear_k != self.k:
            fp = self.execution.plant.footprint(self.pose)
            self._clear, self._clear_k = self.world.clearance(fp), self.k
        return self._clear

    def outcome(self) -> tuple[str, str | None] | None:
        """How the run ends at the current pose, or None while it goes on."""
        pose = self.pose
        plant = self.execution.plant
        # Collision is zero clearance (contact counts); collides() names the obstacle.
        if self._clearance() <= 1e-9:
            hit = plant.collided(self.world, pose)
            if hit is not None:
                return "collision", hit
        hole = plant.fell(self.world, pose)
        if hole is not None:
            return "fall", hole
        tol = self.scenario.sim.goal_tolerance
        if math.hypot(pose[0] - self.goal[0], pose[1] - self.goal[1]) <= tol:
            return "goal", None
        if self.supervisor.should_end(self.t, self.state.v, self.state.omega):
            self.fault = self.supervisor.end_fault
            return "stopped", None
        if self.t >= self.scenario.sim.t_max - 1e-9:
            return "timeout", None
        return None

    def run(
        self,
        stop: Callable[[int], bool] | None = None,
        on_step: Callable[[StepRecord], Any] | None = None,
    ) -> RunResult:
        """Step until the run ends, or ``stop(steps_done)`` says so; return the result.

        The one stepping rule of every entry point (a run, a sweep trial, a driven session
        and its replay, so all of them stop at the same step): before each step the loop's
        own :meth:`outcome` (goal, collision, fall, a safe stop, timeout) is checked first,
        then ``stop``, whose True ends the run as ``stopped``. ``on_step(record)`` is
        called after each step.
        """
        t0 = time.perf_counter()
        records: list[StepRecord] = []
        while True:
            end = self.outcome()
            if end is not None:
                termination, hit = end
                break
            if stop is not None and stop(len(records)):
                termination, hit = "stopped", None
                break
            rec = self.step()
            records.append(rec)
            if on_step is not None:
                on_step(rec)
        return self._result(records, termination, hit, time.perf_counter() - t0)

    def _result(
        self, records: list[StepRecord], termination: str, hit: str | None, wall: float
    ) -> RunResult:
        """The :class:`RunResult` of ``records`` (the only place one is built)."""
        sc = self.scenario
        return RunResult(
            scenario=sc, mode=self.mode, seed=self.seed, records=list(records),
            termination=termination, hit=hit, wall_time_s=float(wall),
            fallbacks=int(self.sequencer.fallbacks),
            plan_fallbacks=(None if self.predictive is None
                            else int(self.predictive.sequencer.fallbacks)),
            plans=(None if self.predictive is None
                   else list(self.predictive.plans[: len(records)])),
            backend=self.sequencer_name, horizon=self.sequencer_horizon,
            final_state=self.state, fault=self.fault,
            inputs=list(self.inputs[: len(records)]),
            protective_stops=(None if self.guard.protective is None
                              else sum(r.protective for r in records)),
        )
