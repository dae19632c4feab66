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

from numba.cpython.unsafe.numbers import trailing_zeros

from kac_gym.jit import kernel

__all__ = ["TRACE_FLOOR", "decay_trace", "decay_trace_reference", "dphi_trace_step",
           "dphi_trace_step_reference", "phi_trace_step", "phi_trace_step_reference",
           "sparse_dphi_trace_step", "sparse_dphi_trace_step_reference", "support_cells", "support_words",
           "clear_support", "trace_support"]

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
# ~log(TRACE_FLOOR) / log(gamma lambda) steps are nonzero (on the acrobot
# preset about half of 4096 cells). ``support`` (int64[2 W], W = ceil(N / 64),
# :func:`trace_support`) is a bit set: bit i of words 0..W-1 is set for every
# nonzero entry i (and possibly for entries that are exactly 0); words W..2W-1
# are scratch, zero between calls (the cells an update has already
# decayed). Loops over the set bits run in ascending order of i, so they do
# the arithmetic of loops over all N entries that skip the zeros, bit for
# bit, at O(m + N / 64) instead of O(N); a cell joins in O(1).


def support_words(n: int) -> int:
    """W, the words of the bit set of an N-entry trace (``support`` has 2 W)."""
    return (n + 63) // 64


@kernel
def _touch(e, support, W, i, decay):
    """First touch of cell ``i`` in an update: decay it (``decay_trace``'s rule), mark it in and touched."""
    word = i >> 6
    bit = np.int64(1) << (i & 63)
    if (support[W + word] & bit) == 0:
        support[W + word] |= bit
        support[word] |= bit
        x = e[i] * decay
        e[i] = x if abs(x) >= TRACE_FLOOR else 0.0


@kernel
def sparse_dphi_trace_step(e, support, idx, idx_next, gamma, lam, terminal, weight, start):
    """:func:`dphi_trace_step` on the support of ``e`` (updated); returns start + sum_i weight_i e_i^2 of the new e.

    The sum adds the nonzero entries to ``start`` one at a time in ascending
    order of i (diagonal KAC(lambda)'s innovation variance
    ``S = 1 + e' diag(P) e``: ``weight = diag(P)``, ``start = 1``, computed in
    the same pass). The active cells are decayed first and marked
    (each cell's own arithmetic is the dense step's: decay, +1 per
    occurrence in ``idx``, -gamma per occurrence in ``idx_next``), then one
    pass over the set bits decays the others, drops flushed ones and sums.
    """
    decay = gamma * lam
    W = support.shape[0] // 2
    for k in range(idx.shape[0]):
        _touch(e, support, W, idx[k], decay)
        e[idx[k]] += 1.0
    if not terminal:
        for k in range(idx_next.shape[0]):
            _touch(e, support, W, idx_next[k], decay)
            e[idx_next[k]] -= gamma
    total = start
    for wi in range(W):
        word = support[wi]
        touched = support[W + wi]
        support[W + wi] = 0
        while word != 0:
            low = word & -word
            i = wi * 64 + trailing_zeros(word)
            word ^= low
            if (touched & low) == 0:
                x = e[i] * decay
                x = x if abs(x) >= TRACE_FLOOR else 0.0
                e[i] = x
                if x == 0.0:
                    support[wi] ^= low
                    continue
            ei = e[i]
            if ei != 0.0:
                total += weight[i] * ei * ei
    return total


def trace_support(e: np.ndarray) -> np.ndarray:
    """The support bit set (int64[2 W], :func:`support_words`) of a trace: its nonzero entries."""
    W = support_words(e.shape[0])
    bits = np.zeros(64 * W, dtype=np.uint64)
    bits[: e.shape[0]] = e != 0.0
    words = np.bitwise_or.reduce(bits.reshape(W, 64) << np.arange(64, dtype=np.uint64), axis=1)
    return np.concatenate([words.view(np.int64), np.zeros(W, dtype=np.int64)])


def support_cells(support: np.ndarray) -> np.ndarray:
    """The cells, ascending, whose bits are set in a support bit set."""
    words = support[: support.shape[0] // 2].view(np.uint64)
    return np.flatnonzero((words[:, None] >> np.arange(64, dtype=np.uint64)) & np.uint64(1))


@kernel
def clear_support(support):
    """Empty the support (a trace reset to 0)."""
    for k in range(support.shape[0]):
        support[k] = 0


def sparse_dphi_trace_step_reference(e, support, idx, idx_next, gamma, lam, terminal, weight, start) -> float:
    """Twin of :func:`sparse_dphi_trace_step`: the dense step; the support of what decay kept plus the active cells."""
    old = support_cells(support)
    decay_trace_reference(e, gamma * lam)
    keep = np.zeros(e.shape[0], dtype=bool)
    keep[old[e[old] != 0.0]] = True
    keep[np.asarray(idx)] = True
    np.add.at(e, idx, 1.0)
    if not terminal:
        np.add.at(e, idx_next, -gamma)
        keep[np.asarray(idx_next)] = True
    support[:] = trace_support(np.where(keep, 1.0, 0.0))
    total = start
    for i in np.flatnonzero(e):  # ascending, one addition at a time: the kernel's order
        total += weight[i] * e[i] * e[i]
    return total
