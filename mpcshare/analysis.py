r"""What the studies compute from a run's trace, for every user: python-control's ``step_info``.

Each function takes a finished :class:`~mpcshare.loop.RunResult` (or a study's rows) and
returns plain numbers; the ``experiments/study_*.py`` scripts only say which runs, how to
group them and what to draw.

- :func:`stop_after_fault`: stopping distance and time after an injected fault, and the
  braking bounds, with the detection delay asked of the supervisor
  (:meth:`~mpcshare.safety.SafetySupervisor.detection_delay`).
- :func:`door_pass_time`: when the platform's centre crosses a doorway's line.
- :func:`disagreement`: |U - U_h|, what the assistance changed of the human's command.
- :func:`mean_intervention`, :func:`alpha_total_variation`: the summary's
  ``mean_intervention_m`` (|U - U_h|'s position part, mean over steps) and how much alpha
  moved over a run.
- :func:`signal_parts`, :func:`band_part`, :func:`band_energies`, :func:`db`,
  :func:`jackknife_gain_db`: the tremor band energies and their pooled gains.
- :func:`direction_reversals`, :func:`time_stalled`: the summary's ``direction_reversals``
  (how often the platform's forward speed changed sign) and ``time_stalled_s`` (how long it
  stood while the person asked it to move).
- :func:`outcome_rate`: ``k`` of ``n`` trials with its 95 % Wilson interval, the one count
  every study reports outcomes with (:func:`wilson_interval`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from mpcshare._angles import wrap_angle
from mpcshare.loop import RunResult
from mpcshare.safety.faults import TIME_TOL
from mpcshare.safety.supervisor import SafetySupervisor

__all__ = [
    "BAND",
    "EDGE",
    "Rate",
    "alpha_total_variation",
    "band_energies",
    "band_part",
    "db",
    "OMEGA_STILL",
    "V_STILL",
    "direction_reversals",
    "disagreement",
    "door_pass_time",
    "jackknife_gain_db",
    "mean_intervention",
    "outcome_rate",
    "signal_parts",
    "stop_after_fault",
    "time_stalled",
    "wilson_interval",
]

# -- outcomes ------------------------------------------------------------------------------

#: The standard normal's 97.5 % quantile (a two-sided 95 % interval).
Z95 = 1.959963984540054


def wilson_interval(k: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion.

    Parameters
    ----------
    k : int
        Successes, 0 <= k <= n.
    n : int
        Trials (n = 0 gives the uninformative interval (0, 1)).
    z : float
        Normal quantile of the two-sided level (1.96: 95 %).

    Returns
    -------
    (float, float)
        ``(p~ - h, p~ + h)`` with ``p~ = (k + z^2/2) / (n + z^2)`` and
        ``h = z sqrt(k (n - k) / n + z^2 / 4) / (n + z^2)`` (Wilson 1927).
    """
    if n <= 0:
        return 0.0, 1.0
    if not 0 <= k <= n:
        raise ValueError(f"need 0 <= k <= n, got k={k}, n={n}")
    z2 = z * z
    centre = (k + z2 / 2.0) / (n + z2)
    half = z * math.sqrt(k * (n - k) / n + z2 / 4.0) / (n + z2)
    return max(0.0, centre - half), min(1.0, centre + half)


@dataclass(frozen=True)
class Rate:
    """``k`` of ``n`` trials: the proportion and its 95 % Wilson interval."""

    k: int
    n: int
    rate: float
    lo: float
    hi: float

    def text(self, digits: int = 2) -> str:
        """``k/n = p [lo, hi]``."""
        return (f"{self.k}/{self.n} = {self.rate:.{digits}f} "
                f"[{self.lo:.{digits}f}, {self.hi:.{digits}f}]")


def outcome_rate(rows: Iterable[Any] | int, n: int | None = None,
                 outcome: Callable[[Any], bool] | str = "reached_goal") -> Rate:
    """How many trials had an outcome, with its Wilson interval.

    Parameters
    ----------
    rows : iterable of rows (summaries or store rows), or an int
        The trials; or the count ``k`` itself (then give ``n``).
    n : int, optional
        With ``rows`` a count: the number of trials.
    outcome : str or callable
        A row's boolean key (``reached_goal``, ``collided``, ``fell``) or a predicate.

    Returns
    -------
    Rate
        ``rate`` is NaN for no trials (and the interval (0, 1)).
    """
    if isinstance(rows, int | np.integer):
        k, total = int(rows), int(n if n is not None else 0)
    else:
        test = outcome if callable(outcome) else (lambda r, key=outcome: bool(r[key]))
        flags = [bool(test(r)) for r in rows]
        k, total = sum(flags), len(flags)
    lo, hi = wilson_interval(k, total)
    return Rate(k, total, k / total if total else float("nan"), lo, hi)


# -- stopping after a fault ----------------------------------------------------------------

def _path(res: RunResult) -> tuple[np.ndarray, np.ndarray]:
    """Per step k (X(k) -> X(k+1), the last to the final pose): distance [m], |turn| [rad]."""
    n = len(res.records)
    xy = np.vstack([np.column_stack([res.column("x"), res.column("y")]) if n
                    else np.zeros((0, 2)), res.final_pose[:2]])
    th = np.append(res.column("theta") if n else np.zeros(0), res.final_pose[2])
    return np.hypot(*np.diff(xy, axis=0).T), np.abs(wrap_angle(np.diff(th)))


def stop_after_fault(res: RunResult) -> dict[str, Any]:
    """The stop a run's (single) injected fault led to, and the bounds it should keep.

    With v the centre's speed over the step before the onset, ``a_max`` the platform's and
    ``t_h = T + t_detect`` (``t_detect`` the supervisor's detection delay for the fault's
    kind, :meth:`~mpcshare.safety.SafetySupervisor.detection_delay`): the held-speed bound
    ``v^2 / (2 a_max) + v t_h`` assumes the speed is held until the fault is seen; the
    worst-case bound ``v t_h + a_max t_h^2 / 2 + v_1^2 / (2 a_max)``, ``v_1 = min(v + a_max
    t_h, v_max)``, lets a stale input's last command accelerate until then (for the kinds
    seen at once it is the held-speed bound).

    Returns
    -------
    dict
        ``fault_kind``, ``onset_s``; ``fault_reached`` (the run was still going at the
        onset); ``v_onset`` [m/s]; ``detect_s`` (onset to the first step the supervisor
        names a fault, None if never); for a run that ended ``stopped``: ``stop_time_s``
        (onset to the first step from which the pose changes by no more than
        ``rest_speed * T``), ``stop_dist_m`` (path of the centre from the onset to rest),
        ``stop_bound_m`` and ``stop_bound_worst_m``; None otherwise. A run without a fault
        gives ``fault_kind`` None and None for the rest.
    """
    sc = res.scenario
    out: dict[str, Any] = {
        "fault_kind": None, "onset_s": None, "fault_reached": False, "v_onset": None,
        "detect_s": None, "stop_time_s": None, "stop_dist_m": None, "stop_bound_m": None,
        "stop_bound_worst_m": None,
    }
    if not sc.faults:
        return out
    (fault,) = sc.faults
    T, onset = sc.sim.T, float(fault.start)
    n = len(res.records)
    step, turn = _path(res)
    k0 = int(math.ceil(onset / T - TIME_TOL))  # the first step at which the fault is active
    reached = k0 < n
    v0 = float(step[k0 - 1] / T) if reached and k0 >= 1 else 0.0
    names = res.column("fault") if n else np.zeros(0, dtype=str)
    named = [k for k in range(k0, n) if names[k]]
    out.update({"fault_kind": fault.kind, "onset_s": onset, "fault_reached": bool(reached),
                "v_onset": v0, "detect_s": (named[0] - k0) * T if named else None})
    if reached and res.termination == "stopped":
        rest = sc.safety.rest_speed * T
        moving = np.nonzero((step[k0:] > rest) | (turn[k0:] > rest))[0]
        kr = k0 + (int(moving[-1]) + 1 if moving.size else 0)
        a_max = sc.platform.a_max
        delay = SafetySupervisor(sc.safety, T).detection_delay(fault.kind)
        t_hold = T + delay
        if delay > 0:  # the last command may still accelerate
            v1 = min(v0 + a_max * t_hold, sc.platform.v_max)
            worst = v0 * t_hold + 0.5 * a_max * t_hold ** 2 + v1 * v1 / (2 * a_max)
        else:  # zeroed in the step it arrives: braking from the onset
            worst = v0 * v0 / (2 * a_max) + v0 * t_hold
        out.update({
            "stop_time_s": kr * T - onset,
            "stop_dist_m": float(step[k0:kr].sum()),
            "stop_bound_m": v0 * v0 / (2 * a_max) + v0 * t_hold,
            "stop_bound_worst_m": worst,
        })
    return out


# -- doorways and disagreement -------------------------------------------------------------

def door_pass_time(res: RunResult, door: str) -> float | None:
    """First time [s] at which the platform's centre is on the far side of a doorway's line.

    The far side is where the doorway's pose heading points (its normal); the final pose
    counts as the step after the last. None if the centre never gets there.
    """
    ob = next(o for o in res.scenario.obstacles if o.id == door)
    x0, y0, phi = ob.pose
    xs = np.append(res.column("x"), res.final_pose[0])
    ys = np.append(res.column("y"), res.final_pose[1])
    beyond = np.nonzero((xs - x0) * math.cos(phi) + (ys - y0) * math.sin(phi) >= 0.0)[0]
    return float(beyond[0] * res.scenario.sim.T) if beyond.size else None


def disagreement(res: RunResult) -> dict[str, float | None]:
    """What the assistance changed of the human's command: |U(k) - U_h(k)|.

    Returns
    -------
    dict
        ``disagreement_mm``: the mean over the steps of the position part in [mm per step];
        ``disagreement_mrad``: mean |U_theta - U_h,theta| [mrad per step];
        ``disagreement_corr_mm``: the position part's mean over the correction-phase steps
        (None if there is none); ``step_mm``: the mean |U_h| position part, for scale.
    """
    col = res.column
    du = np.hypot(col("u_x") - col("uh_x"), col("u_y") - col("uh_y"))
    dth = np.abs(col("u_theta") - col("uh_theta"))
    corr = col("phase") == "correction"
    n = len(du)
    return {
        "disagreement_mm": 1e3 * float(du.mean()) if n else 0.0,
        "disagreement_mrad": 1e3 * float(dth.mean()) if n else 0.0,
        "disagreement_corr_mm": 1e3 * float(du[corr].mean()) if corr.any() else None,
        "step_mm": 1e3 * float(np.hypot(col("uh_x"), col("uh_y")).mean()) if n else 0.0,
    }


def alpha_total_variation(alpha: Any) -> float:
    """Total variation of the weight over a run: ``sum_k |alpha(k+1) - alpha(k)|``.

    What the person feels as the chair's hand changing on the stick: 0 for a constant
    alpha, 2 for each full on/off pulse. 0 for a run of fewer than two steps.
    """
    a = np.asarray(alpha, dtype=float)
    return float(np.abs(np.diff(a)).sum()) if a.size > 1 else 0.0


def mean_intervention(u_xy: Any, uh_xy: Any) -> float:
    """Mean over steps of the position part of ``|U(k) - U_h(k)|`` in [m].

    Parameters
    ----------
    u_xy, uh_xy : array_like
        (n, 2) position parts ``(x, y)`` [m] of the executed increment U and of the human's
        U_h at each step.

    Returns
    -------
    float
        ``mean_k sqrt((u_x - uh_x)^2 + (u_y - uh_y)^2)``: how far, per step, the platform's
        set point moved away from what the person asked for; 0 for an empty run.
    """
    d = np.asarray(u_xy, dtype=float).reshape(-1, 2) - np.asarray(uh_xy, dtype=float).reshape(-1, 2)
    return float(np.hypot(d[:, 0], d[:, 1]).mean()) if len(d) else 0.0


# -- back and forth, and standing still ----------------------------------------------------

#: [m/s]: a forward speed |v| below this is "not moving along the heading" (a reversal is
#: counted only between speeds at least this large, of opposite signs; a stall needs |v|
#: below it). 1 cm/s: slower than a person notices the chair creep.
V_STILL = 0.01
#: [rad/s]: a turn rate |omega| below this is "not turning" (about 3 deg/s).
OMEGA_STILL = 0.05


def direction_reversals(v: Any, eps: float = V_STILL) -> int:
    """How often the forward speed changed sign over a run: ``summary.json``'s key.

    Parameters
    ----------
    v : array_like
        (n,) the forward speed of each step in [m/s] (the trace's ``v``: the execution
        layer's mean command over the step, what the chair is told to do).
    eps : float
        Dead band in [m/s]: speeds with ``|v| < eps`` are skipped, so a speed that passes
        through zero (or dwells near it) on its way from forward to backward counts once,
        and noise about a standstill counts not at all.

    Returns
    -------
    int
        The number of adjacent pairs of opposite sign in the subsequence of ``v`` with
        ``|v| >= eps``: 0 for a run that only goes forward, 2k for k trips forward and back
        ending forward.
    """
    a = np.asarray(v, dtype=float).reshape(-1)
    s = np.sign(a[np.abs(a) >= eps])
    return int(np.count_nonzero(s[1:] != s[:-1])) if s.size > 1 else 0


def time_stalled(v: Any, omega: Any, vh: Any, omegah: Any, T: float,
                 v_still: float = V_STILL, omega_still: float = OMEGA_STILL) -> float:
    """Time [s] the platform stood still while the person commanded motion.

    A step k counts as stalled when the platform is told neither to move nor to turn,
    ``|v(k)| < v_still`` and ``|omega(k)| < omega_still``, while the person's own command
    asks for motion, ``|v_h(k)| >= v_still`` or ``|omega_h(k)| >= omega_still``. Only steps
    of the run are counted (the records end when the run ends: goal, collision, fall,
    timeout or a stop), and a person who has let go of the stick commands nothing.

    Parameters
    ----------
    v, omega : array_like
        (n,) the platform's forward speed [m/s] and turn rate [rad/s] of each step (the
        trace's ``v``, ``omega``).
    vh, omegah : array_like
        (n,) the person's commanded speed [m/s] (``|U_h|``'s position part over T) and turn
        rate [rad/s] (U_h's heading part over T).
    T : float
        The control period in [s].

    Returns
    -------
    float
        ``T`` times the number of stalled steps.
    """
    v, omega = np.abs(np.asarray(v, dtype=float)), np.abs(np.asarray(omega, dtype=float))
    vh, omegah = np.abs(np.asarray(vh, dtype=float)), np.abs(np.asarray(omegah, dtype=float))
    still = (v < v_still) & (omega < omega_still)
    asked = (vh >= v_still) | (omegah >= omega_still)
    return float(T * np.count_nonzero(still & asked))


# -- tremor band ---------------------------------------------------------------------------

#: [Hz]: the human model's 4-8 Hz tremor read once per T = 0.1 s lands in 2-5 Hz.
BAND = (2.0, 5.0)
#: Steps dropped at each end of a run (the zero-phase filter's transients).
EDGE = 10


def signal_parts(res: RunResult, which: str) -> dict[str, np.ndarray]:
    """The forward and turn parts of an increment signal of a trace.

    Parameters
    ----------
    res : RunResult
    which : {"uh", "u", "um", "uc", "ua"}
        U_h, U, the mediated U_m = (1 - alpha) U_h + alpha U_c (eq. 6), U_c or U_a: the
        trace's columns ``{which}_x``, ``{which}_y``, ``{which}_theta``.

    Returns
    -------
    dict
        ``fwd``: the position step along the heading theta(k) in [m]; ``rot``: the heading
        step in [rad].
    """
    col = res.column
    x, y, t = col(f"{which}_x"), col(f"{which}_y"), col(f"{which}_theta")
    th = col("theta")
    return {"fwd": x * np.cos(th) + y * np.sin(th), "rot": t}


def band_part(x: np.ndarray, fs: float, low: float = BAND[0]) -> np.ndarray | None:
    """The part of ``x`` above ``low`` [Hz] (zero-phase Butterworth high-pass), or None if short.

    4th order; up to the Nyquist frequency ``fs / 2`` (5 Hz at T = 0.1 s) this is the band.
    """
    from scipy import signal

    sos = signal.butter(4, low, btype="highpass", fs=fs, output="sos")
    if len(x) <= 3 * (2 * len(sos) + 1) + 2 * EDGE:
        return None
    return signal.sosfiltfilt(sos, x)


def band_energies(res: RunResult, signals: Iterable[str] = ("uh", "u", "um"),
                  gain: float | None = None) -> dict[str, Any]:
    """The band energies of U_h, U and U_m over a run, and their cross sums with U_h's.

    Returns
    -------
    dict
        For each part (``fwd`` [m], ``rot`` [rad]) and signal the energy of its band part
        summed over all steps but the :data:`EDGE` ones (``{part}_{sig}_all``) and over the
        correction-phase steps among them (alpha > 0, ``{part}_{sig}_corr``), and the cross
        sums of U's and U_m's band parts with U_h's (``{part}_{sig}x_{where}``; None if the
        run is too short); ``n_all``, ``n_corr`` the step counts; ``alpha_corr`` the mean
        alpha over the correction steps; with ``gain`` (the sequencer's first-step gain g,
        :meth:`~mpcshare.sequencer.Sequencer.first_step_gain`) also ``g`` and
        ``pred_seq_corr`` / ``pred_blend_corr``, the means of 1 - g alpha and 1 - alpha
        over those steps (the per-step gains dU/dU_h if U_c did not depend on U_h).
    """
    signals = tuple(signals)
    fs = 1.0 / res.scenario.sim.T
    n = len(res.records)
    alpha = res.column("alpha") if n else np.zeros(0)
    keep = np.zeros(n, dtype=bool)
    keep[EDGE:n - EDGE] = True
    corr = keep & (alpha > 0)
    out: dict[str, Any] = {
        "n_all": int(keep.sum()), "n_corr": int(corr.sum()),
        "alpha_corr": float(alpha[corr].mean()) if corr.any() else None,
    }
    if gain is not None:
        g = float(gain)
        out["g"] = g
        out["pred_seq_corr"] = float(np.mean(1 - g * alpha[corr])) if corr.any() else None
        out["pred_blend_corr"] = float(np.mean(1 - alpha[corr])) if corr.any() else None
    sig = {w: signal_parts(res, w) for w in signals} if n else {}
    for p in ("fwd", "rot"):
        hp = {w: band_part(sig[w][p], fs) if n else None for w in signals}
        for where, mask in (("all", keep), ("corr", corr)):
            ok = hp["uh"] is not None
            for w in signals:
                out[f"{p}_{w}_{where}"] = float(np.sum(hp[w][mask] ** 2)) if ok else None
            for w in signals:
                if w != "uh":
                    out[f"{p}_{w}x_{where}"] = (float(np.sum(hp[w][mask] * hp["uh"][mask]))
                                                if ok else None)
    return out


def db(num: float, den: float) -> float:
    """10 log10(num / den), NaN when undefined."""
    if not (den > 0 and num > 0):
        return float("nan")
    return 10.0 * math.log10(num / den)


def gain_db(c: float, u: float) -> float:
    """20 log10 |c / u|: the dB of a least-squares gain c / u (NaN if undefined)."""
    beta = c / u if u > 0 else float("nan")
    return 20.0 * math.log10(abs(beta)) if beta == beta and beta != 0 else float("nan")


def jackknife_gain_db(c: np.ndarray, u: np.ndarray, c2: np.ndarray | None = None,
                      u2: np.ndarray | None = None) -> tuple[float, float]:
    """A pooled gain in dB and its jackknife standard error over the trials.

    Parameters
    ----------
    c, u : array (n,)
        Per trial: the cross sum of a signal's band part with U_h's, and U_h's energy.
    c2, u2 : array (n,), optional
        A second gain's: then the result is the difference of the two gains in dB.

    Returns
    -------
    (float, float)
        ``20 log10 |sum c / sum u|`` (minus the second's), and the jackknife standard error
        ``sqrt((n - 1) / n sum (x_-i - mean x_-i)^2)`` over leave-one-trial-out estimates.
    """
    def est(mask: np.ndarray) -> float:
        g = gain_db(float(c[mask].sum()), float(u[mask].sum()))
        if c2 is not None and u2 is not None:
            g -= gain_db(float(c2[mask].sum()), float(u2[mask].sum()))
        return g

    n = len(c)
    full = est(np.ones(n, dtype=bool))
    if n < 2:
        return full, float("nan")
    loo = np.array([est(np.arange(n) != i) for i in range(n)])
    if not np.all(np.isfinite(loo)):
        return full, float("nan")
    return full, float(math.sqrt((n - 1) / n * np.sum((loo - loo.mean()) ** 2)))


def mean_of(rows: Iterable[Mapping[str, Any]], key: str) -> float:
    """The mean of a key over the rows that have it (NaN if none)."""
    v = [r[key] for r in rows if r.get(key) is not None]
    return float(np.mean(v)) if v else float("nan")
