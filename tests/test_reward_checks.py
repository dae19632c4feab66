"""learn() refuses a non-finite reward at the step that produced it (issue 19, item 5)."""

import gymnasium as gym
import numpy as np
import pytest

import kac_gym  # noqa: F401
from kac_gym.agents import ACAgent, FastAHCAgent, KACAgent


class RewardAt(gym.Wrapper):
    """Returns ``value`` as the reward of step ``at`` (1-based), the env's reward otherwise."""

    def __init__(self, env, value, at):
        super().__init__(env)
        self.value, self.at, self.count = value, at, 0

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        self.count += 1
        return obs, (self.value if self.count == self.at else reward), terminated, truncated, info


@pytest.mark.parametrize("cls", [ACAgent, FastAHCAgent, KACAgent])
@pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf, float("nan"), np.float32("nan")])
def test_a_non_finite_reward_raises_at_its_step(cls, value):
    agent = cls(RewardAt(gym.make("KACCartPole-v0"), value, at=37), seed=0)
    with pytest.raises(ValueError, match="non-finite reward .* at step 37"):
        agent.learn(100)
    assert agent.num_timesteps == 37
    assert np.isfinite(agent.v).all() and np.isfinite(agent.w).all()  # never reached the weights


@pytest.mark.parametrize("value", ["1.0", None, 1j, np.array([1.0, 2.0])])
def test_a_reward_that_is_not_a_real_number_raises(value):
    agent = KACAgent(RewardAt(gym.make("KACCartPole-v0"), value, at=5), seed=0)
    with pytest.raises(ValueError, match="reward that is not a real number, .*, at step 5"):
        agent.learn(20)


def test_a_huge_finite_reward_gives_finite_weights_or_the_divergence_warning():
    agent = KACAgent(RewardAt(gym.make("KACCartPole-v0"), 1e308, at=5), seed=0)
    with pytest.warns(RuntimeWarning, match="diverged"):
        agent.learn(200)
