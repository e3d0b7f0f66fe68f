r"""The shared-control node without a transport: messages in, one command per period out.

A robot gives the node what the simulator gives the loop, as messages: the laser's scans,
the joystick's samples (or a human's twist), the odometry. Each :meth:`SharedControlNode.tick`
is one step k of :class:`mpcshare.loop.Loop` on the latest of them::

    on_scan / on_joy | on_cmd / on_odom   (any order, any rate; malformed ones are counted)
    tick(now) -> (v, omega)               (once per period T: publish it as cmd_vel)

The step is the loop's, with the same layers built from the same scenario: the fault
injector, the safety supervisor's verdict on the joystick and the scan, U_h along the arc,
the deliberative layer (VFH, the indices, alpha), the sequencer, the speed limit near
obstacles, the protective stop and the execution layer. The execution layer predicts the
period from the odometry's state (pose and twist) and the node sends its mean command
``(v_cmd, omega_cmd)``; the robot's own base controller tracks it. A brake (a stale
joystick, any scan fault, a refused command) is the zero twist: the base decelerates
within its limits, as :meth:`~mpcshare.execution.ExecutionLayer.brake` assumes.

What the node adds, and the loop does not need:

* A scan is placed where the laser was at the scan's own time stamp: the odometry nearest
  in time (interpolated between the two around it), composed with the laser's offset in
  the base frame (:class:`~mpcshare.node.params.NodeParams`; no tf needed).
* Malformed messages are rejected and counted in :attr:`SharedControlNode.rejected`: a scan
  whose ``ranges`` do not match its angles, a Joy without the configured axes, non-finite
  odometry. A NaN or infinite joystick axis is counted too, and handed on to the
  supervisor, which zeroes and latches it (a dropped sample would leave the previous
  deflection in force until it went stale); a faulty sample is checked at the next tick
  even if a good one came after it.
* Before the first scan the scan is empty (``scan_empty``: brake); before the first joystick
  sample the stick is neutral, stamped at the start (``joystick_stale`` after the
  timeout); without odometry, or with odometry older than ``odom_timeout``, the command is
  zero and the fault is ``odom_missing`` / ``odom_stale``.
* Times are seconds since ``t0`` (the run's start), so that the scenario's fault schedule
  and the records read as in the simulator.

No ROS import here: :mod:`mpcshare.ros` is one transport of it.
"""

from __future__ import annotations

import bisect
import math
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from mpcshare.deliberative import DeliberativeLayer
from mpcshare.execution import ExecutionLayer, ExecutionOutput, UnicycleState
from mpcshare.human import HumanInput, arc_increment, joystick_to_command
from mpcshare.loop import MODES, Loop, StepRecord, step_record
from mpcshare.node.params import NodeParams
from mpcshare.predictive import PredictiveLayer
from mpcshare.runspec import RunSpec
from mpcshare.safety.faults import FaultInjector
from mpcshare.safety.guard import SafetyGuard
from mpcshare.safety.supervisor import SafetySupervisor
from mpcshare.scenario import Scenario
from mpcshare.schemes import scheme_names
from mpcshare.sequencer import Sequencer
from mpcshare.world.params import MAX_COORDINATE
from mpcshare.world.scan import LaserScan

__all__ = ["MAX_ODOM_SPEED", "SCHEMES", "NodeStatus", "SharedControlNode", "yaw_of_quaternion"]

#: The shared-control schemes a node runs: every registered one (:mod:`mpcshare.schemes`).
SCHEMES = tuple(scheme_names())

_TAU = 2.0 * math.pi
#: A scan may span one turn, and this much more for the rounding of its fields [rad].
_SPAN_TOL = 1e-6
#: Odometry faster than this multiple of the platform's limits is rejected [-].
MAX_ODOM_SPEED = 10.0


@dataclass(frozen=True)
class NodeStatus:
    """What one tick did (the ``/shared_control/state`` message).

    Attributes
    ----------
    t : float
        Tick time in [s] since the start.
    v, omega : float
        The command sent, [m/s] and [rad/s].
    alpha : float
        The mediator's weight of the ANM (0: the human's step; NaN when no step ran).
    phase : str
        The mediator's phase ("" when no step ran).
    p_h, p_c : float
        Non-collision indices of the human's and the ANM's directions [-].
    fault : str
        The faults of this tick, ``+``-joined; "" if none.
    protective : bool
        The protective stop refused the command and the platform brakes.
    rejected : int
        Malformed messages rejected so far (all inputs).
    """

    t: float
    v: float
    omega: float
    alpha: float
    phase: str
    p_h: float
    p_c: float
    fault: str
    protective: bool
    rejected: int


def _finite(*xs: float) -> bool:
    try:
        return all(math.isfinite(float(x)) for x in xs)
    except (TypeError, ValueError, OverflowError):
        return False


def yaw_of_quaternion(q: Sequence[float]) -> float | None:
    """The yaw [rad] of a quaternion (x, y, z, w): its rotation about z, in (-pi, pi].

    ``atan2(2 (w z + x y), w^2 + x^2 - y^2 - z^2)`` is the same for any positive multiple
    of q, so an unnormalised quaternion reads as its unit one. None when q is no rotation:
    a component not finite, or a norm below 1e-6 (a zeroed message) or beyond 1e6.
    """
    try:
        x, y, z, w = (float(c) for c in q)
    except (TypeError, ValueError, OverflowError):
        return None
    if not _finite(x, y, z, w):
        return None
    n = math.sqrt(x * x + y * y + z * z + w * w)
    if not 1e-6 <= n <= 1e6:
        return None
    x, y, z, w = x / n, y / n, z / n, w / n
    return math.atan2(2.0 * (w * z + x * y), w * w + x * x - y * y - z * z)


def _planar_pose(position: Sequence[float],
                 orientation: Sequence[float]) -> tuple[float, float, float] | str:
    """(x, y, yaw) of a pose message's position and quaternion, or what is wrong with it.

    ``"fields"``: a position without two numbers; ``"quaternion"``: no rotation.
    """
    try:
        x, y = float(position[0]), float(position[1])
    except (IndexError, KeyError, TypeError, ValueError, OverflowError):
        return "fields"
    yaw = yaw_of_quaternion(orientation)
    return "quaternion" if yaw is None else (x, y, yaw)


class SharedControlNode:
    """One scenario's shared control, fed by messages (see the module docstring).

    Parameters
    ----------
    scenario : Scenario
        The platform and every layer's parameters (its world is not used: the laser is).
    mode : {"collaborative", "human", "anm"}
        Who drives, as in :class:`~mpcshare.loop.Loop`.
    params : NodeParams, optional
        How the input messages are read.
    t0 : float
        The start time [s] of the clock that stamps the messages; node time is ``now - t0``.
    goal : sequence of float, optional
        (3,) the ANM's destination [m, m, rad] in the odometry's frame; default the
        scenario's goal.
    predictive : bool, optional
        Overrides the scenario's scheme as ``Loop(..., predictive=...)`` does (None: the
        scheme decides).
    loop : Loop, optional
        The loop whose layers to use (its scenario and mode win over the arguments); see
        :meth:`from_spec`.
    """

    def __init__(
        self,
        scenario: Scenario,
        mode: str = "collaborative",
        params: NodeParams | None = None,
        t0: float = 0.0,
        goal: Sequence[float] | None = None,
        predictive: bool | None = None,
        loop: Loop | None = None,
    ) -> None:
        if mode not in MODES:
            raise ValueError(f"mode: must be one of {MODES}, got {mode!r}")
        # The loop's layers, built by the loop itself, so that every scheme's choice of
        # layers is made in one place (its world, laser and human model go unused).
        if loop is None:
            loop = Loop(scenario, mode=mode, seed=0, predictive=predictive)
        self._loop = loop
        self.scenario = sc = loop.scenario
        self.mode = loop.mode
        self.params = params if params is not None else NodeParams()
        self.T = sc.sim.T
        self.deliberative: DeliberativeLayer = loop.deliberative
        self.sequencer: Sequencer = loop.sequencer
        self.predictive: PredictiveLayer | None = loop.predictive
        if self.predictive is not None:  # nothing reads them here, and a node runs for hours
            self.predictive.keep_plans = False
        self.execution: ExecutionLayer = loop.execution
        self.injector: FaultInjector = loop.injector
        self.supervisor: SafetySupervisor = loop.supervisor
        self.guard: SafetyGuard = loop.guard
        p = self.params
        self.laser_offset = (
            float(sc.laser.mount_x if p.laser_x is None else p.laser_x),
            float(0.0 if p.laser_y is None else p.laser_y),
            float(0.0 if p.laser_yaw is None else p.laser_yaw),
        )
        self.t0 = float(t0)
        self.goal = np.asarray(sc.goal if goal is None else goal, dtype=float).reshape(3)
        self.reset()

    @classmethod
    def from_spec(cls, spec: RunSpec, scheme: str | None = None,
                  **kw: object) -> SharedControlNode:
        """A node on the loop of a :class:`~mpcshare.runspec.RunSpec`, and a scheme.

        ``scheme`` (one of :data:`SCHEMES`) overrides the scenario's, as ``--scheme`` does;
        None: the scenario's. Bad input is an :class:`~mpcshare.errors.InputError`, as for
        every entry point.
        """
        loop = (spec if scheme is None else replace(spec, scheme=scheme)).make_loop()
        return cls(loop.scenario, loop.mode, loop=loop, **kw)  # type: ignore[arg-type]

    def reset(self, t0: float | None = None) -> None:
        """Switch-on: no inputs yet, every layer at rest, the supervisor latched."""
        if t0 is not None:
            self.t0 = float(t0)
        self._loop.reset()  # every layer, as the loop resets them
        self._scan: LaserScan | None = None
        self._scan_placed: LaserScan | None = None
        self._joy: HumanInput | None = None
        self._joy_fault: HumanInput | None = None
        self._odom_t: list[float] = []
        self._odom: list[UnicycleState] = []
        #: Malformed messages rejected, by reason (e.g. ``scan_ranges``, ``joy_nan``).
        self.rejected: Counter[str] = Counter()
        self.k = 0
        self._last_tick = -math.inf
        self.record: StepRecord | None = None
        self.output: ExecutionOutput | None = None
        self.status: NodeStatus | None = None

    # -- inputs ------------------------------------------------------------------------------
    def _reject(self, reason: str) -> bool:
        self.rejected[reason] += 1
        return False

    def on_scan(self, scan: LaserScan) -> bool:
        """Take a scan in the laser's own frame (``pose`` is ignored), stamped ``scan.time``.

        ``time`` is in the clock of :attr:`t0`. Returns False (and counts it) if the
        message is malformed: non-finite fields, a zero increment, ``range_min`` negative or
        not below ``range_max``, a span beyond one turn (``scan_fields``); a number of
        ranges that does not match ``(angle_max - angle_min) / angle_increment + 1``
        (``scan_ranges``); more than ``max_beams`` beams (``scan_beams``); a stamp older than
        the scan held (``scan_order``). A negative increment (a laser mounted upside down)
        is turned into a positive one. Ranges are REP 117's: NaN, +inf and values outside
        [range_min, range_max] are readings, for the supervisor and the layers to judge.
        """
        try:
            amin, amax = float(scan.angle_min), float(scan.angle_max)
            inc = float(scan.angle_increment)
            rmin, rmax = float(scan.range_min), float(scan.range_max)
            ranges = np.asarray(scan.ranges, dtype=float).ravel()
            stamp = float(scan.time)
        except (TypeError, ValueError, OverflowError):
            return self._reject("scan_fields")
        if not _finite(amin, amax, inc, rmin, rmax, stamp) or inc == 0.0 \
                or not 0.0 <= rmin < rmax or abs(amax - amin) > _TAU + _SPAN_TOL:
            return self._reject("scan_fields")
        beams = (amax - amin) / inc  # finite: |span| <= 2 pi, |inc| > 0 ... or overflowed
        if not math.isfinite(beams) or ranges.size != round(beams) + 1:
            return self._reject("scan_ranges")
        if ranges.size > self.params.max_beams:
            return self._reject("scan_beams")
        if self._scan is not None and stamp - self.t0 < self._scan.time:
            return self._reject("scan_order")
        if inc < 0.0:
            amin, amax, inc, ranges = amax, amin, -inc, ranges[::-1].copy()
        angles = amin + inc * np.arange(ranges.size)  # as the simulated laser's
        self._scan = LaserScan(amin, amax, inc, rmin, rmax, ranges, time=stamp - self.t0,
                               _angles=angles)
        self._scan_placed = None
        return True

    def _axis(self, a: float, scale: float) -> float:
        dz = self.params.joy_deadzone
        a = float(a)
        if dz > 0.0 and math.isfinite(a):
            a = 0.0 if abs(a) <= dz else math.copysign((abs(a) - dz) / (1.0 - dz), a)
        return a * scale

    def on_joy(self, axes: Sequence[float], stamp: float) -> bool:
        """Take a joystick sample: ``axes`` as in ``sensor_msgs/Joy``, stamped ``stamp``.

        The configured axes are read, deadzoned and scaled. A message without them is
        rejected (``joy_axes``), and so is one older than the sample held (``joy_order``: a
        late centred sample must not undo a newer deflection, nor a late deflection a newer
        centring). A faulty sample (a NaN or infinite axis, ``joy_nan``; a deflection beyond
        full, ``joy_range``; a stamp that is not finite, ``joy_stamp``) is counted and
        handed to the supervisor, which zeroes it and latches until neutral. Returns whether
        the sample is a usable reading.
        """
        p = self.params
        try:
            a_v = float(axes[p.joy_linear_axis])
            a_w = float(axes[p.joy_angular_axis])
            stamp = float(stamp)
        except (IndexError, KeyError, TypeError, ValueError, OverflowError):
            return self._reject("joy_axes")
        inp = HumanInput(stamp - self.t0, self._axis(a_v, p.joy_linear_scale),
                         self._axis(a_w, p.joy_angular_scale), _finite(stamp))
        return self._take(inp, "joy", _finite(a_v, a_w))

    def _take(self, inp: HumanInput, kind: str, finite: bool) -> bool:
        """Hold the latest sample, and the first faulty one since the last tick.

        A sample the supervisor would fault on its own (a non-finite or out-of-range axis,
        invalid) is what the next tick checks even if a good one followed it: a device
        fault between two ticks must latch, not be overwritten unseen. Returns whether it
        is a usable reading; a faulty one is counted (``KIND_nan``, ``KIND_range``,
        ``KIND_stamp``), an older one than the sample held rejected (``KIND_order``).
        """
        if self._joy is not None and inp.t < self._joy.t:
            return self._reject(f"{kind}_order")
        good = bool(inp.valid and finite and abs(inp.v_axis) <= 1.0
                    and abs(inp.omega_axis) <= 1.0)
        if not good:
            reason = "stamp" if not inp.valid else "nan" if not finite else "range"
            self._reject(f"{kind}_{reason}")
            if self._joy_fault is None:
                self._joy_fault = inp
        self._joy = inp
        return good

    def on_cmd(self, v: float, omega: float, stamp: float) -> bool:
        """Take the human's command as a twist ([m/s], [rad/s]) instead of a joystick.

        Read as the deflection ``(v / v_max, omega / omega_max)``: beyond the platform's
        limits it is out of range, and the supervisor latches it. Faults are counted as
        :meth:`on_joy`'s (``cmd_nan``, ``cmd_range``, ``cmd_stamp``, ``cmd_order``).
        """
        pl = self.scenario.platform
        try:
            v, omega, stamp = float(v), float(omega), float(stamp)
        except (TypeError, ValueError, OverflowError):
            return self._reject("cmd_fields")
        return self._take(HumanInput(stamp - self.t0, v / pl.v_max, omega / pl.omega_max,
                                     _finite(stamp)), "cmd", _finite(v, omega))

    def on_odom(self, pose: Sequence[float], twist: Sequence[float], stamp: float) -> bool:
        """Take the odometry: ``pose`` (x, y, yaw) [m, m, rad], ``twist`` (v, omega).

        The yaw is unwrapped against the previous sample (the loop's heading is continuous).
        Samples must come in time order; an older one (``odom_order``), a non-finite one
        (``odom_nan``) or one beyond :data:`~mpcshare.world.params.MAX_COORDINATE` in x or y,
        or a twist beyond :data:`MAX_ODOM_SPEED` times the platform's limits
        (``odom_range``), is rejected.
        """
        try:
            x, y, yaw = (float(c) for c in pose)
            v, w = (float(c) for c in twist)
            t = float(stamp) - self.t0
        except (TypeError, ValueError, OverflowError):
            return self._reject("odom_fields")
        if not _finite(x, y, yaw, v, w, t):
            return self._reject("odom_nan")
        pl = self.scenario.platform
        if max(abs(x), abs(y)) > MAX_COORDINATE or abs(yaw) > MAX_COORDINATE \
                or abs(v) > MAX_ODOM_SPEED * pl.v_max or abs(w) > MAX_ODOM_SPEED * pl.omega_max:
            return self._reject("odom_range")
        if self._odom_t and t < self._odom_t[-1]:
            return self._reject("odom_order")
        if self._odom:
            prev = self._odom[-1].theta
            if abs(yaw - prev) > math.pi:
                yaw = prev + math.remainder(yaw - prev, _TAU)
        self._odom_t.append(t)
        self._odom.append(UnicycleState(x, y, yaw, v, w))
        if len(self._odom) > self.params.odom_history:
            del self._odom_t[0], self._odom[0]
        return True

    def on_odometry(self, position: Sequence[float], orientation: Sequence[float],
                    twist: Sequence[float], stamp: float) -> bool:
        """Take a ``nav_msgs/Odometry``: position (x, y[, z]) [m], orientation (x, y, z, w).

        The yaw is the quaternion's (:func:`yaw_of_quaternion`); a quaternion that is no
        rotation (norm 0, not finite) is rejected (``odom_quaternion``). Then as
        :meth:`on_odom`.
        """
        pose = _planar_pose(position, orientation)
        if isinstance(pose, str):
            return self._reject(f"odom_{pose}")
        return self.on_odom(pose, twist, stamp)

    def on_goal(self, goal: Sequence[float]) -> bool:
        """Set the ANM's destination (x, y, theta) [m, m, rad] in the odometry's frame."""
        try:
            g = np.asarray([float(c) for c in goal], dtype=float).reshape(3)
        except (TypeError, ValueError, OverflowError):
            return self._reject("goal_fields")
        if not np.all(np.isfinite(g)):
            return self._reject("goal_nan")
        if np.max(np.abs(g)) > MAX_COORDINATE:
            return self._reject("goal_range")
        self.goal = g
        return True

    def on_goal_pose(self, position: Sequence[float], orientation: Sequence[float]) -> bool:
        """Set the destination from a pose: position (x, y[, z]) [m], orientation (x, y, z, w).

        A quaternion that is no rotation is rejected (``goal_quaternion``).
        """
        pose = _planar_pose(position, orientation)
        if isinstance(pose, str):
            return self._reject(f"goal_{pose}")
        return self.on_goal(pose)

    # -- the pieces of a tick ----------------------------------------------------------------
    def _pose_at(self, t: float) -> tuple[float, float, float]:
        """The base's pose at time ``t`` from the odometry (interpolated, else the nearest)."""
        ts, od = self._odom_t, self._odom
        i = bisect.bisect_left(ts, t)
        if i < len(ts) and ts[i] == t:
            s = od[i]
            return s.x, s.y, s.theta
        if i == 0 or i == len(ts):
            s = od[0] if i == 0 else od[-1]
            return s.x, s.y, s.theta
        a, b = od[i - 1], od[i]
        f = (t - ts[i - 1]) / (ts[i] - ts[i - 1])
        return (a.x + f * (b.x - a.x), a.y + f * (b.y - a.y),
                a.theta + f * (b.theta - a.theta))

    def _placed_scan(self, t: float) -> LaserScan:
        """The latest scan, placed where the laser was at its stamp (empty before any)."""
        if self._scan is None:
            lp = self.scenario.laser
            return LaserScan(lp.angle_min, lp.angle_min, lp.angle_increment, lp.range_min,
                             lp.range_max, np.zeros(0), time=0.0)
        if self._scan_placed is None:
            x, y, th = self._pose_at(self._scan.time)
            lx, ly, lth = self.laser_offset
            c, s = math.cos(th), math.sin(th)
            pose = (x + lx * c - ly * s, y + lx * s + ly * c, th + lth)
            self._scan_placed = replace(self._scan, pose=pose)
        return self._scan_placed

    def _clock(self, t: float) -> str:
        """Check a tick's time and drop what its clock cannot have stamped; a fault or "".

        A time that is not finite is ``clock_invalid`` (counted ``tick_clock``). A time
        before the previous tick's is ``clock_backwards`` (counted ``tick_order``): the
        clock was reset (a bag played again, a simulator restarted), so every sample held
        is from the old run and every layer restarts as at switch-on (:meth:`reset`'s
        state, the counts kept). Samples stamped more than ``clock_tolerance`` after ``t``
        are dropped and counted (``scan_future``, ``joy_future``, ``odom_future``).
        """
        if not math.isfinite(t):
            self._reject("tick_clock")
            return "clock_invalid"
        if t < self._last_tick:
            self._reject("tick_order")
            rejected, k = self.rejected, self.k
            self.reset()
            self.rejected, self.k = rejected, k
            self._last_tick = t
            return "clock_backwards"
        self._last_tick = t
        ahead = t + self.params.clock_tolerance
        while self._odom_t and self._odom_t[-1] > ahead:
            self._reject("odom_future")
            del self._odom_t[-1], self._odom[-1]
        if self._scan is not None and self._scan.time > ahead:
            self._reject("scan_future")
            self._scan, self._scan_placed = None, None
        if self._joy is not None and self._joy.t > ahead:
            self._reject("joy_future")
            self._joy = None
        if self._joy_fault is not None and self._joy_fault.t > ahead:
            self._joy_fault = None
        return ""

    def _stop(self, t: float, fault: str) -> tuple[float, float]:
        self.record, self.output = None, None
        self.status = NodeStatus(t, 0.0, 0.0, math.nan, "", math.nan, math.nan, fault, False,
                                 sum(self.rejected.values()))
        self.k += 1
        return 0.0, 0.0

    def tick(self, now: float) -> tuple[float, float]:
        """One period of the loop at time ``now`` (the clock of :attr:`t0`): ``(v, omega)``.

        Returns the command to send in [m/s] and [rad/s]; :attr:`record` (a
        :class:`~mpcshare.loop.StepRecord`, ``clearance`` NaN: the node knows no map),
        :attr:`output` (the execution layer's prediction of the period) and :attr:`status`
        tell the rest.
        """
        try:
            t = float(now) - self.t0
        except (TypeError, ValueError, OverflowError):
            t = math.nan
        clock = self._clock(t)
        if clock:
            return self._stop(t, clock)
        if not self._odom:
            return self._stop(t, "odom_missing")
        if t - self._odom_t[-1] > self.params.odom_timeout + 1e-9:
            return self._stop(t, "odom_stale")
        sc = self.scenario
        state = self._odom[-1]
        pose = np.array([state.x, state.y, state.theta])

        # Sensing, with any injected fault; the supervisor checks both inputs before use.
        scan = self.injector.scan(t, self._placed_scan(t))
        raw = self._joy_fault or self._joy or HumanInput(0.0, 0.0, 0.0, True)
        self._joy_fault = None
        if self.mode == "anm":  # no human at the stick
            raw = HumanInput(t, 0.0, 0.0, True)
        verdict = self.supervisor.check(t, self.injector.human(t, raw), scan)
        # A substitute (blocked) scan is not a measurement: no memory takes it in (REP 117).
        measured = verdict.scan if verdict.scan is scan else None
        self.guard.observe(pose, scan, accepted=measured is not None)
        inp, scan = verdict.inp, verdict.scan

        # Human signal U_h(k): the joystick's (v, omega) along the exact arc over T.
        v_h, w_h = joystick_to_command(inp, sc.platform)
        u_h = arc_increment(pose[2], v_h, w_h, self.T)

        # Deliberative layer: U_c, the indices, alpha, the mediated increment.
        d = self.deliberative.step(scan, pose, u_h, self.goal, mode=self.mode)

        # Sequencer: U(k) = U_h(k) + U_a(0) tracking X_m (or the predictive layer's plan).
        seq_fail = "injected_failure" if self.injector.sequencer_fails(t) else None
        points = self.guard.obstacle_points(scan)
        if self.predictive is not None:
            d, s = self.predictive.step(d, pose, (state.v, state.omega), (v_h, w_h), u_h,
                                        measured, seq_fail)
        else:
            s = self.sequencer.step(pose, u_h, d.u_m, fail=seq_fail, obstacle_points=(
                points if self.guard.points_for_sequencer else None))

        # Guard and execution: predicted from the odometry's state; a brake is the zero twist.
        g = self.guard.execute(state, s.u, points, brake=verdict.brake,
                               command=s.command)
        out, refused = g.out, g.refused
        fault = "+".join(f for f in (verdict.fault, "sequencer_fail" if seq_fail else "") if f)

        self.record = step_record(self.k, t, pose, raw, u_h, d, s, g, fault, math.nan)
        self.output = out
        self.status = NodeStatus(t, out.v_cmd, out.omega_cmd, d.alpha, d.phase, d.p_h, d.p_c,
                                 fault, refused, sum(self.rejected.values()))
        self.k += 1
        return out.v_cmd, out.omega_cmd
