"""Fast-AHC critic, RLS-TD(lambda): hand step, convergence to LSTD, padding (its twin: test_kernel_twins.py)."""

import numpy as np
import pytest

from kac_gym.agents.kernels.rls_td_critic import rls_td_update


def _phi(N, idx):
    phi = np.zeros(N)
    np.add.at(phi, idx, 1.0)
    return phi


def test_one_step_by_hand():
    beta, gamma, lam = 0.5, 0.9, 0.5
    v = np.array([1.0, -1.0])
    P = beta * np.eye(2)
    z = np.array([0.0, 2.0])
    delta = rls_td_update(v, P, z, np.array([0]), np.array([1]), 1.0, gamma, lam, False, np.zeros(4))
    # z = 0.45 [0, 2] + [1, 0]; delta = 1 + 0.9 (-1) - 1
    np.testing.assert_allclose(z, [1.0, 0.9], rtol=1e-15)
    assert delta == pytest.approx(-0.9, abs=1e-15)
    dphi = np.array([1.0, -0.9])
    K = beta * z / (1.0 + beta * dphi @ z)  # 1 + 0.5 (1 - 0.81) = 1.095
    np.testing.assert_allclose(v, np.array([1.0, -1.0]) + K * -0.9, rtol=1e-14)
    np.testing.assert_allclose(P, beta * np.eye(2) - np.outer(K, beta * dphi), rtol=1e-14)


@pytest.mark.parametrize("lam", [0.0, 0.5])
def test_converges_to_lstd(lam):
    rng = np.random.default_rng(1)
    N, C, count, gamma, beta = 10, 3, 4000, 0.9, 1e6
    v, P, z, work = np.zeros(N), beta * np.eye(N), np.zeros(N), np.zeros(2 * N)
    A, b, z_ref = np.zeros((N, N)), np.zeros(N), np.zeros(N)
    idx = rng.integers(0, N, C)
    for _ in range(count):
        idx_next = rng.integers(0, N, C)
        terminal = bool(rng.random() < 0.1)
        r = rng.standard_normal() + 0.1 * idx.sum()
        rls_td_update(v, P, z, idx, idx_next, r, gamma, lam, terminal, work)
        # LSTD(lambda): A = sum z (phi - gamma phi')', b = sum z r
        z_ref = gamma * lam * z_ref + _phi(N, idx)
        dphi = _phi(N, idx) - (0.0 if terminal else gamma) * _phi(N, idx_next)
        A += np.outer(z_ref, dphi)
        b += z_ref * r
        if terminal:  # a new trial: the caller resets the trace
            z[:] = 0.0
            z_ref[:] = 0.0
            idx = rng.integers(0, N, C)
        else:
            idx = idx_next
    np.testing.assert_allclose(v, np.linalg.solve(A, b), rtol=1e-4, atol=1e-6)
    # exactly the recursion with prior P0 = beta I
    np.testing.assert_allclose(v, np.linalg.solve(A + np.eye(N) / beta, b), rtol=1e-8, atol=1e-10)


def test_padded_covariance_equals_unpadded_bit_for_bit():
    """P as float64[N, L] with zero columns N..L-1 (the fused loop's layout)."""
    rng = np.random.default_rng(8)
    N, C, L = 30, 4, 32
    A = rng.standard_normal((N, N))
    P = A @ A.T / N + np.eye(N)
    Pp = np.zeros((N, L))
    Pp[:, :N] = P
    v, z = rng.standard_normal(N), np.zeros(N)
    vp, zp = v.copy(), z.copy()
    for t in range(200):
        idx, idx_next = rng.integers(0, N, C), rng.integers(0, N, C)
        r, terminal = rng.standard_normal(), t % 17 == 0
        d1 = rls_td_update(v, P, z, idx, idx_next, r, 0.95, 0.6, terminal, np.zeros(2 * N))
        d2 = rls_td_update(vp, Pp, zp, idx, idx_next, r, 0.95, 0.6, terminal, np.zeros(2 * L))
        assert d1 == d2
    np.testing.assert_array_equal(v, vp)
    np.testing.assert_array_equal(z, zp)
    np.testing.assert_array_equal(P, Pp[:, :N])
    assert not Pp[:, N:].any()
