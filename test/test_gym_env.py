"""The gymnasium environment CuriNav-v0."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import curinav_ros  # noqa: F401 - registers CuriNav-v0


@pytest.fixture
def env():
    e = gym.make("CuriNav-v0", map="map1")
    yield e
    e.close()


def test_spaces(env):
    assert isinstance(env.action_space, gym.spaces.Discrete) and env.action_space.n == 3
    assert isinstance(env.observation_space, gym.spaces.Box)
    assert env.observation_space.shape == (75,) and env.observation_space.dtype == np.float32


def test_check_env_unwrapped(env):
    check_env(env.unwrapped, skip_render_check=True)


@pytest.mark.filterwarnings("ignore:.*different from the unwrapped version")
def test_check_env_wrapped(env):
    check_env(env, skip_render_check=True)


def test_reset_is_reproducible(env):
    obs1, info1 = env.reset(seed=42)
    obs2, info2 = env.reset(seed=42)
    np.testing.assert_array_equal(obs1, obs2)
    assert info1 == info2
    assert env.observation_space.contains(obs1)
    obs3, _ = env.reset(seed=43)
    assert obs3.tobytes() != obs1.tobytes()


def test_seeded_run_is_reproducible():
    def rollout():
        e = gym.make("CuriNav-v0", map="map4", max_steps=50)
        e.action_space.seed(0)
        out = [e.reset(seed=3)[0]]
        for _ in range(200):
            obs, rew, term, trunc, info = e.step(e.action_space.sample())
            out.append(np.append(obs, [rew, term, trunc]))
            if term or trunc:
                out.append(e.reset()[0])  # unseeded reset continues from the seeded generator
        e.close()
        return np.concatenate(out)

    np.testing.assert_array_equal(rollout(), rollout())


def test_step_returns_five_tuple(env):
    env.reset(seed=0)
    result = env.step(1)
    assert len(result) == 5
    obs, reward, terminated, truncated, info = result
    assert env.observation_space.contains(obs)
    assert isinstance(reward, float) and isinstance(terminated, bool) and isinstance(truncated, bool)
    assert info["r_position"] == -0.05  # a turn in place
    assert info["steps"] == 1
    assert {"r_main", "r_orientation", "reached", "collided", "pose", "goal"} <= set(info)


def test_eval_cap_truncates():
    e = gym.make("CuriNav-v0", map="map1", max_steps=5)
    e.reset(seed=1)
    flags = [e.step(1)[2:4] for _ in range(5)]  # turning never ends an episode by itself
    assert flags == [(False, False)] * 4 + [(False, True)]
    e.close()


@pytest.mark.parametrize("action", [3, -1])
def test_bad_action(env, action):
    env.reset(seed=0)
    with pytest.raises(ValueError, match=rf"action {action} is outside 0\.\.2"):
        env.unwrapped.step(action)
