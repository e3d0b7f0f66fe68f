"""The Gymnasium environment: check_env passes, seeded resets are reproducible."""

from __future__ import annotations

import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from mpcshare.drive import ReplaySource
from mpcshare.gym import ENV_ID, SharedControlEnv
from mpcshare.runspec import RunSpec


def _same(a, b):
    return all(np.array_equal(a[k], b[k]) for k in a) and a.keys() == b.keys()


def test_check_env_passes_without_warnings():
    env = SharedControlEnv()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env, skip_render_check=True)
    assert [str(w.message) for w in caught] == []


def test_check_env_passes_with_every_render_mode():
    # Made through the registry, the env has a spec: check_env then tries "human" too.
    env = gymnasium.make(ENV_ID, render_mode="rgb_array", overrides=["sim.t_max=2"]).unwrapped
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env)
    assert [str(w.message) for w in caught] == []
    env.reset(seed=1)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.shape == (560, 1120, 3)
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) >= 8


def test_seeded_resets_are_deterministic():
    env = SharedControlEnv()
    actions = [np.array([0.8, 0.5 * np.sin(0.3 * k)], dtype=np.float32) for k in range(15)]

    def episode(seed):
        obs, _ = env.reset(seed=seed)
        out = [obs]
        for a in actions:
            obs, r, term, trunc, _ = env.step(a)
            out.append(obs)
        return out

    a, b = episode(7), episode(7)
    assert all(_same(x, y) for x, y in zip(a, b, strict=True))
    c = episode(8)
    assert not np.array_equal(a[0]["scan"], c[0]["scan"])  # the laser noise is seeded
    assert a[-1]["pose"][0] > a[0]["pose"][0] + 0.1        # and the platform moved


def test_observation_contents():
    env = SharedControlEnv()
    obs, info = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    np.testing.assert_allclose(obs["pose"], [0.0, 0.0, 0.0])
    np.testing.assert_allclose(obs["goal"], [7.0, 0.0], atol=1e-6)  # E straight ahead
    scan = obs["scan"]
    assert np.all(np.isfinite(scan)) and scan.max() <= env.range_max
    # The beam straight ahead meets box C: 3.3 m minus the scanner's 0.2 m mount.
    mid = scan[len(scan) // 2]
    assert mid == pytest.approx(3.1, abs=0.03)


def test_the_env_runs_the_same_loop_as_run():
    env = SharedControlEnv()
    env.reset(seed=3)
    recs = []
    for k in range(20):
        env.step(np.array([1.0, 0.3 * np.cos(0.2 * k)], dtype=np.float32))
        recs.append(env._info()["record"])
    loop = RunSpec(env.scenario, seed=3).make_loop(human=ReplaySource(env.loop.inputs))
    for r in recs:
        rec = loop.step()
        assert rec.x == r["x"] and rec.y == r["y"] and rec.alpha == r["alpha"]


def test_fall_terminates_with_its_penalty_and_timeout_truncates():
    env = SharedControlEnv(mode="human")
    env.reset(seed=0)
    rewards = []
    for _ in range(200):
        _, r, term, trunc, info = env.step(np.array([1.0, 0.0], dtype=np.float32))
        rewards.append(r)
        if term or trunc:
            break
    assert term and not trunc and info["termination"] == "fall" and info["hit"] == "B"
    assert rewards[-1] < -9.0 and rewards[5] > 0.0  # driving at the goal is progress
    with pytest.raises(RuntimeError):
        env.step(np.zeros(2, dtype=np.float32))

    env = SharedControlEnv(overrides=["sim.t_max=0.5"])
    env.reset(seed=0)
    n, term, trunc = 0, False, False
    while not (term or trunc) and n < 50:
        _, _, term, trunc, info = env.step(np.zeros(2, dtype=np.float32))
        n += 1
    assert trunc and not term and info["termination"] == "timeout" and n == 5


def test_registered_id_makes_the_env():
    env = gymnasium.make(ENV_ID, overrides=["sim.t_max=1"])
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    env.close()
