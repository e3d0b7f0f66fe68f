"""What the assist would have done on a real recording (``mpcshare assess``), open-loop.

The deliberative layer and the sequencer run on each recorded scan at the platform's
recorded pose, with the driver's recorded command as U_h(k); the platform's motion is the
recording's, not the assist's (open loop: the assist's U is computed and recorded, never
applied). Where the recording holds no command, the motion between consecutive poses stands
in for it: v = chord / (dt sinc(dtheta / 2)) (signed by the chord's side of the heading) and
omega = dtheta / dt over the interval to the next scan. Either way U_h(k) is the arc of
(v, omega) over the control period T (:func:`~mpcshare.human.arc_increment`), exactly as in
the closed loop, so a recording of a simulated run gives the closed loop's alpha back.

Per scan (one row of ``trace.csv``, :data:`ASSESS_COLUMNS`): the pose; the recorded (or
derived) command; U_h, U_c, U; P_h, P_c, d_h, d_c, alpha, phase (:class:`AssessRecord`);
the footprint's clearance to the scan's returns (0 when a return lies inside it); whether
the recorded motion, held straight, would hit a return within the mediator's look-ahead
(``would_hit``: the free distance down the straight corridor along U_h, the paper
mediator's d_h, below the look-ahead while moving; the same for every scheme) and when
(``ttc_s`` = that distance / v);
``intervention_m`` = |U - U_h| (position part); ``stopped``: U_h moves but U keeps less
than :data:`STOP_FRACTION` of its step (the assist would have held the platform).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from mpcshare.analysis import alpha_total_variation
from mpcshare.deliberative.mediator import NO_MOTION
from mpcshare.errors import InputError
from mpcshare.human import HumanInput, arc_increment, joystick_to_command
from mpcshare.safety.supervisor import limit_increment
from mpcshare.world._geometry import point_segment_dist2, points_in_polygon, polygon_edges
from mpcshare.world.params import MAX_COORDINATE
from mpcshare.world.recordings import Recording

#: ``stopped``: U keeps less than this fraction of U_h's position step.
STOP_FRACTION = 0.1
#: ``command_source`` of a recording with neither poses nor a command.
NO_MOTION_SOURCE = "at rest (no poses, no command)"


@dataclass(frozen=True)
class AssessRecord:
    """One recorded scan through the layers (one row of ``trace.csv``).

    Poses and increments in [m, m, rad], v in [m/s], omega in [rad/s], distances in [m],
    times in [s], ``solve_us`` in [us].
    """

    k: int
    t: float
    x: float
    y: float
    theta: float
    v_h: float
    omega_h: float
    uh_x: float
    uh_y: float
    uh_theta: float
    uc_x: float
    uc_y: float
    uc_theta: float
    u_x: float
    u_y: float
    u_theta: float
    p_h: float
    p_c: float
    d_h: float
    d_c: float
    alpha: float
    phase: str
    theta_c: float
    blocked: bool
    clearance: float
    would_hit: bool
    ttc_s: float
    intervention_m: float
    stopped: bool
    solver_status: str
    solve_us: float


ASSESS_COLUMNS: tuple[str, ...] = tuple(f.name for f in fields(AssessRecord))


@dataclass
class AssessResult:
    """An assessed recording: its records and what it was assessed with."""

    recording: Recording
    records: list[AssessRecord]
    command_source: str
    mode: str
    scheme: str
    backend: str
    horizon: int
    T: float
    wall_time_s: float
    lookahead: float
    warnings: tuple[str, ...] = ()

    def column(self, name: str) -> np.ndarray:
        """One trace column as an array."""
        return np.array([getattr(r, name) for r in self.records])


def footprint_clearance(corners: np.ndarray, points: np.ndarray) -> float:
    """Least distance in [m] from a convex footprint (k, 2) to points (n, 2); 0 if one is in.

    ``inf`` when there are no points.
    """
    if not len(points):
        return math.inf
    e = polygon_edges(corners)
    px, py = points[:, 0:1], points[:, 1:2]
    ex, ey = e[:, 2] - e[:, 0], e[:, 3] - e[:, 1]
    ee = ex * ex + ey * ey
    inv = np.divide(1.0, ee, out=np.zeros_like(ee), where=ee > 0)
    d2 = point_segment_dist2(px, py, e[:, 0], e[:, 1], ex, ey, inv)
    if np.count_nonzero(points_in_polygon(e, points[:, 0], points[:, 1])):
        return 0.0
    return float(math.sqrt(float(d2.min())))


#: A recorded Twist beyond this multiple of the platform's limits is refused [-].
MAX_COMMAND = 10.0


def recorded_commands(rec: Recording, platform: Any) -> tuple[np.ndarray, str]:
    """(n, 2) the driver's (v [m/s], omega [rad/s]) at each scan, and where it came from.

    A Twist as recorded; a Joy's deflections through
    :func:`~mpcshare.human.joystick_to_command`; none: the motion to the next pose (the
    last scan keeps the one before it). A Twist sample that is not finite is read as the
    zero command, as the supervisor reads a faulty stick (the source says how many); one
    beyond :data:`MAX_COMMAND` times the platform's limits is an :class:`InputError` (no
    driver of this platform commanded it: a unit or decoding error).
    """
    if rec.commands is not None and rec.command_kind == "twist":
        cmds = np.array(rec.commands, dtype=float).reshape(-1, 2)
        topic = rec.topics.get("cmd", "")
        bad = ~np.isfinite(cmds).all(axis=1)
        cmds[bad] = 0.0
        lim = MAX_COMMAND * np.array([platform.v_max, platform.omega_max])
        over = np.flatnonzero((np.abs(cmds) > lim).any(axis=1))
        if over.size:
            k = int(over[0])
            raise InputError(rec.source, topic or "cmd",
                             f"command (v, omega) = ({cmds[k, 0]:g}, {cmds[k, 1]:g}) at scan "
                             f"{k} is beyond {MAX_COMMAND:g} times the platform's limits "
                             "(a unit or decoding error?)")
        zeroed = f" ({int(bad.sum())} non-finite samples read as 0)" if bad.any() else ""
        return cmds, f"twist {topic}{zeroed}"
    if rec.commands is not None and rec.command_kind == "joy":
        out = np.array([joystick_to_command(HumanInput(0.0, float(a), float(b), True), platform)
                        for a, b in rec.commands]).reshape(-1, 2)
        return out, f"joy {rec.topics.get('cmd', '')}"
    if rec.pose_source == "none":  # every pose is (0, 0, 0): there is no motion to derive
        return np.zeros((len(rec), 2)), NO_MOTION_SOURCE
    return motion_between_poses(rec), "motion between poses"


def assessment_warnings(rec: Recording, command_source: str) -> tuple[str, ...]:
    """What makes an assessment of this recording say little, in words for its reader."""
    if command_source == NO_MOTION_SOURCE:
        return ("the recording has no poses and no command: every scan is taken at rest at "
                "(0, 0, 0), so U_h is zero and nothing here says what the assist would have "
                "done while driving (give --odom, or --cmd, if the recording has them)",)
    if rec.pose_source == "none":
        return ("the recording has no poses: every scan is taken at (0, 0, 0), so the "
                "returns are not placed in the world and the clearances ignore the motion",)
    return ()


def motion_between_poses(rec: Recording) -> np.ndarray:
    """(n, 2) (v [m/s], omega [rad/s]) from each scan's pose to the next (the last repeats).

    v = chord / (dt sinc(dtheta / 2)), signed by the chord's side of the heading; omega =
    dtheta / dt; 0 where dt is not positive.
    """
    n = len(rec)
    out = np.zeros((n, 2))
    t = rec.times
    p = rec.poses
    for k in range(n - 1):
        dt = t[k + 1] - t[k]
        if not dt > 0:
            continue
        dx, dy = p[k + 1, 0] - p[k, 0], p[k + 1, 1] - p[k, 1]
        dth = float(math.remainder(p[k + 1, 2] - p[k, 2], 2 * math.pi))
        chord = math.hypot(dx, dy)
        half = 0.5 * dth
        sinc = math.sin(half) / half if abs(half) > 1e-9 else 1.0
        forward = dx * math.cos(p[k, 2] + half) + dy * math.sin(p[k, 2] + half)
        out[k] = (math.copysign(chord / (dt * sinc), forward), dth / dt)
    if n > 1:
        out[-1] = out[-2]
    return out


def assess(
    rec: Recording,
    loop: Any,
    scheme: str = "paper",
    progress: Callable[[int], None] | None = None,
) -> AssessResult:
    """Run the deliberative layer and the sequencer open-loop on every scan of a recording.

    Parameters
    ----------
    rec : Recording
        The recording (:func:`~mpcshare.world.recordings.read_recording`).
    loop : mpcshare.loop.Loop
        A loop built for the run's scenario, mode and scheme: its layers (deliberative,
        sequencer, the plant's footprint) and parameters are used; its world and laser are
        not (the world is the recording's).
    scheme : str
        The scheme's name, for the record.
    progress : callable, optional
        Called with 1 after each scan.

    Returns
    -------
    AssessResult
    """
    sc = loop.scenario
    T = sc.sim.T
    if len(rec) and float(np.max(np.abs(rec.poses))) > MAX_COORDINATE:
        k = int(np.argmax(np.max(np.abs(rec.poses), axis=1)))
        raise InputError(rec.source, rec.topics.get("odom", "pose"),
                         f"pose {tuple(float(v) for v in rec.poses[k])} at scan {k} is beyond "
                         f"{MAX_COORDINATE:g} (m, rad): not a pose of a platform on Earth's "
                         "floor (a unit or decoding error?)")
    loop.reset()
    delib, seq, plant = loop.deliberative, loop.sequencer, loop.execution.plant
    mode = loop.mode
    cmds, source = recorded_commands(rec, sc.platform)
    # The platform's own motion (v, omega) over the interval before each scan: the state
    # the predictive scheme and the speed limit near obstacles read.
    motion = motion_between_poses(rec)
    state = np.vstack([np.zeros((1, 2)), motion[:-1]]) if len(rec) else np.zeros((0, 2))
    limit = sc.safety.speed_limit_near_obstacles
    goal = np.asarray(rec.poses[-1], dtype=float)
    lookahead = float(sc.mediator.lookahead)
    want_points = sc.sequencer.clearance is not None
    out: list[AssessRecord] = []
    t0 = time.perf_counter()
    for k, scan in enumerate(rec.scans):
        pose = np.asarray(rec.poses[k], dtype=float)
        v_h, w_h = float(cmds[k, 0]), float(cmds[k, 1])
        u_h = arc_increment(pose[2], v_h, w_h, T)
        d = delib.step(scan, pose, u_h, goal, mode=mode)
        # The recorded motion held straight: the paper mediator's corridor along U_h, the
        # same whatever the scheme (the predictive one measures along a predicted arc).
        d_straight = float(d.d_h)
        points = scan.hit_points()
        if loop.predictive is not None:  # the predictive scheme's mediator and sequencer
            d, s = loop.predictive.step(d, pose, (float(state[k, 0]), float(state[k, 1])),
                                        (v_h, w_h), u_h, scan, None)
        else:
            s = seq.step(pose, u_h, d.u_m, obstacle_points=points if want_points else None)
        u = s.u
        if limit is not None:
            u = limit_increment(u, pose, points, sc.safety, T, speed=float(state[k, 0]),
                                a_max=sc.platform.a_max)
        clear = footprint_clearance(plant.footprint(pose), points)
        step_h = math.hypot(u_h[0], u_h[1])
        moving = step_h >= NO_MOTION
        hit = bool(moving and d_straight < lookahead)
        speed = abs(v_h)
        out.append(AssessRecord(
            k=k, t=float(scan.time), x=float(pose[0]), y=float(pose[1]), theta=float(pose[2]),
            v_h=v_h, omega_h=w_h,
            uh_x=float(u_h[0]), uh_y=float(u_h[1]), uh_theta=float(u_h[2]),
            uc_x=float(d.u_c[0]), uc_y=float(d.u_c[1]), uc_theta=float(d.u_c[2]),
            u_x=float(u[0]), u_y=float(u[1]), u_theta=float(u[2]),
            p_h=float(d.p_h), p_c=float(d.p_c), d_h=float(d.d_h), d_c=float(d.d_c),
            alpha=float(d.alpha), phase=d.phase, theta_c=float(d.theta_c),
            blocked=bool(d.blocked), clearance=clear, would_hit=hit,
            ttc_s=d_straight / speed if hit and speed > 0 else math.inf,
            intervention_m=float(math.hypot(u[0] - u_h[0], u[1] - u_h[1])),
            stopped=bool(moving and math.hypot(u[0], u[1]) < STOP_FRACTION * step_h),
            solver_status=s.status, solve_us=float(s.solve_us),
        ))
        if progress is not None:
            progress(1)
    wall = time.perf_counter() - t0
    return AssessResult(recording=rec, records=out, command_source=source, mode=mode,
                        scheme=scheme, backend=loop.sequencer_name,
                        horizon=loop.sequencer_horizon, T=T, wall_time_s=wall,
                        lookahead=lookahead, warnings=assessment_warnings(rec, source))


def _finite(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def summarize_assessment(res: AssessResult) -> dict[str, Any]:
    """``summary.json`` of an assessment.

    Rates are fractions of the scans; ``alpha_total_variation`` is sum |alpha(k+1) -
    alpha(k)|; ``mean_intervention_m`` the mean of |U - U_h| (position part);
    ``speedup`` the recording's duration over the assessment's wall time.
    """
    rec = res.recording
    n = len(res.records)
    col = res.column
    alpha = col("alpha") if n else np.zeros(0)
    solve = col("solve_us") if n else np.zeros(1)
    clear = col("clearance") if n else np.zeros(0)
    ttc = col("ttc_s") if n else np.zeros(0)
    dur = rec.duration
    return {
        "recording": rec.source,
        "format": rec.format,
        "scans": n,
        "duration_s": dur,
        "synthetic_time": rec.synthetic_time,
        "topics": dict(rec.topics),
        "pose_source": rec.pose_source,
        "command_source": res.command_source,
        "mode": res.mode,
        "scheme": res.scheme,
        "T": res.T,
        "mean_alpha": float(alpha.mean()) if n else 0.0,
        "max_alpha": float(alpha.max()) if n else 0.0,
        "alpha_total_variation": alpha_total_variation(alpha),
        "correction_fraction": float(np.mean(col("phase") == "correction")) if n else 0.0,
        "stopped_fraction": float(np.mean(col("stopped"))) if n else 0.0,
        "would_hit_fraction": float(np.mean(col("would_hit"))) if n else 0.0,
        "min_ttc_s": _finite(float(ttc.min())) if n else None,
        "min_clearance_m": _finite(float(clear.min())) if n else None,
        "mean_intervention_m": float(col("intervention_m").mean()) if n else 0.0,
        "blocked_fraction": float(np.mean(col("blocked"))) if n else 0.0,
        "wall_time_s": res.wall_time_s,
        "speedup": (dur / res.wall_time_s) if res.wall_time_s > 0 and dur > 0 else None,
        "warnings": list(res.warnings),
        "sequencer": {
            "backend": res.backend,
            "horizon": res.horizon,
            "solve_us_median": float(np.median(solve)),
            "solve_us_p99": float(np.percentile(solve, 99)),
        },
    }


def trace_rows(res: AssessResult) -> Sequence[Sequence[Any]]:
    """The records as CSV rows (header :data:`ASSESS_COLUMNS`): bools as 0/1, floats repr'd."""
    rows = []
    for r in res.records:
        row: list[Any] = []
        for name in ASSESS_COLUMNS:
            v = getattr(r, name)
            if isinstance(v, bool):
                row.append(int(v))
            elif isinstance(v, float):
                row.append(repr(float(v)) if math.isfinite(v) else str(v))
            else:
                row.append(v)
        rows.append(row)
    return rows
