"""One step of the actor-critic learner (Algorithm 1 of the paper), compiled: the one step body.

The same code runs in ``learn()`` (the Gymnasium path, through the packed
kernels below) and in the fused trial loop (``fused_loop.run_trials``,
inlined):

- :func:`~kac_gym.agents.kernels.actor.act`: mean action (eq. 10), exploration width
  (eq. 12) and the noisy action (eq. 11), centred on the clipped mean with
  ``clip_aware``;
- :func:`learn_step`: the cells of s' (eq. 14-17: one
  ``cmac_active_cells_pair`` call, as the agents' two CMACs share their
  tiles, :func:`cmacs_share_tiles`), the critic update of the agent's kind
  (:func:`critic_update`: KAC eq. 4-9 full / diagonal, Fast-AHC's
  RLS-TD(lambda), AC's TD(lambda), KAC(lambda) full / diagonal,
  residual-gradient TD(lambda), fixed-point KAC full / diagonal), the actor's TD-error scale
  (``td_scale_rate``, 0: off) and the actor update (eq. 13, clipping-aware
  with ``clip_aware``).

With the options beyond the paper off (``td_scale_rate = 0``,
``clip_aware = False``) the arithmetic is the paper's step bit for bit.

The critic kind (:class:`~kac_gym.agents.critic_kind.CriticKind`) is a
compile-time constant of every compiled caller (a closure variable):
:func:`learn_step` and :func:`critic_update` are inlined in numba's IR
(``@kernel(dispatch=True)``), so numba prunes the other critics' branches
before typing and each specialization compiles only its critic. Everything
else is inlined by LLVM (``kac_gym.jit``).
"""

from __future__ import annotations

import functools

import numpy as np

from kac_gym.agents.kernels.actor import act, actor_update, linear_output
from kac_gym.agents.kernels.cmac import cmac_active_cells, cmac_active_cells_pair, cmac_address_constant
from kac_gym.agents.critic_kind import CriticKind
from kac_gym.agents.kernels.fixed_point_kalman_critic import (diagonal_fixed_point_kalman_update,
                                                              fixed_point_kalman_update)
from kac_gym.agents.kernels.kalman_critic import diagonal_kalman_td_update, kalman_td_update
from kac_gym.agents.kernels.kalman_lambda_critic import (diagonal_kalman_lambda_td_update,
                                                 kalman_lambda_td_update)
from kac_gym.agents.kernels.residual_td_critic import residual_td_lambda_update
from kac_gym.agents.kernels.rls_td_critic import rls_td_update
from kac_gym.agents.kernels.td_critic import td_lambda_update
from kac_gym.agents.kernels.td_error import scaled_td_error
from kac_gym.jit import kernel

# module-level aliases: numba prunes a branch on ``kind == _KALMAN`` (a global constant),
# not on ``kind == CriticKind.KALMAN`` (an attribute lookup)
_KALMAN = CriticKind.KALMAN
_DIAGONAL_KALMAN = CriticKind.DIAGONAL_KALMAN
_RLS_TD = CriticKind.RLS_TD
_TD = CriticKind.TD
_KALMAN_LAMBDA = CriticKind.KALMAN_LAMBDA
_DIAGONAL_KALMAN_LAMBDA = CriticKind.DIAGONAL_KALMAN_LAMBDA
_FIXED_POINT_KALMAN = CriticKind.FIXED_POINT_KALMAN
_DIAGONAL_FIXED_POINT_KALMAN = CriticKind.DIAGONAL_FIXED_POINT_KALMAN


@kernel(dispatch=True)
def critic_update(kind, v, P, p_diag, trace, support, idx_c, idx_next, reward, gamma, lam, critic_lr, q,
                  terminal, work):
    """Update the critic of kind ``kind`` (a constant) on (s, r, s'); return the TD error.

    delta = r + gamma V(s') - V(s), with V(s') = 0 at a terminal (eq. 4).
    ``P``: the N x N matrix of the full-covariance kinds; ``p_diag``: diag(P)
    of the diagonal kinds; ``trace``: the eligibility trace of the traced
    kinds (``CriticKind.has_trace``), ``support`` the bit set of its nonzero
    entries (the diagonal traced kinds, :mod:`kac_gym.agents.kernels.traces`);
    ``q``: the process noise of KAC(lambda) and fixed-point KAC; ``critic_lr``:
    the step size of TD(lambda) / residual TD(lambda); ``work``: scratch. An
    array a kind does not use is a placeholder.
    """
    if kind == _KALMAN:
        return kalman_td_update(v, P, idx_c, idx_next, reward, gamma, terminal, work)
    if kind == _DIAGONAL_KALMAN:
        return diagonal_kalman_td_update(v, p_diag, idx_c, idx_next, reward, gamma, terminal)
    if kind == _RLS_TD:
        return rls_td_update(v, P, trace, idx_c, idx_next, reward, gamma, lam, terminal, work)
    if kind == _TD:
        return td_lambda_update(v, trace, idx_c, idx_next, reward, gamma, lam, critic_lr, terminal)
    if kind == _KALMAN_LAMBDA:
        return kalman_lambda_td_update(v, P, trace, idx_c, idx_next, reward, gamma, lam, q, terminal, work)
    if kind == _DIAGONAL_KALMAN_LAMBDA:
        return diagonal_kalman_lambda_td_update(v, p_diag, trace, support, idx_c, idx_next, reward, gamma, lam,
                                                q, terminal)
    if kind == _FIXED_POINT_KALMAN:
        return fixed_point_kalman_update(v, P, trace, idx_c, idx_next, reward, gamma, lam, q, terminal, work)
    if kind == _DIAGONAL_FIXED_POINT_KALMAN:
        return diagonal_fixed_point_kalman_update(v, p_diag, trace, support, idx_c, idx_next, reward, gamma, lam,
                                                  q, terminal, work)
    return residual_td_lambda_update(v, trace, idx_c, idx_next, reward, gamma, lam, critic_lr, terminal)


@kernel(dispatch=True)
def learn_step(kind, next_obs, reward, terminal, v, P, p_diag, trace, support, stats, work, w,
               idx_a, idx_c, idx_a_next, idx_next, low, high, offsets, tiles, hyper, a_mean, a_noisy, sigma):
    """The learning half of a step (eq. 4-17) after the action ``a'`` of :func:`~kac_gym.agents.kernels.actor.act`.

    ``tiles = (M, N_a, N_c, mode, addr_const_a, addr_const_c)`` (the shared tiles' partitions,
    the two CMACs' sizes, address mode and constants) and ``hyper = (gamma,
    lam, critic_lr, q, alpha, td_rate, clip_aware, a_low, a_high)`` are tuples
    of scalars (a call takes at most 30 arguments before CPython packs them,
    which numba's IR inlining refuses; LLVM keeps tuple members in registers).

    1. the actor's / critic's cells of s' into ``idx_a_next`` / ``idx_next``
       (CMACs sharing their tiles);
    2. the critic update of ``kind`` on (s, r, s') (:func:`critic_update`),
       ``idx_c`` the critic cells of s;
    3. the actor update (13) on the cells ``idx_a`` of s, with delta scaled
       by its running scale (``stats``, rate ``td_rate``; 0: unscaled) and
       clipping-aware if ``clip_aware`` (bounds ``a_low`` / ``a_high`` in
       actor units).

    Returns the (unscaled) TD error delta.
    """
    gamma, lam, critic_lr, q, alpha, td_rate, clip_aware, a_low, a_high = hyper
    delta = critic_step(kind, next_obs, reward, terminal, v, P, p_diag, trace, support, work, idx_c, idx_a_next,
                        idx_next, low, high, offsets, tiles, hyper)
    actor_update(w, idx_a, scaled_td_error(delta, stats, td_rate), a_noisy, a_mean, sigma, alpha,
                 clip_aware, a_low, a_high)
    return delta


@kernel(dispatch=True)
def critic_step(kind, next_obs, reward, terminal, v, P, p_diag, trace, support, work, idx_c, idx_a_next, idx_next,
                low, high, offsets, tiles, hyper):
    """Steps 1 and 2 of :func:`learn_step` (the cells of s', the critic update); returns delta.

    Shared by :func:`learn_step` (one action) and
    :func:`~kac_gym.agents.loops.vector_step.learn_step_vector` (a vector
    action): only the actor update differs.
    """
    M, N_a, N_c, mode, addr_const_a, addr_const_c = tiles
    gamma, lam, critic_lr, q = hyper[0], hyper[1], hyper[2], hyper[3]
    cmac_active_cells_pair(next_obs, low, high, offsets, M, N_a, N_c, mode, addr_const_a, addr_const_c, idx_a_next, idx_next)
    return critic_update(kind, v, P, p_diag, trace, support, idx_c, idx_next, reward, gamma, lam, critic_lr,
                         q, terminal, work)


@kernel
def policy_step(obs, w, v, a_low, a_high, a_offsets, a_M, a_N, a_mode,
                c_low, c_high, c_offsets, c_M, c_N, c_mode, idx_a, idx_c,
                k1, k2, sigma_is_variance, clip_aware, act_low, act_high, noise):
    """Act in state ``obs`` with two CMACs of any tiles (``predict``); fills ``idx_a`` / ``idx_c``.

    Returns ``(a, a', sigma)`` of :func:`~kac_gym.agents.kernels.actor.act`.
    """
    cmac_active_cells(obs, a_low, a_high, a_offsets, a_M, a_N, a_mode, idx_a)
    cmac_active_cells(obs, c_low, c_high, c_offsets, c_M, c_N, c_mode, idx_c)
    return act(w, v, idx_a, idx_c, k1, k2, sigma_is_variance, clip_aware, act_low, act_high, noise)


def cmacs_share_tiles(a_low, a_high, a_offsets, a_M, a_mode, c_low, c_high, c_offsets, c_M, c_mode):
    """Whether the actor's and the critic's CMACs have the same tiles (all but N equal).

    Plain Python: called once per ``learn()`` / ``learn_trials`` call and by no
    compiled code, so compiling it would only add to the first call's time.
    """
    if a_M != c_M or a_mode != c_mode or a_low.shape[0] != c_low.shape[0]:
        return False
    if a_offsets.shape[0] != c_offsets.shape[0] or a_offsets.shape[1] != c_offsets.shape[1]:
        return False
    for i in range(a_low.shape[0]):
        if a_low[i] != c_low[i] or a_high[i] != c_high[i]:
            return False
    for j in range(a_offsets.shape[0]):
        for i in range(a_offsets.shape[1]):
            if a_offsets[j, i] != c_offsets[j, i]:
                return False
    return True


# ----------------------------------------------------------------------------- packed parameters
# numba's dispatch costs per argument, so learn()'s kernels take the CMAC and
# hyperparameter scalars packed in two small arrays; the fused loop takes the
# same arrays and unpacks them once, before its loops (the scalars then stay
# in registers).

#: iparams layout (int64): critic kind, M, N_a, N_c, address mode, address constants of the two CMACs
IP_KIND, IP_M, IP_N_A, IP_N_C, IP_MODE, IP_ADDR_CONST_A, IP_ADDR_CONST_C = range(7)
#: fparams layout (float64): gamma, lambda, critic step size, alpha, k1, k2, sigma-is-variance (0 / 1),
#: process noise q, TD-scale rate, clipping-aware (0 / 1), the action bounds in actor units, action_scale
(FP_GAMMA, FP_LAM, FP_CRITIC_LR, FP_ALPHA, FP_K1, FP_K2, FP_SIGMA_IS_VARIANCE, FP_Q, FP_TD_RATE,
 FP_CLIP_AWARE, FP_A_LOW, FP_A_HIGH, FP_ACTION_SCALE) = range(13)
#: then the sums learn_step_packed adds to for learn()'s log: delta, sigma, V(s), steps
FP_SUM_TD_ERROR, FP_SUM_SIGMA, FP_SUM_VALUE, FP_SUM_STEPS = range(13, 17)


def pack_params(kind: int, M: int, N_a: int, N_c: int, mode: int, n_obs: int, *, gamma: float, lam: float,
                critic_lr: float, alpha: float, k1: float, k2: float, sigma_is_variance: bool, q: float,
                td_rate: float, clip_aware: bool, action_scale: float) -> tuple[np.ndarray, np.ndarray]:
    """``(iparams, fparams)`` of the packed kernels and the fused loop (sums zeroed).

    The action bounds of the clipping-aware actor are ``+-1 / action_scale``
    (the env's action is ``clip(action_scale a', -1, 1)``).
    """
    iparams = np.array([int(kind), M, N_a, N_c, mode, cmac_address_constant(M, n_obs, N_a, mode),
                        cmac_address_constant(M, n_obs, N_c, mode)], dtype=np.int64)
    bound = 1.0 / action_scale
    fparams = np.array([gamma, lam, critic_lr, alpha, k1, k2, 1.0 if sigma_is_variance else 0.0, q, td_rate,
                        1.0 if clip_aware else 0.0, -bound, bound, action_scale, 0.0, 0.0, 0.0, 0.0])
    return iparams, fparams


@kernel
def unpack_tiles(iparams):
    """The ``tiles`` tuple of :func:`learn_step` from ``iparams``."""
    return (iparams[IP_M], iparams[IP_N_A], iparams[IP_N_C], iparams[IP_MODE], iparams[IP_ADDR_CONST_A],
            iparams[IP_ADDR_CONST_C])


@kernel
def unpack_hyper(fparams):
    """The ``hyper`` tuple of :func:`learn_step` from ``fparams``."""
    return (fparams[FP_GAMMA], fparams[FP_LAM], fparams[FP_CRITIC_LR], fparams[FP_Q], fparams[FP_ALPHA],
            fparams[FP_TD_RATE], fparams[FP_CLIP_AWARE] != 0.0, fparams[FP_A_LOW], fparams[FP_A_HIGH])


@kernel(inline=False)
def act_packed(w, v, cells, fparams, noise):
    """:func:`~kac_gym.agents.kernels.actor.act` on the cached cells of s (``cells[0]`` actor, ``cells[1]`` critic)."""
    return act(w, v, cells[0], cells[1], fparams[FP_K1], fparams[FP_K2], fparams[FP_SIGMA_IS_VARIANCE] != 0.0,
               fparams[FP_CLIP_AWARE] != 0.0, fparams[FP_A_LOW], fparams[FP_A_HIGH], noise)


@kernel(inline=False)
def policy_packed(obs, w, v, cells, low, high, offsets, iparams, fparams, noise):
    """Cells of ``obs`` into ``cells[0]`` / ``cells[1]``, then :func:`~kac_gym.agents.kernels.actor.act`."""
    cmac_active_cells_pair(obs, low, high, offsets, iparams[IP_M], iparams[IP_N_A], iparams[IP_N_C],
                           iparams[IP_MODE], iparams[IP_ADDR_CONST_A], iparams[IP_ADDR_CONST_C], cells[0], cells[1])
    return act(w, v, cells[0], cells[1], fparams[FP_K1], fparams[FP_K2], fparams[FP_SIGMA_IS_VARIANCE] != 0.0,
               fparams[FP_CLIP_AWARE] != 0.0, fparams[FP_A_LOW], fparams[FP_A_HIGH], noise)


@kernel
def end_learn_step(cells, fparams, delta, sigma, value):
    """The end of a ``learn()`` step: the cells of s' become those of s (``cells[2:4]`` -> ``cells[0:2]``);
    delta, sigma, V(s) and 1 are added to the ``FP_SUM_*`` slots (``learn()``'s ``train/*`` log)."""
    for k in range(cells.shape[1]):
        cells[0, k] = cells[2, k]
        cells[1, k] = cells[3, k]
    fparams[FP_SUM_TD_ERROR] += delta
    fparams[FP_SUM_SIGMA] += sigma
    fparams[FP_SUM_VALUE] += value
    fparams[FP_SUM_STEPS] += 1.0


def specialized(func, name: str):
    """``func`` renamed ``name`` (``__name__`` and ``__qualname__``), for the closures of the specializations.

    numba names a function's disk-cache files after its qualified name: each
    specialization then has its own cache index, so processes that compile
    different ones at the same time do not overwrite each other's entries.
    """
    func.__name__ = func.__qualname__ = name
    return func


def learn_step_kernel(kind: int):
    """The compiled :func:`learn_step_packed` of one critic kind (built once per process).

    ``kind`` is a compile-time constant of the returned dispatcher: numba
    prunes the other critics before typing, so ``learn()`` compiles (or loads
    from the disk cache) only the critic it uses.
    """
    return _learn_step_kernel(CriticKind.of(kind))


@functools.lru_cache(maxsize=None)
def _learn_step_kernel(kind: CriticKind):
    """Build the dispatcher of :func:`learn_step_kernel` (``kind`` a closure constant)."""
    kind_value = int(kind)

    def learn_step_packed(next_obs, reward, terminal, v, P, p_diag, trace, support, stats, work, w, cells,
                          low, high, offsets, iparams, fparams, a_mean, a_noisy, sigma):
        """:func:`learn_step` on the cached cells of s; leaves the cells of s' in ``cells[0:2]``.

        ``cells``: int64[4, C], rows 0 / 1 the actor / critic cells of s, rows
        2 / 3 scratch. The critic is that of the closure's ``kind``
        (``iparams[IP_KIND]`` must agree). Adds delta, sigma, V(s) and 1 to
        the ``FP_SUM_*`` slots of ``fparams`` (the sums behind ``learn()``'s
        ``train/*`` log; packed there because every argument costs dispatch
        time). Returns delta.
        """
        value = linear_output(v, cells[1])  # V(s), before the critic update (as act saw it)
        delta = learn_step(kind_value, next_obs, reward, terminal, v, P, p_diag, trace, support, stats, work, w,
                           cells[0], cells[1], cells[2], cells[3], low, high, offsets,
                           unpack_tiles(iparams), unpack_hyper(fparams), a_mean, a_noisy, sigma)
        end_learn_step(cells, fparams, delta, sigma, value)
        return delta

    return kernel(inline=False)(specialized(learn_step_packed, f"learn_step_packed_{kind.label}"))
