"""KAC: the Kalman filter-based actor-critic of Wang & Zhao (IJCNN 2014)."""

from __future__ import annotations

import math

import numpy as np

from kac_gym.agents.api.base_agent import BaseAgent, register_agent_class
from kac_gym.agents.api.hyperparameter_checks import check_choice, check_float, if_missing
from kac_gym.agents.api.generic_preset import FULL_P_MAX_CELLS
from kac_gym.agents.critic_kind import CriticKind
from kac_gym.agents.limits import check_full_covariance_cells
from kac_gym.agents.api.params_doc import document_common_params

COVARIANCES = ("full", "diagonal", "auto")
#: the critic's objective: the paper's Bellman residual, or TD's fixed point
OBJECTIVES = ("residual", "fixed_point")


@register_agent_class
@document_common_params
class KACAgent(BaseAgent):
    """Kalman filter-based Actor-Critic (KAC), Wang & Zhao, IJCNN 2014, doi:10.1109/IJCNN.2014.6889527.

    The critic is a Kalman filter (recursive least squares) on the TD
    residual, eq. (4)-(9) with the sign of eq. (7) corrected:

        delta = r + gamma V(s') - V(s)
        K     = P dphi / (1 + dphi' P dphi),     dphi = phi(s) - gamma phi(s')
        v     = v + K delta
        P     = P - P dphi dphi' P / (1 + dphi' P dphi),   P0 = beta I

    The actor is the shared Gaussian-exploration actor (eq. 10-13) and both
    are CMACs (eq. 14-17).

    This critic fits the Bellman residual: it converges to the
    residual-gradient solution, not to TD's fixed point. ``objective=
    "fixed_point"`` (beyond the paper) is instead the Kalman filter of Choi &
    Van Roy (2006) whose fixed point is TD's, with a trace of phi(s):
    ``v = v + P e delta / S``, ``P = P - P phi phi' P / S + q I``,
    ``S = 1 + phi' P phi`` (:mod:`kac_gym.agents.kernels.fixed_point_kalman_critic`);
    :class:`KACFixedPointAgent` (benchmark name ``kac-fp``) is KAC with that
    objective and its own per-env entries.

    {env_param}
    :param beta: P0 = beta I, the prior covariance of the critic weights
    :param covariance: ``"full"`` (the paper: an N x N P) or ``"diagonal"``
        (beyond the paper: only diag(P) is kept, ignoring dependence between
        basis functions as approximate KFQL does; O(C) per step, so it scales
        to large unhashed CMACs), or ``"auto"``: full up to
        ``FULL_P_MAX_CELLS`` critic cells, diagonal above
    :param lam: beyond the paper, KAC(lambda): the trace decay of the traced
        observation row (:mod:`kac_gym.agents.kernels.kalman_lambda_critic`); 0 (the
        paper's presets) is the paper's critic. With ``objective="fixed_point"``
        the decay of the trace of phi(s)
    :param process_noise: q, P += q I per step (KAC(lambda), fixed-point KAC); 0: none
    :param objective: ``"residual"`` (the paper's critic) or ``"fixed_point"``
        (TD's fixed point, beyond the paper; see above). Default: the env's
        entry, else the preset's: the residual on the paper's presets and in
        the entries tuned for KAC, the fixed point in the generic preset
        (chosen by the pre-registered rule of
        ``benchmarks/experiments/fixed_point_study.md``)
    {common_params}

    Example:
        >>> import gymnasium as gym, kac_gym
        >>> agent = kac_gym.KACAgent("KACCartPole-v0", seed=0)
        >>> result = agent.learn_trials(max_trials=5, max_steps=200)
        >>> len(result.trial_steps) <= 5
        True
    """

    _own_hyperparameters = ("beta", "covariance", "lam", "process_noise", "objective")
    #: the objective when neither an argument, the env's entry nor the preset gives one
    default_objective = "residual"

    def __init__(self, env, *, beta: float | None = None, covariance: str | None = None,
                 lam: float | None = None, process_noise: float | None = None, objective: str | None = None,
                 **kwargs) -> None:
        super().__init__(env, beta=beta, covariance=covariance, lam=lam, process_noise=process_noise,
                         objective=objective, **kwargs)

    def _own_defaults(self, preset: dict) -> dict:
        return {"covariance": preset.get("covariance", "full"), "lam": preset.get("lam", 0.0),
                "process_noise": preset.get("process_noise", 0.0),
                "objective": preset.get("objective", self.default_objective)}

    def _validate_own(self, h: dict) -> None:
        h["beta"] = check_float("beta", h["beta"], 0.0, math.inf, low_open=True)
        h["covariance"] = check_choice("covariance", if_missing(h, "covariance", "full"), COVARIANCES)
        h["lam"] = check_float("lam", if_missing(h, "lam", 0.0), 0.0, 1.0, low_open=False)
        h["process_noise"] = check_float("process_noise", if_missing(h, "process_noise", 0.0), 0.0, math.inf,
                                          low_open=False)
        # a model file from before the option holds no objective: the paper's
        objective = h.get("objective")
        h["objective"] = check_choice("objective", self.default_objective if objective is None else objective,
                                      OBJECTIVES)

    @property
    def full_covariance(self) -> bool:
        """Whether P is N x N (``"full"``, or ``"auto"`` with N <= ``FULL_P_MAX_CELLS``)."""
        cov = self.hyperparameters["covariance"]
        return cov == "full" or (cov == "auto" and self.critic_cmac.num_cells <= FULL_P_MAX_CELLS)

    @property
    def critic_kind(self) -> CriticKind:
        if self.hyperparameters["objective"] == "fixed_point":
            return CriticKind.FIXED_POINT_KALMAN if self.full_covariance else CriticKind.DIAGONAL_FIXED_POINT_KALMAN
        if self.hyperparameters["lam"] > 0.0:
            return CriticKind.KALMAN_LAMBDA if self.full_covariance else CriticKind.DIAGONAL_KALMAN_LAMBDA
        return CriticKind.KALMAN if self.full_covariance else CriticKind.DIAGONAL_KALMAN

    def _check_sizes(self) -> None:
        super()._check_sizes()
        if self.full_covariance:
            check_full_covariance_cells(self.critic_cmac.num_cells)

    def _init_parameters(self) -> None:
        super()._init_parameters()
        N, beta = self.critic_cmac.num_cells, self.hyperparameters["beta"]
        if self.full_covariance:
            self.P = beta * np.eye(N)  # P0 = beta I
        else:
            self.p_diag = np.full(N, beta)  # diag(P0)
        if CriticKind(self.critic_kind).has_trace:
            self.trace = np.zeros(N)  # KAC(lambda): the trace of dphi; fixed-point KAC: of phi(s)


@register_agent_class
class KACFixedPointAgent(KACAgent):
    """KAC on TD's fixed point: ``KACAgent`` with ``objective="fixed_point"`` (benchmark name ``kac-fp``).

    The same actor, features, presets and arguments as :class:`KACAgent`;
    only the objective's default differs, and the per-env entries are its
    own (``kac_gym/hyperparams/kac_fp.toml``), tuned by the same protocol as
    the others'. ``objective="residual"`` gives KAC's critic back.
    """

    default_objective = "fixed_point"
