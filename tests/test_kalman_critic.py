"""KAC critic (Kalman filter on the TD residual): hand step, least squares, invariants."""

import time

import numba
import numpy as np
import pytest

from kac_gym.agents.kernels.cmac import HASH_PAPER, cmac_active_cells, uniform_offsets
from kac_gym.agents.kernels.kalman_critic import (
    diagonal_kalman_td_update,
    kalman_td_update,
    kalman_td_update_reference,
)


def _random_spd(rng, N):
    A = rng.standard_normal((N, N))
    P = A @ A.T / N + 0.5 * np.eye(N)
    return (P + P.T) / 2


def _random_transitions(rng, count, N, C, terminal_rate=0.1):
    idx = rng.integers(0, N, size=(count, C))
    idx_next = rng.integers(0, N, size=(count, C))
    reward = rng.standard_normal(count)
    terminal = rng.random(count) < terminal_rate
    return idx, idx_next, reward, terminal


def _dphi(N, idx, idx_next, gamma, terminal):
    d = np.zeros(N)
    for c in idx:
        d[c] += 1.0
    if not terminal:
        for c in idx_next:
            d[c] -= gamma
    return d


def test_one_step_by_hand():
    beta, gamma, r = 2.0, 0.9, 0.5
    v = np.array([1.0, 2.0, 3.0])
    P = beta * np.eye(3)
    work = np.zeros(6)
    delta = kalman_td_update(v, P, np.array([0, 1]), np.array([1, 2]), r, gamma, False, work)
    # V(s) = 1 + 2, V(s') = 2 + 3, delta = 0.5 + 0.9 * 5 - 3
    assert delta == pytest.approx(2.0, abs=1e-15)
    dphi = np.array([1.0, 1.0 - 0.9, -0.9])
    Pd = beta * dphi  # [2, 0.2, -1.8]
    S = 1.0 + beta * (1.0 + 0.01 + 0.81)  # 4.64
    np.testing.assert_allclose(v, [1.0 + 2.0 * 2.0 / S, 2.0 + 0.2 * 2.0 / S, 3.0 - 1.8 * 2.0 / S], rtol=1e-14)
    np.testing.assert_allclose(P, beta * np.eye(3) - np.outer(Pd, Pd) / S, rtol=1e-14, atol=1e-15)


def test_terminal_step_by_hand_with_a_repeated_cell():
    beta = 0.04
    v = np.array([0.1, -0.2, 0.3])
    P = beta * np.eye(3)
    idx_next = np.array([0, 1])  # ignored at a terminal
    delta = kalman_td_update(v, P, np.array([2, 2]), idx_next, -1.0, 0.95, True, np.zeros(6))
    # V(s) = 0.6, V(s') = 0: delta = -1.6; dphi = [0, 0, 2]
    assert delta == pytest.approx(-1.6, abs=1e-15)
    S = 1.0 + beta * 4.0
    np.testing.assert_allclose(v, [0.1, -0.2, 0.3 + 2 * beta * -1.6 / S], rtol=1e-14)
    np.testing.assert_allclose(P, np.diag([beta, beta, beta - (2 * beta) ** 2 / S]), rtol=1e-14)


def test_diagonal_equals_full_when_dphi_has_one_nonzero():
    # With P diagonal and dphi = c e_i, the full update keeps P diagonal, so
    # the two forms agree step after step (self-loops and terminals only).
    rng = np.random.default_rng(2)
    N, gamma = 8, 0.9
    v_full, v_diag = np.zeros(N), np.zeros(N)
    p = rng.uniform(0.5, 2.0, N)
    P = np.diag(p)
    work = np.zeros(2 * N)
    for _ in range(200):
        cell = rng.integers(0, N)
        idx = np.array([cell, cell])
        terminal = bool(rng.random() < 0.3)
        r = rng.standard_normal()
        d_full = kalman_td_update(v_full, P, idx, idx, r, gamma, terminal, work)
        d_diag = diagonal_kalman_td_update(v_diag, p, idx, idx, r, gamma, terminal)
        assert d_full == pytest.approx(d_diag, rel=1e-12, abs=1e-14)
    np.testing.assert_allclose(v_full, v_diag, rtol=1e-12)
    np.testing.assert_allclose(P, np.diag(p), rtol=1e-12, atol=0)


def test_diagonal_first_step_weights_equal_full_from_diagonal_P():
    # From P = diag(p), P dphi = p * dphi: the weight updates coincide for any dphi.
    rng = np.random.default_rng(3)
    N = 10
    p = rng.uniform(0.1, 1.0, N)
    v = rng.standard_normal(N)
    idx, idx_next = np.array([0, 3, 3, 7]), np.array([3, 4, 9, 9])
    v_full, v_diag, P = v.copy(), v.copy(), np.diag(p)
    kalman_td_update(v_full, P, idx, idx_next, 0.3, 0.95, False, np.zeros(2 * N))
    diagonal_kalman_td_update(v_diag, p, idx, idx_next, 0.3, 0.95, False)
    np.testing.assert_allclose(v_full, v_diag, rtol=1e-14)
    np.testing.assert_allclose(np.diag(P), p, rtol=1e-14)


def test_converges_to_the_least_squares_solution_of_eq6():
    rng = np.random.default_rng(4)
    N, C, count, gamma, beta = 10, 3, 3000, 0.9, 1e6
    idx, idx_next, reward, terminal = _random_transitions(rng, count, N, C)
    v, P, work = np.zeros(N), beta * np.eye(N), np.zeros(2 * N)
    for t in range(count):
        kalman_td_update(v, P, idx[t], idx_next[t], reward[t], gamma, bool(terminal[t]), work)
    D = np.array([_dphi(N, idx[t], idx_next[t], gamma, terminal[t]) for t in range(count)])
    v_ls = np.linalg.lstsq(D, reward, rcond=None)[0]
    np.testing.assert_allclose(v, v_ls, rtol=1e-4, atol=1e-6)
    # exactly: the recursion solves the ridge problem with prior P0 = beta I
    v_ridge = np.linalg.solve(D.T @ D + np.eye(N) / beta, D.T @ reward)
    np.testing.assert_allclose(v, v_ridge, rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(P, np.linalg.inv(D.T @ D + np.eye(N) / beta), rtol=1e-7, atol=1e-12)


@numba.njit(cache=True)  # cached: the compile is most of the test
def _random_walk_driver(rng, v, P, work, low, high, offsets, M, N, mode, steps, gamma):
    """Paper-like cart-pole critic on a random walk through a CMAC; all compiled."""
    n = low.shape[0]
    obs = np.zeros(n)
    idx = np.empty(offsets.shape[0], dtype=np.int64)
    idx_next = np.empty(offsets.shape[0], dtype=np.int64)
    cmac_active_cells(obs, low, high, offsets, M, N, mode, idx)
    failures = 0
    for _ in range(steps):
        terminal = False
        for i in range(n):
            obs[i] += 0.05 * (high[i] - low[i]) * rng.standard_normal()
            if obs[i] < low[i] or obs[i] > high[i]:
                terminal = True
        cmac_active_cells(obs, low, high, offsets, M, N, mode, idx_next)
        kalman_td_update(v, P, idx, idx_next, -1.0 if terminal else 0.0, gamma, terminal, work)
        if terminal:
            failures += 1
            for i in range(n):
                obs[i] = 0.1 * (high[i] - low[i]) * (rng.random() - 0.5)
            cmac_active_cells(obs, low, high, offsets, M, N, mode, idx)
        else:
            idx[:] = idx_next
    return failures


@pytest.mark.parametrize("beta", [0.04, 100.0])
def test_P_stays_bit_symmetric_and_positive_definite_over_1e6_updates(beta):
    N, C, M, steps = 30, 4, 7, 1_000_000
    low, high = -np.ones(4), np.ones(4)
    offsets = uniform_offsets(C, 4)
    v, P, work = np.zeros(N), beta * np.eye(N), np.zeros(2 * N)
    args = (low, high, offsets, M, N, HASH_PAPER)
    _random_walk_driver(np.random.default_rng(0), v.copy(), P.copy(), work, *args, 10, 0.95)  # compile
    start = time.perf_counter()
    failures = _random_walk_driver(np.random.default_rng(5), v, P, work, *args, steps, 0.95)
    assert time.perf_counter() - start < 5.0
    assert failures > 1000
    assert np.array_equal(P, P.T)
    assert np.all(np.isfinite(v)) and np.all(np.isfinite(P))
    np.linalg.cholesky(P)
    assert np.linalg.eigvalsh(P).min() > 0


@pytest.mark.parametrize("terminal", [False, True])
def test_padded_covariance_equals_unpadded_bit_for_bit(terminal):
    """P as float64[N, L] with zero columns N..L-1 (the fused loop's layout)."""
    rng = np.random.default_rng(7)
    N, C, L = 30, 4, 32
    P = _random_spd(rng, N)
    Pp = np.zeros((N, L))
    Pp[:, :N] = P
    v = rng.standard_normal(N)
    vp, vr, Pr = v.copy(), v.copy(), P.copy()
    for _ in range(200):
        idx, idx_next = rng.integers(0, N, C), rng.integers(0, N, C)
        r, gamma = rng.standard_normal(), 0.95
        d1 = kalman_td_update(v, P, idx, idx_next, r, gamma, terminal, np.zeros(2 * N))
        d2 = kalman_td_update(vp, Pp, idx, idx_next, r, gamma, terminal, np.zeros(2 * L))
        kalman_td_update_reference(vr, Pr, idx, idx_next, r, gamma, terminal, None)
        assert d1 == d2
    np.testing.assert_array_equal(v, vp)
    np.testing.assert_array_equal(P, Pp[:, :N])
    assert not Pp[:, N:].any()
    assert np.array_equal(P, P.T)
    np.testing.assert_allclose(P, Pr, rtol=1e-9, atol=1e-12)
