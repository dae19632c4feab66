"""The step body for a ``Discrete(n)`` action: the softmax actor (:mod:`kac_gym.agents.kernels.softmax_actor`).

The critic half of the step is the one of every agent
(:func:`~kac_gym.agents.loops.step.critic_step`: the cells of s', the
critic update of the agent's kind, delta); only the actor differs:

    pi(.|s)  from the preferences psi(s)' w_b / tau       ``act_discrete``
    a        ~ pi(.|s)  (inverse CDF of one uniform u)
    w_b     += alpha delta (1[b = a] - pi(b|s)) psi(s)    ``learn_step_discrete``, every b

with delta scaled by the actor's running TD-error scale when
``td_scale_rate > 0`` (as for the Gaussian actor). ``w`` is n x N_a; the
Gaussian actor's hyperparameters (k1, k2, sigma_reading, action_scale,
clip_aware) play no part. The packed kernels have the call forms of the
one-dimensional ``act_packed`` / ``policy_packed`` / ``learn_step_packed``
(:func:`discrete_step_functions`), with ``(pi, a, entropy)`` where those
have ``(a, a', sigma)``, so ``learn()`` runs one loop for every action space.
"""

from __future__ import annotations

import functools

import numpy as np

from kac_gym.agents.critic_kind import CriticKind
from kac_gym.agents.kernels.actor import linear_output
from kac_gym.agents.kernels.cmac import cmac_active_cells, cmac_active_cells_pair
from kac_gym.agents.kernels.softmax_actor import (policy_entropy, sample_action, softmax_actor_update,
                                                  softmax_policy)
from kac_gym.agents.kernels.td_error import scaled_td_error
from kac_gym.agents.loops.step import (IP_ADDR_CONST_A, IP_ADDR_CONST_C, IP_M, IP_MODE, IP_N_A, IP_N_C,
                                       critic_step, end_learn_step, specialized, unpack_hyper, unpack_tiles)
from kac_gym.jit import kernel

__all__ = ["act_discrete", "discrete_step_functions", "learn_step_discrete", "learn_step_discrete_kernel",
           "policy_discrete_step"]


@kernel
def act_discrete(w, idx_a, tau, u, prefs, probs):
    """pi(.|s) into ``probs`` (preferences into ``prefs``), then a sample with the uniform ``u``.

    Returns ``(a, greedy, entropy)``: the sampled action, the greedy one
    (lowest index of the largest preference) and the policy's entropy.
    """
    greedy = softmax_policy(w, idx_a, tau, prefs, probs)
    return sample_action(probs, u), greedy, policy_entropy(probs)


@kernel(dispatch=True)
def learn_step_discrete(kind, next_obs, reward, terminal, v, P, p_diag, trace, support, stats, work, w,
                        idx_a, idx_c, idx_a_next, idx_next, low, high, offsets, tiles, hyper, probs, action):
    """:func:`~kac_gym.agents.loops.step.learn_step` with the softmax actor: the same cells of s' and
    critic update (:func:`~kac_gym.agents.loops.step.critic_step`), then the softmax update on
    every row of ``w`` with the (scaled) TD error and the ``probs`` the action was drawn from.
    Returns delta."""
    alpha, td_rate = hyper[4], hyper[5]
    delta = critic_step(kind, next_obs, reward, terminal, v, P, p_diag, trace, support, work, idx_c, idx_a_next,
                        idx_next, low, high, offsets, tiles, hyper)
    softmax_actor_update(w, idx_a, scaled_td_error(delta, stats, td_rate), probs, action, alpha)
    return delta


@kernel
def policy_discrete_step(obs, w, a_low, a_high, a_offsets, a_M, a_N, a_mode, idx_a, tau, u, prefs, probs):
    """``predict``'s act in state ``obs`` (the actor's CMAC only): ``(a, greedy, entropy)`` of :func:`act_discrete`."""
    cmac_active_cells(obs, a_low, a_high, a_offsets, a_M, a_N, a_mode, idx_a)
    return act_discrete(w, idx_a, tau, u, prefs, probs)


# ----------------------------------------------------------------------------- packed (learn())

# No allocation in compiled code (kac_gym.jit): pi and the preferences go into a caller's buffer
# ``out`` (float64[2, n]: row 0 pi(.|s), row 1 the preferences).

@kernel(inline=False)
def act_discrete_packed(w, cells, tau, u, out):
    """:func:`act_discrete` on the cached actor cells of s (``cells[0]``); pi into ``out[0]``."""
    return act_discrete(w, cells[0], tau, u, out[1], out[0])


@kernel(inline=False)
def policy_discrete_packed(obs, w, cells, low, high, offsets, iparams, tau, u, out):
    """Cells of ``obs`` into ``cells[0]`` / ``cells[1]``, then :func:`act_discrete_packed`'s act."""
    cmac_active_cells_pair(obs, low, high, offsets, iparams[IP_M], iparams[IP_N_A], iparams[IP_N_C],
                           iparams[IP_MODE], iparams[IP_ADDR_CONST_A], iparams[IP_ADDR_CONST_C], cells[0], cells[1])
    return act_discrete(w, cells[0], tau, u, out[1], out[0])


def discrete_step_functions(kind: int, n: int, tau: float):
    """``(act, policy, learn_step)`` of ``learn()`` for ``Discrete(n)``, in the call forms of
    ``act_packed``, ``policy_packed`` and ``learn_step_packed``: act and policy take the uniform
    ``u`` where those take the noise and return ``(pi, a, entropy)`` (``pi`` a view of one buffer
    that the next call overwrites, ``a`` an int in ``[0, n)``); learn_step takes them in the places
    of ``(a, a', sigma)``."""
    out = np.empty((2, n))
    probs = out[0]

    def act(w, v, cells, fparams, u):
        a, _, entropy = act_discrete_packed(w, cells, tau, u, out)
        return probs, a, entropy

    def policy(obs, w, v, cells, low, high, offsets, iparams, fparams, u):
        a, _, entropy = policy_discrete_packed(obs, w, cells, low, high, offsets, iparams, tau, u, out)
        return probs, a, entropy

    return act, policy, learn_step_discrete_kernel(kind)


def learn_step_discrete_kernel(kind: int):
    """The compiled :func:`learn_step_discrete` of one critic kind, packed as ``learn_step_kernel``'s."""
    return _learn_step_discrete_kernel(CriticKind.of(kind))


@functools.lru_cache(maxsize=None)
def _learn_step_discrete_kernel(kind: CriticKind):
    # the twin of step._learn_step_kernel (numba disk-caches no closure over a dispatcher, see vector_step)
    kind_value = int(kind)

    def learn_step_discrete_packed(next_obs, reward, terminal, v, P, p_diag, trace, support, stats, work, w, cells,
                                   low, high, offsets, iparams, fparams, probs, action, entropy):
        """:func:`learn_step_discrete` on the cached cells of s, as ``learn_step_packed`` (``w`` n x N_a;
        ``probs``, ``action``, ``entropy`` in the places of a, a', sigma; entropy goes to the sigma sum)."""
        value = linear_output(v, cells[1])
        delta = learn_step_discrete(kind_value, next_obs, reward, terminal, v, P, p_diag, trace, support, stats,
                                    work, w, cells[0], cells[1], cells[2], cells[3], low, high, offsets,
                                    unpack_tiles(iparams), unpack_hyper(fparams), probs, action)
        end_learn_step(cells, fparams, delta, entropy, value)
        return delta

    return kernel(inline=False)(specialized(learn_step_discrete_packed,
                                            f"learn_step_discrete_packed_{kind.label}"))
