"""Presets and validation of the agents' hyperparameters."""

import gymnasium as gym
import numpy as np
import pytest

import kac_gym  # noqa: F401
from kac_gym.agents import ACAgent, FastAHCAgent, KACAgent


def test_cartpole_preset_is_table_one():
    h = KACAgent("KACCartPole-v0").hyperparameters
    assert (h["n_tilings"], h["n_partitions"], h["actor_cells"], h["critic_cells"]) == (4, 7, 80, 30)
    assert (h["alpha"], h["k1"], h["k2"], h["gamma"], h["beta"]) == (0.5, 0.4, 0.5, 0.95, 0.04)


def test_acrobot_preset_is_section_four():
    agent = KACAgent("KACAcrobot-v0", preset="paper")
    h = agent.hyperparameters
    assert (h["actor_cells"], h["critic_cells"], h["gamma"], h["alpha"], h["beta"]) == (100, 80, 0.9, 0.2, 0.01)
    assert agent.P.shape == (80, 80) and np.array_equal(agent.P, 0.01 * np.eye(80))
    assert h["obs_high"] == pytest.approx([np.pi, np.pi, 4 * np.pi, 9 * np.pi])


def test_override_and_agent_specific():
    a = FastAHCAgent("KACCartPole-v0", lam=0.3, alpha=0.1)
    assert a.hyperparameters["lam"] == 0.3 and a.hyperparameters["alpha"] == 0.1
    assert "beta" not in ACAgent("KACCartPole-v0").hyperparameters


def test_generic_env_takes_ranges_from_space():
    agent = KACAgent("MountainCarContinuous-v0")
    space = agent.observation_space
    assert agent.hyperparameters["obs_low"] == pytest.approx(space.low.tolist())


@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"gamma": 0.0}, "gamma"),
        ({"gamma": 1.5}, "gamma"),
        ({"n_tilings": 0}, "n_tilings"),
        ({"n_partitions": -1}, "n_partitions"),
        ({"actor_cells": 2.5}, "actor_cells"),
        ({"critic_cells": 0}, "critic_cells"),
        ({"k1": 0.0}, "k1"),
        ({"alpha": float("nan")}, "alpha"),
        ({"beta": -1.0}, "beta"),
        ({"hashing": "md5"}, "hashing"),
        ({"sigma_reading": "var"}, "sigma_reading"),
        ({"obs_low": [0, 0, 0, 0], "obs_high": [1, 1, 0, 1]}, "obs_low"),
        ({"obs_low": [0, 0]}, "obs_low"),
        ({"covariance": "sparse"}, "covariance"),
        ({"seed": -1}, "seed"),
    ],
)
def test_bad_hyperparameters_name_the_argument(kwargs, name):
    with pytest.raises(ValueError, match=name):
        KACAgent("KACCartPole-v0", **kwargs)


def test_bad_lambda_and_step_size():
    with pytest.raises(ValueError, match="lam"):
        FastAHCAgent("KACCartPole-v0", lam=1.5)
    with pytest.raises(ValueError, match="critic_lr"):
        ACAgent("KACCartPole-v0", critic_lr=0.0)


def test_unbounded_observation_space_needs_ranges():
    with pytest.raises(ValueError, match="obs_low"):
        KACAgent(_unbounded_env())
    agent = KACAgent(_unbounded_env(), obs_low=[-1, -1], obs_high=[1, 1])
    assert agent.hyperparameters["obs_high"] == [1.0, 1.0]


def test_float32_max_bounds_count_as_unbounded():
    with pytest.raises(ValueError, match="unbounded"):
        KACAgent(_unbounded_env(np.finfo(np.float32).max))


def test_non_box_spaces_rejected():
    env = gym.make("CartPole-v1")
    env.action_space = gym.spaces.MultiBinary(2)  # Discrete(n) is taken (the softmax actor), MultiBinary is not
    with pytest.raises(ValueError, match="action_space MultiBinary is not supported"):
        KACAgent(env, obs_low=[-1] * 4, obs_high=[1] * 4)


def test_huge_full_covariance_refused():
    with pytest.raises(ValueError, match="diagonal"):
        KACAgent("KACCartPole-v0", hashing="none", n_partitions=20)
    agent = KACAgent("KACCartPole-v0", hashing="none", covariance="diagonal")
    assert agent.z.shape == (4 * 8**4,)


def _unbounded_env(bound=np.inf):
    class Unbounded(gym.Env):
        observation_space = gym.spaces.Box(-bound, bound, (2,), np.float32)
        action_space = gym.spaces.Box(-1, 1, (1,), np.float32)

        def reset(self, *, seed=None, options=None):
            super().reset(seed=seed)
            return np.zeros(2, np.float32), {}

        def step(self, action):
            return np.zeros(2, np.float32), 0.0, False, False, {}

    return Unbounded()


def test_unknown_keyword_rejected():
    with pytest.raises(TypeError, match="no_such_hyperparameter"):
        KACAgent("KACCartPole-v0", no_such_hyperparameter=1)
    with pytest.raises(TypeError, match="beta"):
        ACAgent("KACCartPole-v0", beta=0.1)  # AC has no covariance prior
