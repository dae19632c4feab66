"""KAC(lambda): the Kalman critic of KAC with an eligibility trace (beyond the paper).

The paper's critic (``kalman_critic.py``, eq. 4-9) is a Kalman filter whose
observation row is ``dphi' = (phi(s) - gamma phi(s'))'``: it fits the
one-step TD residual. Its future work points to eligibility traces;
Fast-AHC's RLS-TD(lambda) traces ``phi`` and uses an asymmetric gain. Here the
*observation row itself* is traced, the backward view of fitting the
lambda-discounted sum of residuals (residual-gradient TD(lambda)):

    e     = gamma lambda e + dphi                 (reset to 0 at each episode start)
    delta = r + gamma V(s') - V(s)                (4)
    S     = 1 + e' P e                            innovation variance, R = 1
    v     = v + P e delta / S                     (7)-(8) with e for dphi
    P     = P - (P e)(P e)' / S + q I             (9), plus process noise q (q = 0: none)

At lambda = 0, e = dphi and q = 0 this is the paper's KAC step exactly. The
gain does not depend on the rewards, so the critic is equivariant to the
reward scale (like KAC). ``q > 0`` models the weights as a random walk
(the critic's target moves while the actor learns), which keeps P from
collapsing to 0 (a step size that never vanishes).

Two kernels: ``kalman_lambda_td_update`` (full N x N covariance, O(N^2) per
step, the trace is dense) and ``diagonal_kalman_lambda_td_update`` (only
diag(P) = ``p_diag``, O(m) per step for the m nonzero entries of the trace,
kept in a support bit set). The update given
``P e`` is KAC's (:func:`~kac_gym.agents.kernels.kalman_critic.symmetric_kalman_update`,
:func:`~kac_gym.agents.kernels.kalman_critic.diagonal_kalman_entry`), the trace the
dphi trace of :mod:`kac_gym.agents.kernels.traces`. Both work in place and never
allocate; each has a readable dense NumPy twin ``*_reference``.
"""

from __future__ import annotations

import numpy as np
from numba.cpython.unsafe.numbers import trailing_zeros

from kac_gym.agents.kernels.kalman_critic import (diagonal_kalman_entry, symmetric_kalman_update,
                                          symmetric_kalman_update_reference)
from kac_gym.agents.kernels.td_error import td_error, td_error_reference
from kac_gym.agents.kernels.traces import (dphi_trace_step, dphi_trace_step_reference, sparse_dphi_trace_step,
                                   sparse_dphi_trace_step_reference)
from kac_gym.jit import kernel

__all__ = [
    "diagonal_kalman_lambda_td_update",
    "diagonal_kalman_lambda_td_update_reference",
    "kalman_lambda_td_update",
    "kalman_lambda_td_update_reference",
]


@kernel
def kalman_lambda_td_update(v, P, trace, idx, idx_next, reward, gamma, lam, q, terminal, work):
    """One KAC(lambda) step with a full covariance, in place on ``v``, ``P`` (N x L, L >= N) and ``trace``.

    idx / idx_next: int64[C] active cells of s and s'; terminal: V(s') = 0;
    work: float64 scratch of length >= 2L. Returns delta (before the update).
    """
    N = v.shape[0]
    L = P.shape[1]
    delta = td_error(v, idx, idx_next, reward, gamma, terminal)
    dphi_trace_step(trace, idx, idx_next, gamma, lam, terminal)
    Pe = work[:L]
    # Pe = P e over the nonzero entries of e (P symmetric: rows of P)
    for i in range(L):
        Pe[i] = 0.0
    for j in range(N):
        ej = trace[j]
        if ej != 0.0:
            for i in range(L):
                Pe[i] += P[j, i] * ej
    quad = 0.0
    for i in range(N):
        quad += trace[i] * Pe[i]
    symmetric_kalman_update(v, P, Pe, quad, delta, q, work[L:2 * L])
    return delta


@kernel
def diagonal_kalman_lambda_td_update(v, p_diag, trace, support, idx, idx_next, reward, gamma, lam, q,
                                     terminal):
    """One KAC(lambda) step with a diagonal covariance ``diag(p_diag)``, in place.

    ``support`` is the bit set of the trace's nonzero entries (int64[2 W], see
    :mod:`kac_gym.agents.kernels.traces`; updated): the step costs O(m + N / 64)
    for m of them, plus O(N) when ``q > 0``, in two passes over the support
    (the trace step with S, then v and P). S sums the entries in ascending
    order, so the result is that of the dense loops over all N bit for bit.
    Returns delta (before the update).
    """
    delta = td_error(v, idx, idx_next, reward, gamma, terminal)
    # the trace step and S = 1 + e' diag(P) e in one pass over the support
    denom = sparse_dphi_trace_step(trace, support, idx, idx_next, gamma, lam, terminal, p_diag, 1.0)
    step = delta / denom
    inv = 1.0 / denom
    W = support.shape[0] // 2
    for wi in range(W):
        word = support[wi]
        while word != 0:
            i = wi * 64 + trailing_zeros(word)
            word &= word - 1
            ei = trace[i]
            if ei != 0.0:
                diagonal_kalman_entry(v, p_diag, i, ei, step, inv)
    if q != 0.0:
        for i in range(v.shape[0]):
            p_diag[i] += q
    return delta


# --------------------------------------------------------------------------
# readable references (dense NumPy)


def kalman_lambda_td_update_reference(v, P, trace, idx, idx_next, reward, gamma, lam, q, terminal,
                                      work=None) -> float:
    """Dense twin of ``kalman_lambda_td_update``."""
    delta = td_error_reference(v, idx, idx_next, reward, gamma, terminal)
    dphi_trace_step_reference(trace, idx, idx_next, gamma, lam, terminal)
    N = v.shape[0]
    Pe = P[:, :N] @ trace
    symmetric_kalman_update_reference(v, P, Pe, trace @ Pe, delta, q)
    return delta


def diagonal_kalman_lambda_td_update_reference(v, p_diag, trace, support, idx, idx_next, reward, gamma, lam, q,
                                               terminal) -> float:
    """Dense twin of ``diagonal_kalman_lambda_td_update`` (the support as its trace step's twin keeps it)."""
    delta = td_error_reference(v, idx, idx_next, reward, gamma, terminal)
    sparse_dphi_trace_step_reference(trace, support, idx, idx_next, gamma, lam, terminal, p_diag, 1.0)
    S = 1.0 + np.sum(p_diag * trace**2)
    v += p_diag * trace * delta / S
    p_diag -= (p_diag * trace) ** 2 / S
    p_diag += q
    return delta
