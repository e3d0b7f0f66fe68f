"""The collaborative scheme's layers behind one ``step`` (issue 21): the predictive ones, yielding.

The predictive scheme's mediator, sequencer and way out (:mod:`mpcshare.predictive`), with
the ANM's direction, its push and its manoeuvres made to yield to the person, from the stick
alone (``predictive.yield_person``, :mod:`mpcshare.deliberative.collaborative`):

1. **Direction.** Not VFH's: the free direction nearest where the stick points, never on
   the side the person has steered away from (:class:`PersonSide`,
   :func:`yielding_direction`). Where none is free, the ANM has no signal at all: the
   sequencer tracks the person's command alone and keeps the footprint off the laser's
   points (a minimal-intervention safety filter round U_h: it slides the platform along a
   wall the person pushes it against, it does not push anywhere else).
2. **Push.** While the person reacts along a way the laser sees free, the ANM gives no
   signal (the sequencer alone keeps the footprint off the laser's points; where their way
   is blocked, its direction is beyond their stick's, on their side) and alpha falls at
   once (no release delay, as fast as it rises): the person has taken the way.
3. **Way out, once where there is none.** The ANM backs out
   (:class:`~mpcshare.deliberative.predictive.Escape`) once per command of the person (a
   new one after the stick's direction has changed by :data:`COMMAND_CHANGE` or gone to
   rest), again only while each way out found a way round (a direction of its own after
   it) and from a new spot (:data:`NEW_SPOT`: not the dead end it backed out of), at most
   :data:`ESCAPES` times; going on after backing out, it keeps the way it found
   while it finds none. Where the person's path is blocked at
   once and the ANM has no way, the platform is held at rest (the sequencer is given the
   stop as the person's command) until the command changes: it stops and stays stopped,
   instead of trembling forward and back at the obstacle's margin.
"""

from __future__ import annotations

import math
from dataclasses import replace

from mpcshare.deliberative.collaborative import PersonSide, stick_direction, yielding_direction
from mpcshare.deliberative.predictive import (
    STICK_AT_REST,
    STILL_SPEED,
    arc_path,
    swept_free_distance,
)
from mpcshare.predictive import PredictiveLayer
from mpcshare.scenario import Scenario
from mpcshare.sequencer import SequencerStep

#: A change of the stick's direction in [rad] that makes a new command of the person.
COMMAND_CHANGE = math.radians(30.0)
#: Ways out for one command of the person, while each found a way round (a dead end: one).
ESCAPES = 3
#: ... and each from a new spot: this far [m] from where the last one began.
NEW_SPOT = 0.15


class CollaborativeLayer(PredictiveLayer):
    """The predictive layers yielding to the person (module docstring)."""

    def __init__(self, scenario: Scenario, T: float) -> None:
        super().__init__(scenario, T)
        q = scenario.predictive
        self.side = PersonSide(q.react_turn, q.keepout_distance, scenario.platform.omega_max,
                               T, scenario.platform.v_max)
        self.lookahead = scenario.mediator.lookahead
        self.margin = scenario.mediator.margin
        self.reset()

    def reset(self) -> None:
        """Forget alpha, the plan, the memory and the person's side."""
        super().reset()
        self.side.reset()
        self._escaped: float | None = None  # the stick's direction at the last back-out
        self._held: float | None = None  # the stick's direction when the hold began
        self._detour = 0  # the side of the person's direction the ANM's detour is on
        self._escapes = 0  # ways out for the person's current command
        self._way = False  # whether the ANM has had a direction since the last way out began
        self._backing = False  # whether it was backing out last step
        self._last_dir = math.nan  # the ANM's last direction [rad]
        self._spot = (math.inf, math.inf)  # where the last way out began [m]

    def step(self, d, pose, vel, human, u_h, scan, fail):
        """(deliberative output with the collaborative alpha and direction, SequencerStep)."""
        pl = self.platform
        pts = d.anm.points
        theta_c = self.signal(pose, human, pts)
        if math.isfinite(theta_c):
            self._way, self._last_dir = True, theta_c
        elif self.escape.commit and self.side.turning == 0:
            theta_c = self._last_dir  # going on round after backing out: the way it found
        med = self.mediator.step(pose, human, theta_c, pts, self.escape.floor,
                                 self.side.turning != 0)
        self.last_mediator = med
        stick = min(1.0, math.hypot(human[0] / pl.v_max, human[1] / pl.omega_max))
        speed = max(abs(float(human[0])), stick * self.v_nominal)
        now = stick_direction(pose[2], human, pl.v_max, pl.omega_max)
        asked = stick >= STICK_AT_REST
        fresh = self._fresh(now, asked, pose)
        anm = (speed, theta_c) if math.isfinite(theta_c) else None
        cmd = human
        reacting = self.side.turning != 0
        if self.escape.step(pose, vel, med.d_c, not math.isfinite(theta_c),
                            asked and not reacting and (self.escape.active or fresh)):
            back = theta_c if math.isfinite(theta_c) else float(pose[2])
            anm = (-min(speed, self.escape_speed), back)
            if not self._backing:  # a new way out
                self._escapes += 1
                self._way = False
                self._spot = (float(pose[0]), float(pose[1]))
            self._escaped = now if self._escaped is None else self._escaped
        elif asked and anm is None and med.d_h < self.sequencer.params.path_step:
            self._held = now if self._held is None else self._held
        self._backing = self.escape.active
        if self._held is not None and not self.escape.active:
            cmd = (0.0, 0.0)  # blocked both ways: stopped until the person's command changes
        ps = self.sequencer.step(pose, vel, cmd, anm, med.alpha if anm is not None else 0.0,
                                 scan=scan, fail=fail)
        if self.keep_plans:
            self.plans.append(ps.x)
        d = replace(d, alpha=med.alpha, phase=med.phase, p_h=med.p_h, p_c=med.p_c,
                    d_h=med.d_h, d_c=med.d_c, u_m=ps.x_ref[0] - pose, theta_c=theta_c)
        return d, SequencerStep(ps.u, ps.u - u_h, ps.status, ps.solve_us, ps.fallback,
                               ps.command)

    def _fresh(self, now: float, asked: bool, pose) -> bool:
        """Whether the command is new since the last back-out and hold (forgets them if so)."""
        for name in ("_escaped", "_held"):
            was = getattr(self, name)
            if was is not None and (not asked or abs(math.remainder(now - was, math.tau))
                                    >= COMMAND_CHANGE):
                setattr(self, name, None)
                self._escapes = 0
        moved = math.hypot(pose[0] - self._spot[0], pose[1] - self._spot[1]) >= NEW_SPOT
        if self._escaped is not None and self._way and moved and self._escapes < ESCAPES:
            return True  # the last way out found a way round: another from a new spot
        return self._escaped is None and self._held is None

    def signal(self, pose, human, points) -> float:
        """The ANM's direction [rad] this step (NaN: no signal), from the stick and the scan.

        While the person reacts (:attr:`PersonSide.turning`) along a way of their own that
        the laser sees free for ``yield_need``, none: they have taken the way, and the
        sequencer alone keeps the footprint off the laser's points (an ANM path on the same
        side but turning less sharply than their stick would still pull the chair back
        toward the side they steer away from). Where their way is blocked, the ANM's
        direction, beyond their stick's on the side they steer to.
        """
        direction = self._direction(pose, human, points)
        if self.side.turning != 0 and self._own_way_free(pose, human, points):
            return math.nan
        return direction

    def _own_way_free(self, pose, human, points) -> bool:
        """Whether the footprint along the person's own arc is free for ``yield_need``."""
        pl, q = self.platform, self.sequencer.params
        v, w = float(human[0]), float(human[1])
        if v < STILL_SPEED:
            return True
        own = arc_path(pose, v, w, q.yield_need, q.path_step)
        return swept_free_distance(own, points, q.path_step, 0.5 * pl.length, 0.5 * pl.width,
                                   self.margin, q.yield_need, pose) >= q.yield_need - 1e-9

    def _direction(self, pose, human, points) -> float:
        """The ANM's direction [rad] (NaN: none), from the stick and the laser's points."""
        pl, q = self.platform, self.sequencer.params
        v, w = float(human[0]), float(human[1])
        hl, hw = 0.5 * pl.length, 0.5 * pl.width
        stick = math.hypot(v / pl.v_max, w / pl.omega_max)
        self.side.step(pose, human)
        if v < -1e-9:  # the person backs: the ANM has no way of its own
            return math.nan
        if stick < STICK_AT_REST:
            return float(pose[2])
        person = stick_direction(pose[2], human, pl.v_max, pl.omega_max)
        kmax = pl.omega_max / STILL_SPEED  # it may slow down to turn: near a box, sharply
        direction, _ = yielding_direction(
            pose, person, self.side, points, fan=q.yield_fan, need=q.yield_need,
            gain=q.anm_gain, kappa_max=kmax, lookahead=self.lookahead, step=q.path_step,
            half_length=hl, half_width=hw, margin=self.margin, prefer=self._detour)
        off = math.remainder(direction - person, math.tau) if math.isfinite(direction) else 0.0
        if abs(off) > 1e-6:
            self._detour = 1 if off > 0 else -1
        elif math.isfinite(direction) and self.mediator.alpha <= 0.0:
            self._detour = 0  # the person's own way, and the ANM let go: the detour is over
        return direction
