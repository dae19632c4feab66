"""KAC(lambda) critics: hand-computed steps, lambda = 0 is the paper's KAC (the dense twins: test_kernel_twins.py)."""

import numpy as np
import pytest

from kac_gym.agents.kernels.traces import support_cells, trace_support

from kac_gym.agents.kernels.kalman_critic import diagonal_kalman_td_update, kalman_td_update
from kac_gym.agents.kernels.kalman_lambda_critic import (
    diagonal_kalman_lambda_td_update,
    kalman_lambda_td_update,
)

IDX, IDX_NEXT = np.array([0]), np.array([1])


def test_full_step_by_hand():
    # v = 0, P = I, e = 0; s -> cell 0, s' -> cell 1, r = 1, gamma = lambda = 0.5
    v, P, e, work = np.zeros(3), np.eye(3), np.zeros(3), np.zeros(6)
    delta = kalman_lambda_td_update(v, P, e, IDX, IDX_NEXT, 1.0, 0.5, 0.5, 0.0, False, work)
    assert delta == 1.0                                   # 1 + 0.5 * 0 - 0
    np.testing.assert_allclose(e, [1.0, -0.5, 0.0])       # e = dphi
    # S = 1 + e'e = 2.25; v = e / 2.25; P = I - e e' / 2.25
    np.testing.assert_allclose(v, [4 / 9, -2 / 9, 0.0], rtol=1e-15)
    np.testing.assert_allclose(P, [[5 / 9, 2 / 9, 0], [2 / 9, 8 / 9, 0], [0, 0, 1]], rtol=1e-15, atol=1e-16)
    # second step s -> cell 1, s' -> cell 2, r = 0: the trace carries cell 0
    delta = kalman_lambda_td_update(v, P, e, np.array([1]), np.array([2]), 0.0, 0.5, 0.5, 0.0, False, work)
    assert delta == pytest.approx(2 / 9, rel=1e-15)       # 0 + 0.5 * 0 - (-2/9)
    np.testing.assert_allclose(e, [0.25, 0.875, -0.5])    # 0.25 e + [0, 1, -0.5]
    Pe = np.array([5 / 9 * 0.25 + 2 / 9 * 0.875, 2 / 9 * 0.25 + 8 / 9 * 0.875, -0.5])
    S = 1.0 + 0.25 * Pe[0] + 0.875 * Pe[1] - 0.5 * Pe[2]
    np.testing.assert_allclose(v, np.array([4 / 9, -2 / 9, 0]) + Pe * (2 / 9) / S, rtol=1e-14)


def test_diagonal_step_by_hand_with_process_noise():
    v, p, e = np.zeros(3), np.ones(3), np.zeros(3)
    delta = diagonal_kalman_lambda_td_update(v, p, e, trace_support(e), IDX, IDX_NEXT, 1.0, 0.5, 0.5, 0.1, False)
    assert delta == 1.0
    # S = 1 + 1 * 1 + 1 * 0.25 = 2.25
    np.testing.assert_allclose(v, [4 / 9, -2 / 9, 0.0], rtol=1e-15)
    np.testing.assert_allclose(p, [5 / 9 + 0.1, 8 / 9 + 0.1, 1.1], rtol=1e-15)


def test_terminal_step_drops_the_next_state():
    v, P, e, work = np.array([1.0, 2.0]), 2.0 * np.eye(2), np.zeros(2), np.zeros(4)
    delta = kalman_lambda_td_update(v, P, e, np.array([0]), np.array([1]), -1.0, 0.9, 0.9, 0.0, True, work)
    assert delta == -2.0                                   # -1 - V(s) (V(s') = 0)
    np.testing.assert_allclose(e, [1.0, 0.0])
    np.testing.assert_allclose(v, [1.0 + 2.0 * -2.0 / 3.0, 2.0])   # S = 1 + 2


@pytest.mark.parametrize("full", [True, False])
def test_lambda_zero_is_the_papers_kac(full):
    rng = np.random.default_rng(5)
    N, C = 10, 2
    v1 = rng.standard_normal(N)
    v2 = v1.copy()
    P1 = 0.5 * np.eye(N) if full else np.full(N, 0.5)
    P2 = P1.copy()
    e = np.zeros(N)
    work = np.zeros(2 * N)
    for t in range(100):
        idx, idx_next = rng.choice(N, C, replace=False), rng.choice(N, C, replace=False)
        r, term = rng.standard_normal(), rng.random() < 0.1
        if full:
            d1 = kalman_lambda_td_update(v1, P1, e, idx, idx_next, r, 0.9, 0.0, 0.0, term, work)
            d2 = kalman_td_update(v2, P2, idx, idx_next, r, 0.9, term, work)
        else:
            d1 = diagonal_kalman_lambda_td_update(v1, P1, e, trace_support(e), idx, idx_next, r, 0.9, 0.0, 0.0,
                                                  term)
            d2 = diagonal_kalman_td_update(v2, P2, idx, idx_next, r, 0.9, term)
        assert d1 == pytest.approx(d2, rel=1e-12, abs=1e-12)
        e[:] = 0.0  # lambda = 0: e is dphi of this step only
    np.testing.assert_allclose(v1, v2, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(P1, P2, rtol=1e-12, atol=1e-12)


def test_sparse_diagonal_step_equals_the_dense_loops_bit_for_bit():
    """The support-set kernel does the dense loops' arithmetic (ascending order, zeros skipped) exactly.

    N = 150: three words of the bit set, the last one partial, bits 0 and 63 of each reached.
    """
    rng = np.random.default_rng(11)
    N, C = 150, 4
    v1, p1 = rng.standard_normal(N), np.full(N, 0.5)
    e1 = np.zeros(N)
    v2, p2, e2 = v1.copy(), p1.copy(), e1.copy()
    support = trace_support(e1)
    for t in range(3000):
        idx, idx_next = rng.integers(0, 8 + t % 143, C), rng.integers(0, 8 + t % 143, C)
        r, term = rng.standard_normal(), rng.random() < 0.01
        d1 = diagonal_kalman_lambda_td_update(v1, p1, e1, support, idx, idx_next, r, 0.9, 0.5, 0.0, term)
        # the dense loops of the kernel before the support set
        d2 = r + (0.0 if term else 0.9 * v2[idx_next].sum()) - v2[idx].sum()
        for i in range(N):
            x = e2[i] * 0.45
            e2[i] = x if abs(x) >= 1e-20 else 0.0
        for k in idx:
            e2[k] += 1.0
        if not term:
            for k in idx_next:
                e2[k] -= 0.9
        denom = 1.0
        for i in range(N):
            if e2[i] != 0.0:
                denom += p2[i] * e2[i] * e2[i]
        step, inv = d2 / denom, 1.0 / denom
        for i in range(N):
            if e2[i] != 0.0:
                pe = p2[i] * e2[i]
                v2[i] += pe * step
                p2[i] -= pe * pe * inv
        assert d1 == d2
        if term:
            e1[:] = e2[:] = 0.0
            support[:] = 0
        # the bit set holds every nonzero entry and no cell that is neither nonzero nor active
        cells = set(support_cells(support).tolist())
        assert set(np.flatnonzero(e1).tolist()) <= cells <= set(np.flatnonzero(e1).tolist()) | set(idx) | set(idx_next)
        assert not support[support.shape[0] // 2:].any()  # the touched-cells scratch is left empty
    np.testing.assert_array_equal(v1, v2)
    np.testing.assert_array_equal(p1, p2)
    np.testing.assert_array_equal(e1, e2)
