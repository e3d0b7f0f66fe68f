"""Position controller of the execution layer (paper sec. 3.3).

Each control period T the layer above hands over a set point ``X_s = X(k) + U(k)`` (eq. 11
assumes it is reached within T). An inner loop of ``substeps`` steps of ``h = T / substeps``
runs one of two laws with the plant (:mod:`mpcshare.execution.plant`).

Tracking law (Kanayama et al. 1990), the normal case
------------------------------------------------------
The reference is a moving pose ``X_r(t)``, t in [0, T], that starts at ``X(k)`` and ends at
``X_s``. With the set-point increment seen from the robot (heading change
``dtheta = wrap(theta_s - theta)``, chord direction ``phi = theta + dtheta / 2``):

    omega_r = dtheta / T
    v_r     = ((p_s - p) . e_phi) / (T sinc(dtheta / 2))

i.e. the unicycle arc with the set point's heading change whose end is nearest the set
point: for an increment that is itself an exact arc (the human's ``U_h`` alone) it is that
arc, and ``(v_r, omega_r)`` are the joystick's ``(v, omega)``. What the arc misses, the
sideways residual ``r`` (perpendicular to the chord), is added linearly in time,

    X_r(t) = X(k) + arc(v_r, omega_r, t) + (t / T) [r, 0],

so that ``X_r(T) = X_s``. The law, on the error in the robot frame
``e = R(theta)^T (X_r - X)``:

    v     = v_r cos(e_theta) + k_x e_x
    omega = omega_r + v_r k_y e_y + |v_r| k_theta sin(e_theta)

(``|v_r|`` in the last term keeps Kanayama's Lyapunov function decreasing when reversing,
``v_r < 0``; for ``v_r > 0`` it is the original law).

Polar law toward the point, the sideways fallback
------------------------------------------------
Kanayama's law cannot remove a sideways error when ``v_r = 0``: a set point straight to the
side would never be reached, however often it is re-issued. So a period is driven instead
by a polar law toward the set point's position when that position is further than
``position_tolerance`` and either lies off the tracking arc's chord by more than
``lateral_angle`` (sideways offset > tan(lateral_angle) x progress along the chord) or asks
for a heading change above ``max_tracking_turn``. With the distance ``rho`` and the
bearing ``alpha`` of the point from the heading (after Aicardi et al. 1995, without their
goal-heading term; Astolfi 1999 for the polar coordinates), and ``a_go = drive_angle``:

    v     = k_rho rho max(0, cos(alpha) - cos(a_go)) / (1 - cos(a_go))
    omega = k_alpha alpha + v sin(alpha) / rho

so that ``alpha' = -k_alpha alpha`` and ``rho' <= 0``: turn toward the point (on the spot
while ``|alpha| > a_go``), drive to it, never orbit. ``v`` is further limited so that the
bearing's drift ``|v sin(alpha)| / rho`` stays below ``omega_max / 2``: the turn toward the
point wins even when omega saturates. When the point is behind (``cos(alpha) < 0`` at the
period start) the law is applied to the reversed platform (heading + pi): it backs up
rather than turning round. Once the point is within ``position_tolerance`` the tracking
law turns the platform on the spot to the set point's heading, in later periods. A set
point 5 cm to the side is thus reached by turn, drive, turn (about 4.5 s with the default
limits).

Commands are saturated to the platform's speed limits before the plant, which then applies
the acceleration limits. All arithmetic in the inner loop is on Python floats.

The layer tracks a stream of set points and plans no stops: when the same point is
re-issued until it is reached, the platform, which lags behind the reference while it
accelerates, overshoots it by about the braking distance v^2 / (2 a_max) of the speed it
reached (3 cm ahead from rest: 1 cm; 0.1 rad on the spot: 0.056 rad), then settles.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from mpcshare.execution.params import ControllerParams, PlatformParams
from mpcshare.execution.plant import UnicycleState, _advance, sinc

__all__ = ["PositionController"]

_TAU = 2.0 * math.pi
#: A law: substep i's (v, omega) [m/s, rad/s] from the pose (x, y, theta) reached.
Command = Callable[[int, float, float, float], tuple[float, float]]


class PositionController:
    """Drives the plant toward a set point over one period T (see the module docstring).

    Parameters
    ----------
    platform : PlatformParams
        Limits of the plant (speeds, accelerations).
    params : ControllerParams
        Gains, substeps and the switching thresholds of the two laws.
    """

    def __init__(self, platform: PlatformParams, params: ControllerParams) -> None:
        self.platform = platform
        self.params = params
        self._tan_lat = math.tan(params.lateral_angle)

    def law_for(self, state: UnicycleState, setpoint: Any) -> str:
        """Which law drives a period from ``state`` to ``setpoint``: "tracking" or "polar"."""
        return self._plan(state, float(setpoint[0]), float(setpoint[1]),
                          float(setpoint[2]))[0]

    def _plan(self, state: UnicycleState, xs: float, ys: float,
              ths: float) -> tuple[str, float, float, float]:
        """Law, chord progress ``along`` [m], sideways residual ``lat`` [m], dtheta [rad]."""
        th0 = state.theta
        dx, dy = xs - state.x, ys - state.y
        dth = math.remainder(ths - th0, _TAU)
        phi = th0 + 0.5 * dth
        c, s = math.cos(phi), math.sin(phi)
        along = c * dx + s * dy
        lat = -s * dx + c * dy
        p = self.params
        polar = math.hypot(dx, dy) > p.position_tolerance and (
            abs(lat) > self._tan_lat * abs(along) or abs(dth) > p.max_tracking_turn)
        return ("polar" if polar else "tracking"), along, lat, dth

    def run(
        self, state: UnicycleState, setpoint: Any, T: float,
        trajectory: list[tuple[float, float, float, float, float]] | None = None,
    ) -> tuple[UnicycleState, float, float, str]:
        """Run the inner loop over one period.

        Parameters
        ----------
        state : UnicycleState
            Plant state at the start of the period.
        setpoint : array_like
            Target pose ``(x, y, theta)`` in [m, m, rad] to reach at the end of the period;
            the heading may be unwrapped (only ``wrap(theta_s - theta)`` is used).
        T : float
            Control period in [s], > 0.
        trajectory : list, optional
            If given, ``(x, y, theta, v, omega)`` after every substep is appended to it.

        Returns
        -------
        state : UnicycleState
            Plant state at the end of the period.
        v_mean, omega_mean : float
            Mean of the (speed-saturated) commands over the period in [m/s], [rad/s].
        law : str
            "tracking" or "polar".
        """
        xs, ys, ths = float(setpoint[0]), float(setpoint[1]), float(setpoint[2])
        if not (math.isfinite(xs) and math.isfinite(ys) and math.isfinite(ths)):
            raise ValueError(f"setpoint: must be finite, got {(xs, ys, ths)}")
        if not T > 0.0:
            raise ValueError(f"T: must be > 0, got {T}")
        law, along, lat, dth = self._plan(state, xs, ys, ths)
        n = self.params.substeps
        h = T / n
        if law == "tracking":
            command = self._tracking(state, along, lat, dth, T, h)
        else:
            command = self._polar(state, xs, ys)
        pl = self.platform
        dv, dw = pl.a_max * h, pl.alpha_max * h
        v_max, w_max = pl.v_max, pl.omega_max
        x, y, th, v, w = state.x, state.y, state.theta, state.v, state.omega
        v_sum = w_sum = 0.0
        for i in range(n):
            vc, wc = command(i, x, y, th)
            if vc > v_max:
                vc = v_max
            elif vc < -v_max:
                vc = -v_max
            if wc > w_max:
                wc = w_max
            elif wc < -w_max:
                wc = -w_max
            v_sum += vc
            w_sum += wc
            x, y, th, v, w = _advance(x, y, th, v, w, vc, wc, h, dv, dw, v_max, w_max)
            if trajectory is not None:
                trajectory.append((x, y, th, v, w))
        return UnicycleState(x, y, th, v, w), v_sum / n, w_sum / n, law

    def _tracking(self, state: UnicycleState, along: float, lat: float, dth: float,
                  T: float, h: float) -> Command:
        """Kanayama's law on the moving reference X_r(t): substep i's (v, omega)."""
        p = self.params
        half = 0.5 * dth
        v_r = along / (T * sinc(half))
        w_r = dth / T
        x0, y0, th0 = state.x, state.y, state.theta
        phi = th0 + half
        # Sideways residual of the arc's end, spread linearly over the period [m/s].
        rvx, rvy = -lat * math.sin(phi) / T, lat * math.cos(phi) / T
        kx, ky, kth = p.k_x, p.k_y, p.k_theta * abs(v_r)

        def command(i: int, x: float, y: float, th: float) -> tuple[float, float]:
            t = i * h
            hr = 0.5 * w_r * t
            chord = sinc(hr, v_r * t)
            a = th0 + hr
            th_r = th0 + w_r * t
            ex_w = x0 + chord * math.cos(a) + rvx * t - x
            ey_w = y0 + chord * math.sin(a) + rvy * t - y
            c, s = math.cos(th), math.sin(th)
            ex = c * ex_w + s * ey_w
            ey = -s * ex_w + c * ey_w
            eth = th_r - th
            return (v_r * math.cos(eth) + kx * ex,
                    w_r + v_r * ky * ey + kth * math.sin(eth))

        return command

    def _polar(self, state: UnicycleState, xs: float, ys: float) -> Command:
        """The polar law toward the set point's position: substep i's (v, omega)."""
        p = self.params
        alpha0 = math.atan2(ys - state.y, xs - state.x) - state.theta
        flip = math.pi if math.cos(alpha0) < 0.0 else 0.0
        sign = -1.0 if flip else 1.0
        krho, kal, tol = p.k_rho, p.k_alpha, p.position_tolerance
        half_wmax = 0.5 * self.platform.omega_max
        c_go = math.cos(p.drive_angle)
        go_scale = 1.0 / (1.0 - c_go)

        def command(i: int, x: float, y: float, th: float) -> tuple[float, float]:
            ex_w, ey_w = xs - x, ys - y
            rho = math.hypot(ex_w, ey_w)
            if rho <= tol:
                # At the point: close the remaining distance along the heading only;
                # the bearing of a point this near is meaningless.
                return krho * (math.cos(th) * ex_w + math.sin(th) * ey_w), 0.0
            al = math.remainder(math.atan2(ey_w, ex_w) - th - flip, _TAU)
            sa = math.sin(al)
            ca = math.cos(al)
            u = krho * rho * (ca - c_go) * go_scale if ca > c_go else 0.0
            drift = abs(u * sa) / rho
            if drift > half_wmax:
                u *= half_wmax / drift
            return sign * u, kal * al + u * sa / rho

        return command
