"""Critic of Fast-AHC: RLS-TD(lambda) (Xu, He & Hu 2002, JAIR 16, 259-292).

Recursive least-squares TD with an eligibility trace, the critic of the
Fast-AHC baseline. With linear features ``V(s) = phi(s)' v``:

=========  ==============================================  ==========
symbol     meaning                                         code
=========  ==============================================  ==========
v          critic weights                                  ``v``
P          inverse-correlation matrix, ``P0 = beta I``     ``P``
z          eligibility trace (reset to 0 each trial)       ``trace``
dphi       ``phi(s) - gamma phi(s')`` (phi(s') = 0 at a    sparse
           failure / goal terminal)
delta      TD error                                        returned
K          gain                                            ``work[:N]``
mu         forgetting factor, 1 here                       ``mu``
=========  ==============================================  ==========

    z     = gamma lambda z + phi(s)
    delta = r + gamma V(s') - V(s)
    K     = P z / (mu + dphi' P z)
    v     = v + K delta
    P     = (P - K dphi' P) / mu

P is not symmetric in general (z != dphi), so nothing symmetrises it. With
lambda = 0 the trace is phi(s) and the recursion is recursive LSTD: after t
steps from ``v0 = 0``, ``v = (I / beta + A)^-1 b`` with
``A = sum phi (phi - gamma phi')'`` and ``b = sum phi r``.
``dphi' P`` is a sum of at most 2C rows of P; ``P z`` is dense (z is dense).
Cost O(N^2) per step, no allocation.
"""

from __future__ import annotations

import numpy as np

from kac_gym.agents.kernels.sparse_dphi import dphi_rows
from kac_gym.agents.kernels.td_error import td_error, td_error_reference
from kac_gym.agents.kernels.traces import phi_trace_step, phi_trace_step_reference
from kac_gym.jit import kernel

__all__ = ["rls_td_update", "rls_td_update_reference"]


@kernel
def rls_td_update(v, P, trace, idx, idx_next, reward, gamma, lam, terminal, work):
    """One RLS-TD(lambda) step, in place on ``v``, ``P`` and the eligibility trace z (``trace``).

    v, trace: float64[N]; P: float64[N, N]; idx / idx_next: int64[C] active cells
    of s and s'; terminal: V(s') = 0 and phi(s') = 0; work: float64 scratch of
    length >= 2N. Returns the TD error delta computed before the update.

    ``P`` may also be float64[N, L] with L > N and zero columns N..L-1 (rows
    padded to a multiple of the SIMD width; they stay zero), with ``work`` of
    length >= 2L; the N x N block is then updated bit for bit identically.
    """
    N = v.shape[0]
    L = P.shape[1]
    mu = 1.0
    # z = gamma lambda z + phi(s)
    phi_trace_step(trace, idx, gamma, lam)
    # (4) delta = r + gamma V(s') - V(s), V(s') = 0 at a terminal
    delta = td_error(v, idx, idx_next, reward, gamma, terminal)

    Pz = work[:L]
    dP = work[L:2 * L]
    # Pz = P z, each row summed in order j = 0..N-1; four rows at a time
    # (independent dependency chains, same sums as one row at a time)
    i = 0
    while i + 4 <= N:
        a0 = 0.0
        a1 = 0.0
        a2 = 0.0
        a3 = 0.0
        for j in range(N):
            zj = trace[j]
            a0 += P[i, j] * zj
            a1 += P[i + 1, j] * zj
            a2 += P[i + 2, j] * zj
            a3 += P[i + 3, j] * zj
        Pz[i] = a0
        Pz[i + 1] = a1
        Pz[i + 2] = a2
        Pz[i + 3] = a3
        i += 4
    while i < N:
        acc = 0.0
        for j in range(N):
            acc += P[i, j] * trace[j]
        Pz[i] = acc
        i += 1
    # dP = dphi' P: sum of rows of P
    dphi_rows(P, idx, idx_next, gamma, terminal, dP)
    # K = P z / (mu + dphi' P z)
    denom = mu
    for j in range(N):
        denom += dP[j] * trace[j]
    inv = 1.0 / denom
    for i in range(N):
        Pz[i] *= inv  # Pz now holds K
    # v = v + K delta
    for i in range(N):
        v[i] += Pz[i] * delta
    # P = (P - K dphi' P) / mu, with mu = 1 (dividing by 1.0 is exact, so it is left out)
    for i in range(N):
        Ki = Pz[i]
        for j in range(L):
            P[i, j] -= Ki * dP[j]
    return delta


def rls_td_update_reference(v, P, trace, idx, idx_next, reward, gamma, lam, terminal, work) -> float:
    """Dense twin of ``rls_td_update`` (``work`` is unused; padding columns are left alone)."""
    N = v.shape[0]
    P = P[:, :N]
    mu = 1.0
    phi = np.zeros(N)
    np.add.at(phi, idx, 1.0)
    phi_next = np.zeros(N)
    if not terminal:
        np.add.at(phi_next, idx_next, 1.0)
    phi_trace_step_reference(trace, idx, gamma, lam)
    delta = td_error_reference(v, idx, idx_next, reward, gamma, terminal)
    dphi = phi - gamma * phi_next
    K = P @ trace / (mu + dphi @ P @ trace)
    v += K * delta
    P[:] = (P - np.outer(K, dphi @ P)) / mu
    return delta
