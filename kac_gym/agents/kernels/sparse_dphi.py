"""Products with the sparse TD feature difference dphi = phi(s) - gamma phi(s').

phi(s) is the list of the C active cells of s (a cell hit twice counts
twice), and phi(s') = 0 at a terminal; so dphi has at most 2C nonzeros and
is never formed densely. Shared by the KAC and Fast-AHC critics; the twins
(``*_reference``) form it densely (:func:`dense_dphi`).
"""

from __future__ import annotations

import numpy as np

from kac_gym.jit import kernel

__all__ = ["dense_dphi", "dphi_dot", "dphi_dot_reference", "dphi_rows", "dphi_rows_reference"]


@kernel
def dphi_rows(P, idx, idx_next, gamma, terminal, out):
    """``out = dphi' P``: the sum of P's rows of the cells of s, minus gamma times those of the cells of s'.

    Equals ``P dphi`` when P is symmetric. Runs over all ``P.shape[1]``
    columns (padded columns included); ``out`` needs that length.
    """
    L = P.shape[1]
    row = idx[0]
    for j in range(L):
        out[j] = P[row, j]
    for k in range(1, idx.shape[0]):
        row = idx[k]
        for j in range(L):
            out[j] += P[row, j]
    if not terminal:
        for k in range(idx_next.shape[0]):
            row = idx_next[k]
            for j in range(L):
                out[j] -= gamma * P[row, j]


@kernel
def dphi_dot(x, idx, idx_next, gamma, terminal):
    """``dphi' x`` for a dense vector ``x``."""
    total = 0.0
    for k in range(idx.shape[0]):
        total += x[idx[k]]
    if not terminal:
        for k in range(idx_next.shape[0]):
            total -= gamma * x[idx_next[k]]
    return total


def dense_dphi(N, idx, idx_next, gamma, terminal) -> np.ndarray:
    """dphi = phi(s) - gamma phi(s') as a dense vector (phi(s') = 0 at a terminal)."""
    dphi = np.zeros(N)
    np.add.at(dphi, idx, 1.0)
    if not terminal:
        np.add.at(dphi, idx_next, -gamma)
    return dphi


def dphi_rows_reference(P, idx, idx_next, gamma, terminal, out) -> None:
    """Twin of :func:`dphi_rows`."""
    out[: P.shape[1]] = dense_dphi(P.shape[0], idx, idx_next, gamma, terminal) @ P


def dphi_dot_reference(x, idx, idx_next, gamma, terminal) -> float:
    """Twin of :func:`dphi_dot`."""
    return float(dense_dphi(x.shape[0], idx, idx_next, gamma, terminal) @ x)
