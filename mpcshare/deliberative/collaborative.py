r"""The collaborative scheme's reading of the person (issue 21): their steering is information.

The laser and the person each see what the other misses. When the person steers away from
where the platform is going, they are reacting to something, and from the stick alone (no
access to the world nor to what the person perceives) that is all the assistance can know:
the side they steer away from is a side they do not want. Two pieces, both from U_h's
history and the platform's pose only:

- :class:`PersonSide`, the side the person steers to, remembered. A reaction toward side s
  is the stick leaving the person's own course: its turn deflection departs from its mean
  over the last :data:`COURSE_TIME` by ``react_turn`` or more (a sudden turn), and the
  stick's direction in the world points :data:`REACT_ANGLE` or more beyond their course
  (the stick's world direction averaged over :data:`DIRECTION_TIME` while they are not
  reacting). It refuses the other side: the heading the platform had at that moment is
  remembered with s until the platform has gone ``keepout_distance`` without another
  reaction to that side. The first side wins while it is remembered (the turn back from a
  reaction is no new one). A course correction is not a reaction: pure pursuit steering
  back onto the person's line round the ANM's detour points the stick back at their
  course, not beyond it. (From the stick alone the two are told apart only so. Measured on
  our sweeps: counting every firm turn let the turn back onto the line refuse the
  detour's side and sent the chair to the drop-off; counting only turns whose own path is
  free of the laser's points missed reactions that turn toward the box the person does not
  see; asking two periods in a row missed reactions of one period; letting the latest
  reaction replace the remembered side timed out on 4 of 10 of fig. 9's draws.)
- :func:`yielding_direction`, the ANM's direction where the person's own path is blocked by
  what the laser sees: of the directions every ``SEARCH_STEP`` degrees up to ``fan`` either
  side of where the person's stick points, nearest first, the first along which the
  footprint is free for ``need``, among those the person has not steered away from: none on
  the remembered side -s of the remembered heading, and, while the person is turning now,
  none on the far side of their own direction. Nearest the person's direction: the detour
  that overrides the person least. Where no allowed direction is free, the ANM has none
  (NaN): it does not push, and the predictive sequencer alone keeps the footprint off the
  laser's points (a minimal-intervention safety filter round U_h).
"""

from __future__ import annotations

import math

import numpy as np

from mpcshare.deliberative.predictive import heading_path, swept_free_distance

#: Spacing in [deg] of the directions the collaborative ANM sweeps.
SEARCH_STEP = 15.0
#: Time in [s] over which the stick's turn is averaged into the person's course: a
#: reaction departs from it faster than a course correction (pure pursuit back onto a line
#: turns the stick gradually, as the heading error grows).
COURSE_TIME = 1.0
#: Time in [s] over which the stick's direction (world frame) is averaged into the
#: person's course, while they are not reacting.
DIRECTION_TIME = 2.0
#: A reaction's stick points at least this far [rad] beyond the person's course.
REACT_ANGLE = math.radians(15.0)


def stick_direction(theta: float, human, v_max: float, omega_max: float) -> float:
    """Where the stick points: theta + atan2(omega_h / omega_max, v_h / v_max) [rad]."""
    return float(theta) + math.atan2(float(human[1]) / omega_max, float(human[0]) / v_max)


class PersonSide:
    """The side the person steers to, remembered (module docstring): ``step(...) -> side``.

    Parameters
    ----------
    react_turn : float
        Departure of the stick's turn deflection omega_h / omega_max from its mean over the
        last :data:`COURSE_TIME` at or above which (with the stick pointing beyond the
        course, module docstring) the person reacts.
    keepout_distance : float
        Travel in [m] after the last reaction to the side before it is forgotten.
    omega_max : float
        The platform's turn-rate limit [rad/s] (the stick's full turn deflection).
    T : float
        Control period in [s].
    """

    def __init__(self, react_turn: float, keepout_distance: float, omega_max: float,
                 T: float, v_max: float = 0.5) -> None:
        self.react_turn = float(react_turn)
        self.v_max = float(v_max)
        self.dir_smoothing = min(1.0, float(T) / DIRECTION_TIME)
        self.keepout_distance = float(keepout_distance)
        self.omega_max = float(omega_max)
        self.smoothing = min(1.0, float(T) / COURSE_TIME)
        self.reset()

    def reset(self) -> None:
        """Nothing remembered."""
        self.side = 0  # +1: the person steered left (away from the right); -1: right
        self.heading = 0.0  # the platform's heading when they did [rad]
        self.travel = 0.0  # distance since the last reaction to that side [m]
        self.turning = 0  # the side the person reacts to now (0: none)
        self.course = 0.0  # the stick's turn deflection, low-passed over COURSE_TIME
        self.course_dir: float | None = None  # the stick's direction, low-passed [rad]
        self._last: np.ndarray | None = None

    def step(self, pose, human) -> int:
        """Update from this step's pose and command (v_h, omega_h); the remembered side."""
        pose = np.asarray(pose, dtype=float)
        if self._last is not None:
            self.travel += math.hypot(pose[0] - self._last[0], pose[1] - self._last[1])
        self._last = pose[:2].copy()
        v, turn = float(human[0]), float(human[1]) / self.omega_max
        away = turn - self.course
        self.course += self.smoothing * away
        stick = float(pose[2]) + math.atan2(turn, v / self.v_max)
        if self.course_dir is None or v < 0.0 or math.hypot(turn, v / self.v_max) < 0.02:
            self.course_dir = stick if v >= 0.0 else self.course_dir
            self.turning = 0
            return self._forget()
        off = math.remainder(stick - self.course_dir, math.tau)
        now = 0
        if abs(away) >= self.react_turn and abs(off) >= REACT_ANGLE and away * off > 0.0:
            now = 1 if away > 0 else -1
        # reacting while the stick leaves the course (at most about COURSE_TIME: the course
        # catches up with a turn held on)
        self.turning = now if self.side in (0, now) else 0
        if self.turning == 0:  # the course follows the stick while the person is not reacting
            self.course_dir += self.dir_smoothing * off
        self._forget()
        if self.turning != 0 and self.side in (0, self.turning):
            if self.side != self.turning:
                self.heading = float(pose[2])
            self.side, self.travel = self.turning, 0.0
        return self.side

    def _forget(self) -> int:
        if self.side != 0 and self.travel >= self.keepout_distance:
            self.side = 0
        return self.side

    def allowed(self, direction: float, person: float) -> bool:
        """Whether the ANM may head to ``direction`` [rad], the person's stick at ``person``."""
        if self.side != 0 and self.side * math.remainder(direction - self.heading,
                                                         math.tau) < -1e-9:
            return False
        return not (self.turning != 0
                    and self.turning * math.remainder(direction - person, math.tau) < -1e-9)


def yielding_direction(pose, person: float, side: PersonSide, pts, *, fan: float,
                       need: float, gain: float, kappa_max: float, lookahead: float,
                       step: float, half_length: float, half_width: float, margin: float,
                       prefer: int = 0) -> tuple[float, float]:
    """(direction [rad] or NaN, its free length [m]): the ANM's way (module docstring).

    ``person`` is the stick's direction [rad]; directions ``person`` +- k ``SEARCH_STEP``
    (k = 0, 1, .., ``fan`` / ``SEARCH_STEP``), nearest first, those on the side ``prefer``
    (+1 left, -1 right: the side of the ANM's detour so far; 0: the remembered side's, else
    left) one step before the other side's (a detour does not swap sides for a few
    degrees), the first allowed whose footprint path (:func:`heading_path`) is free for
    ``need`` [m]; else the freest allowed one if it is free longer than the person's own
    direction by a ``step``; else NaN.
    """
    n = int(fan // SEARCH_STEP)
    first = prefer if prefer != 0 else (1 if side.side >= 0 else -1)
    order = sorted([(0, 0.0)] + [(i + (0 if sg == first else 1), sg * i)
                                 for i in range(1, n + 1) for sg in (1, -1)])
    best_d, best = -1.0, math.nan
    d_person = 0.0
    for _rank, k in order:
        cand = person + math.radians(k * SEARCH_STEP)
        if not side.allowed(cand, person):
            continue
        path = heading_path(pose, cand, gain, kappa_max, lookahead, step)
        d = swept_free_distance(path, pts, step, half_length, half_width, margin,
                                lookahead, pose)
        if k == 0:
            d_person = d
        if d >= need - 1e-9:
            return math.remainder(cand, math.tau), d
        if d > best_d + 1e-9:
            best_d, best = d, cand
    if math.isfinite(best) and best_d >= d_person + step - 1e-9 and best_d > 0.0:
        return math.remainder(best, math.tau), best_d
    return math.nan, 0.0
