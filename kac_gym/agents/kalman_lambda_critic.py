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
diag(P) = ``p``, O(N) per step, as the diagonal KAC). Both work in place and
never allocate; each has a readable dense NumPy twin ``*_reference``.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from kac_gym.agents.kalman_critic import _dense_dphi
from kac_gym.agents.td_critic import TRACE_FLOOR
from kac_gym.agents.td_error import td_error, td_error_reference

__all__ = [
    "diagonal_kalman_lambda_td_update",
    "diagonal_kalman_lambda_td_update_reference",
    "kalman_lambda_td_update",
    "kalman_lambda_td_update_reference",
]


@numba.njit(cache=True, inline="always")
def dphi_trace_step(e, idx, idx_next, gamma, lam, terminal):
    """e = gamma lambda e + dphi, dphi = phi(s) - gamma phi(s') (phi(s') = 0 at a terminal)."""
    decay = gamma * lam
    for i in range(e.shape[0]):
        x = e[i] * decay
        e[i] = x if abs(x) >= TRACE_FLOOR else 0.0
    for k in range(idx.shape[0]):
        e[idx[k]] += 1.0
    if not terminal:
        for k in range(idx_next.shape[0]):
            e[idx_next[k]] -= gamma


@numba.njit(cache=True, inline="always")
def kalman_lambda_td_update(v, P, e, idx, idx_next, reward, gamma, lam, q, terminal, work):
    """One KAC(lambda) step with a full covariance, in place on ``v``, ``P`` (N x N) and ``e``.

    idx / idx_next: int64[C] active cells of s and s'; terminal: V(s') = 0;
    work: float64 scratch of length >= N. Returns delta (before the update).
    """
    N = v.shape[0]
    delta = td_error(v, idx, idx_next, reward, gamma, terminal)
    dphi_trace_step(e, idx, idx_next, gamma, lam, terminal)
    Pe = work[:N]
    # Pe = P e over the nonzero entries of e (P symmetric: rows of P)
    for i in range(N):
        Pe[i] = 0.0
    for j in range(N):
        ej = e[j]
        if ej != 0.0:
            for i in range(N):
                Pe[i] += P[j, i] * ej
    quad = 0.0
    for i in range(N):
        quad += e[i] * Pe[i]
    denom = 1.0 + quad
    step = delta / denom
    for i in range(N):
        v[i] += Pe[i] * step
    # P = P - k k' + q I, k = P e / sqrt(S) (the same k on both sides keeps P symmetric)
    scale = 1.0 / math.sqrt(denom)
    for i in range(N):
        Pe[i] *= scale
    for i in range(N):
        gi = Pe[i]
        if gi != 0.0:
            for j in range(N):
                P[i, j] -= gi * Pe[j]
        P[i, i] += q
    return delta


@numba.njit(cache=True, inline="always")
def diagonal_kalman_lambda_td_update(v, p, e, idx, idx_next, reward, gamma, lam, q, terminal):
    """One KAC(lambda) step with a diagonal covariance ``diag(p)``, in place; O(N).

    Returns delta (before the update).
    """
    N = v.shape[0]
    delta = td_error(v, idx, idx_next, reward, gamma, terminal)
    dphi_trace_step(e, idx, idx_next, gamma, lam, terminal)
    denom = 1.0
    for i in range(N):
        ei = e[i]
        if ei != 0.0:
            denom += p[i] * ei * ei
    step = delta / denom
    inv = 1.0 / denom
    for i in range(N):
        ei = e[i]
        if ei != 0.0:
            pe = p[i] * ei
            v[i] += pe * step
            p[i] -= pe * pe * inv
        p[i] += q
    return delta


# --------------------------------------------------------------------------
# readable references (dense NumPy)


def dphi_trace_step_reference(e, idx, idx_next, gamma, lam, terminal) -> None:
    e *= gamma * lam
    e[np.abs(e) < TRACE_FLOOR] = 0.0
    e += _dense_dphi(e.shape[0], idx, idx_next, gamma, terminal)


def kalman_lambda_td_update_reference(v, P, e, idx, idx_next, reward, gamma, lam, q, terminal,
                                      work=None) -> float:
    """Dense twin of ``kalman_lambda_td_update``."""
    delta = td_error_reference(v, idx, idx_next, reward, gamma, terminal)
    dphi_trace_step_reference(e, idx, idx_next, gamma, lam, terminal)
    Pe = P @ e
    S = 1.0 + e @ Pe
    v += Pe * delta / S
    P -= np.outer(Pe, Pe) / S
    P += q * np.eye(P.shape[0])
    return delta


def diagonal_kalman_lambda_td_update_reference(v, p, e, idx, idx_next, reward, gamma, lam, q,
                                               terminal) -> float:
    """Dense twin of ``diagonal_kalman_lambda_td_update``."""
    delta = td_error_reference(v, idx, idx_next, reward, gamma, terminal)
    dphi_trace_step_reference(e, idx, idx_next, gamma, lam, terminal)
    S = 1.0 + np.sum(p * e**2)
    v += p * e * delta / S
    p -= (p * e) ** 2 / S
    p += q
    return delta
