"""Parameters of a simulated run that belong to no single layer."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated

from pydantic import ConfigDict, Field

from mpcshare.param_types import Pos

#: Longest run in [s] (an hour of driving).
MAX_T = 3600.0
#: Most control periods of one run (``t_max / T``): each is one trace record.
MAX_STEPS = 200_000


@dataclass(frozen=True)
class SimParams:
    """Timing and termination of one run.

    Attributes
    ----------
    T : float
        Control period in [s] (the paper's step k). Not given in the paper; 0.1 s.
        At least 1 ms.
    t_max : float
        Timeout in [s]; at most :data:`MAX_T` (an hour) and :data:`MAX_STEPS` periods, so a
        run's records fit in memory.
    goal_tolerance : float
        Distance to the goal's (x, y) that counts as reached, in [m].
    """

    __pydantic_config__ = ConfigDict(extra="forbid")
    T: Annotated[float, Field(ge=1e-3, le=10)] = 0.1  # >= 1 ms: a real controller's floor
    t_max: Annotated[float, Field(gt=0, le=MAX_T)] = 120.0
    goal_tolerance: Pos = 0.25

    def __post_init__(self) -> None:
        if self.t_max / self.T > MAX_STEPS:
            raise ValueError(f"t_max: at most {MAX_STEPS} periods of T = {self.T} s "
                             f"({MAX_STEPS * self.T:g} s), got {self.t_max} s")
