"""The deliberative layer's one step: the ANM and the mediator together (paper sec. 3.1)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mpcshare.deliberative.anm import ANMOutput, AutonomousNavigationModule
from mpcshare.deliberative.mediator import NO_MOTION, Mediator, MediatorOutput
from mpcshare.deliberative.params import ANMParams, MediatorParams
from mpcshare.execution.params import PlatformParams
from mpcshare.execution.plant import sinc
from mpcshare.modes import MODES
from mpcshare.world.scan import LaserScan


@dataclass(slots=True)
class DeliberativeOutput:
    """One deliberative step, everything a record needs (read it only).

    Attributes
    ----------
    u_c : (3,) float
        ANM increment U_c(k) in [m, m, rad].
    theta_c : float
        VFH direction in [rad] (NaN when blocked).
    blocked : bool
        The ANM found no free direction.
    p_h, p_c : float
        Non-collision indices of U_h and U_c (eqs. 3-4).
    d_h, d_c : float
        Their free distances in [m].
    alpha : float
        The ANM's weight actually applied: eq. 5 in ``"collaborative"`` mode, 0 in
        ``"human"``, 1 in ``"anm"``.
    phase : str
        ``"supervision"`` or ``"correction"``. Collaborative: the arbitration's phase.
        ``"human"``: the phase eq. 5 would have chosen from P_h (a record of where the
        mediator would have stepped in; the applied alpha is 0). ``"anm"``:
        ``"correction"``, since the ANM's signal is applied in full (alpha = 1).
    u_m : (3,) float
        Mediated increment in [m, m, rad]; X_m(k+1) = X(k) + u_m.
    mode : str
        ``"collaborative"``, ``"human"`` or ``"anm"``.
    target_direction : float
        The direction the ANM aimed at in [rad].
    anm : ANMOutput
        The ANM's step (with its VFH histograms).
    mediator : MediatorOutput
        The mediator's step (its alpha and u_m are eq. 5's, whatever the mode).
    """

    u_c: np.ndarray
    theta_c: float
    blocked: bool
    p_h: float
    p_c: float
    d_h: float
    d_c: float
    alpha: float
    phase: str
    u_m: np.ndarray
    mode: str
    target_direction: float
    anm: ANMOutput
    mediator: MediatorOutput


class DeliberativeLayer:
    """The ANM and the mediator behind one ``step``.

    Parameters
    ----------
    anm : ANMParams
        The autonomous navigation module's parameters.
    mediator : MediatorParams
        The arbitration's parameters.
    platform : PlatformParams
        Footprint and omega_max.
    T : float
        Control period in [s].

    Notes
    -----
    What the ANM perceives, for the free distances d_h and d_c, is the current scan's
    hit points: exact to the laser's noise, where the certainty grid would blur them by
    half a cell (0.05 m, most of the doorway's 0.05 m clearance per side). The price is
    the laser's field of view: the scanner does not see behind itself, so a motion
    backwards is not checked (d = lookahead there).
    """

    def __init__(
        self,
        anm: ANMParams,
        mediator: MediatorParams,
        platform: PlatformParams,
        T: float,
    ) -> None:
        self.anm = AutonomousNavigationModule(anm, platform, T)
        self.mediator = Mediator(mediator, platform)
        self.params = anm
        self.T = float(T)

    def stick_direction(self, theta: float, u_h) -> float:
        """The direction the human's stick points to, from U_h (``human_direction="stick"``).

        Parameters
        ----------
        theta : float
            Heading in [rad] at the start of the step.
        u_h : (3,) float
            The human's increment, an arc of (v_h, omega_h) over T, in [m, m, rad].

        Returns
        -------
        float
            theta + atan2(omega_h / omega_max, v_h / v_max) in [rad] (not wrapped), where
            omega_h = U_h[2] / T and v_h = chord / (T sinc(omega_h T / 2)), signed by the
            chord's side of the heading (negative backwards).
        """
        uh = np.asarray(u_h, dtype=float).reshape(3)
        T = self.T
        chord = math.hypot(uh[0], uh[1])
        half = 0.5 * float(uh[2])
        forward = uh[0] * math.cos(theta + half) + uh[1] * math.sin(theta + half)
        v = math.copysign(chord / (T * sinc(half)), forward)
        w = float(uh[2]) / T
        pl = self.anm.platform
        return float(theta) + math.atan2(w / pl.omega_max, v / pl.v_max)

    def reset(self) -> None:
        """Forget the ANM's map and memory."""
        self.anm.reset()
        self.mediator.reset()

    def step(
        self,
        scan: LaserScan,
        pose,
        u_h,
        goal,
        mode: str = "collaborative",
    ) -> DeliberativeOutput:
        """One deliberative step.

        Parameters
        ----------
        scan : LaserScan
            The current scan.
        pose : (3,) float
            Platform pose X(k) in [m, m, rad].
        u_h : (3,) float or None
            The human's increment U_h(k) (may be None only in ``"anm"`` mode).
        goal : (2,) or (3,) float
            The destination; its bearing is the ANM's target when it drives alone, or in
            collaboration with ``ANMParams.target == "destination"``.
        mode : {"collaborative", "human", "anm"}
            ``"collaborative"``: U_m by eq. 5. ``"human"``: U_m = U_h (alpha = 0), the
            indices still computed for the record. ``"anm"``: the ANM alone toward the
            goal at v_nominal, U_m = U_c (alpha = 1).

        Returns
        -------
        DeliberativeOutput
        """
        if mode not in MODES:
            raise ValueError(f"mode: must be one of {MODES}, got {mode!r}")
        x = np.asarray(pose, dtype=float).reshape(3)
        g = np.asarray(goal, dtype=float).reshape(-1)
        goal_bearing = math.atan2(g[1] - x[1], g[0] - x[0])
        if u_h is None:
            if mode != "anm":
                raise ValueError(f"u_h: required in mode {mode!r}")
            uh = None
        else:
            uh = np.asarray(u_h, dtype=float).reshape(3)
            # count_nonzero for .all(): the same test, without the method's overhead.
            if np.count_nonzero(np.isfinite(uh)) != 3:
                raise ValueError(f"u_h: must be finite, got {u_h!r}")
        human_dir = None
        if uh is not None and math.hypot(uh[0], uh[1]) >= NO_MOTION:
            human_dir = math.atan2(uh[1], uh[0])
        steer_dir = human_dir
        if human_dir is not None and self.params.human_direction == "stick":
            steer_dir = self.stick_direction(x[2], uh)

        if mode == "anm":
            target = goal_bearing
            out = self.anm.step(scan, x, target, u_h=None, human_direction=None)
        else:
            if self.params.target == "destination":
                target = goal_bearing
            elif human_dir is not None:
                target = human_dir
            else:  # the human turns in place or stands: aim where they turn to
                target = float(x[2] + uh[2])
            out = self.anm.step(scan, x, target, u_h=uh, human_direction=steer_dir)

        med = self.mediator.step(x, uh if uh is not None else np.zeros(3), out.u_c, out.points)
        if mode == "collaborative":
            alpha, u_m = med.alpha, med.u_m
        elif mode == "human":
            alpha, u_m = 0.0, uh.copy()
        else:
            alpha, u_m = 1.0, out.u_c.copy()
        phase = "correction" if mode == "anm" else med.phase
        return DeliberativeOutput(
            u_c=out.u_c,
            theta_c=out.theta_c,
            blocked=out.blocked,
            p_h=med.p_h,
            p_c=med.p_c,
            d_h=med.d_h,
            d_c=med.d_c,
            alpha=alpha,
            phase=phase,
            u_m=u_m,
            mode=mode,
            target_direction=float(target),
            anm=out,
            mediator=med,
        )
