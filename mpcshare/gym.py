r"""The closed loop as a Gymnasium environment: the agent holds the joystick.

:class:`SharedControlEnv` runs the same :class:`~mpcshare.loop.Loop` as ``mpcshare run``;
the agent takes the human's place (``mode="collaborative"``: the ANM and the sequencer
still arbitrate and shape what the agent commands; ``"human"``: the agent drives alone;
``"anm"``: the action is ignored). One ``step`` is one period T of the loop.

Action
    ``Box([-1, -1], [1, 1], float32)``: the joystick's ``(v_axis, omega_axis)``, forward and
    counter-clockwise positive, mapped to (v, omega) by the loop exactly as a person's stick.
    Out-of-range actions are clipped; a non-finite one is an invalid stick reading
    (``valid = False``, axes 0).

Observation (``Dict``, all float32)
    ``scan``: the laser's ranges in [m] at the current pose (the scenario's laser, with its
    noise drawn from a stream seeded by the episode's seed; no return ``+inf`` and invalid
    ``NaN`` read ``range_max``, below ``range_min`` reads 0), in ``[0, range_max]``;
    ``pose``: ``(x, y, theta)`` in [m, m, rad], theta wrapped to (-pi, pi];
    ``goal``: the goal's position relative to the platform, in the platform frame
    ``(ahead, left)`` in [m];
    ``velocity``: the platform's ``(v, omega)`` in [m/s, rad/s] (the plant has acceleration
    limits, so pose alone is not a state), within ``v_max``, ``omega_max``.
    Position bounds are physical: no farther from the start than ``v_max * t_max`` (+1 m).

Reward (:class:`RewardParams`, per step)
    ``progress * (d_k - d_{k+1}) / (v_max T)`` (``d`` the distance to the goal: +1 per step
    driving straight at the goal at full speed) ``+ step + alpha_weight * alpha_k``, plus
    ``goal`` on reaching the goal, ``collision`` on a collision, ``fall`` on a fall.

Episode end
    ``terminated`` on goal, collision or fall (or any other end the loop declares but
    timeout); ``truncated`` on the scenario's timeout ``sim.t_max``.

Seeding
    ``reset(seed=s)`` gives the loop the seed ``s`` (as ``mpcshare run --seed s``), so a
    seeded episode is reproducible; ``reset()`` without a seed draws one from the env's
    ``np_random``.

Registered as ``mpcshare/SharedControl-v0`` when this module is imported
(``gymnasium.make("mpcshare.gym:mpcshare/SharedControl-v0")`` imports it for you).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

from mpcshare._angles import wrap_angle
from mpcshare.drive.record import TIMING_COLUMNS
from mpcshare.errors import InputError
from mpcshare.human import HumanInput
from mpcshare.loop import StepRecord
from mpcshare.runspec import RunSpec
from mpcshare.scenario import Scenario

ENV_ID = "mpcshare/SharedControl-v0"

#: The override every environment applies first (see :class:`SharedControlEnv`).
NO_SWITCH_ON_CHECK = "safety.switch_on_requires_neutral=false"


@dataclass(frozen=True)
class RewardParams:
    """Weights of the reward (see the module docstring).

    Attributes
    ----------
    progress : float
        Weight of the progress toward the goal, per ``v_max * T`` metres.
    goal, collision, fall : float
        Added once when the episode ends that way.
    step : float
        Added every step (negative: a time penalty).
    alpha_weight : float
        Times the step's alpha (negative: penalise needing the ANM's correction).
    """

    progress: float = 1.0
    goal: float = 10.0
    collision: float = -10.0
    fall: float = -10.0
    step: float = 0.0
    alpha_weight: float = 0.0


class ActionSource:
    """The human source whose next input is the environment's last action."""

    label = "gymnasium action"

    def __init__(self) -> None:
        self.action = np.zeros(2)

    def reset(self, rng: np.random.Generator) -> None:
        """Centre the stick (``rng`` is unused)."""
        self.action = np.zeros(2)

    def step(self, t: float, pose: np.ndarray) -> HumanInput:
        """The stick as the action set it; a non-finite action is an invalid reading."""
        a = self.action
        if not np.all(np.isfinite(a)):
            return HumanInput(t=float(t), v_axis=0.0, omega_axis=0.0, valid=False)
        return HumanInput(t=float(t), v_axis=float(a[0]), omega_axis=float(a[1]), valid=True)


class SharedControlEnv(gymnasium.Env):
    """Shared control of a platform with an agent at the joystick (see the module docstring).

    Parameters
    ----------
    scenario : str or Scenario
        A built-in scenario name, a TOML file, or a loaded :class:`~mpcshare.scenario.Scenario`.
    mode : {"collaborative", "human", "anm"}
        Who drives, as for ``mpcshare run``.
    overrides : sequence of str
        ``KEY=VALUE`` scenario overrides, applied to a loaded scenario as to a named one.
        One rule for every scenario: ``safety.switch_on_requires_neutral=false`` is applied
        first (a policy's first action is no stick at switch-on; without this the
        supervisor would hold most episodes still), so only an override of it restores
        the switch-on check.
    render_mode : {None, "rgb_array", "human"}
        ``rgb_array``: :meth:`render` returns the drive view as an (H, W, 3) uint8 array;
        ``human``: the view in a pygame window, updated every step.
    reward : RewardParams
        The reward's weights.
    backend, horizon : optional
        The sequencer's backend and horizon M, as for ``mpcshare run``.
    """

    metadata: dict[str, Any] = {"render_modes": ["rgb_array", "human"], "render_fps": 10}

    def __init__(
        self,
        scenario: str | Scenario = "paper-obstacles",
        mode: str = "collaborative",
        overrides: Sequence[str] = (),
        render_mode: str | None = None,
        reward: RewardParams = RewardParams(),  # noqa: B008 - frozen, immutable default
        backend: str | None = None,
        horizon: int | None = None,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise InputError("argument", "render_mode",
                             f"must be None or one of {self.metadata['render_modes']}")
        # A policy is not a physical stick at switch-on: its first action is whatever it
        # is, so the supervisor's switch-on check (refuse a deflected stick until neutral)
        # would freeze most episodes. Off here, for a scenario given by name, by file or
        # loaded, before the caller's overrides; every other safety response stays on.
        # Pass "safety.switch_on_requires_neutral=true" to restore it.
        self.run_spec = RunSpec(scenario, mode=mode, seed=0,
                             overrides=(NO_SWITCH_ON_CHECK, *overrides), backend=backend,
                             horizon=horizon)
        self.source = ActionSource()
        self.loop = self.run_spec.make_loop(human=self.source)
        self.scenario = self.loop.scenario
        self.mode = mode
        self.render_mode = render_mode
        self.reward_params = reward
        T = self.scenario.sim.T
        self.metadata = {**self.metadata, "render_fps": 1.0 / T}

        lp = self.scenario.laser
        self.range_max = float(lp.range_max)
        n = len(self.loop.laser.scan(self.loop.pose, None, 0.0).ranges)
        # Finite bounds from physics: in t_max at v_max the platform gets no farther.
        pf = self.scenario.platform
        reach = 1.01 * pf.v_max * self.scenario.sim.t_max + 1.0
        x0, y0 = float(self.scenario.start[0]), float(self.scenario.start[1])
        g = math.hypot(self.loop.goal[0] - x0, self.loop.goal[1] - y0) + reach

        def box(lo: Sequence[float], hi: Sequence[float]) -> spaces.Box:
            return spaces.Box(np.array(lo, dtype=np.float32), np.array(hi, dtype=np.float32),
                              dtype=np.float32)

        self.action_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self.observation_space = spaces.Dict({
            "scan": spaces.Box(0.0, self.range_max, shape=(n,), dtype=np.float32),
            "pose": box([x0 - reach, y0 - reach, -np.pi], [x0 + reach, y0 + reach, np.pi]),
            "goal": box([-g, -g], [g, g]),
            "velocity": box([-pf.v_max, -pf.omega_max], [pf.v_max, pf.omega_max]),
        })
        self._obs_rng = np.random.default_rng(0)
        self._record: StepRecord | None = None
        self._trail: list[tuple[float, float]] = []
        self._end: tuple[str, str | None] | None = None
        self._view: Any = None
        self._screen: Any = None
        self._clock: Any = None
        self.episode_seed = 0

    # -- observation and reward ------------------------------------------------------------
    def _goal_distance(self) -> float:
        p, g = self.loop.pose, self.loop.goal
        return math.hypot(g[0] - p[0], g[1] - p[1])

    def _obs(self) -> dict[str, np.ndarray]:
        loop = self.loop
        pose = loop.pose
        r = np.array(loop.laser.scan(pose, self._obs_rng, loop.t).ranges, dtype=float)
        r[np.isposinf(r) | np.isnan(r)] = self.range_max
        r[np.isneginf(r)] = 0.0
        r = np.clip(r, 0.0, self.range_max)
        th = float(pose[2])
        dx, dy = loop.goal[0] - pose[0], loop.goal[1] - pose[1]
        c, s = math.cos(th), math.sin(th)
        st = loop.state
        pf = self.scenario.platform
        return {
            "scan": r.astype(np.float32),
            "pose": np.array([pose[0], pose[1], wrap_angle(th)], dtype=np.float32),
            "goal": np.array([c * dx + s * dy, -s * dx + c * dy], dtype=np.float32),
            "velocity": np.array([np.clip(st.v, -pf.v_max, pf.v_max),
                                  np.clip(st.omega, -pf.omega_max, pf.omega_max)],
                                 dtype=np.float32),
        }

    def _info(self) -> dict[str, Any]:
        end = self._end
        return {
            "t": float(self.loop.t),
            "k": int(self.loop.k),
            "seed": int(self.episode_seed),
            "termination": end[0] if end else None,
            "hit": end[1] if end else None,
            "record": self._record_dict(),
        }

    def _record_dict(self) -> dict[str, Any] | None:
        """The last step's record without its measured times (so info is reproducible)."""
        if self._record is None:
            return None
        d = asdict(self._record)
        for name in TIMING_COLUMNS:
            d.pop(name, None)
        return d

    # -- Gymnasium API ---------------------------------------------------------------------
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """Start an episode at the scenario's start; ``seed`` seeds the loop (see above)."""
        super().reset(seed=seed)
        ep_seed = int(seed) if seed is not None else int(self.np_random.integers(0, 2**31 - 1))
        self.episode_seed = ep_seed
        self.loop.seed = ep_seed
        self.loop.reset()
        # The observation's laser noise: a third child stream beside the loop's two.
        self._obs_rng = np.random.default_rng(np.random.SeedSequence(ep_seed).spawn(3)[2])
        self._record = None
        self._end = None
        self._trail = [(float(self.loop.pose[0]), float(self.loop.pose[1]))]
        obs = self._obs()
        if self.render_mode == "human":
            self._render_human()
        return obs, self._info()

    def step(
        self, action: Any
    ) -> tuple[dict[str, np.ndarray], float, bool, bool, dict[str, Any]]:
        """One period T of the loop with the action as the joystick."""
        if self._end is not None:
            raise RuntimeError("the episode has ended: call reset() before step()")
        a = np.asarray(action, dtype=float).reshape(2)
        self.source.action = np.where(np.isfinite(a), np.clip(a, -1.0, 1.0), np.nan)
        rp = self.reward_params
        d0 = self._goal_distance()
        rec = self.loop.step()
        self._record = rec
        self._trail.append((float(self.loop.pose[0]), float(self.loop.pose[1])))
        d1 = self._goal_distance()
        sc = self.scenario
        reward = rp.progress * (d0 - d1) / (sc.platform.v_max * sc.sim.T)
        reward += rp.step + rp.alpha_weight * float(rec.alpha)
        self._end = self.loop.outcome()
        terminated = truncated = False
        if self._end is not None:
            kind = self._end[0]
            truncated = kind == "timeout"
            terminated = not truncated
            reward += {"goal": rp.goal, "collision": rp.collision, "fall": rp.fall}.get(kind, 0.0)
        obs = self._obs()
        if self.render_mode == "human":
            self._render_human()
        return obs, float(reward), terminated, truncated, self._info()

    # -- rendering -------------------------------------------------------------------------
    def _draw(self) -> Any:
        from mpcshare.drive.view import DriveView, Frame

        if self._view is None:
            self._view = DriveView(self.scenario, self.loop.world)
        pose = self.loop.pose
        hits = self.loop.laser.scan(pose, None, self.loop.t).hit_points()
        end = self._end
        lines = [f"mode: {self.mode}   seed: {self.episode_seed}", "source: gymnasium action"]
        return self._view.draw(Frame(pose=pose, record=self._record, hits=hits,
                                     trail=np.asarray(self._trail),
                                     outcome=end[0] if end else None,
                                     hit=end[1] if end else None, t=self.loop.t, lines=lines))

    def _render_human(self) -> None:
        from mpcshare.drive import open_window

        surf = self._draw()
        pg = self._view.pg
        if self._screen is None:
            self._screen = open_window(self._view.size, f"mpcshare: {self.scenario.name}")
            self._clock = pg.time.Clock()
        pg.event.pump()
        self._screen.blit(surf, (0, 0))
        pg.display.flip()
        self._clock.tick(self.metadata["render_fps"])

    def render(self) -> np.ndarray | None:
        """``rgb_array``: the view as (H, W, 3) uint8; ``human``: drawn in step; else None."""
        if self.render_mode == "rgb_array":
            self._draw()
            return self._view.to_array()
        if self.render_mode == "human":
            self._render_human()
        return None

    def close(self) -> None:
        """Close the window, if one was opened."""
        if self._screen is not None:
            self._view.pg.display.quit()
            self._screen = None


if ENV_ID not in gymnasium.registry:
    gymnasium.register(id=ENV_ID, entry_point="mpcshare.gym:SharedControlEnv")
