"""Parameters of the predictive scheme (issue 14): its mediator's and its sequencer's.

Below both layers, which read them (:mod:`mpcshare.deliberative.predictive`,
:mod:`mpcshare.sequencer.predictive`), so that neither imports the other.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, Literal

from pydantic import ConfigDict, Field

from mpcshare.param_types import NonNeg, Pos


@dataclass(frozen=True)
class PredictiveParams:
    """The predictive sequencer: a horizon-N MPC over (v, omega) of the unicycle.

    Attributes
    ----------
    horizon : int
        N, stages of the plan, each one control period T long (25: 2.5 s at T = 0.1 s).
    q : (float, float, float)
        Weight of the tracking error X(j) - X_m(j) per stage, j = 1..N, for (x, y, theta)
        in [1/m^2, 1/m^2, 1/rad^2] (the paper's Q_a).
    r : (float, float)
        Weight of the correction (v(j) - v_h(j), omega(j) - omega_h(j)) per stage in
        [s^2/m^2, s^2/rad^2] (the paper's R_a, on the command the human's signal asked for).
    smooth : (float, float)
        Weight of the correction's change, Delta u(j) - Delta u_h(j) with
        Delta u(j) = u(j) - u(j-1), j = 0..N-1 (u(-1) = u_h(-1) = the platform's velocities
        now), in [s^2/m^2, s^2/rad^2]: a correction that comes on gently. (On the correction,
        not on u, so that with alpha = 0 and nothing
        near the plan is the human's command exactly.)
    margin : float
        Clearance in [m] the footprint keeps from every perceived point at every stage in
        the plan's constraints (where the platform is already closer, no closer than now).
    verify_margin : float
        Clearance in [m] the exact check of a candidate plan asks for (between the stages
        too, :attr:`verify_substeps`); below :attr:`margin`, so that the linearisation's
        error is absorbed, above 0 so that the position controller's tracking is.
    verify_substeps : int
        Poses checked per stage by the exact check (the stage's end included).
    points_per_stage : int
        K, perceived points constrained per stage: the nearest to the stage's footprint at
        the current guess in each of K sectors of bearing round it (the exact check sees
        every point within reach).
    max_iter : int
        SQP iterations per step (each one QP); 1 is a real-time iteration.
    tol : float
        Step size |du|_inf below which the SQP stops, in [m/s] / [rad/s].
    trust : (float, float) or None
        Largest change of each stage's (v, omega) in one SQP iteration, in [m/s, rad/s]
        (``sqp`` only): the step stays where the footprint rows' linearisation holds. A
        real-time iteration from the stop toward a turn past a box (a rotation of 0.3 rad
        over the horizon swings a corner 13 cm) otherwise left the linearised rows 13 mm
        off the exact check: the plan failed it step after step and the platform stood
        (14 of 200 runs of the look-ahead envelope). None: no trust region.
    recover_iter : int
        Further solves (each ``max_iter`` QPs) from a solved plan that failed the exact
        check and could not be cut back to a safe one, before the step falls back.
    deadline : float
        A step whose solving takes longer than this in [s] is late: it falls back. 0 (the
        default): no deadline, so that a simulation's outcome does not depend on the load
        of the machine it runs on; on a robot, set it (e.g. T / 2).
    solver : {"sqp", "ipopt", "sqpmethod", "fatrop"}
        The CasADi path (see :mod:`mpcshare.sequencer.predictive.backends`): ``sqp`` (our
        SQP on CasADi's model Jacobians, dense QPs by DAQP), ``ipopt`` / ``sqpmethod``
        (``casadi.nlpsol`` built once), ``fatrop`` (``casadi.nlpsol("fatrop")`` of the same
        problem in stage-wise form, built once).
    qp : {"daqp", "osqp"}
        The QP solver inside ``sqp``.
    memory : float
        Perceived points that leave the laser's view are remembered until the platform
        is this far from them, in [m] (:class:`mpcshare.safety.protective.ProtectiveField`).
    memory_support : float
        0 (default): every return is remembered; above 0 [m], only those with another
        return within this distance, in the scan or the previous one (a real laser's lone
        mixed pixels and outliers are not kept: ``ProtectiveField``'s ``support``).
    memory_clear_close : bool
        False (default): a return within 5 cm of the footprint is remembered while it is
        within ``memory`` (the worst sample stands); True: also forgotten once a later scan
        reads free space beyond it (a heavy-tailed laser's short outliers:
        ``ProtectiveField``'s ``clear_close``).
    memory_lone : {"check", "drop"}
        A return ``memory_support`` finds alone: checked in its own step ("check", the
        default) or left out of the check too ("drop", a speckle filter):
        ``ProtectiveField``'s ``lone``.
    alpha_band : float
        Width of the blend into the correction phase on P_h (dimensionless): the predictive
        mediator's alpha is eq. 5's times clip((P0 - P_h) / alpha_band, 0, 1), continuous
        where eq. 5 jumps at P_h = P0 (:mod:`mpcshare.deliberative.predictive`).
    alpha_rate : float
        Largest rise of alpha per second [1/s] (alpha follows its target within it).
    alpha_release : float
        Largest fall of alpha per second [1/s]: slower than the rise, so that the ANM's
        weight, once a danger is seen, does not drop while the person pauses or turns on
        the spot and come back a moment later (the on/off pulses of eq. 5).
    alpha_hold : float
        Time in [s] the target must stay below alpha before alpha starts to fall (a
        release delay: a danger seen a moment ago is still there).
    anm_gain : float
        Heading gain of the ANM's predicted path toward its direction, in [1/m] of travel
        (the mediator's path) and times the speed in [1/s] (the sequencer's reference).
    path_step : float
        Spacing in [m] of the footprints swept along each signal's predicted path for the
        non-collision indices.
    anm_search : float
        Where the footprint swept toward VFH's direction is free for less than
        :attr:`escape_release`, the predictive mediator also sweeps the directions up to
        this many [deg] either side (every 15 deg) and takes the freest as the ANM's
        (:meth:`mpcshare.deliberative.predictive.PredictiveMediator.step`); 0: VFH's only.
        45: farther off VFH's valley (which leans toward where the person heads) is
        turning back; at 90 the platform turned round at corridor corners and drove back
        down the corridor (3 freezes of the schemes study that 45 does not have).
    escape_speed : float
        Speed in [m/s] at which the ANM's signal backs out when its forward path is
        blocked at once (its free length below one :attr:`path_step`, or VFH finds no
        valley) while the person asks to move: the reference reverses, turning toward the
        ANM's direction, so that the plan is not held at rest against the obstacle
        (:class:`mpcshare.deliberative.predictive.Escape`). 0: never back out.
    escape_release : float
        Free length in [m] of the ANM's forward path at which backing out ends (once it
        has backed at least two :attr:`path_step`).
    escape_stall : float
        The ANM also backs out when the platform has stood still (|v| < 0.03 m/s,
        |omega| < 0.1 rad/s) this long in [s] while the person asks to move, whatever
        holds it: the blend of two blocked paths (alpha near 1/2 between a person and an
        ANM turning opposite ways), or a point at the margin beside it that every forward
        plan's corner would pass a hair too close to (measured: 30 s at rest with the
        ANM's path free, until a reversing plan was found).
    escape_max : float
        Largest distance in [m] backed out in one escape (then the ANM's forward signal
        again; a new escape only after the platform has gone forward as far).
    yield_person : bool
        The collaborative scheme (issue 21; off: the predictive scheme as it was): the ANM's
        direction is not VFH's but the free direction nearest where the person's stick
        points, never on a side the person has steered away from
        (:mod:`mpcshare.deliberative.collaborative`); where it has none, it does not push
        (the sequencer alone keeps the footprint off the laser's points); it backs out at
        most once per command of the person.
    react_turn : float
        With ``yield_person``: a departure of the stick's turn deflection omega_h /
        omega_max from its mean over the last second at or above this, the stick pointing
        15 deg or more beyond the person's course, is the person reacting: steering to that
        side (dimensionless, 0-1).
    keepout_distance : float
        With ``yield_person``: the side the person steered away from is remembered until
        the platform has gone this far in [m] without another reaction away from it.
    yield_fan : float
        With ``yield_person``: the ANM's directions are searched up to this many [deg]
        either side of the stick's direction.
    yield_need : float
        With ``yield_person``: the free length in [m] of the footprint's path that makes a
        direction the ANM's (the nearest such to the stick's direction).
    """

    __pydantic_config__ = ConfigDict(extra="forbid")
    horizon: Annotated[int, Field(ge=2, le=200)] = 25
    q: tuple[NonNeg, NonNeg, NonNeg] = (1.0, 1.0, 0.1)
    r: tuple[Pos, Pos] = (0.05, 0.01)
    smooth: tuple[NonNeg, NonNeg] = (0.5, 0.05)
    margin: NonNeg = 0.03
    verify_margin: NonNeg = 0.01
    verify_substeps: Annotated[int, Field(ge=1, le=20)] = 2
    points_per_stage: Annotated[int, Field(ge=4, le=64)] = 8
    max_iter: Annotated[int, Field(ge=1, le=50)] = 1
    tol: Pos = 1e-3
    trust: tuple[Pos, Pos] | None = (0.05, 0.2)
    recover_iter: Annotated[int, Field(ge=0, le=20)] = 3
    deadline: NonNeg = 0.0
    solver: Literal["sqp", "ipopt", "sqpmethod", "fatrop"] = "sqp"
    qp: Literal["daqp", "osqp"] = "daqp"
    memory: NonNeg = 1.5
    memory_support: NonNeg = 0.0
    memory_clear_close: bool = False
    memory_lone: Literal["check", "drop"] = "check"
    alpha_band: Pos = 0.2
    alpha_rate: Pos = 2.0
    alpha_release: Pos = 0.5
    alpha_hold: NonNeg = 1.0
    anm_gain: Pos = 3.0
    path_step: Annotated[float, Field(ge=0.005)] = 0.05
    anm_search: Annotated[float, Field(ge=0, le=180)] = 45.0
    escape_speed: NonNeg = 0.15
    escape_release: NonNeg = 0.3
    escape_stall: NonNeg = 1.0
    escape_max: NonNeg = 0.6
    yield_person: bool = False
    react_turn: Annotated[float, Field(gt=0, le=1)] = 0.25
    keepout_distance: NonNeg = 2.0
    yield_fan: Annotated[float, Field(ge=0, le=180)] = 90.0
    yield_need: Pos = 0.6

    def __post_init__(self) -> None:
        if self.verify_margin > self.margin:
            raise ValueError("verify_margin: must not exceed margin")
