"""Fast-AHC: the RLS-TD(lambda) actor-critic of Xu, He & Hu (JAIR 16, 2002)."""

from __future__ import annotations

import math

import numpy as np

from kac_gym.agents.api.base_agent import BaseAgent, register_agent_class
from kac_gym.agents.api.hyperparameter_checks import check_float
from kac_gym.agents.critic_kind import CriticKind
from kac_gym.agents.api.params_doc import document_common_params
from kac_gym.agents.limits import check_full_covariance_cells


@register_agent_class
@document_common_params
class FastAHCAgent(BaseAgent):
    """Fast Adaptive Heuristic Critic (Fast-AHC), Xu, He & Hu, JAIR 16 (2002) 259-292.

    The critic is RLS-TD(lambda), with mu = 1:

        z     = gamma lambda z + phi(s)                (reset each trial)
        K     = P z / (mu + dphi' P z),   dphi = phi(s) - gamma phi(s')
        v     = v + K delta
        P     = (P - K dphi' P) / mu,     P0 = beta I

    with the same actor and CMACs as KAC ("the comparison configurations are
    all the same as KAC").

    {env_param}
    :param beta: P0 = beta I
    :param lam: the trace decay lambda, in [0, 1] (the paper does not give it; default 0.6)
    {common_params}
    """

    critic_kind = CriticKind.RLS_TD
    _own_hyperparameters = ("beta", "lam")

    def __init__(self, env, *, beta: float | None = None, lam: float | None = None, **kwargs) -> None:
        super().__init__(env, beta=beta, lam=lam, **kwargs)

    def _own_defaults(self, preset: dict) -> dict:
        return {"lam": preset.get("lam", 0.6)}

    def _validate_own(self, h: dict) -> None:
        h["beta"] = check_float("beta", h["beta"], 0.0, math.inf, low_open=True)
        h["lam"] = check_float("lam", h["lam"], 0.0, 1.0, low_open=False)

    def _check_sizes(self) -> None:
        super()._check_sizes()
        check_full_covariance_cells(self.critic_cmac.num_cells)

    def _init_parameters(self) -> None:
        super()._init_parameters()
        N = self.critic_cmac.num_cells
        self.P = self.hyperparameters["beta"] * np.eye(N)  # P0 = beta I
        self.trace = np.zeros(N)  # eligibility trace z
