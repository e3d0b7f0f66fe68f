"""Parameters of the simulated laser range finder."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Annotated

from pydantic import ConfigDict, Field

#: Largest |coordinate| or length in [m] a scenario may give (start, goal, obstacles, maps,
#: route points, sizes): beyond, float rounding eats the centimetres that collisions are
#: decided by, and products of two lengths overflow long before 1e300.
MAX_COORDINATE = 1e5

#: Widest field of view in [rad]: one full turn.
MAX_FIELD_OF_VIEW = 2 * math.pi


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
