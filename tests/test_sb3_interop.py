"""SB3 interop: evaluate_policy and SB3's callbacks work through learn(callback=...)."""

import pytest

pytest.importorskip("stable_baselines3")

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402
from stable_baselines3.common.callbacks import (  # noqa: E402
    CheckpointCallback,
    EvalCallback,
    StopTrainingOnMaxEpisodes,
    StopTrainingOnRewardThreshold,
)
from stable_baselines3.common.evaluation import evaluate_policy  # noqa: E402
from stable_baselines3.common.monitor import Monitor  # noqa: E402

import kac_gym  # noqa: E402,F401
from kac_gym.agents import ALGOS, KACAgent, make_agent  # noqa: E402


class _UniformPolicy:
    """A policy that does not learn: uniform random forces (SB3's predict signature)."""

    def __init__(self, seed):
        self.rng = np.random.default_rng(seed)

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        return self.rng.uniform(-1.0, 1.0, size=(len(observation), 1)).astype(np.float32), state


@pytest.mark.parametrize("algo", sorted(ALGOS))
def test_evaluate_policy(algo):
    """After a 12000-step success, KAC and Fast-AHC balance every 200-step evaluation episode (return 0),
    AC at least one; a random policy balances none (return -1: cart-pole pays -1 at a failure, else 0)."""
    agent = make_agent(algo, "KACCartPole-v0", seed=0)
    assert agent.learn_trials(max_trials=2000).first_success is not None
    env = Monitor(gym.make("KACCartPole-v0", max_episode_steps=200))
    env.reset(seed=0)
    mean, std = evaluate_policy(agent, env, n_eval_episodes=5)
    random_mean, _ = evaluate_policy(_UniformPolicy(0), env, n_eval_episodes=5)
    assert random_mean == -1.0  # uniform forces drop the pole within 200 steps
    if algo == "ac":  # its deterministic (mean) policy is less robust to other start states
        assert mean > -1.0
    else:
        assert mean == 0.0 and std == 0.0


def test_checkpoint_callback(tmp_path):
    agent = KACAgent("KACCartPole-v0", seed=0)
    agent.learn(1000, callback=CheckpointCallback(save_freq=400, save_path=str(tmp_path), name_prefix="kac"))
    saved = sorted(p.name for p in tmp_path.iterdir())
    assert saved == ["kac_400_steps.zip", "kac_800_steps.zip"]
    loaded = KACAgent.load(tmp_path / "kac_800_steps.zip")
    assert loaded.num_timesteps == 800


def test_stop_on_max_episodes():
    agent = KACAgent("KACCartPole-v0", seed=0)
    agent.learn(10**6, callback=StopTrainingOnMaxEpisodes(max_episodes=3))
    assert agent._episode_num == 3
    assert agent.num_timesteps < 10**6


@pytest.mark.slow
def test_eval_callback_with_reward_threshold(tmp_path):
    agent = KACAgent("KACCartPole-v0", seed=0)
    eval_env = Monitor(gym.make("KACCartPole-v0", max_episode_steps=50))
    eval_env.reset(seed=0)
    stop = StopTrainingOnRewardThreshold(reward_threshold=-0.6, verbose=0)
    cb = EvalCallback(eval_env, callback_on_new_best=stop, eval_freq=500, n_eval_episodes=2,
                      best_model_save_path=str(tmp_path), verbose=0, warn=False)
    agent.learn(200_000, callback=cb)
    # training stopped once at most one of two 50-step evaluations failed
    assert cb.best_mean_reward > -0.6
    assert agent.num_timesteps < 200_000
    assert (tmp_path / "best_model.zip").exists()
    assert any("eval/mean_reward" in row for row in agent.logger.history)


def test_callback_list_and_callable():
    calls = []
    agent = KACAgent("KACCartPole-v0", seed=0)
    agent.learn(300, callback=lambda l, g: calls.append(l["self"].num_timesteps) or len(calls) < 100)
    assert len(calls) == 100 and calls[-1] == 100
    agent.learn(300, callback=[StopTrainingOnMaxEpisodes(max_episodes=1)])
