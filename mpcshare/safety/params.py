"""Parameters of the safety supervisor (ISO 7176-14-style responses to faults)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, Literal

from pydantic import ConfigDict, Field

from mpcshare.param_types import NonNeg, Pos


@dataclass(frozen=True)
class SafetyParams:
    """Thresholds of the safety supervisor.

    Attributes
    ----------
    joystick_timeout : float
        A joystick sample older than this is stale, in [s] (default 0.2 s).
    scan_timeout_periods : float
        A scan older than this many control periods is stale.
    neutral : float
        The stick is in neutral when both axes are within this deflection.
    stop_after : float
        A run whose platform has stood still under a latched fault for this long ends with
        termination "stopped", in [s].
    speed_limit_near_obstacles : float or None
        If set, the applied speed is capped at this value in [m/s] while an obstacle the ANM
        perceives is within ``near_distance``.
    near_distance : float
        Distance in [m] for ``speed_limit_near_obstacles``, from the platform's reference
        point (the pose's x, y) to the nearest perceived point.
    switch_on_requires_neutral : bool
        The supervisor starts latched (ISO 7176-14: no motion at switch-on until the stick
        has been in neutral); False skips that check (for recorded or modelled inputs that
        start deflected; not for a real joystick).
    stale_requires_neutral : bool
        After a stale joystick, motion resumes only once a fresh sample is in neutral (the
        stale fault latches like an invalid one); False: it resumes as soon as the samples
        are fresh again.
    empty_scan_is_fault : bool
        Whether a scan with no return at all (every beam ``+inf``) is the ``scan_empty``
        fault. False by default: REP 117 makes +inf a valid reading (nothing within
        ``range_max``), which is what a laser in open space reads, e.g. just past a doorway.
        A scan with no beams at all is always the fault.
    max_invalid_fraction : float
        A scan in which at least this fraction of the beams is invalid (NaN, negative or
        below ``range_min``) is the ``scan_invalid`` fault (1: only an all-invalid scan).
    blocked_range : float
        Radius in [m] of the outer ring of returns of the scan that replaces an empty or
        invalid one (:func:`~mpcshare.safety.supervisor.blocked_scan`).
    rest_speed : float
        The platform is at rest when |v| < rest_speed in [m/s] and |omega| < rest_speed in
        [rad/s].
    protective_stop : bool
        Refuse any command whose period and subsequent full stop would bring the footprint
        within ``protective_margin`` of a point the laser has seen, and brake instead
        (:mod:`mpcshare.safety.protective`). Beyond the paper, so off by default: the
        paper's figures reproduce its scheme without it. Turn it on for anything that
        should not touch what it sees (the fault study runs both).
    protective_margin : float
        Clearance in [m] the protective stop keeps (ours: 0.02 m, the order of the laser's
        noise and of the path's sampling; a platform already closer may not get closer).
    protective_memory : float
        The protective stop forgets a return once the platform is this far from it, in [m]
        (ours: 1.5 m; the laser sees 180 degrees ahead, and a turn swings the footprint
        through what it has passed; returns are remembered only if they came within the
        stop's reach, about 0.6 m).
    protective_support : float
        0 (default): every return is remembered; above 0 [m], only those with another
        return within this distance, in the scan or the previous one (a real laser's lone
        mixed pixels and outliers are checked in their step, not kept:
        :class:`~mpcshare.safety.protective.ProtectiveField`'s ``support``).
    protective_clear_close : bool
        False (default): a return within 5 cm of the footprint is remembered while it is
        within ``protective_memory``; True: also forgotten once a later scan reads free
        space beyond it (``ProtectiveField``'s ``clear_close``).
    protective_lone : {"check", "drop"}
        A return ``protective_support`` finds alone: checked in its own step ("check", the
        default) or left out of the check too ("drop"): ``ProtectiveField``'s ``lone``.
    """

    __pydantic_config__ = ConfigDict(extra="forbid")
    joystick_timeout: Pos = 0.2
    scan_timeout_periods: Pos = 2.0
    neutral: Annotated[float, Field(ge=0, lt=1)] = 0.05
    stop_after: Pos = 1.0
    speed_limit_near_obstacles: Pos | None = None
    near_distance: Pos = 1.0
    switch_on_requires_neutral: bool = True
    stale_requires_neutral: bool = True
    empty_scan_is_fault: bool = False
    max_invalid_fraction: Annotated[float, Field(gt=0, le=1)] = 1.0
    blocked_range: Pos = 1.0
    rest_speed: Pos = 1e-3
    protective_stop: bool = False
    protective_margin: NonNeg = 0.02
    protective_memory: NonNeg = 1.5
    protective_support: NonNeg = 0.0
    protective_clear_close: bool = False
    protective_lone: Literal["check", "drop"] = "check"
