"""Parameters of the simulated laser range finder."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Annotated, Literal

from pydantic import ConfigDict, Field

#: Largest |coordinate| or length in [m] a scenario may give (start, goal, obstacles, maps,
#: route points, sizes): beyond, float rounding eats the centimetres that collisions are
#: decided by, and products of two lengths overflow long before 1e300.
MAX_COORDINATE = 1e5

#: Widest field of view in [rad]: one full turn.
MAX_FIELD_OF_VIEW = 2 * math.pi

#: Most beams of one scan (explicit lists and counts): 1e-3 rad apart over one turn.
MAX_BEAMS = 6284


@dataclass(frozen=True)
class LaserParams:
    """A planar laser scanner; the defaults are the SICK LMS200 (the paper's sensor).

    Attributes
    ----------
    angle_min, angle_max : float
        First and last beam angle in the platform frame in [rad] (LMS200: -90 and +90 deg);
        each in [-2 pi, 2 pi], ``angle_min < angle_max``, at most one turn apart
        (:data:`MAX_FIELD_OF_VIEW`), so a scan has at most ~6300 beams.
    angle_increment : float
        Beam spacing in [rad] (LMS200: 0.5 deg, 361 beams).
    range_min, range_max : float
        Valid range in [m] (LMS200: 8.191 m in its 8 m mode).
    noise_std : float
        Standard deviation of Gaussian range noise in [m]; 0 for none.
    height : float
        Height of the scan plane above the ground in [m] (our choice: 0.35 m).
    mount_x : float
        Forward offset of the scanner from the platform's reference point in [m].

    The artefacts of a real scanner (:mod:`mpcshare.world.laser_model`; beyond the paper).
    Every default keeps the idealised LMS200 above, and draws nothing more from the laser's
    random stream, so that runs with them are the runs of before:

    beams : int
        Number of beams spread evenly from ``angle_min`` to ``angle_max`` (both included);
        0 (default): as many as ``angle_increment`` gives.
    angles : tuple of float
        An explicit, strictly increasing list of beam angles in [rad] (at most one turn);
        empty (default): the even layout. Overrides ``angle_*`` and ``beams``.
    quantum : float
        Range quantisation step in [m] (a SICK LMS in cm mode: 0.01); 0: continuous.
    tail_fraction : float
        Probability that a reading carries heavy-tailed noise, in [0, 1].
    tail_std : float
        Standard deviation in [m] of that extra Gaussian component (added to the core
        ``noise_std`` noise): a contaminated normal.
    no_return : "inf", "nan" or float
        How a beam without a return within ``range_max`` is reported: ``"inf"`` (REP 117's
        +inf, default), ``"nan"``, or a driver's code in [m] outside [range_min, range_max]
        (0, or e.g. 81.83: what a layer must read as "no valid reading").
    nan_fraction : float
        Probability that a beam with a return reads NaN (an invalid measurement).
    dropout : float
        Probability that a beam with a return reads as no return (``no_return``).
    dropout_burst : float
        Mean length in beams of a run of dropouts along the scan (a two-state Markov chain
        whose stationary fraction is ``dropout``); at most ``1 / (1 - dropout)`` (the
        default, 1): independent beams.
    dark_dropout, glass_dropout : float
        Probability that a beam whose return is on an obstacle with ``laser_return = "dark"``
        (low reflectance: the beam reads no return) or ``"glass"`` (transparent: it reads
        the surface behind) is lost to it (our choices: 0.5, 0.9); obstacles are
        ``"diffuse"`` by default.
    mixed_pixel : float
        Probability that a range discontinuity of more than ``mixed_jump`` [m] between two
        neighbouring beams gives a mixed pixel: one of the two beams reads a range uniformly
        between the near and the far surface.
    mixed_jump : float
        Smallest discontinuity in [m] that can make a mixed pixel (our choice: 0.3 m, the
        edge of :mod:`mpcshare.world.scanstats`; neighbouring beams on an oblique wall can
        differ by several cm without any edge between them).
    time_jitter : float
        Standard deviation in [s] of the interval between consecutive scans; each scan is
        taken a half-normal age before the step's time (never after it) at the pose the
        platform had then, and stamped with that time.
    preset : str
        The preset these values came from (a built-in name or a TOML file, read when the
        scenario is loaded, :mod:`mpcshare.world.laser_presets`); keys the scenario sets
        itself take precedence. "" (default): none.
    """

    __pydantic_config__ = ConfigDict(extra="forbid")
    angle_min: Annotated[float, Field(ge=-MAX_FIELD_OF_VIEW, le=MAX_FIELD_OF_VIEW)] = -math.pi / 2
    angle_max: Annotated[float, Field(ge=-MAX_FIELD_OF_VIEW, le=MAX_FIELD_OF_VIEW)] = math.pi / 2
    # >= 1e-3 rad (at most ~6300 beams): finer would make one scan cost seconds.
    angle_increment: Annotated[float, Field(ge=1e-3)] = math.radians(0.5)
    range_min: Annotated[float, Field(ge=0)] = 0.05
    range_max: Annotated[float, Field(gt=0)] = 8.191
    noise_std: Annotated[float, Field(ge=0)] = 0.005
    height: Annotated[float, Field(gt=0)] = 0.35
    mount_x: Annotated[float, Field(ge=-10, le=10)] = 0.2
    beams: Annotated[int, Field(ge=0, le=MAX_BEAMS)] = 0
    angles: Annotated[tuple[float, ...], Field(max_length=MAX_BEAMS)] = ()
    quantum: Annotated[float, Field(ge=0, le=1)] = 0.0
    tail_fraction: Annotated[float, Field(ge=0, le=1)] = 0.0
    tail_std: Annotated[float, Field(ge=0, le=10)] = 0.0
    no_return: Literal["inf", "nan"] | float = "inf"
    nan_fraction: Annotated[float, Field(ge=0, le=1)] = 0.0
    dropout: Annotated[float, Field(ge=0, lt=1)] = 0.0
    dropout_burst: Annotated[float, Field(ge=1, le=MAX_BEAMS)] = 1.0
    dark_dropout: Annotated[float, Field(ge=0, le=1)] = 0.5
    glass_dropout: Annotated[float, Field(ge=0, le=1)] = 0.9
    mixed_pixel: Annotated[float, Field(ge=0, le=1)] = 0.0
    mixed_jump: Annotated[float, Field(gt=0)] = 0.3
    time_jitter: Annotated[float, Field(ge=0, le=1)] = 0.0
    preset: Annotated[str, Field(max_length=4096)] = ""

    def __post_init__(self) -> None:
        if not self.angle_min < self.angle_max:
            raise ValueError(f"angle_max: must be above angle_min ({self.angle_min} rad), "
                             f"got {self.angle_max}")
        if self.angle_max - self.angle_min > MAX_FIELD_OF_VIEW + 1e-9:
            raise ValueError("angle_max: the field of view angle_max - angle_min is at most "
                             f"2 pi rad (one turn), got {self.angle_max - self.angle_min:g}")
        if not self.range_min < self.range_max:
            raise ValueError(f"range_max: must be above range_min ({self.range_min} m)")
        if self.range_max > MAX_COORDINATE:
            raise ValueError(f"range_max: at most {MAX_COORDINATE:g} m, got {self.range_max}")
        if self.beams == 1:
            raise ValueError("beams: at least 2 (or 0: from angle_increment)")
        if self.beams and (self.angle_max - self.angle_min) / (self.beams - 1) < 1e-3:
            raise ValueError(f"beams: at most one beam per 1e-3 rad, got {self.beams}")
        a = self.angles
        if a:
            if len(a) < 2 or any(not b > c for b, c in zip(a[1:], a[:-1], strict=False)):
                raise ValueError("angles: at least two, strictly increasing")
            if any(abs(v) > MAX_FIELD_OF_VIEW for v in a) \
                    or a[-1] - a[0] > MAX_FIELD_OF_VIEW + 1e-9:
                raise ValueError("angles: within [-2 pi, 2 pi] and at most one turn apart")
        c = self.no_return
        if not isinstance(c, str) and (
                not math.isfinite(c) or self.range_min <= c <= self.range_max):
            raise ValueError(f"no_return: a code must lie outside [range_min, range_max] "
                             f"= [{self.range_min}, {self.range_max}] m (else it reads as a "
                             f"return), got {c}")
