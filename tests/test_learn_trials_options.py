"""learn_trials runs the one step body of learn(): every critic kind and every option beyond the paper.

For the same seed, ``learn(n)`` on the Gymnasium env and
``learn_trials(total_timesteps=n)`` on the fused loop leave bit-identical
weights (w, v), critic state (P, diag(P), trace) and TD-error scale.
"""

import gymnasium as gym
import numpy as np
import pytest

import kac_gym  # noqa: F401
from kac_gym.agents import ACAgent, FastAHCAgent, KACAgent
from kac_gym.agents.critic_kind import CriticKind

ENVS = ["KACCartPole-v0", "KACAcrobot-v0"]
#: the options of the generic preset (Pendulum, MountainCar), on the paper's envs
GENERIC = {"step_size_per_tiling": True, "td_scale_rate": 1e-3, "clip_aware": True, "gamma": 0.99}
#: (agent class, its arguments, the critic kind they select)
CRITICS = [
    (KACAgent, {}, CriticKind.KALMAN),
    (KACAgent, {"covariance": "diagonal"}, CriticKind.DIAGONAL_KALMAN),
    (FastAHCAgent, {}, CriticKind.RLS_TD),
    (ACAgent, {}, CriticKind.TD),
    (KACAgent, {"lam": 0.9, "process_noise": 1e-4}, CriticKind.KALMAN_LAMBDA),
    (KACAgent, {"lam": 0.9, "covariance": "diagonal", "process_noise": 1e-4}, CriticKind.DIAGONAL_KALMAN_LAMBDA),
    (ACAgent, {"objective": "residual"}, CriticKind.RESIDUAL_TD),
    (KACAgent, {"objective": "fixed_point"}, CriticKind.FIXED_POINT_KALMAN),
    (KACAgent, {"objective": "fixed_point", "lam": 0.9, "process_noise": 1e-4}, CriticKind.FIXED_POINT_KALMAN),
    (KACAgent, {"objective": "fixed_point", "covariance": "diagonal"}, CriticKind.DIAGONAL_FIXED_POINT_KALMAN),
    (KACAgent, {"objective": "fixed_point", "lam": 0.9, "covariance": "diagonal", "process_noise": 1e-4},
     CriticKind.DIAGONAL_FIXED_POINT_KALMAN),
]
#: test ids: the kind, and lambda where a kind runs with and without a trace
CRITIC_IDS = [k.label + ("_lambda" if kw.get("lam") and "fixed_point" in k.label else "") for _, kw, k in CRITICS]
#: CMAC addresses and sizes beyond the paper's printed one
ADDRESSES = [
    {},  # the paper's printed address
    {"hashing": "hash", "tilings": "asymmetric", "n_tilings": 8, "n_partitions": 8,
     "actor_cells": 512, "critic_cells": 256},
    {"hashing": "mixed_radix", "n_tilings": 8, "actor_cells": 256, "critic_cells": 128},
]
STEPS = 3000


def _state(agent):
    return {"w": agent.w, "v": agent.v, "P": agent.P, "p_diag": agent.p_diag, "trace": agent.trace, "stats": agent.stats}


def _assert_same(a, b):
    """``a`` ran learn(), ``b`` learn_trials: equal state, the trace too unless an episode ended at the last step.

    (learn() then resets the env, which zeroes the trace; the fused loop
    zeroes it when its next trial starts.)
    """
    for name, array in _state(a).items():
        if name == "trace" and not array.any():
            continue
        np.testing.assert_array_equal(array, _state(b)[name], err_msg=name)
    assert a.num_timesteps == b.num_timesteps == STEPS
    assert a.rng.random() == b.rng.random()  # the same noise stream was used


def _pair(cls, env_id, kwargs):
    kwargs = {"preset": "paper", **kwargs}  # the options on top of the paper's values, on both envs
    return cls(gym.make(env_id), seed=5, **kwargs), cls(gym.make(env_id), seed=5, **kwargs)


@pytest.mark.parametrize("env_id", ENVS)
@pytest.mark.parametrize("cls, kwargs, kind", CRITICS, ids=CRITIC_IDS)
@pytest.mark.parametrize("options", [{}, GENERIC], ids=["paper_options", "generic_options"])
def test_learn_trials_equals_learn_for_every_critic_kind(env_id, cls, kwargs, kind, options):
    gymnasium_path, fused = _pair(cls, env_id, {**kwargs, **options})
    assert gymnasium_path.critic_kind == kind
    gymnasium_path.learn(STEPS)
    result = fused.learn_trials(max_trials=10**6, total_timesteps=STEPS, stop_on_success=False)
    assert result.env_steps == STEPS
    assert np.abs(fused.w).max() > 0  # the actor learned something
    if options:
        assert fused.stats[1] == STEPS  # the TD-error scale ran
    _assert_same(gymnasium_path, fused)


@pytest.mark.parametrize("env_id", ENVS)
@pytest.mark.parametrize("address", ADDRESSES[1:], ids=["hash", "mixed_radix"])
@pytest.mark.parametrize("cls, kwargs", [
    (KACAgent, {"lam": 0.9, "covariance": "diagonal"}), (ACAgent, {"lam": 0.9}), (KACAgent, {}),
    (KACAgent, {"lam": 0.9, "covariance": "full", "critic_cells": 128}),
    (KACAgent, {"lam": 0.5, "covariance": "diagonal", "process_noise": 1e-4}),
    (KACAgent, {"lam": 0.0, "covariance": "diagonal"}),
    (ACAgent, {"lam": 0.9, "objective": "residual"}), (FastAHCAgent, {"lam": 0.9, "critic_cells": 64})],
    ids=["kac_lambda_diagonal", "ac", "kac", "kac_lambda_full", "kac_lambda_q", "kac_lam0_diagonal",
         "ac_residual", "fast_ahc"])
def test_learn_trials_equals_learn_for_tile_coded_addresses(env_id, address, cls, kwargs):
    gymnasium_path, fused = _pair(cls, env_id, {**kwargs, **address, **GENERIC})
    gymnasium_path.learn(STEPS)
    result = fused.learn_trials(max_trials=10**6, total_timesteps=STEPS, stop_on_success=False)
    assert len(result.trial_steps) > 1  # several trials: the traces restart
    _assert_same(gymnasium_path, fused)


@pytest.mark.parametrize("cls, kwargs", [(KACAgent, {"lam": 0.9, "covariance": "diagonal"}),
                                         (ACAgent, {"lam": 0.9})], ids=["kac_lambda_diagonal", "ac"])
def test_trial_lengths_equal_learn_episodes(cls, kwargs):
    """Table III's protocol: the trial lengths of learn_trials are learn()'s episode lengths."""
    a, b = _pair(cls, "KACAcrobot-v0", {**kwargs, **ADDRESSES[1], **GENERIC})
    res = a.learn_trials(max_trials=30, max_steps=300, stop_on_success=False)
    b.stats_window_size = 10**6
    b.learn(int(res.env_steps))
    assert [e["l"] for e in b.ep_info_buffer] == [int(s) for s in res.trial_steps]
    np.testing.assert_array_equal(a.w, b.w)
