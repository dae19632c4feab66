"""set_env / load(env=...) refuse an env whose spaces differ from the agent's, as SB3 does."""

import os
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import kac_gym  # noqa: F401
from kac_gym.agents import ACAgent, FastAHCAgent, KACAgent
from kac_gym.agents.api.env_checks import space_difference

AGENTS = [KACAgent, FastAHCAgent, ACAgent]


@pytest.mark.parametrize("cls", AGENTS)
def test_set_env_refuses_other_spaces(cls):
    agent = cls("KACCartPole-v0", seed=0)
    # same shapes and dtypes as the cart-pole, other observation bounds
    with pytest.raises(ValueError, match="observation spaces do not match.*low differs"):
        agent.set_env("KACAcrobot-v0")
    with pytest.raises(ValueError, match="observation spaces do not match.*shape"):
        agent.set_env("Pendulum-v1")
    agent.set_env(gym.make("KACCartPole-v0", max_episode_steps=100))  # the same spaces: accepted


@pytest.mark.parametrize("cls", AGENTS)
def test_load_refuses_other_spaces(cls, tmp_path):
    path = cls("KACCartPole-v0", seed=0).save(tmp_path / "agent")
    with pytest.raises(ValueError, match="observation spaces do not match"):
        cls.load(path, env="KACAcrobot-v0")
    assert cls.load(path, env="KACCartPole-v0").env is not None


def test_space_difference_names_what_differs():
    box = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)
    assert space_difference(box, gym.spaces.Box(-1.0, 1.0, (2,), np.float32)) == ""
    assert "dtype" in space_difference(box, gym.spaces.Box(-1.0, 1.0, (2,), np.float64))
    assert "high differs at index 1: the env's [2], the agent's [1]" in space_difference(
        box, gym.spaces.Box(-1.0, np.array([1.0, 2.0], np.float32), (2,), np.float32))
    assert "Discrete" in space_difference(box, gym.spaces.Discrete(3))


def test_a_mismatch_prints_bounds_as_a_person_reads_them():
    """It printed NumPy's repr, arrays of 3.4028235e+38 (issue 29): now inf, max, shapes."""
    agent = KACAgent("KACCartPole-v0", seed=0)
    with pytest.raises(ValueError) as exc:
        agent.set_env("KACAcrobot-v0")
    message = str(exc.value)
    assert "e+38" not in message.replace("3.4e+38", "") and "Box([" not in message
    assert "the agent's Box(low=[-4.8, -max, -0.1745329, -max], high=[4.8, max, 0.1745329, max], " \
           "shape (4,), float32)" in message
    assert "max = float32's largest, 3.4e+38" in message
    unbounded = gym.spaces.Box(-np.inf, np.inf, (30,), np.float32)
    with pytest.raises(ValueError, match=r"Box\(low=-inf \(all 30\), high=inf \(all 30\), shape \(30,\)"):
        KACAgent("Pendulum-v1", seed=0).set_env(_with_observation_space(unbounded))


def _with_observation_space(space):
    env = gym.make("Pendulum-v1")
    env.observation_space = space
    return env


def test_action_space_checked():
    agent = KACAgent("Pendulum-v1", seed=0)
    env = gym.make("Pendulum-v1")
    env.action_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)  # Pendulum's is [-2, 2]
    with pytest.raises(ValueError, match="action spaces do not match"):
        agent.set_env(env)


def test_env_checks_import_no_sb3():
    """Telling a VecEnv from a gym env must not import stable-baselines3 (it imports torch)."""
    code = ("import sys, gymnasium as gym, kac_gym\n"
            "agent = kac_gym.KACAgent('KACCartPole-v0', seed=0)\n"
            "agent.set_env(gym.make('KACCartPole-v0'))\n"
            "agent.learn(10)\n"
            "heavy = sorted(m for m in sys.modules if m.split('.')[0] in ('torch', 'stable_baselines3'))\n"
            "assert not heavy, heavy\n")
    root = Path(__file__).resolve().parents[1]
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(root), os.environ.get("PYTHONPATH", "")]))
    result = subprocess.run([sys.executable, "-c", code], cwd=root, env=env, capture_output=True,
                            text=True, timeout=120)
    assert result.returncode == 0, result.stderr
