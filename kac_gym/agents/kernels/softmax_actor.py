"""Softmax (Gibbs) actor for a ``Discrete(n)`` action space (Sutton & Barto 2018, sec. 13.5).

One weight row ``w_b`` per action b over the actor cells ``psi(s)`` (a list
of active cells; a repeated cell counts twice):

    h(s, b)  = psi(s)' w_b                                  preferences
    pi(b|s)  = exp(h(s, b) / tau) / sum_c exp(h(s, c) / tau)  the policy, temperature tau > 0
    w_b     += alpha delta (1[b = a] - pi(b|s)) psi(s)      the actor update, every b

The policy is computed stably: ``exp((h_b - max_c h_c) / tau)``, so no
exponent is positive and the largest is 0. The update is the
log-likelihood gradient ``d log pi(a|s) / d w_b = (1[b = a] - pi(b|s))
psi(s) / tau`` with the factor ``1 / tau`` folded into ``alpha`` (with
tau = 1 it is eq. 13.9 of the book as printed); it is a one-step actor,
like the Gaussian actor's eq. (13): no actor trace (the critic keeps its
own trace, if its kind has one). ``pi(b|s)`` is the policy the action was
drawn from (computed before this step's updates).

The action is drawn by the inverse CDF from one uniform ``u`` in [0, 1)
(:func:`sample_action`); the greedy action is the lowest index of the
largest preference (:func:`softmax_policy`'s return value).
"""

from __future__ import annotations

import math

import numpy as np

from kac_gym.agents.kernels.actor import linear_output, linear_output_reference
from kac_gym.jit import kernel

__all__ = ["policy_entropy", "policy_entropy_reference", "sample_action", "sample_action_reference",
           "softmax_actor_update", "softmax_actor_update_reference", "softmax_policy",
           "softmax_policy_reference"]


@kernel
def softmax_policy(w, idx, tau, prefs, probs):
    """Preferences ``h_b = psi(s)' w_b`` into ``prefs`` and ``pi(b|s)`` into ``probs``; returns the greedy action.

    ``w`` is n x N_a, ``idx`` the actor cells of s. The greedy action is the
    lowest index of the largest preference.
    """
    best = 0
    for b in range(w.shape[0]):
        prefs[b] = linear_output(w[b], idx)
        if prefs[b] > prefs[best]:
            best = b
    top = prefs[best]
    total = 0.0
    for b in range(w.shape[0]):
        e = math.exp((prefs[b] - top) / tau)
        probs[b] = e
        total += e
    for b in range(w.shape[0]):
        probs[b] = probs[b] / total
    return best


@kernel
def sample_action(probs, u):
    """The smallest b with ``u < pi_0 + ... + pi_b`` (``u`` uniform in [0, 1)), skipping actions of probability 0.

    If rounding leaves the sum of the probabilities at or below ``u``, the
    last action of nonzero probability (0 if there is none).
    """
    total = 0.0
    last = 0
    for b in range(probs.shape[0]):
        if probs[b] > 0.0:
            last = b
            total += probs[b]
            if u < total:
                return b
    return last


@kernel
def policy_entropy(probs):
    """``-sum_b pi_b log pi_b`` (0 log 0 = 0): the exploration measure ``learn()`` logs as ``train/entropy``."""
    total = 0.0
    for b in range(probs.shape[0]):
        if probs[b] > 0.0:
            total -= probs[b] * math.log(probs[b])
    return total


@kernel
def softmax_actor_update(w, idx, delta, probs, action, alpha):
    """``w[b, idx] += alpha delta (1[b = action] - probs[b])`` for every b, once per index occurrence."""
    for b in range(w.shape[0]):
        step = alpha * delta * ((1.0 if b == action else 0.0) - probs[b])
        for k in range(idx.shape[0]):
            w[b, idx[k]] += step


# --------------------------------------------------------------------------
# readable references


def softmax_policy_reference(w, idx, tau, prefs, probs) -> int:
    """Twin of :func:`softmax_policy`."""
    prefs[:] = [linear_output_reference(w[b], idx) for b in range(w.shape[0])]
    e = np.exp((prefs - prefs.max()) / tau)
    probs[:] = e / e.sum()
    return int(np.argmax(prefs))  # the first maximum


def sample_action_reference(probs, u) -> int:
    """Twin of :func:`sample_action`: ``searchsorted`` in the cumulative sum."""
    b = int(np.searchsorted(np.cumsum(probs), u, side="right"))
    if b < probs.shape[0]:
        return b
    nonzero = np.flatnonzero(probs > 0.0)
    return int(nonzero[-1]) if nonzero.size else 0


def policy_entropy_reference(probs) -> float:
    """Twin of :func:`policy_entropy`."""
    p = probs[probs > 0.0]
    return float(-np.sum(p * np.log(p)))


def softmax_actor_update_reference(w, idx, delta, probs, action, alpha) -> None:
    """Twin of :func:`softmax_actor_update` (``np.add.at`` adds once per occurrence)."""
    onehot = np.zeros(w.shape[0])
    onehot[action] = 1.0
    for b in range(w.shape[0]):
        np.add.at(w[b], idx, alpha * delta * (onehot[b] - probs[b]))
