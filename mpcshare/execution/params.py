"""Parameters of the execution layer: the platform (plant) and its position controller."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, Literal

from pydantic import ConfigDict, Field

from mpcshare.param_types import NonNeg, Pos


@dataclass(frozen=True)
class PlatformParams:
    """A differential-drive (unicycle) platform with a rectangular footprint.

    Defaults are the paper's ATRV-Mini: 0.55 m wide (sec. 4.1); the length is not in the
    paper and is our choice (0.65 m, the ATRV-Mini's datasheet order of size).

    Attributes
    ----------
    width : float
        Footprint width in [m].
    length : float
        Footprint length in [m], centred on the wheel axle's midpoint.
    v_max : float
        Speed limit |v| in [m/s].
    omega_max : float
        Turn-rate limit |omega| in [rad/s].
    a_max : float
        Linear acceleration limit in [m/s^2].
    alpha_max : float
        Angular acceleration limit in [rad/s^2].
    fall_check : {"centre", "wheels"}
        What must be over a hole for a fall: any wheel contact point ("wheels", the
        default: a wheelchair tips when one wheel drops), or only the footprint centre
        ("centre", lenient). See :class:`mpcshare.execution.plant.Unicycle`.
    wheel_base : float
        Longitudinal distance between the front and rear wheel contact points in [m]
        (ours: 0.45 m, i.e. 0.10 m in from the footprint's front and rear); <= length.
    wheel_track : float
        Lateral distance between the left and right wheel contact points in [m]
        (ours: 0.45 m, i.e. 0.05 m in from the footprint's sides); <= width.
    """

    __pydantic_config__ = ConfigDict(extra="forbid")
    width: Pos = 0.55
    length: Pos = 0.65
    v_max: Pos = 0.5
    omega_max: Pos = 1.2
    a_max: Pos = 1.0
    alpha_max: Pos = 4.0
    fall_check: Literal["centre", "wheels"] = "wheels"
    wheel_base: Pos = 0.45
    wheel_track: Pos = 0.45

    def __post_init__(self) -> None:
        if self.wheel_base > self.length:
            raise ValueError("wheel_base: must not exceed length")
        if self.wheel_track > self.width:
            raise ValueError("wheel_track: must not exceed width")


@dataclass(frozen=True)
class ControllerParams:
    """Position controller of the execution layer: Kanayama tracking, polar fallback.

    See :mod:`mpcshare.execution.controller` for the laws and when each one drives.

    Attributes
    ----------
    k_x, k_y, k_theta : float
        Gains of the Kanayama et al. (1990) tracking law v = v_r cos(e_theta) + k_x e_x,
        omega = omega_r + v_r k_y e_y + |v_r| k_theta sin(e_theta), in [1/s], [1/m^2],
        [1/m] (k_theta = 2 sqrt(k_y) is Kanayama's critical damping: 8.9 for k_y = 20).
    substeps : int
        Inner-loop substeps per control period T (10: a 100 Hz loop at T = 0.1 s).
    k_rho, k_alpha : float
        Gains of the polar law toward a point in [1/s]:
        v = k_rho rho max(0, cos(alpha) - cos(drive_angle)) / (1 - cos(drive_angle)),
        omega = k_alpha alpha + v sin(alpha) / rho (after Aicardi et al. 1995, without
        their goal-heading term): the bearing alpha decays as exp(-k_alpha t) and the
        distance rho never grows.
    drive_angle : float
        In [rad]. The polar law turns on the spot while the point's bearing exceeds this,
        and only then drives toward it (0.5 rad: a short, straight path to the point).
    lateral_angle : float
        In [rad]. The polar law drives a period when the set point lies further than this
        angle off the chord of the arc the tracking law would follow (its sideways offset
        from that arc exceeds tan(lateral_angle) times its progress along it): a unicycle
        cannot absorb such a sideways step by steering on the way.
    max_tracking_turn : float
        In [rad]. The polar law also drives when the set point's heading change exceeds
        this (and its position is beyond ``position_tolerance``): first reach the point,
        then turn on the spot.
    position_tolerance : float
        In [m]. Set points nearer than this to the current position never trigger the
        polar law (a unicycle cannot remove a few millimetres sideways without a
        manoeuvre); the tracking law still turns to the set point's heading.
    """

    __pydantic_config__ = ConfigDict(extra="forbid")
    k_x: Pos = 4.0
    k_y: Pos = 20.0
    k_theta: Pos = 8.0
    substeps: Annotated[int, Field(ge=1, le=1000)] = 10
    k_rho: Pos = 3.0
    k_alpha: Pos = 6.0
    drive_angle: Annotated[float, Field(gt=0, lt=1.5707963267948966)] = 0.5
    lateral_angle: Annotated[float, Field(gt=0, lt=1.5707963267948966)] = 0.7853981633974483
    max_tracking_turn: Pos = 1.0471975511965976
    position_tolerance: NonNeg = 0.005
