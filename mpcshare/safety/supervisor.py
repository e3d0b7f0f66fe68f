"""The safety supervisor: every step, check the joystick and the scan before they are used.

Responses, in the spirit of ISO 7176-14 (a safe response to a failed command signal, a
defined state at switch-on), each named in :attr:`Verdict.fault`:

``joystick_nan``
    An axis is NaN: zero, latch.
``joystick_inf``
    An axis is +/-inf: zero, latch.
``joystick_out_of_range``
    An axis beyond full deflection (magnitude > 1): zero, latch.
``joystick_invalid``
    ``valid`` is False, or the sample's time stamp is not finite or in the future: zero,
    latch.
``switch_on_deflected``
    The first samples after :meth:`SafetySupervisor.reset` are not in neutral: zero, latch.
``joystick_stale``
    ``t - inp.t > joystick_timeout``: zero, brake (and latch).
``scan_stale``
    ``t - scan.time > scan_timeout_periods * T``: brake.
``scan_empty``
    No beam at all, or (with ``empty_scan_is_fault``) every beam ``+inf``: blocked, brake.
``scan_invalid``
    No valid return and some beams invalid (NaN, negative, below ``range_min``), or at
    least ``max_invalid_fraction`` of the beams invalid, or a time stamp that is not finite
    or in the future: blocked, brake.

*zero*: :attr:`Verdict.inp` is the neutral stick (both axes 0) in the same step.
*latch*: it stays neutral until a fresh, valid sample has both axes within ``neutral``;
the supervisor starts latched (switch-on), so a stick deflected at switch-on gives no
motion until it has been returned to neutral. A stale joystick latches too unless
``stale_requires_neutral`` is False. *brake*: :attr:`Verdict.brake` asks the execution
layer to decelerate to a stop within the acceleration limits. *blocked*: :attr:`Verdict.scan`
is :func:`blocked_scan`, a scan with returns on every bearing of the full circle (at
``range_min`` and at ``blocked_range``), so that the ANM sees every direction blocked.

Several faults at once are joined with ``+`` (joystick first), e.g.
``joystick_stale+scan_empty``. Time stamps are compared with a tolerance of 1e-9 s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from mpcshare.safety.params import SafetyParams

if TYPE_CHECKING:
    from mpcshare.human.sources import HumanInput
    from mpcshare.world.scan import LaserScan

#: Every fault name a :class:`Verdict` can carry (alone or joined with ``+``).
SUPERVISOR_FAULTS: tuple[str, ...] = (
    "joystick_nan",
    "joystick_inf",
    "joystick_out_of_range",
    "joystick_invalid",
    "switch_on_deflected",
    "joystick_stale",
    "scan_stale",
    "scan_empty",
    "scan_invalid",
)

_TOL = 1e-9
_SWITCH_ON = "switch_on_deflected"


@dataclass(frozen=True)
class Verdict:
    """What the supervisor lets through in one step.

    Attributes
    ----------
    inp : HumanInput
        The joystick sample to use: the input itself, or the neutral stick (both axes 0,
        valid) under a fault or a latch. Always finite, both axes in [-1, 1].
    scan : LaserScan
        The scan to give the ANM: the input itself, or :func:`blocked_scan` of it when it
        is empty or invalid.
    brake : bool
        Decelerate to a stop within the acceleration limits (stale joystick or any scan
        fault).
    fault : str
        The fault(s) of this step, ``+``-joined, ``""`` if none (a latch still holding
        names the fault that set it).
    latched : bool
        The joystick is latched: no motion from the human until the stick is in neutral.
    """

    inp: HumanInput
    scan: LaserScan
    brake: bool
    fault: str
    latched: bool


def _finite(x: object) -> bool:
    try:
        return math.isfinite(float(x))  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return False


def blocked_scan(scan: LaserScan, radius: float = 1.0) -> LaserScan:
    """A scan that shows obstacles on every bearing: the ANM sees no free direction.

    The full circle of bearings (``[-pi, pi)`` with the scan's own beam spacing, or 0.5 deg
    if that is not usable), every beam a valid return (:meth:`LaserScan.valid`), on two
    interleaved rings round the scanner: even beams at ``range_min`` (1 mm if that is 0),
    odd beams at ``radius`` (clipped to the valid range). Time stamp and pose are kept.

    Why two rings (checked against :mod:`mpcshare.deliberative`): the inner ring lies
    inside the platform's footprint, so the mediator's free distance is 0 along every
    direction of motion (P_h = P_c = 0 for any translation); the outer ring encloses the
    platform's reference point (the scanner is mounted ``mount_x`` ahead of it), so every
    polar sector of VFH's and VFH+'s histogram is above threshold and the ANM reports
    ``blocked`` (U_c = 0). Together: alpha = 1 and the mediated increment U_m has no
    translation, in either VFH variant.

    Parameters
    ----------
    scan : LaserScan
        The scan to replace (its range limits, pose and time are kept).
    radius : float, optional
        Radius of the outer ring in [m] (default 1 m: beyond the footprint, within VFH's
        active window).

    Returns
    -------
    LaserScan
        The blocked scan (a new object; ``scan`` is not modified).
    """
    inc = float(scan.angle_increment)
    if not (_finite(inc) and 1e-4 <= inc <= math.pi / 4):
        inc = math.radians(0.5)
    n = int(math.floor(2.0 * math.pi / inc))
    r_min = float(scan.range_min) if _finite(scan.range_min) and scan.range_min > 0 else 1e-3
    r_max = float(scan.range_max) if _finite(scan.range_max) and scan.range_max > r_min else (
        max(r_min, float(radius)) * 2.0
    )
    ranges = np.full(n, r_min)
    ranges[1::2] = min(max(float(radius), r_min), r_max)
    return replace(
        scan,
        angle_min=-math.pi,
        angle_max=-math.pi + (n - 1) * inc,
        angle_increment=inc,
        range_min=r_min,
        range_max=r_max,
        ranges=ranges,
        _angles=None,
    )


def _neutral_like(inp: HumanInput, t: float) -> HumanInput:
    """The neutral stick (both axes 0, valid), stamped like ``inp`` if its stamp is sane."""
    stamp = float(inp.t) if _finite(inp.t) else float(t)
    return replace(inp, t=stamp, v_axis=0.0, omega_axis=0.0, valid=True)


class SafetySupervisor:
    """Checks the joystick and the scan every step (see the module docstring).

    Parameters
    ----------
    params : SafetyParams
        Thresholds (joystick timeout [s], scan timeout [periods], neutral deflection, ...).
    T : float
        Control period in [s].

    Attributes
    ----------
    events : list of (float, str)
        Every change of :attr:`Verdict.fault` to a non-empty value: (time [s], fault).
    end_fault : str or None
        The fault that ended the run, once :meth:`should_end` has returned True.
    """

    def __init__(self, params: SafetyParams, T: float) -> None:
        if not (_finite(T) and T > 0):
            raise ValueError(f"T: must be a positive period in [s], got {T}")
        self.params = params
        self.T = float(T)
        self.reset()

    def reset(self) -> None:
        """Switch-on state: latched until the first fresh, valid sample in neutral."""
        self._latch: str | None = _SWITCH_ON if self.params.switch_on_requires_neutral else None
        self._last: Verdict | None = None
        self._rest_since: float | None = None
        self.events: list[tuple[float, str]] = []
        self.end_fault: str | None = None

    def detection_delay(self, kind: str) -> float:
        """Time in [s] this supervisor takes, by design, to see a fault of ``kind``.

        A sample is stale once it is strictly older than the timeout (``joystick_timeout``,
        or ``scan_timeout_periods * T``), so a stale input is seen at the first period after
        it: 0.3 s for both at the defaults and T = 0.1 s. Every other kind of fault is seen
        in the step it arrives (0).
        """
        T, p = self.T, self.params
        if kind == "joystick_stale":
            timeout = float(p.joystick_timeout)
        elif kind == "scan_stale":
            timeout = float(p.scan_timeout_periods * T)
        else:
            return 0.0
        return (math.floor(timeout / T + 1e-9) + 1) * T

    @property
    def last(self) -> Verdict | None:
        """The verdict of the latest :meth:`check` (None before the first)."""
        return self._last

    # -- the joystick ----------------------------------------------------------------------
    def _joystick_fault(self, t: float, inp: HumanInput) -> str:
        """The sample's own fault, "" if it is a usable reading (stale or not)."""
        v, w = inp.v_axis, inp.omega_axis
        try:
            fv, fw = float(v), float(w)
        except (TypeError, ValueError):
            return "joystick_invalid"
        if math.isnan(fv) or math.isnan(fw):
            return "joystick_nan"
        if math.isinf(fv) or math.isinf(fw):
            return "joystick_inf"
        if abs(fv) > 1.0 or abs(fw) > 1.0:
            return "joystick_out_of_range"
        if not bool(inp.valid):
            return "joystick_invalid"
        if not _finite(inp.t) or float(inp.t) > t + _TOL:
            return "joystick_invalid"
        return ""

    def _is_neutral(self, inp: HumanInput) -> bool:
        n = self.params.neutral
        return abs(float(inp.v_axis)) <= n and abs(float(inp.omega_axis)) <= n

    # -- the scan ----------------------------------------------------------------------------
    def _scan_faults(self, t: float, scan: LaserScan) -> tuple[list[str], bool]:
        """The scan's faults and whether its content must be replaced by a blocked scan."""
        p = self.params
        faults: list[str] = []
        if not _finite(scan.time) or float(scan.time) > t + _TOL:
            faults.append("scan_invalid")
            return faults, True
        if t - float(scan.time) > p.scan_timeout_periods * self.T + _TOL:
            faults.append("scan_stale")
        r = np.asarray(scan.ranges, dtype=float).ravel()
        if r.size == 0:
            faults.append("scan_empty")
            return faults, True
        # No np.errstate block (~2 us a step): numpy's comparisons give False for NaN
        # without a floating-point warning, as the HIMM grid update already relies on.
        valid = np.isfinite(r) & (r >= scan.range_min) & (r <= scan.range_max)
        no_return = np.isposinf(r)
        bad = ~(valid | no_return)
        # count_nonzero instead of .any() / .mean(): the same answers (the fraction is
        # the same correctly rounded quotient), without ndarray.mean's Python-level
        # overhead, a few us per step on a 361-beam scan.
        if not np.count_nonzero(valid) and not np.count_nonzero(bad):
            # Every beam +inf is, by REP 117, a valid reading of open space: a fault
            # only where the scenario says the laser must see something.
            if p.empty_scan_is_fault:
                faults.append("scan_empty")
                return faults, True
        elif not np.count_nonzero(valid | no_return):
            faults.append("scan_invalid")  # not one beam measured anything
            return faults, True
        elif np.count_nonzero(bad) / bad.size >= p.max_invalid_fraction:
            # Open space read by a real scanner (REP 117's +inf) with a few invalid beams
            # (NaN) is judged by the invalid fraction, as a scan with returns is.
            faults.append("scan_invalid")
            return faults, True
        return faults, False

    # -- one step ----------------------------------------------------------------------------
    def check(self, t: float, inp: HumanInput, scan: LaserScan) -> Verdict:
        """Check one step's joystick sample and scan.

        Parameters
        ----------
        t : float
            Current time in [s].
        inp : HumanInput
            The joystick sample as received (``t`` [s] when it was taken, both axes, valid).
        scan : LaserScan
            The scan as received (``time`` [s] when it was taken).

        Returns
        -------
        Verdict
            The sanitised sample and scan, whether to brake, the fault named, the latch.
        """
        p = self.params
        t = float(t)
        names: list[str] = []

        # Joystick: own faults latch; staleness brakes (and latches); a latch releases only
        # on a fresh, valid sample in neutral.
        own = self._joystick_fault(t, inp)
        stale = False
        if own:
            self._latch = own
            names.append(own)
        else:
            stale = t - float(inp.t) > p.joystick_timeout + _TOL
            if stale:
                names.append("joystick_stale")
                if p.stale_requires_neutral and self._latch is None:
                    self._latch = "joystick_stale"
            elif self._latch is not None and self._is_neutral(inp):
                self._latch = None
            if self._latch is not None and not stale:
                names.append(self._latch)
        latched = self._latch is not None
        out_inp = _neutral_like(inp, t) if (own or stale or latched) else inp

        # Scan: staleness brakes; empty or invalid content is replaced by a blocked scan.
        scan_names, replace_scan = self._scan_faults(t, scan)
        names.extend(scan_names)
        out_scan = blocked_scan(scan, p.blocked_range) if replace_scan else scan

        fault = "+".join(names)
        prev = self._last.fault if self._last is not None else ""
        if fault and fault != prev:
            self.events.append((t, fault))
        verdict = Verdict(
            inp=out_inp, scan=out_scan, brake=bool(stale or scan_names), fault=fault,
            latched=latched,
        )
        self._last = verdict
        return verdict

    def should_end(self, t: float, speed: float, omega: float = 0.0) -> bool:
        """Whether the run ends "stopped": a fault has held the platform at rest long enough.

        True once the latest verdict's fault is latched or braking and the platform has
        been at rest (``|speed|`` and ``|omega|`` below ``rest_speed``) under such a fault
        for ``stop_after`` seconds; :attr:`end_fault` then names the fault.

        Parameters
        ----------
        t : float
            Current time in [s].
        speed : float
            The platform's speed |v| in [m/s].
        omega : float, optional
            Its turn rate in [rad/s] (turning on the spot is not rest).
        """
        p = self.params
        v = self._last
        holding = v is not None and bool(v.fault) and (v.latched or v.brake)
        at_rest = (
            _finite(speed) and abs(float(speed)) < p.rest_speed
            and _finite(omega) and abs(float(omega)) < p.rest_speed
        )
        if not (holding and at_rest):
            self._rest_since = None
            return False
        if self._rest_since is None:
            self._rest_since = float(t)
        if float(t) - self._rest_since >= p.stop_after - _TOL:
            self.end_fault = v.fault if v is not None else None
            return True
        return False


def limit_increment(
    u: np.ndarray,
    pose: np.ndarray,
    points: np.ndarray,
    params: SafetyParams,
    T: float,
    *,
    speed: float | None = None,
    a_max: float | None = None,
) -> np.ndarray:
    """Cap the translational part of an increment near perceived obstacles.

    If ``params.speed_limit_near_obstacles`` (``v_lim`` [m/s]) is set and a perceived point
    lies within the zone round the platform's reference point, the increment is scaled so
    that ``|u[0:2]| / T <= v_lim``. The whole increment is scaled, heading change included:
    the platform follows the same arc (same direction, same curvature
    ``u[2] / |u[0:2]|``), only slower; scaling the position part alone would turn it more
    sharply per metre, near obstacles of all places. An increment that is a pure turn is
    left alone. Otherwise ``u`` is returned unchanged (as a new array).

    The zone is ``params.near_distance`` [m]; with ``a_max`` given it is enlarged by the
    distance needed to slow from ``v = max(|u[0:2]| / T, |speed|)`` to ``v_lim`` at ``a_max``
    plus one period's travel, ``(v^2 - v_lim^2) / (2 a_max) + v T``, so that the platform
    is already down to the limit when it comes within ``near_distance``.

    Parameters
    ----------
    u : numpy.ndarray
        (3,) pose increment U(k) in [m, m, rad].
    pose : numpy.ndarray
        (3,) pose X(k) in [m, m, rad].
    points : numpy.ndarray
        (k, 2) world points the ANM perceives in [m] (e.g. ``scan.hit_points()``); non-finite
        rows are ignored.
    params : SafetyParams
        ``speed_limit_near_obstacles`` [m/s] and ``near_distance`` [m].
    T : float
        Control period in [s].
    speed : float, optional
        The platform's current speed |v| in [m/s] (for the enlarged zone).
    a_max : float, optional
        The platform's deceleration limit in [m/s^2]; None: no enlargement.

    Returns
    -------
    numpy.ndarray
        (3,) the limited increment (a new array).
    """
    out = np.array(u, dtype=float, copy=True).reshape(3)
    v_lim = params.speed_limit_near_obstacles
    if v_lim is None:
        return out
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    if pts.size == 0:
        return out
    step = float(np.hypot(out[0], out[1]))
    zone = params.near_distance
    if a_max is not None and a_max > 0:
        v = max(step / float(T), abs(float(speed)) if speed is not None and _finite(speed) else 0.0)
        zone += max(0.0, v * v - v_lim * v_lim) / (2.0 * float(a_max)) + v * float(T)
    d = np.hypot(pts[:, 0] - float(pose[0]), pts[:, 1] - float(pose[1]))
    if float(d.min()) > zone:
        return out
    cap = v_lim * float(T)
    if step > cap:
        out *= cap / step
    return out
