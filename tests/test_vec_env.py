"""SB3 VecEnvs: a DummyVecEnv of one env is unwrapped (as SB3 wraps a gym env); other VecEnvs are stepped as they are."""

import pytest

pytest.importorskip("stable_baselines3")

import gymnasium as gym  # noqa: E402
from stable_baselines3.common.monitor import Monitor  # noqa: E402
from stable_baselines3.common.vec_env import DummyVecEnv, VecMonitor  # noqa: E402

import kac_gym  # noqa: E402,F401
from kac_gym.agents import ACAgent, FastAHCAgent, KACAgent  # noqa: E402
from kac_gym.agents.api.presets import ACROBOT_PRESET  # noqa: E402

AGENTS = [KACAgent, FastAHCAgent, ACAgent]


def _vec(env_id: str, n: int = 1) -> DummyVecEnv:
    return DummyVecEnv([lambda: Monitor(gym.make(env_id))] * n)


@pytest.mark.parametrize("cls", AGENTS)
def test_vec_env_of_one_env_is_unwrapped(cls):
    venv = _vec("KACAcrobot-v0")
    agent = cls(venv, seed=0)
    assert agent.env is venv.envs[0]
    assert agent.get_env() is venv
    # the acrobot preset is found through DummyVecEnv, Monitor and gymnasium's wrappers
    per_agent = ACROBOT_PRESET["per_agent"].get(cls.__name__, {})
    assert agent.hyperparameters["critic_cells"] == per_agent.get("critic_cells", ACROBOT_PRESET["critic_cells"])
    assert agent.hyperparameters["obs_high"] == list(ACROBOT_PRESET["obs_high"])
    agent.learn(300)
    assert agent.num_timesteps == 300
    result = agent.learn_trials(max_trials=2, max_steps=50)
    assert len(result.trial_steps) == 2


@pytest.mark.parametrize("cls", AGENTS)
def test_vec_env_of_two_envs_is_stepped_as_one(cls):
    """n_envs > 1 is learned from, all envs at once (tests/test_many_envs.py); it is not unwrapped."""
    venv = _vec("KACCartPole-v0", n=2)
    agent = cls(venv, seed=0)
    assert agent.env.venv is venv and agent.get_env() is venv
    agent = cls("KACCartPole-v0", seed=0)
    agent.set_env(venv)
    assert agent.learn(100).num_timesteps == 100


def test_vec_env_wrapper_is_stepped_through_the_wrapper():
    venv = VecMonitor(DummyVecEnv([lambda: gym.make("KACCartPole-v0")]))
    agent = KACAgent(venv)
    assert agent.env.venv is venv and agent.get_env() is venv


@pytest.mark.parametrize("cls", AGENTS)
def test_set_env_takes_get_env(cls):
    agent = cls("KACCartPole-v0", seed=0).learn(200)
    env = agent.env
    agent.set_env(agent.get_env())
    assert agent.env is env
    agent.learn(200, reset_num_timesteps=False)
    assert agent.num_timesteps == 400
    venv = _vec("KACCartPole-v0")
    agent.set_env(venv)
    assert agent.env is venv.envs[0] and agent.get_env() is venv
    agent.set_env(gym.make("KACCartPole-v0"))   # back to a plain env: get_env wraps it anew
    assert agent.get_env().envs[0] is agent.env
