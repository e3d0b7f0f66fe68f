"""A simulated robot for the node: the simulator's world, laser, human and plant.

What a chair gives a :class:`~mpcshare.node.core.SharedControlNode`, from the simulator:
:meth:`SimulatedRobot.sense` is the scan (in the laser's frame), the odometry and the
human's stick at time t; :meth:`SimulatedRobot.drive` holds a twist for one period, as a
base controller would, within the plant's acceleration and speed limits. The world, the
laser's noise stream, the human model and the end of a run (goal, collision, fall,
timeout) are those of the :class:`~mpcshare.loop.Loop` it wraps, so a run through the node
and a run of the loop start from the same seeds and end by the same rules.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from mpcshare.execution import UnicycleState
from mpcshare.human import HumanInput
from mpcshare.loop import Loop, StepRecord
from mpcshare.node.core import SharedControlNode
from mpcshare.scenario import Scenario
from mpcshare.world.scan import LaserScan

__all__ = ["NodeRun", "Sensed", "SimulatedRobot", "feed", "run_node"]


@dataclass(frozen=True)
class Sensed:
    """What the robot's sensors give at time ``t`` [s].

    ``scan`` in the laser's frame (its ``pose`` is the simulator's ground truth, which a
    node must not use), ``pose`` (x, y, theta) [m, m, rad] and ``twist`` (v, omega)
    [m/s, rad/s] the odometry (exact: the plant's state), ``joy`` the human's stick.
    """

    t: float
    scan: LaserScan
    pose: tuple[float, float, float]
    twist: tuple[float, float]
    joy: HumanInput


class SimulatedRobot:
    """The simulated platform a node drives (see the module docstring).

    Parameters
    ----------
    scenario : Scenario
        World, laser, human model and platform.
    seed : int
        Seeds the laser's noise and the human model, as :class:`~mpcshare.loop.Loop` does.
    mode : str
        Passed to the wrapped loop (the human model runs in every mode).
    """

    def __init__(self, scenario: Scenario, seed: int = 0, mode: str = "collaborative") -> None:
        self.loop = Loop(scenario, mode=mode, seed=seed)
        self.T = self.loop.T

    def reset(self) -> None:
        """Back to the start, at rest, every random stream re-seeded."""
        self.loop.reset()

    @property
    def t(self) -> float:
        """Simulated time [s]: k T."""
        return self.loop.t

    @property
    def state(self) -> UnicycleState:
        """The plant's state (pose and velocities)."""
        return self.loop.state

    def sense(self) -> Sensed:
        """The scan, the odometry and the stick at the current time (one call per period)."""
        lp = self.loop
        pose = lp.pose
        t = lp.t
        s = lp.state
        scan = lp.laser.scan(pose, lp._rng_laser, t, (s.v, s.omega))  # as Loop.step senses
        joy = lp.human.step(t, pose)
        return Sensed(t, scan, (s.x, s.y, s.theta), (s.v, s.omega), joy)

    def _advance(self, state: UnicycleState) -> None:
        lp = self.loop
        lp.state = state
        lp.k += 1
        lp.t = lp.k * lp.T

    def drive(self, v: float, omega: float) -> UnicycleState:
        """Hold the twist ``(v, omega)`` [m/s, rad/s] for one period T and advance time."""
        lp = self.loop
        n = lp.execution.controller.params.substeps
        dt = lp.T / n
        st = lp.state
        for _ in range(n):
            st = lp.execution.plant.step(st, v, omega, dt)
        self._advance(st)
        return st

    def follow(self, state: UnicycleState) -> None:
        """Put the plant where a period ended (an ideal base: the node's own prediction)."""
        self._advance(state)

    def outcome(self) -> tuple[str, str | None] | None:
        """How the run ends at the current pose (goal, collision, fall, timeout), or None."""
        return self.loop.outcome()


@dataclass
class NodeRun:
    """A closed-loop run of a node on a simulated robot.

    ``records`` are the node's :class:`~mpcshare.loop.StepRecord` rows (None for a tick
    that stopped without a step, e.g. no odometry), ``commands`` the (v, omega) sent,
    ``termination`` and ``hit`` as in :class:`~mpcshare.loop.RunResult`.
    """

    records: list[StepRecord | None]
    commands: list[tuple[float, float]]
    termination: str
    hit: str | None


def feed(node: SharedControlNode, s: Sensed, *, scan: bool = True, joy: bool = True) -> None:
    """Hand one period's sensing to a node: odometry first, then the stick, then the scan."""
    node.on_odom(s.pose, s.twist, s.t)
    if joy:
        node.on_joy([s.joy.omega_axis, s.joy.v_axis], s.joy.t)
    if scan:
        node.on_scan(s.scan)


def run_node(node: SharedControlNode, robot: SimulatedRobot, base: str = "twist",
             before_tick: Callable[[SharedControlNode, Sensed], None] | None = None) -> NodeRun:
    """Run ``node`` on ``robot`` until the run ends, one tick per period.

    Parameters
    ----------
    node : SharedControlNode
        A node at switch-on, its clock the robot's (``t0`` = 0).
    robot : SimulatedRobot
        The robot at its start.
    base : {"twist", "ideal"}
        "twist": the plant holds each tick's (v, omega) for the period, as a robot's base
        does with cmd_vel; "ideal": the plant ends the period where the node's execution
        layer predicted it (the loop's own execution, for a check against the loop).
    before_tick : callable, optional
        ``before_tick(node, sensed) -> None`` replaces :func:`feed` (to drop or corrupt
        messages).
    """
    if base not in ("twist", "ideal"):
        raise ValueError(f"base: must be twist or ideal, got {base!r}")
    # A run also ends "stopped" when a fault has held the platform at rest (the loop's
    # rule): the robot's loop asks the supervisor that saw the faults, the node's.
    robot.loop.supervisor = node.supervisor
    records: list[StepRecord | None] = []
    commands: list[tuple[float, float]] = []
    while (end := robot.outcome()) is None:
        s = robot.sense()
        if before_tick is None:
            feed(node, s)
        else:
            before_tick(node, s)
        v, w = node.tick(s.t)
        records.append(node.record)
        commands.append((v, w))
        out = node.output
        if base == "ideal" and out is not None:
            robot.follow(out.state)
        else:
            robot.drive(v, w)
    return NodeRun(records, commands, end[0], end[1])
