"""KAC on the TD fixed point: a Kalman critic whose fixed point is TD's (beyond the paper).

The paper's critic (:mod:`kac_gym.agents.kernels.kalman_critic`, eq. 4-9) is
a Kalman filter with the observation row ``dphi' = (phi(s) - gamma phi(s'))'``:
least squares on the Bellman residual, which converges to the
residual-gradient solution, not to TD's fixed point. Choi & Van Roy (2006,
"A generalized Kalman filter for fixed point approximation and efficient
temporal-difference learning", Discrete Event Dynamic Systems 16) give a
Kalman filter whose fixed point is TD's (their FPKF; Geist & Pietquin 2013,
IEEE TNNLS, survey it beside KTD and LSTD): the gain is built from
``phi(s)`` alone and the TD error is the innovation. With an eligibility
trace (KAC ``objective="fixed_point"``):

    delta = r + gamma V(s') - V(s)                 (4)
    e     = gamma lambda e + phi(s)                (reset to 0 at each trial; lambda = 0: e = phi(s))
    S     = 1 + phi(s)' P phi(s)                   (>= 1 for P positive semi-definite)
    v     = v + P e delta / S
    P     = P - P phi(s) phi(s)' P / S + q I       (q: process noise, 0: none)

With lambda = 0 and q = 0 this is Choi & Van Roy's filter: P is the inverse
of ``I / beta + sum phi phi'`` (recursive least squares on the features
alone), and v a preconditioned TD(0) step ``P phi delta / S``, so the
expected update vanishes where TD's does.

Why this denominator. The LSTD-like form ``1 + (phi(s) - gamma phi(s'))' P e``
(the denominator of RLS-TD, Fast-AHC's critic) is not a quadratic form: it
can reach zero or go negative (a prototype of this critic with it blew up on
LunarLanderContinuous-v3). ``1 + phi' P phi`` is >= 1 whenever P is positive
semi-definite, and P stays symmetric positive definite (the update is a
Sherman-Morrison downdate by ``phi`` plus q I), so the step is always defined.

Two kernels: :func:`fixed_point_kalman_update` (full N x N covariance,
O(C L + m L + N L) per step for m nonzero trace entries; rows padded to L as
KAC's, :func:`~kac_gym.agents.kernels.kalman_critic.kalman_td_update`) and
:func:`diagonal_fixed_point_kalman_update` (only diag(P) = ``p_diag``, O(m + C)
per step on the trace's support bit set, plus O(N) when q > 0). Each has a
readable dense NumPy twin ``*_reference``.
"""

from __future__ import annotations

import numpy as np
from numba.cpython.unsafe.numbers import trailing_zeros

from kac_gym.agents.kernels.kalman_critic import kalman_covariance_update, kalman_covariance_update_reference
from kac_gym.agents.kernels.sparse_dphi import dense_dphi, dphi_dot, dphi_rows
from kac_gym.agents.kernels.td_error import td_error, td_error_reference
from kac_gym.agents.kernels.traces import (phi_trace_step, phi_trace_step_reference, sparse_dphi_trace_step,
                                           sparse_dphi_trace_step_reference)
from kac_gym.jit import kernel

__all__ = [
    "diagonal_fixed_point_kalman_update",
    "diagonal_fixed_point_kalman_update_reference",
    "fixed_point_kalman_update",
    "fixed_point_kalman_update_reference",
]


@kernel
def fixed_point_kalman_update(v, P, trace, idx, idx_next, reward, gamma, lam, q, terminal, work):
    """One fixed-point KAC step with a full covariance, in place on ``v``, ``P`` (N x L, L >= N) and ``trace``.

    idx / idx_next: int64[C] active cells of s and s'; terminal: V(s') = 0;
    work: float64 scratch of length >= 2L. Columns N..L-1 of a padded P are
    zero and stay zero. Returns delta (before the update).

    ``P phi`` is the sum of the rows of P at the active cells (P symmetric),
    ``S = 1 + phi' (P phi)``; with lambda = 0 the trace is phi(s) and
    ``P e = P phi`` (not recomputed), else ``P e`` sums the rows of the
    trace's nonzero entries.
    """
    N = v.shape[0]
    L = P.shape[1]
    delta = td_error(v, idx, idx_next, reward, gamma, terminal)
    phi_trace_step(trace, idx, gamma, lam)
    Pphi = work[:L]
    dphi_rows(P, idx, idx_next, gamma, True, Pphi)  # dphi with phi(s') = 0: P phi(s)
    denom = 1.0 + dphi_dot(Pphi, idx, idx_next, gamma, True)  # S = 1 + phi' P phi
    step = delta / denom
    if lam == 0.0:  # e = phi(s)
        for i in range(N):
            v[i] += Pphi[i] * step
    else:
        Pe = work[L:2 * L]
        for i in range(L):
            Pe[i] = 0.0
        for j in range(N):
            ej = trace[j]
            if ej != 0.0:
                for i in range(L):
                    Pe[i] += P[j, i] * ej
        for i in range(N):
            v[i] += Pe[i] * step
    # P = P - (P phi)(P phi)' / S + q I (work[L:2L], free again, is the gain's scratch)
    kalman_covariance_update(P, Pphi, denom, q, work[L:2 * L])
    return delta


@kernel
def diagonal_fixed_point_kalman_update(v, p_diag, trace, support, idx, idx_next, reward, gamma, lam, q,
                                       terminal, work):
    """One fixed-point KAC step with a diagonal covariance ``diag(p_diag)``, in place.

    ``support``: the bit set of the trace's nonzero entries (int64[2 W],
    :mod:`kac_gym.agents.kernels.traces`; updated). ``work``: float64 scratch
    of length >= N (``work[idx]`` holds the counts phi_i of the active cells
    during the call and is left 0 there). Returns delta (before the update).

        S      = 1 + sum_i p_i phi_i^2        over the distinct active cells (a repeated cell: phi_i = 2, ...)
        e      = gamma lambda e + phi(s)      on the support
        v_i   += p_i e_i delta / S            for every nonzero e_i (p before the update)
        p_i   -= (p_i phi_i)^2 / S            at the active cells, then p += q

    Each p_i stays > 0 (``p_i phi_i^2 <= S - 1 < S``) and, with q = 0, never
    grows. O(m + C + N / 64) for m trace entries: the trace step is
    :func:`~kac_gym.agents.kernels.traces.sparse_dphi_trace_step` with phi(s') = 0.
    """
    delta = td_error(v, idx, idx_next, reward, gamma, terminal)
    C = idx.shape[0]
    # phi_i of the distinct active cells: counts in work, S in order of first occurrence
    for k in range(C):
        work[idx[k]] = 0.0
    for k in range(C):
        work[idx[k]] += 1.0
    denom = 1.0
    for k in range(C):
        i = idx[k]
        c = work[i]
        if c > 0.0:
            denom += p_diag[i] * c * c
            work[i] = -c  # counted: marked by its sign
    step = delta / denom
    # e = gamma lambda e + phi(s) (the dphi trace step without s'; its weighted sum is unused)
    sparse_dphi_trace_step(trace, support, idx, idx_next, gamma, lam, True, p_diag, 0.0)
    W = support.shape[0] // 2
    for wi in range(W):
        word = support[wi]
        while word != 0:
            i = wi * 64 + trailing_zeros(word)
            word &= word - 1
            ei = trace[i]
            if ei != 0.0:
                v[i] += p_diag[i] * ei * step
    inv = 1.0 / denom
    for k in range(C):
        i = idx[k]
        c = work[i]
        if c < 0.0:
            ph = p_diag[i] * c
            p_diag[i] -= ph * ph * inv
            work[i] = 0.0
    if q != 0.0:
        for i in range(v.shape[0]):
            p_diag[i] += q
    return delta


# --------------------------------------------------------------------------
# readable references (dense NumPy)


def fixed_point_kalman_update_reference(v, P, trace, idx, idx_next, reward, gamma, lam, q, terminal,
                                        work=None) -> float:
    """Dense twin of ``fixed_point_kalman_update`` (on the N x N block)."""
    delta = td_error_reference(v, idx, idx_next, reward, gamma, terminal)
    phi_trace_step_reference(trace, idx, gamma, lam)
    N = v.shape[0]
    phi = dense_dphi(N, idx, idx_next, gamma, True)
    Pphi = P[:, :N] @ phi
    S = 1.0 + phi @ Pphi
    v += P[:, :N] @ trace * delta / S
    kalman_covariance_update_reference(P, Pphi, S, q)
    return delta


def diagonal_fixed_point_kalman_update_reference(v, p_diag, trace, support, idx, idx_next, reward, gamma, lam,
                                                 q, terminal, work=None) -> float:
    """Dense twin of ``diagonal_fixed_point_kalman_update`` (``work`` unused)."""
    delta = td_error_reference(v, idx, idx_next, reward, gamma, terminal)
    sparse_dphi_trace_step_reference(trace, support, idx, idx_next, gamma, lam, True, p_diag, 0.0)
    phi = dense_dphi(v.shape[0], idx, idx_next, gamma, True)
    S = 1.0 + np.sum(p_diag * phi**2)
    v += p_diag * trace * delta / S
    p_diag -= (p_diag * phi) ** 2 / S
    p_diag += q
    return delta
