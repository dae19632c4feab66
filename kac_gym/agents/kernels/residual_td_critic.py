"""Residual-gradient TD(lambda): AC's step-size critic on KAC's objective (beyond the paper).

An experiment's critic, not the paper's: it tells apart what KAC(lambda)
fits from how it fits it. AC's TD(lambda) (``td_critic.py``) traces phi(s)
and converges to the TD fixed point; the Kalman critic of KAC(lambda)
(``kalman_lambda_critic.py``) traces the observation row dphi and fits the
Bellman residual, with a Kalman gain. This critic keeps AC's constant step
size and takes the residual's gradient, the trace of dphi (Baird 1995's
residual gradient, with a trace):

    e     = gamma lambda e + dphi,  dphi = phi(s) - gamma phi(s')   (phi(s') = 0 at a terminal)
    delta = r + gamma V(s') - V(s)                                  (4)
    v     = v + critic_lr delta e

so it is KAC(lambda) with the gain P e / (1 + e' P e) replaced by
``critic_lr e``. ``ACAgent(objective="residual")`` uses it (``learn()`` only).
Cost O(N) per step (the trace is dense), no allocation.
"""

from __future__ import annotations

from kac_gym.agents.kernels.td_error import td_error, td_error_reference
from kac_gym.agents.kernels.traces import dphi_trace_step, dphi_trace_step_reference
from kac_gym.jit import kernel

__all__ = ["residual_td_lambda_update", "residual_td_lambda_update_reference"]


@kernel
def residual_td_lambda_update(v, trace, idx, idx_next, reward, gamma, lam, critic_lr, terminal):
    """One residual-gradient TD(lambda) step, in place on ``v`` and ``trace`` (float64[N]).

    idx / idx_next: int64[C] active cells of s and s'; terminal: V(s') = 0.
    Returns the TD error delta (computed before the weight update).
    """
    # (4) delta = r + gamma V(s') - V(s), V(s') = 0 at a terminal
    delta = td_error(v, idx, idx_next, reward, gamma, terminal)
    # e = gamma lambda e + dphi
    dphi_trace_step(trace, idx, idx_next, gamma, lam, terminal)
    # v = v + critic_lr delta e
    step = critic_lr * delta
    for i in range(v.shape[0]):
        v[i] += step * trace[i]
    return delta


def residual_td_lambda_update_reference(v, trace, idx, idx_next, reward, gamma, lam, critic_lr,
                                        terminal) -> float:
    """Dense twin of ``residual_td_lambda_update``."""
    delta = td_error_reference(v, idx, idx_next, reward, gamma, terminal)
    dphi_trace_step_reference(trace, idx, idx_next, gamma, lam, terminal)
    v += critic_lr * delta * trace
    return delta
