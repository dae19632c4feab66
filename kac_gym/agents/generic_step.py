"""The learner step off the paper's two tasks (``learn()`` path only), compiled.

The paper's step (``agent_step.learn_step_packed``) is kept bit for bit for
the paper presets. This step adds what the measurements on Pendulum-v1 and
MountainCarContinuous-v0 showed the method needs away from the paper's
reward scale and action range (see :mod:`kac_gym.agents.generic_preset`):

- step sizes per active tiling: ``alpha / C`` and ``critic_lr / C`` (a CMAC
  output sums C weights, so the summed step grows with C otherwise); done by
  the caller when it packs ``fparams``;
- a running TD-error scale for the actor: eq. (13) uses ``delta / s`` with
  ``s^2`` an exponential moving average of ``delta^2`` (rate ``td_scale_rate``,
  ``1 / t`` for the first steps), so the actor's step does not depend on the
  reward scale (the critics are already equivariant to it);
- clipping-aware actor: the noise is added to the mean clipped into the
  action range, eq. (13) uses ``a' - clip(a)``, and an update that would push
  a mean already outside the range further out is skipped (the env sees only
  ``clip(a')``: past the bound the printed gradient is noise and the mean
  drifts without limit);
- the KAC(lambda) critics of :mod:`kac_gym.agents.kalman_lambda_critic`;
- the residual-gradient TD(lambda) critic of :mod:`kac_gym.agents.residual_td_critic`
  (``ACAgent(objective="residual")``, an experiment's critic).

With every option off and a paper critic kind, the arithmetic is that of
``learn_step_packed``.
"""

from __future__ import annotations

import math

from numba import njit

from kac_gym.agents.actor import exploration_sigma, linear_output
from kac_gym.agents.agent_step import FP_ALPHA, FP_CRITIC_LR, FP_GAMMA, FP_K1, FP_K2, FP_LAM
from kac_gym.agents.agent_step import FP_SIGMA_IS_VARIANCE, IP_K_A, IP_K_C, IP_KIND, IP_M
from kac_gym.agents.agent_step import IP_MODE, IP_N_A, IP_N_C, critic_update
from kac_gym.agents.agent_step import end_learn_step
from kac_gym.agents.cmac import cmac_active_cells_pair
from kac_gym.agents.kalman_lambda_critic import (diagonal_kalman_lambda_td_update,
                                                 kalman_lambda_td_update)
from kac_gym.agents.residual_td_critic import residual_td_lambda_update

CRITIC_KALMAN_LAMBDA = 4
CRITIC_DIAGONAL_KALMAN_LAMBDA = 5
CRITIC_RESIDUAL_TD = 6

#: gparams layout (float64): action bounds in actor units, TD-scale rate (0: off),
#: clipping-aware (0 / 1), KAC(lambda) process noise q
GP_A_LOW, GP_A_HIGH, GP_TD_RATE, GP_CLIP_AWARE, GP_Q = range(5)
#: stats layout (float64): running mean of delta^2, steps counted
ST_MS, ST_COUNT = range(2)


@njit(cache=True, inline="always")
def _clip(x, lo, hi):
    return lo if x < lo else (hi if x > hi else x)


@njit(cache=True, inline="always")
def act_generic(w, v, idx_a, idx_c, fparams, gparams, noise):
    """Eq. (10)-(12); with clipping awareness the noise is added to clip(a). Returns (a, a', sigma)."""
    a_mean = linear_output(w, idx_a)
    sigma = exploration_sigma(linear_output(v, idx_c), fparams[FP_K1], fparams[FP_K2])
    std = math.sqrt(sigma) if fparams[FP_SIGMA_IS_VARIANCE] != 0.0 else sigma
    center = a_mean
    if gparams[GP_CLIP_AWARE] != 0.0:
        center = _clip(a_mean, gparams[GP_A_LOW], gparams[GP_A_HIGH])
    return a_mean, center + std * noise, sigma


@njit(cache=True)
def act_generic_packed(w, v, cells, fparams, gparams, noise):
    """:func:`act_generic` on the cached cells of s."""
    return act_generic(w, v, cells[0], cells[1], fparams, gparams, noise)


@njit(cache=True)
def policy_generic_packed(obs, w, v, cells, low, high, offsets, iparams, fparams, gparams, noise):
    """Cells of ``obs`` into ``cells[0]`` / ``cells[1]``, then :func:`act_generic`."""
    cmac_active_cells_pair(obs, low, high, offsets, iparams[IP_M], iparams[IP_N_A], iparams[IP_N_C],
                           iparams[IP_MODE], iparams[IP_K_A], iparams[IP_K_C], cells[0], cells[1])
    return act_generic(w, v, cells[0], cells[1], fparams, gparams, noise)


@njit(cache=True, inline="always")
def scaled_td_error(delta, stats, rate):
    """``delta / s``, s^2 the running mean of delta^2 (rate ``max(rate, 1 / t)``); rate 0: delta."""
    if rate <= 0.0:
        return delta
    stats[ST_COUNT] += 1.0
    r = 1.0 / stats[ST_COUNT]
    if r < rate:
        r = rate
    stats[ST_MS] += r * (delta * delta - stats[ST_MS])
    return delta / (math.sqrt(stats[ST_MS]) + 1e-8)


@njit(cache=True, inline="always")
def generic_actor_update(w, idx, delta, a_noisy, a_mean, sigma, alpha, gparams):
    """Eq. (13) ``w[idx] += alpha delta (a' - a) / sigma``, clipping-aware if asked."""
    if sigma <= 0.0:
        return
    if gparams[GP_CLIP_AWARE] != 0.0:
        lo, hi = gparams[GP_A_LOW], gparams[GP_A_HIGH]
        step = alpha * delta * (a_noisy - _clip(a_mean, lo, hi)) / sigma
        if (a_mean >= hi and step > 0.0) or (a_mean <= lo and step < 0.0):
            return  # would push a saturated mean further out
    else:
        step = alpha * delta * (a_noisy - a_mean) / sigma
    for k in range(idx.shape[0]):
        w[idx[k]] += step


@njit(cache=True)
def learn_step_generic(next_obs, reward, terminal, v, P, z, trace, work, w, cells, low, high,
                       offsets, iparams, fparams, gparams, stats, a_mean, a_noisy, sigma):
    """Critic then actor update on the cached cells of s; leaves the cells of s' in ``cells[0:2]``.

    Critic kinds 0-3 as in ``agent_step.critic_update``; 4 / 5 KAC(lambda)
    with a full / diagonal covariance (``z`` holds diag(P) for 5, ``trace``
    the trace); 6 residual-gradient TD(lambda) (``z`` the trace of dphi). Adds delta, sigma, V(s) and 1 to the ``FP_SUM_*`` slots of
    ``fparams`` (``learn()``'s ``train/*`` log), as the paper's step does.
    Returns delta (unscaled).
    """
    idx_a = cells[0]
    idx_c = cells[1]
    idx_a_next = cells[2]
    idx_next = cells[3]
    value = linear_output(v, idx_c)  # V(s), before the critic update
    cmac_active_cells_pair(next_obs, low, high, offsets, iparams[IP_M], iparams[IP_N_A], iparams[IP_N_C],
                           iparams[IP_MODE], iparams[IP_K_A], iparams[IP_K_C], idx_a_next, idx_next)
    kind = iparams[IP_KIND]
    gamma, lam = fparams[FP_GAMMA], fparams[FP_LAM]
    if kind == CRITIC_KALMAN_LAMBDA:
        delta = kalman_lambda_td_update(v, P, trace, idx_c, idx_next, reward, gamma, lam,
                                        gparams[GP_Q], terminal, work)
    elif kind == CRITIC_DIAGONAL_KALMAN_LAMBDA:
        delta = diagonal_kalman_lambda_td_update(v, z, trace, idx_c, idx_next, reward, gamma, lam,
                                                 gparams[GP_Q], terminal)
    elif kind == CRITIC_RESIDUAL_TD:
        delta = residual_td_lambda_update(v, z, idx_c, idx_next, reward, gamma, lam,
                                          fparams[FP_CRITIC_LR], terminal)
    else:
        delta = critic_update(kind, v, P, z, idx_c, idx_next, reward, gamma, lam,
                              fparams[FP_CRITIC_LR], terminal, work)
    d = scaled_td_error(delta, stats, gparams[GP_TD_RATE])
    generic_actor_update(w, idx_a, d, a_noisy, a_mean, sigma, fparams[FP_ALPHA], gparams)
    end_learn_step(cells, fparams, delta, sigma, value)
    return delta
