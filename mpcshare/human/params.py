"""Parameters of the human agent model (route following, reaction, tremor, lapses, delay)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Annotated

from pydantic import ConfigDict, Field

from mpcshare.param_types import NonNeg, Pos


@dataclass(frozen=True)
class HumanParams:
    """A human at the joystick who follows a route of waypoints.

    Attributes
    ----------
    route : list of (x, y)
        Waypoints in [m], driven in order with a pursuit law; the last is the human's goal.
        The route is the human's own plan: it goes round what the human perceives.
    speed : float
        Nominal forward speed in [m/s] (mapped to a joystick deflection).
    lookahead : float
        Pursuit look-ahead distance in [m].
    waypoint_tolerance : float
        Distance in [m] at which a waypoint (but the last) counts as passed.
    stop_tolerance : float
        Distance in [m] to the last waypoint at which the person has arrived and lets go
        of the stick for good (no tremor on a released stick).
    deadzone : float
        Joystick deadzone, as a fraction of full deflection.
    tremor_amplitude : float
        RMS of the tremor on each joystick axis, as a fraction of full deflection.
    tremor_band : (float, float)
        Tremor band in [Hz] (physiological/essential tremor: 4-8 Hz), 0 < low < high.
    tremor_order : int
        Butterworth order N of the tremor's band-pass (order 2N); 4 puts about 90 % of
        the tremor's power inside the band.
    lapse_rate : float
        Attention lapses per second (Poisson); the stick is frozen during a lapse.
    lapse_duration : float
        Mean lapse duration in [s] (exponential).
    reaction_delay : float
        Delay between perception and the joystick in [s], rounded to whole periods T.
    switch_on_delay : float
        Time after switch-on (t = 0) before the person takes the stick, in [s]; until then
        it rests in neutral. A wheelchair's controller refuses a stick deflected at switch-on
        (ISO 7176-14), so a person who grabbed it at once would not move at all.
    dangers : list of polygons
        Dangers the person watches for, each a list of (x, y) vertices in [m], as the person
        perceives them (e.g. a hole's outline; they may misjudge it). The model has no
        access to the world: a scenario states here what the person reacts to. Used only
        when ``avoid_distance > 0``.
    avoid_distance : float
        How far along the platform's path, as the person extrapolates it from the motion
        they see, they watch for a danger, in [m] of travel. 0 (the default): the person
        does not react, the route is the whole plan.
    avoid_turn : float
        The turn deflection (a fraction of full, so ``avoid_turn * omega_max`` [rad/s]) with
        which the person steers away from a danger on the path, in (0, 1].
    avoid_margin : float
        Lateral margin in [m] the person adds to each side of the platform's footprint when
        judging whether a danger is on the path.

    See :class:`mpcshare.human.model.HumanModel` for how these combine.
    """

    __pydantic_config__ = ConfigDict(extra="forbid")
    route: list[tuple[float, float]] = field(default_factory=list)
    speed: Pos = 0.3
    lookahead: Pos = 0.5
    waypoint_tolerance: Pos = 0.3
    stop_tolerance: Pos = 0.1
    deadzone: Annotated[float, Field(ge=0, lt=1)] = 0.05
    tremor_amplitude: NonNeg = 0.0
    tremor_band: tuple[float, float] = (4.0, 8.0)
    tremor_order: Annotated[int, Field(ge=1, le=8)] = 4
    lapse_rate: NonNeg = 0.0
    lapse_duration: NonNeg = 0.5
    reaction_delay: Annotated[float, Field(ge=0, le=10)] = 0.0  # [s]; a buffer of delay/T
    switch_on_delay: NonNeg = 0.2
    dangers: list[Annotated[list[tuple[float, float]], Field(min_length=3)]] = field(
        default_factory=list)
    avoid_distance: NonNeg = 0.0
    avoid_turn: Annotated[float, Field(gt=0, le=1)] = 1.0
    avoid_margin: NonNeg = 0.05

    def __post_init__(self) -> None:
        lo, hi = self.tremor_band
        if not 0.0 < lo < hi:
            raise ValueError(f"tremor_band: need 0 < low < high in [Hz], got {self.tremor_band}")
