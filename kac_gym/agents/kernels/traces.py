"""Eligibility traces of the traced critics: one decay, the trace of phi(s) and the trace of dphi.

    decay:       e = gamma lambda e, entries below TRACE_FLOOR flushed to 0
    phi trace:   e = gamma lambda e + phi(s)                       (TD(lambda), RLS-TD(lambda))
    dphi trace:  e = gamma lambda e + dphi,  dphi = phi(s) - gamma phi(s')
                 (phi(s') = 0 at a terminal; KAC(lambda), residual TD(lambda))

The caller resets the trace to 0 at the start of every trial. Each kernel
has a readable NumPy twin ``*_reference``.
"""

from __future__ import annotations

import numpy as np

from kac_gym.jit import kernel

__all__ = ["TRACE_FLOOR", "decay_trace", "decay_trace_reference", "dphi_trace_step",
           "dphi_trace_step_reference", "phi_trace_step", "phi_trace_step_reference",
           "sparse_dphi_trace_step", "sparse_dphi_trace_step_reference", "trace_support"]

#: traces that decay below this are set to 0: a geometric decay of an unvisited
#: cell's trace otherwise ends in subnormal floats (about 16x slower arithmetic,
#: and stuck at 5e-324 forever); the change to v is below 1e-20 * step per update.
TRACE_FLOOR = 1e-20


@kernel
def decay_trace(e, decay):
    """``e = decay e`` in place, entries whose magnitude falls below ``TRACE_FLOOR`` set to 0."""
    for i in range(e.shape[0]):
        x = e[i] * decay
        e[i] = x if abs(x) >= TRACE_FLOOR else 0.0


@kernel
def phi_trace_step(e, idx, gamma, lam):
    """``e = gamma lambda e + phi(s)``, ``idx`` the active cells of s (a repeated cell adds twice)."""
    decay_trace(e, gamma * lam)
    for k in range(idx.shape[0]):
        e[idx[k]] += 1.0


@kernel
def dphi_trace_step(e, idx, idx_next, gamma, lam, terminal):
    """``e = gamma lambda e + dphi``, dphi = phi(s) - gamma phi(s') (phi(s') = 0 at a terminal)."""
    decay_trace(e, gamma * lam)
    for k in range(idx.shape[0]):
        e[idx[k]] += 1.0
    if not terminal:
        for k in range(idx_next.shape[0]):
            e[idx_next[k]] -= gamma


def decay_trace_reference(e, decay) -> None:
    """Twin of :func:`decay_trace`."""
    e *= decay
    e[np.abs(e) < TRACE_FLOOR] = 0.0


def phi_trace_step_reference(e, idx, gamma, lam) -> None:
    """Twin of :func:`phi_trace_step`."""
    decay_trace_reference(e, gamma * lam)
    np.add.at(e, idx, 1.0)


def dphi_trace_step_reference(e, idx, idx_next, gamma, lam, terminal) -> None:
    """Twin of :func:`dphi_trace_step`."""
    decay_trace_reference(e, gamma * lam)
    np.add.at(e, idx, 1.0)
    if not terminal:
        np.add.at(e, idx_next, -gamma)


# ----------------------------------------------------------------------------- the dphi trace on its support
# A trace decays geometrically, so only the cells visited in the last
# ~log(TRACE_FLOOR) / log(gamma lambda) steps are nonzero (a few hundred of
# the thousands of a tile coder's cells). ``support`` (int64[N + 1]) lists
# them: ``support[0] = m`` and ``support[1..m]`` the indices, ascending, of
# every nonzero entry (and possibly of entries that are exactly 0). Loops
# over the support in that order do the arithmetic of loops over all N
# entries that skip the zeros, bit for bit, at O(m) instead of O(N).


@kernel
def _insert_sorted(support, cell):
    """Add ``cell`` to the sorted support list (nothing if it is there)."""
    m = support[0]
    lo = 1
    hi = m + 1
    while lo < hi:  # first position whose index is >= cell
        mid = (lo + hi) // 2
        if support[mid] < cell:
            lo = mid + 1
        else:
            hi = mid
    if lo <= m and support[lo] == cell:
        return
    for t in range(m, lo - 1, -1):
        support[t + 1] = support[t]
    support[lo] = cell
    support[0] = m + 1


@kernel
def sparse_dphi_trace_step(e, support, idx, idx_next, gamma, lam, terminal):
    """:func:`dphi_trace_step` on the support of ``e`` (updated: flushed entries leave, active cells join)."""
    decay = gamma * lam
    m = support[0]
    kept = 0
    for t in range(1, m + 1):
        i = support[t]
        x = e[i] * decay
        x = x if abs(x) >= TRACE_FLOOR else 0.0
        e[i] = x
        if x != 0.0:
            kept += 1
            support[kept] = i
    support[0] = kept
    for k in range(idx.shape[0]):
        e[idx[k]] += 1.0
        _insert_sorted(support, idx[k])
    if not terminal:
        for k in range(idx_next.shape[0]):
            e[idx_next[k]] -= gamma
            _insert_sorted(support, idx_next[k])


def trace_support(e: np.ndarray) -> np.ndarray:
    """The support list (int64[N + 1]) of a trace: its nonzero entries, ascending."""
    support = np.zeros(e.shape[0] + 1, dtype=np.int64)
    nonzero = np.flatnonzero(e)
    support[0] = nonzero.size
    support[1: nonzero.size + 1] = nonzero
    return support


def sparse_dphi_trace_step_reference(e, support, idx, idx_next, gamma, lam, terminal) -> None:
    """Twin of :func:`sparse_dphi_trace_step`: the dense step; the support of what decay kept plus the active cells."""
    old = support[1: support[0] + 1].copy()
    decay_trace_reference(e, gamma * lam)
    cells = set(old[e[old] != 0.0].tolist()) | set(np.asarray(idx).tolist())
    np.add.at(e, idx, 1.0)
    if not terminal:
        np.add.at(e, idx_next, -gamma)
        cells |= set(np.asarray(idx_next).tolist())
    support[:] = 0
    support[0] = len(cells)
    support[1: len(cells) + 1] = sorted(cells)
