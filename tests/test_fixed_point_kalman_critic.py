"""Fixed-point KAC critics: hand-computed steps, invariants, Choi & Van Roy's P, TD's fixed point (twins: test_kernel_twins.py)."""

import numpy as np
import pytest

from kac_gym.agents.kernels.fixed_point_kalman_critic import (diagonal_fixed_point_kalman_update,
                                                              fixed_point_kalman_update)
from kac_gym.agents.kernels.kalman_critic import kalman_td_update
from kac_gym.agents.kernels.traces import support_cells, trace_support


def _cells(*cells):
    return np.array(cells, dtype=np.int64)


def test_full_step_by_hand():
    # v = 0, P = I, e = 0, gamma = lambda = 0.5
    v, P, e, work = np.zeros(3), np.eye(3), np.zeros(3), np.zeros(6)
    # s -> cell 0, s' -> cell 1, r = 1: delta = 1, e = phi = [1, 0, 0], S = 1 + 1 = 2
    assert fixed_point_kalman_update(v, P, e, _cells(0), _cells(1), 1.0, 0.5, 0.5, 0.0, False, work) == 1.0
    np.testing.assert_array_equal(e, [1.0, 0.0, 0.0])
    np.testing.assert_array_equal(v, [0.5, 0.0, 0.0])                  # P e delta / S
    # I - phi phi' / 2 (to rounding: the kernel subtracts k k', k = P phi / sqrt(S))
    np.testing.assert_allclose(P, np.diag([0.5, 1.0, 1.0]), rtol=1e-15, atol=1e-16)
    # s -> cell 1, s' -> cell 2, r = 1: delta = 1, e = [0.25, 1, 0], S = 1 + P_11 = 2, P e = [0.125, 1, 0]
    assert fixed_point_kalman_update(v, P, e, _cells(1), _cells(2), 1.0, 0.5, 0.5, 0.0, False, work) == 1.0
    np.testing.assert_array_equal(e, [0.25, 1.0, 0.0])
    np.testing.assert_allclose(v, [0.5625, 0.5, 0.0], rtol=1e-15)
    np.testing.assert_allclose(P, np.diag([0.5, 0.5, 1.0]), rtol=1e-15, atol=1e-16)
    # s -> cell 0, s' -> cell 2, r = 0: delta = -0.5625, e = [1.0625, 0.25, 0], S = 1.5, P e = [0.53125, 0.125, 0]
    delta = fixed_point_kalman_update(v, P, e, _cells(0), _cells(2), 0.0, 0.5, 0.5, 0.0, False, work)
    assert delta == pytest.approx(-0.5625, rel=1e-15)
    np.testing.assert_allclose(v, [0.5625 - 0.53125 * 0.375, 0.5 - 0.125 * 0.375, 0.0], rtol=1e-15)
    np.testing.assert_allclose(P, np.diag([1 / 3, 0.5, 1.0]), rtol=1e-15)


def test_full_terminal_step_with_process_noise_and_padding():
    # P = [[2, 1], [1, 2]] padded to 8 columns; s -> cell 0, terminal, r = -1, q = 0.1, lambda = 0
    P = np.zeros((2, 8))
    P[:, :2] = [[2.0, 1.0], [1.0, 2.0]]
    v, e, work = np.array([1.0, 2.0]), np.zeros(2), np.zeros(16)
    delta = fixed_point_kalman_update(v, P, e, _cells(0), _cells(1), -1.0, 0.9, 0.0, 0.1, True, work)
    assert delta == -2.0                                                 # -1 - V(s); V(s') = 0
    # P phi = [2, 1], S = 3: v += [2, 1] (-2 / 3); P -= [[4, 2], [2, 1]] / 3, + 0.1 I
    np.testing.assert_allclose(v, [1.0 - 4 / 3, 2.0 - 2 / 3], rtol=1e-15)
    np.testing.assert_allclose(P[:, :2], [[2 / 3 + 0.1, 1 / 3], [1 / 3, 5 / 3 + 0.1]], rtol=1e-15)
    assert not P[:, 2:].any()                                            # the padding stays zero


def test_diagonal_step_by_hand_with_a_repeated_cell_and_process_noise():
    v, p, e, work = np.zeros(3), np.ones(3), np.zeros(3), np.zeros(6)
    support = trace_support(e)
    # s -> cells [0, 0] (phi_0 = 2), s' -> [1, 1], r = 1, gamma = lambda = 0.5, q = 0.1
    delta = diagonal_fixed_point_kalman_update(v, p, e, support, _cells(0, 0), _cells(1, 1), 1.0, 0.5, 0.5, 0.1,
                                               False, work)
    assert delta == 1.0
    np.testing.assert_array_equal(e, [2.0, 0.0, 0.0])                  # phi(s), not dphi
    np.testing.assert_array_equal(v, [0.4, 0.0, 0.0])                  # S = 1 + 1 * 2^2 = 5: 1 * 2 * 1 / 5
    np.testing.assert_allclose(p, [1.0 - 4.0 / 5.0 + 0.1, 1.1, 1.1], rtol=1e-15)
    assert not work.any()                                                # the count scratch is left zero
    np.testing.assert_array_equal(support_cells(support), [0])
    # s -> cells [1, 2], s' -> [0, 0], r = 0: delta = 0.5 * 0.8 - 0 = 0.4; e = [0.5, 1, 1]; S = 1 + 1.1 + 1.1
    delta = diagonal_fixed_point_kalman_update(v, p, e, support, _cells(1, 2), _cells(0, 0), 0.0, 0.5, 0.5, 0.0,
                                               False, work)
    assert delta == pytest.approx(0.4, rel=1e-15)
    np.testing.assert_array_equal(e, [0.5, 1.0, 1.0])
    S = 1.0 + 1.1 + 1.1
    np.testing.assert_allclose(v, [0.4 + 0.3 * 0.5 * 0.4 / S, 1.1 * 0.4 / S, 1.1 * 0.4 / S], rtol=1e-14)
    np.testing.assert_allclose(p, [0.3, 1.1 - 1.21 / S, 1.1 - 1.21 / S], rtol=1e-14)   # cell 0 not active
    np.testing.assert_array_equal(support_cells(support), [0, 1, 2])


def _chain(seed, n_states=12, N=6, C=2, steps=40_000, gamma=0.8):
    """A random Markov reward process with aliased features: (idx, idx_next, rewards) of one long trajectory."""
    rng = np.random.default_rng(seed)
    T = rng.random((n_states, n_states)) ** 4
    T /= T.sum(axis=1, keepdims=True)
    R = rng.standard_normal(n_states)
    features = np.array([rng.choice(N, C, replace=False) for _ in range(n_states)])
    s = 0
    states = np.empty(steps + 1, dtype=np.int64)
    for t in range(steps + 1):
        states[t] = s
        s = rng.choice(n_states, p=T[s])
    return features[states[:-1]], features[states[1:]], R[states[:-1]], gamma


def _phi(N, idx):
    phi = np.zeros(N)
    np.add.at(phi, idx, 1.0)
    return phi


def test_lambda_zero_is_choi_and_van_roys_filter_and_reaches_tds_fixed_point():
    """P = (I / beta + sum phi phi')^-1 exactly; v near LSTD(0)'s solution, far from the residual solution."""
    N, beta = 6, 10.0
    idx, idx_next, r, gamma = _chain(3, N=N)
    v, P, e, work = np.zeros(N), beta * np.eye(N), np.zeros(N), np.zeros(2 * N)
    v_res, P_res = np.zeros(N), beta * np.eye(N)
    for t in range(len(r)):
        fixed_point_kalman_update(v, P, e, idx[t], idx_next[t], r[t], gamma, 0.0, 0.0, False, work)
        kalman_td_update(v_res, P_res, idx[t], idx_next[t], r[t], gamma, False, work)
    Phi = np.array([_phi(N, i) for i in idx])
    Phi_next = np.array([_phi(N, i) for i in idx_next])
    np.testing.assert_allclose(P, np.linalg.inv(np.eye(N) / beta + Phi.T @ Phi), rtol=1e-9, atol=1e-13)
    assert np.array_equal(P, P.T)
    v_td = np.linalg.solve(Phi.T @ (Phi - gamma * Phi_next), Phi.T @ r)      # LSTD(0): TD's fixed point
    v_rg = np.linalg.lstsq(Phi - gamma * Phi_next, r, rcond=None)[0]        # the Bellman residual's minimum
    gap = np.linalg.norm(v_rg - v_td)
    assert gap > 0.1 * np.linalg.norm(v_td)                                  # the two objectives differ here
    # a gain ~ 1 / t converges slowly: within a quarter of the gap (measured: 0.11), the other well outside
    assert np.linalg.norm(v - v_td) < 0.25 * gap < 0.75 * gap < np.linalg.norm(v - v_rg)   # fixed-point KAC: TD's
    assert np.linalg.norm(v_res - v_rg) < 0.25 * gap < 0.75 * gap < np.linalg.norm(v_res - v_td)  # the paper's


@pytest.mark.parametrize("lam", [0.0, 0.8])
def test_diagonal_and_full_invariants_over_a_long_run(lam):
    """S >= 1, diag(P) > 0 and non-increasing (q = 0); full P bit-symmetric and positive definite."""
    N = 6
    idx, idx_next, r, gamma = _chain(4, N=N, steps=20_000)
    v, P, e, work = np.zeros(N), np.eye(N), np.zeros(N), np.zeros(2 * N)
    vd, p, ed = np.zeros(N), np.ones(N), np.zeros(N)
    support = trace_support(ed)
    for t in range(len(r)):
        terminal = t % 97 == 96
        fixed_point_kalman_update(v, P, e, idx[t], idx_next[t], r[t], gamma, lam, 0.0, terminal, work)
        before = p.copy()
        diagonal_fixed_point_kalman_update(vd, p, ed, support, idx[t], idx_next[t], r[t], gamma, lam, 0.0,
                                           terminal, work)
        assert np.all(p > 0.0) and np.all(p <= before)
        if terminal:  # a trial ends: the agents reset the trace
            e[:] = 0.0
            ed[:] = 0.0
            support[:] = 0
    assert np.array_equal(P, P.T)
    assert np.linalg.eigvalsh(P).min() > 0.0
    assert np.all(np.isfinite(v)) and np.all(np.isfinite(vd))
