"""The autonomous navigation module (paper sec. 3.1.1, fig. 2).

At each step the ANM updates its certainty grid with the laser scan, lets VFH (or VFH+)
pick the free direction theta_c nearest a target direction, and turns it into a control
signal with the human's step length, "a method that will allow the human agent to move
and stop the platform at will":

    U_c = [s cos theta_c, s sin theta_c, wrap(theta_c - theta)],  s = |U_h[0:2]|,

so that X_c(k+1) lies on the VFH direction at the distance from X(k) that X_h(k+1) is.
Alone (no human signal), s = v_nominal T. No free direction: U_c = 0 (stop).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mpcshare._angles import wrap_angle
from mpcshare.deliberative.params import ANMParams
from mpcshare.deliberative.vfh import VFH, VFHResult
from mpcshare.execution.params import PlatformParams
from mpcshare.world.scan import LaserScan


@dataclass(slots=True)
class ANMOutput:
    """One ANM step (a record: read it only).

    Attributes
    ----------
    theta_c : float
        VFH direction in [rad], wrapped; NaN when blocked.
    blocked : bool
        VFH found no free direction (then U_c = 0).
    u_c : (3,) float
        ANM increment U_c(k) in [m, m, rad].
    s : float
        Step length |U_c[0:2]| asked for in [m] (the human's, or v_nominal T alone).
    target_direction : float
        The direction VFH aimed at in [rad].
    turning_radius : float
        VFH+ trajectory-circle radius s / (T omega_max) in [m].
    vfh : VFHResult
        The decision with its histograms.
    points : (k, 2) float
        The scan's valid hit points in the world in [m] (what the ANM perceives now).
    """

    theta_c: float
    blocked: bool
    u_c: np.ndarray
    s: float
    target_direction: float
    turning_radius: float
    vfh: VFHResult
    points: np.ndarray


class AutonomousNavigationModule:
    """VFH-based obstacle avoidance that yields U_c (paper sec. 3.1.1).

    Parameters
    ----------
    params : ANMParams
        Nominal speed, target mode and the VFH parameters.
    platform : PlatformParams
        For omega_max (the VFH+ turning radius v / omega_max).
    T : float
        Control period in [s].
    """

    def __init__(self, params: ANMParams, platform: PlatformParams, T: float) -> None:
        if not (math.isfinite(T) and T > 0):
            raise ValueError(f"T: must be finite and > 0, got {T!r}")
        self.params = params
        self.platform = platform
        self.T = float(T)
        self.vfh = VFH(params.vfh)

    def reset(self) -> None:
        """Forget the map and the VFH+ memory (hysteresis, previous direction)."""
        self.vfh.reset()

    def step(
        self,
        scan: LaserScan,
        pose,
        target_direction: float,
        u_h=None,
        human_direction: float | None = None,
    ) -> ANMOutput:
        """One ANM step (a record: read it only).

        Parameters
        ----------
        scan : LaserScan
            The current scan (its ``pose`` is the scanner's in the world).
        pose : (3,) float
            Platform pose X(k) = (x, y, theta) in [m, m, rad].
        target_direction : float
            World direction VFH aims at in [rad] (the caller's choice: the destination's
            bearing alone, the human's direction of motion or the destination in
            collaboration, see ``ANMParams.target``).
        u_h : (3,) float or None
            The human's increment U_h(k); its step length sets s. None: the ANM is alone,
            s = v_nominal T.
        human_direction : float or None
            The human's commanded direction in [rad] for VFH+'s mu_h term.

        Returns
        -------
        ANMOutput
        """
        if u_h is None:
            s = self.params.v_nominal * self.T
        else:
            uh = np.asarray(u_h, dtype=float).reshape(3)
            s = math.hypot(uh[0], uh[1])
        rate = self.T * self.platform.omega_max  # underflows to 0 for a denormal omega_max
        r_turn = s / rate if rate > 0.0 else math.inf
        points = self.vfh.update(scan, pose)
        res = self.vfh.direction(pose, target_direction, human_direction, r_turn)
        if res.blocked:
            u_c = np.zeros(3)
            theta_c = math.nan
        else:
            theta_c = res.direction
            u_c = np.array(
                [
                    s * math.cos(theta_c),
                    s * math.sin(theta_c),
                    wrap_angle(theta_c - float(pose[2])),
                ]
            )
        return ANMOutput(
            theta_c, res.blocked, u_c, s, float(target_direction), r_turn, res, points
        )
