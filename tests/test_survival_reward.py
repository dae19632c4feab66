"""The cart-pole's ``reward="survival"`` option (+1 a step, as CartPole-v1) and its threshold."""

import math

import gymnasium as gym
import numpy as np
import pytest

import kac_gym  # noqa: F401  (registers the envs)
from kac_gym import KACAgent
from kac_gym.envs import SURVIVAL_REWARD_THRESHOLD, KACCartPoleEnv
from kac_gym.envs.cartpole_dynamics import (
    P_REWARD,
    REWARD_FAILURE,
    REWARD_SURVIVAL,
    cartpole_step,
    cartpole_step_reference,
    make_cartpole_params,
)


def test_registered_spec():
    paper = gym.spec("KACCartPole-v0")
    survival = gym.spec("KACCartPoleSurvival-v0")
    assert paper.reward_threshold is None and paper.kwargs.get("reward", "failure") == "failure"
    assert survival.reward_threshold == SURVIVAL_REWARD_THRESHOLD == 12000.0
    assert survival.kwargs == {"reward": "survival"}
    # the threshold is the return of an episode balanced to the time limit
    assert survival.max_episode_steps * 1.0 == survival.reward_threshold
    assert gym.make("KACCartPoleSurvival-v0").spec.reward_threshold == 12000.0


@pytest.mark.parametrize("reward, mode", [("failure", REWARD_FAILURE), ("survival", REWARD_SURVIVAL)])
def test_kernel_matches_reference(reward, mode):
    params = make_cartpole_params(reward=reward)
    assert params[P_REWARD] == mode
    rng = np.random.default_rng(7)
    seen = set()
    for _ in range(2000):
        state = rng.uniform(-1, 1, 4) * np.array([3.0, 2.0, 0.2, 2.0])
        action = float(rng.uniform(-1, 1))
        fast, slow = state.copy(), state.copy()
        out = cartpole_step(fast, action, params)
        assert out == cartpole_step_reference(slow, action, params)
        assert np.array_equal(fast, slow)
        seen.add(out)
    expected = {(0.0, False), (-1.0, True)} if reward == "failure" else {(1.0, False), (1.0, True)}
    assert seen == expected


def test_survival_changes_the_reward_only():
    paper, survival = gym.make("KACCartPole-v0"), gym.make("KACCartPoleSurvival-v0")
    obs_p, _ = paper.reset(seed=3)
    obs_s, _ = survival.reset(seed=3)
    ret_p = ret_s = 0.0
    for t in range(1000):
        action = np.array([0.3], np.float32)
        obs_p, r_p, term_p, trunc_p, _ = paper.step(action)
        obs_s, r_s, term_s, trunc_s, _ = survival.step(action)
        assert np.array_equal(obs_p, obs_s) and (term_p, trunc_p) == (term_s, trunc_s)
        assert r_s == 1.0 and r_p == (-1.0 if term_p else 0.0)
        ret_p, ret_s = ret_p + r_p, ret_s + r_s
        if term_p:
            break
    assert term_p and ret_p == -1.0 and ret_s == t + 1  # the return is the episode's length


def test_survival_failure_step():
    env = KACCartPoleEnv(reward="survival")
    env.reset(seed=0)
    env.state = np.array([0.0, 0.0, math.radians(5.0) - 1e-4, 1.0])
    _, reward, terminated, _, _ = env.step(np.array([0.0], np.float32))
    assert (reward, terminated) == (1.0, True)


def test_invalid_reward():
    with pytest.raises(ValueError, match="reward must be one of"):
        KACCartPoleEnv(reward="dense")
    with pytest.raises(ValueError, match="reward must be one of"):
        make_cartpole_params(reward="sparse")
    env = KACCartPoleEnv()
    env.reward = "bogus"
    with pytest.raises(ValueError, match="reward"):
        env.reset()


def test_learn_trials_learns_from_the_env_reward():
    """The compiled loop reads the reward mode from the env's params, as learn() does."""
    python_path = KACAgent("KACCartPoleSurvival-v0", seed=3)
    fused = KACAgent("KACCartPoleSurvival-v0", seed=3)
    python_path.learn(3000)
    fused.learn_trials(max_trials=10**6, total_timesteps=3000, stop_on_success=False)
    for name in ("w", "v", "P"):
        np.testing.assert_array_equal(getattr(python_path, name), getattr(fused, name), err_msg=name)
    paper = KACAgent("KACCartPole-v0", seed=3)
    paper.learn_trials(max_trials=10**6, total_timesteps=3000, stop_on_success=False)
    assert not np.array_equal(paper.v, fused.v)  # the reward reached the critic


def _stop_at_threshold(agent, total):
    from stable_baselines3.common.callbacks import EvalCallback, StopTrainingOnRewardThreshold
    from stable_baselines3.common.monitor import Monitor

    eval_env = Monitor(gym.make("KACCartPoleSurvival-v0"))
    stop = StopTrainingOnRewardThreshold(reward_threshold=eval_env.spec.reward_threshold)
    callback = EvalCallback(eval_env, callback_on_new_best=stop, eval_freq=2000, n_eval_episodes=1)
    agent.learn(total, callback=callback)
    return callback


def test_eval_callback_stops_training_at_the_threshold():
    """Train on the paper's reward, evaluate on the survival reward, stop when solved."""
    pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.evaluation import evaluate_policy

    agent = KACAgent("KACCartPole-v0", seed=0)
    callback = _stop_at_threshold(agent, 100_000)
    assert callback.best_mean_reward == 12000.0
    assert agent.num_timesteps < 100_000  # stopped early
    mean, std = evaluate_policy(agent, gym.make("KACCartPoleSurvival-v0"), n_eval_episodes=1,
                                warn=False)
    assert (mean, std) == (12000.0, 0.0)


def test_eval_callback_does_not_stop_an_agent_that_fails():
    pytest.importorskip("stable_baselines3")
    agent = KACAgent("KACCartPole-v0", seed=0, alpha=0.0)  # the actor never learns
    callback = _stop_at_threshold(agent, 6000)
    assert agent.num_timesteps == 6000
    assert callback.best_mean_reward < 100.0
