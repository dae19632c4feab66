"""AC critic, linear TD(lambda): reference twin, hand step, tabular convergence."""

import numpy as np
import pytest

from kac_gym.agents.kernels.td_critic import td_lambda_update, td_lambda_update_reference


@pytest.mark.parametrize("terminal", [False, True])
def test_kernel_equals_reference(terminal):
    rng = np.random.default_rng(0)
    N, C = 15, 4
    for _ in range(50):
        v, e = rng.standard_normal(N), rng.uniform(0.0, 2.0, N)
        idx, idx_next = rng.integers(0, N, C), rng.integers(0, N, C)
        idx[1] = idx[0]
        r, gamma, lam, beta_c = rng.standard_normal(), rng.uniform(0.5, 1), rng.uniform(0, 1), rng.uniform(0, 0.5)
        v2, e2 = v.copy(), e.copy()
        d1 = td_lambda_update(v, e, idx, idx_next, r, gamma, lam, beta_c, terminal)
        d2 = td_lambda_update_reference(v2, e2, idx, idx_next, r, gamma, lam, beta_c, terminal)
        assert d1 == pytest.approx(d2, rel=1e-13, abs=1e-14)
        np.testing.assert_allclose(e, e2, rtol=1e-15)
        np.testing.assert_allclose(v, v2, rtol=1e-13, atol=1e-14)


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
