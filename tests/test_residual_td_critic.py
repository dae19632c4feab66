"""Residual-gradient TD(lambda) (``ACAgent(objective="residual")``): hand step, KAC(lambda) link, agent option (twin: test_kernel_twins.py)."""

import numpy as np
import pytest

from kac_gym import ACAgent
from kac_gym.agents.critic_kind import CriticKind
from kac_gym.agents.kernels.kalman_lambda_critic import kalman_lambda_td_update_reference
from kac_gym.agents.kernels.residual_td_critic import (residual_td_lambda_update,
                                              residual_td_lambda_update_reference)


def test_one_step_by_hand():
    v = np.array([0.5, 0.0, 1.0])
    e = np.array([1.0, 0.0, 0.0])
    delta = residual_td_lambda_update(v, e, np.array([1, 1]), np.array([2, 0]), -1.0, 0.9, 0.5,
                                      0.1, False)
    # delta = -1 + 0.9 (1 + 0.5) - 0 = 0.35 (before the update)
    # e = 0.45 [1, 0, 0] + dphi, dphi = [0, 2, 0] - 0.9 [1, 0, 1] = [-0.9, 2, -0.9]
    assert delta == pytest.approx(0.35, abs=1e-15)
    np.testing.assert_allclose(e, [0.45 - 0.9, 2.0, -0.9], rtol=1e-15)
    np.testing.assert_allclose(v, [0.5 + 0.035 * -0.45, 0.035 * 2.0, 1.0 + 0.035 * -0.9], rtol=1e-14)


def test_terminal_step_has_no_next_state_term():
    v, e = np.array([1.0, 2.0]), np.zeros(2)
    delta = residual_td_lambda_update(v, e, np.array([0]), np.array([1]), 3.0, 0.9, 0.5, 0.5, True)
    assert delta == 2.0  # 3 - V(s) = 3 - 1, V(s') = 0
    np.testing.assert_array_equal(e, [1.0, 0.0])
    np.testing.assert_array_equal(v, [2.0, 2.0])


def test_same_trace_and_direction_as_kac_lambda():
    """KAC(lambda) with P = c I moves v along the same trace e, by delta c / (1 + c e'e)."""
    rng = np.random.default_rng(2)
    N, c = 10, 0.3
    v, e = rng.standard_normal(N), rng.standard_normal(N)
    idx, idx_next = np.array([1, 4, 7]), np.array([2, 4, 9])
    v_r, e_r = v.copy(), e.copy()
    v_k, e_k, P = v.copy(), e.copy(), c * np.eye(N)
    d_r = residual_td_lambda_update_reference(v_r, e_r, idx, idx_next, 0.7, 0.95, 0.6, 1.0, False)
    d_k = kalman_lambda_td_update_reference(v_k, P, e_k, idx, idx_next, 0.7, 0.95, 0.6, 0.0, False)
    assert d_r == d_k
    np.testing.assert_array_equal(e_r, e_k)
    gain = c / (1.0 + c * e_k @ e_k)
    np.testing.assert_allclose(v_k - v, gain * (v_r - v), rtol=1e-12)


def test_agent_option():
    agent = ACAgent("Pendulum-v1", seed=0, objective="residual")
    assert agent.critic_kind == CriticKind.RESIDUAL_TD
    assert ACAgent("Pendulum-v1", seed=0).critic_kind != CriticKind.RESIDUAL_TD
    with pytest.raises(ValueError, match="objective"):
        ACAgent("Pendulum-v1", objective="bellman")
    assert ACAgent("KACCartPole-v0", objective="residual").learn_trials(max_trials=1, max_steps=5).env_steps > 0
