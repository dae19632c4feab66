"""AC critic, linear TD(lambda): hand step, tabular convergence (its twin: test_kernel_twins.py)."""

import numpy as np
import pytest

from kac_gym.agents.kernels.td_critic import td_lambda_update


def test_one_step_by_hand():
    v = np.array([0.5, 0.0, 1.0])
    e = np.array([1.0, 0.0, 0.0])
    delta = td_lambda_update(v, e, np.array([1, 1]), np.array([2, 0]), -1.0, 0.9, 0.5, 0.1, False)
    # e = 0.45 [1, 0, 0] + [0, 2, 0]; delta = -1 + 0.9 (1 + 0.5) - 0
    np.testing.assert_allclose(e, [0.45, 2.0, 0.0], rtol=1e-15)
    assert delta == pytest.approx(0.35, abs=1e-15)
    np.testing.assert_allclose(v, [0.5 + 0.1 * 0.35 * 0.45, 0.1 * 0.35 * 2.0, 1.0], rtol=1e-14)


def test_tabular_chain_converges_to_true_values():
    # states 0 -> 1 -> ... -> 4 -> terminal with reward 1: V(i) = gamma^(4 - i)
    N, gamma = 5, 0.9
    v, e = np.zeros(N), np.zeros(N)
    for _ in range(300):
        e[:] = 0.0
        for s in range(N):
            terminal = s == N - 1
            td_lambda_update(v, e, np.array([s]), np.array([min(s + 1, N - 1)]),
                             1.0 if terminal else 0.0, gamma, 0.8, 0.2, terminal)
    np.testing.assert_allclose(v, gamma ** np.arange(N - 1, -1, -1.0), rtol=1e-6)
