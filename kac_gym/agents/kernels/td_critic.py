"""Critic of the conventional actor-critic (AC): linear TD(lambda) with a step size.

Sutton (1988); the AC baseline of Wang & Zhao (2014). With linear features
``V(s) = phi(s)' v`` and an accumulating eligibility trace ``e`` (``trace``, float64[N],
reset to 0 by the caller at the start of each trial):

    e     = gamma lambda e + phi(s)
    delta = r + gamma V(s') - V(s)        (V(s') = 0 at a failure / goal terminal)
    v     = v + critic_lr delta e

Cost O(N) per step (the trace is dense), no allocation.
"""

from __future__ import annotations

from kac_gym.agents.kernels.td_error import td_error, td_error_reference
from kac_gym.agents.kernels.traces import TRACE_FLOOR, phi_trace_step, phi_trace_step_reference
from kac_gym.jit import kernel

__all__ = ["TRACE_FLOOR", "td_lambda_update", "td_lambda_update_reference"]


@kernel
def td_lambda_update(v, trace, idx, idx_next, reward, gamma, lam, critic_lr, terminal):
    """One TD(lambda) step, in place on ``v`` and ``trace`` (float64[N]).

    idx / idx_next: int64[C] active cells of s and s'; terminal: V(s') = 0.
    Returns the TD error delta (computed before the weight update).
    """
    # e = gamma lambda e + phi(s)
    phi_trace_step(trace, idx, gamma, lam)
    # (4) delta = r + gamma V(s') - V(s), V(s') = 0 at a terminal
    delta = td_error(v, idx, idx_next, reward, gamma, terminal)
    # v = v + critic_lr delta e
    step = critic_lr * delta
    for i in range(v.shape[0]):
        v[i] += step * trace[i]
    return delta


def td_lambda_update_reference(v, trace, idx, idx_next, reward, gamma, lam, critic_lr, terminal) -> float:
    """Dense twin of ``td_lambda_update``."""
    phi_trace_step_reference(trace, idx, gamma, lam)
    delta = td_error_reference(v, idx, idx_next, reward, gamma, terminal)
    v += critic_lr * delta * trace
    return delta
