"""AC: the conventional actor-critic with a linear TD(lambda) critic."""

from __future__ import annotations

import math

import numpy as np

from kac_gym.agents.api.base_agent import BaseAgent, register_agent_class
from kac_gym.agents.api.hyperparameter_checks import check_choice, check_float, if_missing
from kac_gym.agents.critic_kind import CriticKind
from kac_gym.agents.api.params_doc import document_common_params


@register_agent_class
@document_common_params
class ACAgent(BaseAgent):
    """Conventional actor-critic (Barto, Sutton & Anderson 1983; Sutton & Barto 1998).

    The critic is linear TD(lambda) with a constant step size:

        e = gamma lambda e + phi(s)                    (reset each trial)
        v = v + critic_lr * delta * e

    with the same actor and CMACs as KAC. ``objective="residual"`` (beyond
    the paper, an experiment's critic) takes the gradient of the Bellman
    residual instead, the objective of KAC's Kalman critic
    (:mod:`kac_gym.agents.kernels.residual_td_critic`: ``e = gamma lambda e + dphi``).

    {env_param}
    :param critic_lr: the critic's step size (the paper does not give it; default 0.01)
    :param lam: the trace decay lambda, in [0, 1] (not given either; default 0.6)
    :param objective: ``"td"`` (TD(lambda), the default) or ``"residual"``
        (residual-gradient TD(lambda))
    {common_params}
    """

    _own_hyperparameters = ("critic_lr", "lam", "objective")

    def __init__(self, env, *, critic_lr: float | None = None, lam: float | None = None,
                 objective: str | None = None, **kwargs) -> None:
        super().__init__(env, critic_lr=critic_lr, lam=lam, objective=objective, **kwargs)

    def _own_defaults(self, preset: dict) -> dict:
        return {"critic_lr": preset.get("critic_lr", 0.01), "lam": preset.get("lam", 0.6),
                "objective": "td"}

    def _validate_own(self, h: dict) -> None:
        h["critic_lr"] = check_float("critic_lr", h["critic_lr"], 0.0, math.inf, low_open=True)
        h["lam"] = check_float("lam", h["lam"], 0.0, 1.0, low_open=False)
        h["objective"] = check_choice("objective", if_missing(h, "objective", "td"), ("td", "residual"))

    @property
    def critic_kind(self) -> CriticKind:
        return CriticKind.RESIDUAL_TD if self.hyperparameters["objective"] == "residual" else CriticKind.TD

    def _init_parameters(self) -> None:
        super()._init_parameters()
        self.trace = np.zeros(self.critic_cmac.num_cells)  # eligibility trace e
