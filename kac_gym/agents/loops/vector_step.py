"""The step body for a D-dimensional Box action: a diagonal Gaussian actor (eq. 10-13 per dimension).

The actor keeps one weight row ``w_d`` per action dimension over the shared
actor cells ``psi(s)``; the critic, the features and the exploration width
are those of the one-dimensional agents:

    a_d   = psi(s)' w_d                                   (10) per dimension
    sigma = k1 / (1 + exp(k2 V(s)))                       (12) one width, from the critic
    a'_d  = c_d + std n_d,  n_d ~ N(0, 1) independent     (11)
    w_d  += alpha delta (a'_d - c_d) / sigma psi(s)       (13) per dimension, one delta

with ``c_d = a_d`` (or ``clip(a_d)`` with ``clip_aware``) and ``std = sigma``
(or ``sqrt(sigma)``): a Gaussian policy with covariance ``std^2 I``, whose
log-likelihood gradient is the sum of the per-dimension ones, so (13) per
row is the paper's update for each coordinate. Every line is a call of the
one-dimensional kernels (:mod:`kac_gym.agents.kernels.actor`) on row ``d``.

An agent on a one-dimensional action keeps the scalar path of
:mod:`kac_gym.agents.loops.step` (``w`` of shape ``(N_a,)``), so Tables II
and III are unchanged; this module serves ``D > 1`` (``w`` of shape
``(D, N_a)``) in ``learn()`` and ``predict``. ``learn_trials`` runs the
paper's envs, whose action is one-dimensional.
"""

from __future__ import annotations

import functools

import numpy as np

from kac_gym.agents.critic_kind import CriticKind
from kac_gym.agents.kernels.actor import act, act_reference, actor_update, actor_update_reference, linear_output
from kac_gym.agents.kernels.cmac import cmac_active_cells, cmac_active_cells_pair
from kac_gym.agents.kernels.td_error import scaled_td_error
from kac_gym.agents.loops.step import (FP_A_HIGH, FP_A_LOW, FP_CLIP_AWARE, FP_K1, FP_K2, FP_SIGMA_IS_VARIANCE,
                                       IP_ADDR_CONST_A, IP_ADDR_CONST_C, IP_M, IP_MODE, IP_N_A, IP_N_C,
                                       critic_step, end_learn_step, specialized, unpack_hyper, unpack_tiles)
from kac_gym.jit import kernel

__all__ = ["act_vector", "act_vector_reference", "actor_update_vector", "actor_update_vector_reference",
           "learn_step_vector", "learn_step_vector_kernel", "policy_vector_step", "vector_step_functions"]


@kernel
def act_vector(w, v, idx_a, idx_c, k1, k2, sigma_is_variance, clip_aware, a_low, a_high, noise, a_mean, a_noisy):
    """(10)-(12) per row of ``w`` (D x N_a): fills ``a_mean[d]`` / ``a_noisy[d]``, returns the shared sigma.

    ``noise[d]`` is dimension d's N(0, 1) draw.
    """
    sigma = 0.0
    for d in range(w.shape[0]):
        mean, noisy, sigma = act(w[d], v, idx_a, idx_c, k1, k2, sigma_is_variance, clip_aware, a_low, a_high,
                                 noise[d])
        a_mean[d] = mean
        a_noisy[d] = noisy
    return sigma


@kernel
def actor_update_vector(w, idx, delta, a_noisy, a_mean, sigma, alpha, clip_aware, a_low, a_high):
    """(13) per row of ``w``: ``w[d, idx] += alpha delta (a'_d - c_d) / sigma`` (one delta, one sigma)."""
    for d in range(w.shape[0]):
        actor_update(w[d], idx, delta, a_noisy[d], a_mean[d], sigma, alpha, clip_aware, a_low, a_high)


@kernel(dispatch=True)
def learn_step_vector(kind, next_obs, reward, terminal, v, P, p_diag, trace, support, stats, work, w,
                      idx_a, idx_c, idx_a_next, idx_next, low, high, offsets, tiles, hyper, a_mean, a_noisy, sigma):
    """:func:`~kac_gym.agents.loops.step.learn_step` with a vector action: the same cells of s' and
    critic update (:func:`~kac_gym.agents.loops.step.critic_step`), then (13) on every row of ``w``
    with the one (scaled) TD error. Returns delta."""
    gamma, lam, critic_lr, q, alpha, td_rate, clip_aware, a_low, a_high = hyper
    delta = critic_step(kind, next_obs, reward, terminal, v, P, p_diag, trace, support, work, idx_c, idx_a_next,
                        idx_next, low, high, offsets, tiles, hyper)
    actor_update_vector(w, idx_a, scaled_td_error(delta, stats, td_rate), a_noisy, a_mean, sigma, alpha,
                        clip_aware, a_low, a_high)
    return delta


@kernel
def policy_vector_step(obs, w, v, a_low, a_high, a_offsets, a_M, a_N, a_mode,
                       c_low, c_high, c_offsets, c_M, c_N, c_mode, idx_a, idx_c,
                       k1, k2, sigma_is_variance, clip_aware, act_low, act_high, noise, out):
    """``predict``'s act in state ``obs`` (two CMACs of any tiles): a, a' into ``out[0]``, ``out[1]``; returns sigma."""
    cmac_active_cells(obs, a_low, a_high, a_offsets, a_M, a_N, a_mode, idx_a)
    cmac_active_cells(obs, c_low, c_high, c_offsets, c_M, c_N, c_mode, idx_c)
    return act_vector(w, v, idx_a, idx_c, k1, k2, sigma_is_variance, clip_aware, act_low, act_high, noise,
                      out[0], out[1])


# ----------------------------------------------------------------------------- packed (learn())

# The compiled code runs without numba's reference counting (kac_gym.jit), so it allocates nothing:
# a and a' go into a caller's buffer ``out`` (float64[2, D]: row 0 a, row 1 a').

@kernel(inline=False)
def act_vector_packed(w, v, cells, fparams, noise, out):
    """:func:`act_vector` on the cached cells of s, a / a' into ``out[0]`` / ``out[1]``; returns sigma."""
    return act_vector(w, v, cells[0], cells[1], fparams[FP_K1], fparams[FP_K2],
                      fparams[FP_SIGMA_IS_VARIANCE] != 0.0, fparams[FP_CLIP_AWARE] != 0.0, fparams[FP_A_LOW],
                      fparams[FP_A_HIGH], noise, out[0], out[1])


@kernel(inline=False)
def policy_vector_packed(obs, w, v, cells, low, high, offsets, iparams, fparams, noise, out):
    """Cells of ``obs`` into ``cells[0]`` / ``cells[1]``, then :func:`act_vector_packed`'s act."""
    cmac_active_cells_pair(obs, low, high, offsets, iparams[IP_M], iparams[IP_N_A], iparams[IP_N_C],
                           iparams[IP_MODE], iparams[IP_ADDR_CONST_A], iparams[IP_ADDR_CONST_C], cells[0], cells[1])
    return act_vector(w, v, cells[0], cells[1], fparams[FP_K1], fparams[FP_K2],
                      fparams[FP_SIGMA_IS_VARIANCE] != 0.0, fparams[FP_CLIP_AWARE] != 0.0, fparams[FP_A_LOW],
                      fparams[FP_A_HIGH], noise, out[0], out[1])


def vector_step_functions(kind: int, D: int):
    """``(act, policy, learn_step)`` of ``learn()`` for D action dimensions, in the call forms of the
    one-dimensional ``act_packed``, ``policy_packed`` and ``learn_step_packed``: act and policy
    return ``(a, a', sigma)``, a and a' views of one buffer that the next call overwrites."""
    out = np.empty((2, D))
    a_mean, a_noisy = out[0], out[1]

    def act(w, v, cells, fparams, noise):
        return a_mean, a_noisy, act_vector_packed(w, v, cells, fparams, noise, out)

    def policy(obs, w, v, cells, low, high, offsets, iparams, fparams, noise):
        return a_mean, a_noisy, policy_vector_packed(obs, w, v, cells, low, high, offsets, iparams, fparams,
                                                     noise, out)

    return act, policy, learn_step_vector_kernel(kind)


def learn_step_vector_kernel(kind: int):
    """The compiled :func:`learn_step_vector` of one critic kind, packed as ``learn_step_kernel``'s."""
    return _learn_step_vector_kernel(CriticKind.of(kind))


@functools.lru_cache(maxsize=None)
def _learn_step_vector_kernel(kind: CriticKind):
    # The twin of step._learn_step_kernel, not one factory closing over the step function: numba does
    # not disk-cache a closure over a dispatcher (measured: a miss in every new process), and these
    # kernels must load from the cache.
    kind_value = int(kind)

    def learn_step_vector_packed(next_obs, reward, terminal, v, P, p_diag, trace, support, stats, work, w, cells,
                                 low, high, offsets, iparams, fparams, a_mean, a_noisy, sigma):
        """:func:`learn_step_vector` on the cached cells of s, as ``learn_step_packed`` (same arguments,
        ``w`` D x N_a, ``a_mean`` / ``a_noisy`` of length D)."""
        value = linear_output(v, cells[1])
        delta = learn_step_vector(kind_value, next_obs, reward, terminal, v, P, p_diag, trace, support, stats,
                                  work, w, cells[0], cells[1], cells[2], cells[3], low, high, offsets,
                                  unpack_tiles(iparams), unpack_hyper(fparams), a_mean, a_noisy, sigma)
        end_learn_step(cells, fparams, delta, sigma, value)
        return delta

    return kernel(inline=False)(specialized(learn_step_vector_packed, f"learn_step_vector_packed_{kind.label}"))


# ----------------------------------------------------------------------------- readable references

def act_vector_reference(w, v, idx_a, idx_c, k1, k2, sigma_is_variance, clip_aware, a_low, a_high, noise):
    """Twin of :func:`act_vector`: ``(a, a', sigma)`` with a, a' arrays of length D."""
    rows = [act_reference(w[d], v, idx_a, idx_c, k1, k2, sigma_is_variance, clip_aware, a_low, a_high, noise[d])
            for d in range(w.shape[0])]
    return (np.array([r[0] for r in rows]), np.array([r[1] for r in rows]),
            rows[0][2] if rows else 0.0)


def actor_update_vector_reference(w, idx, delta, a_noisy, a_mean, sigma, alpha, clip_aware=False,
                                  a_low=-np.inf, a_high=np.inf) -> None:
    """Twin of :func:`actor_update_vector`."""
    for d in range(w.shape[0]):
        actor_update_reference(w[d], idx, delta, a_noisy[d], a_mean[d], sigma, alpha, clip_aware, a_low, a_high)
