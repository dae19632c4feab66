"""The TD error of eq. (4), shared by the critics, and the actor's running TD-error scale.

``scaled_td_error`` (beyond the paper, ``td_scale_rate > 0``; the generic
preset): eq. (13) uses ``delta / s`` with ``s^2`` an exponential moving
average of ``delta^2`` (rate ``max(td_scale_rate, 1 / t)``), so the actor's
step does not depend on the reward scale (the Kalman critics already are
equivariant to it). Rate 0 returns delta unchanged (the paper).
"""

from __future__ import annotations

import math

from kac_gym.jit import kernel

__all__ = ["ST_COUNT", "ST_MS", "scaled_td_error", "scaled_td_error_reference", "td_error",
           "td_error_reference"]

#: layout of the scale's state ``stats`` (float64[2], ``agent.stats``): running mean of delta^2, steps
ST_MS, ST_COUNT = range(2)


@kernel
def td_error(v, idx, idx_next, reward, gamma, terminal):
    """(4) ``delta = r + gamma V(s') - V(s)``.

    ``V(s) = sum v[idx]`` (eq. 5, the C active cells of s) and
    ``V(s') = sum v[idx_next]``, taken as 0 when s' is a terminal (failure
    or goal), never at a truncation.
    """
    value = 0.0
    for k in range(idx.shape[0]):
        value += v[idx[k]]
    value_next = 0.0
    if not terminal:
        for k in range(idx_next.shape[0]):
            value_next += v[idx_next[k]]
    return reward + gamma * value_next - value


def td_error_reference(v, idx, idx_next, reward, gamma, terminal) -> float:
    """Readable twin of :func:`td_error`."""
    value_next = 0.0 if terminal else float(v[idx_next].sum())
    return float(reward + gamma * value_next - v[idx].sum())


@kernel
def scaled_td_error(delta, stats, rate):
    """``delta / (s + 1e-8)``, s^2 the running mean of delta^2 in ``stats`` (updated); rate 0: delta."""
    if rate <= 0.0:
        return delta
    stats[ST_COUNT] += 1.0
    r = 1.0 / stats[ST_COUNT]
    if r < rate:
        r = rate
    stats[ST_MS] += r * (delta * delta - stats[ST_MS])
    return delta / (math.sqrt(stats[ST_MS]) + 1e-8)


def scaled_td_error_reference(delta, stats, rate) -> float:
    """Readable twin of :func:`scaled_td_error`."""
    if rate <= 0.0:
        return delta
    stats[ST_COUNT] += 1.0
    r = max(rate, 1.0 / stats[ST_COUNT])
    stats[ST_MS] = stats[ST_MS] + r * (delta * delta - stats[ST_MS])
    return delta / (math.sqrt(stats[ST_MS]) + 1e-8)
