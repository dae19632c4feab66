"""Critic of KAC: a Kalman filter (recursive least squares) on the TD residual.

Wang & Zhao (2014), eq. (4)-(9). The critic's value ``V(s) = phi(s)' v`` is a
linear function of sparse CMAC features; least squares on the TD residual
(eq. 6), ``J(v) = sum_j (r_j - dphi_j' v)^2``, is solved recursively by a
Kalman filter whose state is the weight vector ``v``:

=========  =====================================================  ==========
symbol     meaning in the critic                                  code
=========  =====================================================  ==========
x          state estimate = critic weights                        ``v``
P          state covariance, ``P0 = beta I``                      ``P``
H          observation row = ``dphi' = (phi(s) - gamma phi(s'))'`` sparse
z          measurement = reward ``r``                             ``reward``
y          innovation ``r - dphi' v`` = TD error ``delta``        returned
S          innovation variance ``1 + dphi' P dphi`` (R = 1)       ``denom``
K          gain ``P dphi / S``                                    ``Pd / denom``
=========  =====================================================  ==========

with ``phi(s') = 0`` (so ``V(s') = 0``) when the transition ends in a failure
or goal terminal, never at a time-limit truncation. The update is

    delta = r + gamma V(s') - V(s)                       (4)
    K     = P dphi / (1 + dphi' P dphi)                  (8)
    v     = v + K delta                                  (7), sign corrected
    P     = P - P dphi dphi' P / (1 + dphi' P dphi)      (9)

The paper prints ``v - K delta`` in (7); since ``delta = r - dphi' v`` is the
innovation, the Kalman update adds it (with "-" the critic diverges).

``dphi`` has at most 2C nonzeros (C active cells at s, C at s'; repeated
cells add), so ``P dphi`` is a sum of at most 2C rows of P (P is symmetric).
The covariance update subtracts ``k k'`` with ``k = P dphi / sqrt(S)``, which
keeps P bit-for-bit symmetric. Cost O(C N + N^2) per step, no allocation. The
kernel multiplies by ``delta / S`` and ``1 / sqrt(S)`` (two divisions per step
instead of 2N), so it agrees with the dense reference to rounding, not bit for bit.

``diagonal_kalman_td_update`` is an approximation beyond the paper: it keeps
only the diagonal of P (``p_diag``, as approximate KFQL does, ignoring the
dependence between basis functions), so a step costs O(C^2) instead of O(N^2).

The two updates of (7)-(9) given the product ``P h`` of an observation row
``h`` are shared with KAC(lambda) (:mod:`kac_gym.agents.kernels.kalman_lambda_critic`,
``h`` its trace): :func:`symmetric_kalman_update` (full P) and
:func:`diagonal_kalman_entry` (one entry of a diagonal P).
"""

from __future__ import annotations

import math

import numpy as np

from kac_gym.agents.kernels.sparse_dphi import dense_dphi, dphi_dot, dphi_rows
from kac_gym.agents.kernels.td_error import td_error, td_error_reference
from kac_gym.jit import kernel

__all__ = [
    "diagonal_kalman_entry",
    "kalman_covariance_update",
    "kalman_covariance_update_reference",
    "diagonal_kalman_td_update",
    "diagonal_kalman_td_update_reference",
    "kalman_td_update",
    "kalman_td_update_reference",
    "symmetric_kalman_update",
    "symmetric_kalman_update_reference",
]


@kernel
def kalman_covariance_update(P, Ph, denom, q, gain):
    """(9) given ``Ph = P h`` and ``denom = S = 1 + h' P h``, in place on ``P``.

        P = P - k k' + q I,   k = Ph / sqrt(S)

    The same k on both sides keeps P bit-for-bit symmetric. ``P`` may be
    float64[N, L] with zero columns N..L-1 (padded rows, see
    :func:`kalman_td_update`); ``Ph`` and ``gain`` (scratch) then have length >= L.
    """
    N = P.shape[0]
    L = P.shape[1]
    # (9) P = P - (P h)(P h)' / S = P - k k'
    scale = 1.0 / math.sqrt(denom)
    for i in range(L):
        gain[i] = Ph[i] * scale
    for i in range(N):
        gi = gain[i]
        for j in range(L):
            P[i, j] -= gi * gain[j]
    if q != 0.0:
        for i in range(N):
            P[i, i] += q


@kernel
def symmetric_kalman_update(v, P, Ph, quad, delta, q, gain):
    """(7)-(9) given ``Ph = P h`` and ``quad = h' P h`` of an observation row h, in place on ``v`` and ``P``.

        S = 1 + quad,   v = v + Ph delta / S,   P = P - k k' + q I,   k = Ph / sqrt(S)

    (R = 1; q: process noise, 0 for KAC). Multiplies by ``delta / S`` and
    ``1 / sqrt(S)`` (two divisions per step instead of 2N); the covariance
    part is :func:`kalman_covariance_update`.
    """
    N = v.shape[0]
    denom = 1.0 + quad
    # (7)-(8) v = v + K delta, K = P h / S: v += Ph (delta / S)
    step = delta / denom
    for i in range(N):
        v[i] += Ph[i] * step
    kalman_covariance_update(P, Ph, denom, q, gain)


@kernel
def diagonal_kalman_entry(v, p_diag, i, h, step, inv):
    """(7)-(9) on entry i of a diagonal P: ``v_i += p_i h_i delta / S``, ``p_i -= (p_i h_i)^2 / S``.

    ``step = delta / S`` and ``inv = 1 / S``, computed once per update by the caller.
    """
    ph = p_diag[i] * h
    v[i] += ph * step
    p_diag[i] -= ph * ph * inv


@kernel
def kalman_td_update(v, P, idx, idx_next, reward, gamma, terminal, work):
    """One KAC critic step, in place on ``v`` (float64[N]) and ``P`` (float64[N, N]).

    idx / idx_next: int64[C] active cells of s and s'; terminal: s' is a
    failure / goal state (V(s') = 0, phi(s') = 0); work: float64 scratch of
    length >= 2N. Returns the TD error delta computed before the update.

    ``P`` may also be float64[N, L] with L > N whose columns N..L-1 are zero
    (rows padded to a multiple of the SIMD width, so that the row loops have
    no scalar remainder; they stay zero); then ``work`` needs length >= 2L.
    Every entry of the N x N block, of v and delta is computed by the same
    operations either way, so the padded and unpadded updates agree bit for bit.
    """
    L = P.shape[1]
    # (4) delta = r + gamma V(s') - V(s), V(s') = 0 at a terminal
    delta = td_error(v, idx, idx_next, reward, gamma, terminal)

    Pd = work[:L]
    # Pd = P dphi, dphi = phi(s) - gamma phi(s'): sum of rows of P (P symmetric)
    dphi_rows(P, idx, idx_next, gamma, terminal, Pd)
    # S = 1 + dphi' P dphi; (7)-(9)
    symmetric_kalman_update(v, P, Pd, dphi_dot(Pd, idx, idx_next, gamma, terminal), delta, 0.0,
                            work[L:2 * L])
    return delta


@kernel
def _is_first_occurrence(idx, idx_next, use_next, t):
    """Whether entry t of the concatenation (idx, idx_next) holds a new cell."""
    C = idx.shape[0]
    cell = idx[t] if t < C else idx_next[t - C]
    for u in range(min(t, C)):
        if idx[u] == cell:
            return False
    if use_next:
        for u in range(t - C):
            if idx_next[u] == cell:
                return False
    return True


@kernel
def _dphi_at(cell, idx, idx_next, gamma, use_next):
    """Component ``cell`` of dphi = phi(s) - gamma phi(s') (counts repeats)."""
    d = 0.0
    for u in range(idx.shape[0]):
        if idx[u] == cell:
            d += 1.0
    if use_next:
        for u in range(idx_next.shape[0]):
            if idx_next[u] == cell:
                d -= gamma
    return d


@kernel
def diagonal_kalman_td_update(v, p_diag, idx, idx_next, reward, gamma, terminal):
    """KAC critic step with a diagonal covariance ``P = diag(p_diag)`` (beyond the paper).

    Touches only the <= 2C active entries of ``v`` and ``p_diag`` (float64[N]);
    O(C^2), no allocation. Returns the TD error delta before the update.
    """
    C = idx.shape[0]
    # (4) delta = r + gamma V(s') - V(s), V(s') = 0 at a terminal
    delta = td_error(v, idx, idx_next, reward, gamma, terminal)

    use_next = not terminal
    entries = C + idx_next.shape[0] if use_next else C
    # S = 1 + sum_i p_i dphi_i^2 over the unique active cells
    denom = 1.0
    for t in range(entries):
        if _is_first_occurrence(idx, idx_next, use_next, t):
            cell = idx[t] if t < C else idx_next[t - C]
            d = _dphi_at(cell, idx, idx_next, gamma, use_next)
            denom += p_diag[cell] * d * d
    # v_i += p_i dphi_i delta / S ;  p_i -= (p_i dphi_i)^2 / S
    step = delta / denom
    inv = 1.0 / denom
    for t in range(entries):
        if _is_first_occurrence(idx, idx_next, use_next, t):
            cell = idx[t] if t < C else idx_next[t - C]
            diagonal_kalman_entry(v, p_diag, cell, _dphi_at(cell, idx, idx_next, gamma, use_next), step, inv)
    return delta


# --------------------------------------------------------------------------
# readable references (dense NumPy)


def kalman_td_update_reference(v, P, idx, idx_next, reward, gamma, terminal, work) -> float:
    """Dense twin of ``kalman_td_update`` (``work`` is unused; padding columns are left alone)."""
    delta = td_error_reference(v, idx, idx_next, reward, gamma, terminal)
    dphi = dense_dphi(v.shape[0], idx, idx_next, gamma, terminal)
    P = P[:, : v.shape[0]]
    symmetric_kalman_update_reference(v, P, P @ dphi, dphi @ P @ dphi, delta, 0.0)
    return delta


def symmetric_kalman_update_reference(v, P, Ph, quad, delta, q, gain=None) -> None:
    """Dense twin of ``symmetric_kalman_update`` (on the N x N block; ``gain`` unused)."""
    N = v.shape[0]
    S = 1.0 + quad
    v += Ph[:N] * delta / S
    kalman_covariance_update_reference(P, Ph, S, q)


def kalman_covariance_update_reference(P, Ph, denom, q, gain=None) -> None:
    """Dense twin of ``kalman_covariance_update`` (on the N x N block; ``gain`` unused)."""
    N = P.shape[0]
    Ph = Ph[:N]
    P[:, :N] -= np.outer(Ph, Ph) / denom
    P[:, :N] += q * np.eye(N)


def diagonal_kalman_td_update_reference(v, p_diag, idx, idx_next, reward, gamma, terminal) -> float:
    """Dense twin of ``diagonal_kalman_td_update``."""
    delta = td_error_reference(v, idx, idx_next, reward, gamma, terminal)
    dphi = dense_dphi(v.shape[0], idx, idx_next, gamma, terminal)
    S = 1.0 + np.sum(p_diag * dphi**2)
    v += p_diag * dphi * delta / S
    p_diag -= (p_diag * dphi) ** 2 / S
    return delta
