"""The no-learning controls (frozen KAC, uniform random actions) on the trial protocols."""

import gymnasium as gym
import numpy as np
import pytest

import kac_gym  # noqa: F401
from kac_gym.agents import CONTROLS, FrozenAgent, RandomAgent, make_agent
from kac_gym.agents.kernels.actor import exploration_sigma_reference


def test_make_agent_knows_the_controls():
    assert set(CONTROLS) == {"frozen", "random"}
    assert isinstance(make_agent("frozen", "KACAcrobot-v0", seed=0), FrozenAgent)
    assert isinstance(make_agent("random", "KACAcrobot-v0", seed=0), RandomAgent)
    with pytest.raises(ValueError, match="unknown algo"):
        make_agent("nope", "KACAcrobot-v0")


@pytest.mark.parametrize("key", ["alpha", "beta", "covariance"])
def test_frozen_refuses_the_arguments_it_fixes(key):
    with pytest.raises(TypeError, match="fixes"):
        FrozenAgent("KACAcrobot-v0", **{key: 0.5 if key != "covariance" else "full"})


def test_frozen_never_updates_and_acts_with_the_initial_noise():
    agent = FrozenAgent(gym.make("KACAcrobot-v0", integrator="semi_euler4"), seed=3)
    res = agent.learn_trials(max_trials=5, max_steps=300, stop_on_success=False)
    assert res.env_steps == int(res.trial_steps.sum()) > 0
    assert not agent.w.any() and not agent.v.any() and not agent.z.any()
    # its actions are a' = n with n ~ N(0, sigma(V = 0)) (sigma read as a variance): the same
    # stream of standard normals gives the same env actions
    rng = np.random.default_rng(np.random.SeedSequence(3).spawn(2)[0])
    h = agent.hyperparameters
    sigma = exploration_sigma_reference(0.0, h["k1"], h["k2"])
    std = np.sqrt(sigma) if h["sigma_reading"] == "variance" else sigma
    noise = rng.standard_normal(res.env_steps)[-len(res.actions):]  # the recorded trial is the last
    expected = np.clip(std * noise * h["action_scale"], -1, 1).astype(np.float32).astype(np.float64)
    np.testing.assert_allclose(res.actions, expected, rtol=1e-6, atol=0)


def test_random_control_is_uniform_over_the_bound_and_deterministic():
    results = []
    for _ in range(2):
        agent = RandomAgent(gym.make("KACAcrobot-v0", integrator="semi_euler4", max_torque=3.0), seed=1)
        results.append(agent.learn_trials(max_trials=20, max_steps=300, stop_on_success=False))
    a, b = results
    assert np.array_equal(a.trial_steps, b.trial_steps) and np.array_equal(a.actions, b.actions)
    assert a.actions.min() >= -1.0 and a.actions.max() <= 1.0
    assert a.actions.std() == pytest.approx(1 / np.sqrt(3), rel=0.2)  # uniform on [-1, 1]
    action, state = RandomAgent("KACAcrobot-v0", seed=0).predict(np.zeros(4, np.float32))
    assert action.shape == (1,) and -1.0 <= action[0] <= 1.0 and state is None


def test_random_control_fails_the_cartpole_quickly():
    res = RandomAgent("KACCartPole-v0", seed=0).learn_trials(max_trials=50, max_steps=12000)
    assert not res.trial_success.any() and res.trial_steps.max() < 500


def test_explicit_euler_makes_the_swing_up_degenerate():
    """The finding of REPLICATION.md in miniature: with explicit Euler the non-learning policy succeeds."""
    rates = {}
    for integrator in ("euler4", "semi_euler4"):
        agent = FrozenAgent(gym.make("KACAcrobot-v0", integrator=integrator, max_torque=1.0), seed=0)
        rates[integrator] = agent.learn_trials(max_trials=30, max_steps=300,
                                               stop_on_success=False).trial_success.mean()
    assert rates["euler4"] > 0.8 and rates["semi_euler4"] == 0.0


def test_random_control_checks_the_caps_before_allocating():
    agent = RandomAgent("KACAcrobot-v0", seed=0)
    with pytest.raises(ValueError, match="max_steps must be <="):
        agent.learn_trials(max_trials=1, max_steps=10**10)
    with pytest.raises(ValueError, match="max_trials must be <="):
        agent.learn_trials(max_trials=10**12, max_steps=10)
