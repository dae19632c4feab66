"""Gaussian exploration actor shared by KAC, Fast-AHC and AC (Wang & Zhao 2014, eq. 10-13).

The actor is linear in sparse CMAC features ``psi(s)`` (a list of active
cells; a repeated cell counts twice):

    a     = psi(s)' w                          (10) mean action, ``linear_output``
    a'    = a + n,  n ~ N(0, sigma)            (11) the action sent to the env
    sigma = k1 / (1 + exp(k2 V(s)))            (12) ``exploration_sigma``
    w     = w + alpha delta (a' - a) / sigma psi(s)   (13) ``actor_update``

Std-vs-variance reading: the paper calls sigma of (12) a "variance" but writes
``N(0, sigma)``. The caller draws the noise, ``n = std * rng.standard_normal()``,
with ``std = sigma`` (the default "std" reading) or ``std = sqrt(sigma)``
(the "variance" reading); ``actor_update`` divides by ``sigma`` in both, as
printed in (13). sigma is positive for finite ``k2 V`` below about 745 (beyond
it ``exp(-k2 V)`` underflows and sigma is 0, and the update divides by 0).

``linear_output`` is also the critic's ``V(s) = phi(s)' v``.

Clipping-aware actor (beyond the paper, ``clip_aware=True``; the generic
preset): the env sees only ``clip(a')``, so :func:`act` centres the noise
on the mean clipped into the action range, ``a' = clip(a) + n``, and
:func:`actor_update` uses ``a' - clip(a)`` in (13) and skips an update that
would push a mean already outside the range further out (past the bound the
printed gradient is noise and the mean drifts without limit). With
``clip_aware=False`` both are eq. (10)-(13) as printed, bit for bit.
"""

from __future__ import annotations

import math

import numpy as np

from kac_gym.agents.kernels.cmac import clip_scalar
from kac_gym.jit import kernel

__all__ = [
    "act",
    "act_reference",
    "actor_update",
    "actor_update_reference",
    "exploration_sigma",
    "exploration_sigma_reference",
    "linear_output",
    "linear_output_reference",
    "env_action",
]


@kernel
def linear_output(w, idx):
    """``sum(w[idx])``: the mean action (10) or the value V(s) (5)."""
    total = 0.0
    for k in range(idx.shape[0]):
        total += w[idx[k]]
    return total


@kernel
def exploration_sigma(value, k1, k2):
    """(12) ``sigma = k1 / (1 + exp(k2 V))``, without overflow for large ``|k2 V|``."""
    x = k2 * value
    if x > 0.0:
        # k1 / (1 + e^x) = k1 e^-x / (1 + e^-x)
        t = math.exp(-x)
        return k1 * t / (1.0 + t)
    return k1 / (1.0 + math.exp(x))


@kernel
def act(w, v, idx_a, idx_c, k1, k2, sigma_is_variance, clip_aware, a_low, a_high, noise):
    """Eq. (10)-(12) from the active cells ``idx_a`` (actor) and ``idx_c`` (critic) of s.

    a      = psi(s)' w                              (10)
    sigma  = k1 / (1 + exp(k2 V(s)))                 (12)
    a'     = c + std * noise,  noise ~ N(0, 1)       (11)

    with std = sigma (read as a standard deviation) or sqrt(sigma)
    (``sigma_is_variance``), and c = a, or clip(a, a_low, a_high) if
    ``clip_aware``. Returns ``(a, a', sigma)``.
    """
    a_mean = linear_output(w, idx_a)
    sigma = exploration_sigma(linear_output(v, idx_c), k1, k2)
    std = math.sqrt(sigma) if sigma_is_variance else sigma
    center = clip_scalar(a_mean, a_low, a_high) if clip_aware else a_mean
    return a_mean, center + std * noise, sigma


@kernel
def actor_update(w, idx, delta, a_noisy, a_mean, sigma, alpha, clip_aware, a_low, a_high):
    """(13) ``w[idx] += alpha delta (a' - c) / sigma``, once per index occurrence.

    ``c = a``; with ``clip_aware``, ``c = clip(a, a_low, a_high)`` and the
    update is skipped when it would push a mean already at or beyond a
    bound further out. When sigma underflows to 0 (``k2 V`` above ~745)
    there was no exploration (a' = a) and the gradient estimate is taken as
    0: no update, instead of 0 / 0.
    """
    if sigma <= 0.0:
        return
    if clip_aware:
        step = alpha * delta * (a_noisy - clip_scalar(a_mean, a_low, a_high)) / sigma
        if (a_mean >= a_high and step > 0.0) or (a_mean <= a_low and step < 0.0):
            return  # would push a saturated mean further out
    else:
        step = alpha * delta * (a_noisy - a_mean) / sigma
    for k in range(idx.shape[0]):
        w[idx[k]] += step


@kernel
def env_action(a_noisy, action_scale):
    """The env's normalized action: the float32 of ``min(1, max(-1, action_scale a'))`` (as a float64).

    Python's ``min`` / ``max`` semantics (a NaN gives -1), written as two
    selects (numba's builtin float ``min`` / ``max`` are slow); the
    Gymnasium path (``BaseAgent._env_action``) computes the same number.
    """
    u = a_noisy * action_scale
    u = u if u > -1.0 else -1.0
    u = u if u < 1.0 else 1.0
    return np.float64(np.float32(u))


# --------------------------------------------------------------------------
# readable references


def linear_output_reference(w, idx) -> float:
    """Twin of ``linear_output``."""
    return float(np.sum(w[idx]))


def exploration_sigma_reference(value, k1, k2) -> float:
    """Twin of ``exploration_sigma``: ``k1 * sigmoid(-k2 V)``, computed stably."""
    x = k2 * value
    return float(k1 * np.exp(-np.logaddexp(0.0, x)))


def act_reference(w, v, idx_a, idx_c, k1, k2, sigma_is_variance, clip_aware, a_low, a_high, noise):
    """Twin of ``act``."""
    a_mean = linear_output_reference(w, idx_a)
    sigma = exploration_sigma_reference(linear_output_reference(v, idx_c), k1, k2)
    std = np.sqrt(sigma) if sigma_is_variance else sigma
    center = float(np.clip(a_mean, a_low, a_high)) if clip_aware else a_mean
    return a_mean, center + std * noise, sigma


def actor_update_reference(w, idx, delta, a_noisy, a_mean, sigma, alpha, clip_aware=False,
                           a_low=-np.inf, a_high=np.inf) -> None:
    """Twin of ``actor_update`` (``np.add.at`` adds once per occurrence)."""
    if sigma <= 0.0:
        return  # no exploration, no gradient estimate
    center = float(np.clip(a_mean, a_low, a_high)) if clip_aware else a_mean
    step = alpha * delta * (a_noisy - center) / sigma
    if clip_aware and ((a_mean >= a_high and step > 0.0) or (a_mean <= a_low and step < 0.0)):
        return
    np.add.at(w, idx, step)
