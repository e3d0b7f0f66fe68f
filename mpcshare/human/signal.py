"""From a joystick sample to the human's control signal U_h (DESIGN.md, deliberative layer).

``joystick_to_command`` scales a deflection to ``(v, omega)``; ``arc_increment`` integrates
``(v, omega)`` exactly along the unicycle arc over one period T: the increment U_h(k) the
human's command alone would give.
"""

from __future__ import annotations

import math

import numpy as np

from mpcshare.execution.params import PlatformParams
from mpcshare.execution.plant import arc_displacement
from mpcshare.human.sources import HumanInput

__all__ = ["apply_deadzone", "arc_increment", "joystick_to_command"]


def apply_deadzone(a: float, width: float) -> float:
    """A scaled joystick deadzone on one axis.

    Deflections with ``|a| <= width`` give 0; beyond, the output rises continuously from 0
    to 1 at full deflection: ``sign(a) (|a| - width) / (1 - width)``.

    Parameters
    ----------
    a : float
        Deflection in [-1, 1].
    width : float
        Deadzone as a fraction of full deflection, in [0, 1).
    """
    m = abs(a)
    if m <= width:
        return 0.0
    return math.copysign((m - width) / (1.0 - width), a)


def joystick_to_command(inp: HumanInput, platform: PlatformParams) -> tuple[float, float]:
    """The platform command of a joystick sample.

    The deadzone belongs to the source (model or device); here the deflection, clipped to
    [-1, 1], is scaled to the platform's limits. An invalid or non-finite sample is a zero
    command.

    Parameters
    ----------
    inp : HumanInput
        The sample.
    platform : PlatformParams
        Gives ``v_max`` [m/s] and ``omega_max`` [rad/s].

    Returns
    -------
    (v, omega) : tuple of float
        Forward speed in [m/s] and turn rate in [rad/s].
    """
    v, w = inp.v_axis, inp.omega_axis
    if not (inp.valid and math.isfinite(v) and math.isfinite(w)):
        return 0.0, 0.0
    v = min(1.0, max(-1.0, float(v)))
    w = min(1.0, max(-1.0, float(w)))
    return v * platform.v_max, w * platform.omega_max


def arc_increment(theta: float, v: float, omega: float, T: float) -> np.ndarray:
    """The pose increment U_h of a unicycle holding ``(v, omega)`` for ``T`` [s].

    :func:`~mpcshare.execution.plant.arc_displacement` (exact along the arc, the straight
    step its ``omega -> 0`` limit) from the heading ``theta`` [rad], the speed ``v`` [m/s]
    and the turn rate ``omega`` [rad/s], as a (3,) array ``[dx, dy, dtheta]`` in the world
    frame in [m, m, rad].
    """
    return np.array(arc_displacement(float(theta), float(v), float(omega), float(T)))
