"""The fused loop runs the generic step (tile coder, traces, KAC(lambda), TD scale, clip-aware actor)
with exactly the arithmetic of learn(): the same weights, traces, P and TD-scale statistics."""

import gymnasium as gym
import numpy as np
import pytest

import kac_gym  # noqa: F401
from kac_gym.agents import make_agent

TILES = dict(hashing="hash", tilings="asymmetric", n_tilings=8, n_partitions=8, actor_cells=512,
             critic_cells=512, alpha=0.1, k1=1.0, k2=0.0, gamma=0.99, sigma_reading="std",
             step_size_per_tiling=True, td_scale_rate=1e-3, clip_aware=True)
CASES = {
    "kac-lambda-diagonal": ("kac", dict(lam=0.9, beta=1.0, covariance="diagonal")),
    "kac-lambda-full": ("kac", dict(lam=0.9, beta=1.0, covariance="full", critic_cells=128)),
    "kac-lambda-q": ("kac", dict(lam=0.5, beta=1.0, covariance="diagonal", process_noise=1e-4)),
    "kac-lam0-generic": ("kac", dict(lam=0.0, beta=1.0, covariance="diagonal")),
    "ac-lambda": ("ac", dict(lam=0.9, critic_lr=0.1)),
    "ac-residual": ("ac", dict(lam=0.9, critic_lr=0.1, objective="residual")),
    "fast-ahc-lambda": ("fast-ahc", dict(lam=0.9, beta=1.0, critic_cells=64)),
}
ARRAYS = ("w", "v", "P", "z", "trace", "stats")


@pytest.mark.parametrize("env_id", ["KACAcrobot-v0", "KACCartPole-v0"])
@pytest.mark.parametrize("case", sorted(CASES))
def test_generic_fused_loop_equals_learn(env_id, case):
    algo, own = CASES[case]
    kwargs = {**TILES, **own}
    python_path = make_agent(algo, gym.make(env_id), seed=5, **kwargs)
    fused = make_agent(algo, gym.make(env_id), seed=5, **kwargs)
    python_path.learn(2993)  # not at a trial's end: learn() resets the traces when an episode ends
    result = fused.learn_trials(max_trials=10**6, total_timesteps=2993, stop_on_success=False)
    assert result.env_steps == 2993 and len(result.trial_steps) > 1  # several trials: traces reset
    assert np.abs(python_path.w).max() > 0
    for name in ARRAYS:
        np.testing.assert_array_equal(getattr(python_path, name), getattr(fused, name), err_msg=name)
    assert python_path.rng.random() == fused.rng.random()


@pytest.mark.parametrize("case", ["kac-lambda-diagonal", "ac-lambda"])
def test_generic_trials_equal_learn_episodes(case):
    """Table III's protocol: the trial lengths of learn_trials are learn()'s episode lengths."""
    algo, own = CASES[case]
    a = make_agent(algo, gym.make("KACAcrobot-v0"), seed=2, **TILES, **own)
    b = make_agent(algo, gym.make("KACAcrobot-v0"), seed=2, **TILES, **own)
    res = a.learn_trials(max_trials=30, max_steps=300, stop_on_success=False)
    b.stats_window_size = 10**6
    b.learn(int(res.env_steps))
    lengths = [e["l"] for e in b.ep_info_buffer]
    assert lengths == [int(s) for s in res.trial_steps]
    np.testing.assert_array_equal(a.w, b.w)
