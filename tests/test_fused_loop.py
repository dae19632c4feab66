"""The fused compiled loop does exactly the arithmetic of the Gymnasium learn() path."""

import gymnasium as gym
import numpy as np
import pytest

import kac_gym  # noqa: F401
from kac_gym.agents import ALGOS, KACAgent, make_agent

ENVS = ["KACCartPole-v0", "KACAcrobot-v0"]


@pytest.mark.parametrize("env_id", ENVS)
@pytest.mark.parametrize("algo", sorted(ALGOS))
def test_fused_loop_equals_gymnasium_learn(env_id, algo):
    python_path = make_agent(algo, gym.make(env_id), seed=3)
    fused = make_agent(algo, gym.make(env_id), seed=3)
    python_path.learn(4000)
    result = fused.learn_trials(max_trials=10**6, total_timesteps=4000, stop_on_success=False)
    assert result.env_steps == 4000
    assert np.abs(python_path.w).max() > 0  # something was learned
    for name in ("w", "v", "P", "z"):
        np.testing.assert_array_equal(getattr(python_path, name), getattr(fused, name), err_msg=name)
    assert python_path.num_timesteps == fused.num_timesteps == 4000
    # both paths leave the agent's Generator in the same state
    assert python_path.rng.random() == fused.rng.random()


def test_fused_loop_diagonal_kac_equals_learn():
    a = KACAgent("KACCartPole-v0", covariance="diagonal", seed=1)
    b = KACAgent("KACCartPole-v0", covariance="diagonal", seed=1)
    a.learn(3000)
    b.learn_trials(max_trials=10**6, total_timesteps=3000, stop_on_success=False)
    np.testing.assert_array_equal(a.w, b.w)
    np.testing.assert_array_equal(a.z, b.z)


def test_trials_result_cartpole_protocol():
    agent = KACAgent("KACCartPole-v0", seed=0)
    res = agent.learn_trials(max_trials=300, max_steps=500)
    assert res.trial_steps.dtype == np.int64 and len(res.trial_steps) == len(res.trial_success)
    assert res.env_steps == res.trial_steps.sum()
    if res.first_success is not None:
        # stops at the first success, which lasted max_steps
        assert res.first_success == len(res.trial_steps)
        assert res.trial_steps[-1] == 500 and res.trial_success[-1]
        assert res.trajectory.shape == (501, 4) and res.actions.shape == (500,)
        assert np.all(np.abs(res.trajectory[:, 2]) <= np.radians(5.0))
    # failed trials are exactly those shorter than max_steps
    np.testing.assert_array_equal(res.trial_success, res.trial_steps == 500)


def test_trials_result_acrobot_goal():
    agent = KACAgent("KACAcrobot-v0", seed=0)
    res = agent.learn_trials(max_trials=20, stop_on_success=False)
    assert len(res.trial_steps) == 20
    assert np.all(res.trial_steps <= 300)
    # a trial that reached the goal ended before or at step 300 by termination
    assert np.all(res.trial_steps[~res.trial_success] == 300)
    if res.trial_success.any():
        last = res.trajectory[-1]
        assert res.trajectory.shape[0] == res.trial_steps[np.flatnonzero(res.trial_success)[-1]] + 1
        assert abs(last[0]) > 2.0  # link 1 ended near upright (wrapped angle)


def test_learn_trials_rejects_other_envs():
    agent = KACAgent("Pendulum-v1", seed=0)
    with pytest.raises(ValueError, match="learn_trials runs the compiled loop"):
        agent.learn_trials(max_trials=1)


@pytest.mark.parametrize("env_id", ENVS)
def test_fused_loop_reset_options_equal_gymnasium_reset(env_id):
    """learn_trials(reset_options=...) starts every trial as env.reset(options=...) does."""
    options = {"low": -0.02, "high": 0.03}

    class ResetWith(gym.Wrapper):
        def reset(self, *, seed=None, options=None):
            return self.env.reset(seed=seed, options={"low": -0.02, "high": 0.03})

    python_path = KACAgent(ResetWith(gym.make(env_id)), seed=4)
    fused = KACAgent(gym.make(env_id), seed=4)
    python_path.learn(3000)
    fused.learn_trials(max_trials=10**6, total_timesteps=3000, stop_on_success=False, reset_options=options)
    np.testing.assert_array_equal(python_path.w, fused.w)
    np.testing.assert_array_equal(python_path.P, fused.P)


def test_divergence_is_reported():
    agent = make_agent("ac", "KACCartPole-v0", seed=0, critic_lr=1.0)
    with pytest.warns(RuntimeWarning, match="diverged"):
        result = agent.learn_trials(max_trials=2000)
    assert result.diverged
    assert not make_agent("ac", "KACCartPole-v0", seed=0).learn_trials(max_trials=5).diverged


@pytest.mark.parametrize("rows, cols", [(30, 32), (80, 80), (1, 8), (7, 16)])
def test_aligned_scratch_is_zero_and_on_a_cache_line(rows, cols):
    from kac_gym.agents.loops.fused_loop import aligned_zeros

    for _ in range(5):  # several allocations: NumPy's own alignment varies
        a = aligned_zeros(rows, cols)
        assert a.shape == (rows, cols) and a.flags.c_contiguous
        assert a.ctypes.data % 64 == 0
        assert not a.any()


def test_numpy_yardstick_learns_like_kac():
    """The throughput benchmark's plain NumPy KAC runs the real maths: it balances within few trials."""
    from kac_gym.benchmarks.numpy_loop import run_numpy_kac

    trials = run_numpy_kac(15_000, seed=0)
    # a policy that does not learn fails every ~10-100 steps (hundreds of trials);
    # KAC's cart-pole preset balances the pole within a handful of trials
    assert 1 <= trials <= 30
    assert run_numpy_kac(3_000, seed=1) == run_numpy_kac(3_000, seed=1)
