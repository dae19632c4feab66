"""The three agents (KAC, Fast-AHC, AC) and their shared parts.

``kernels/`` (compiled kernels, one equation each), ``loops/`` (the one step
body and the fused loop), ``api/`` (the SB3-style classes, presets, model
files); see docs/ARCHITECTURE.md. The modules' old flat paths
(``kac_gym.agents.cmac``, ``kac_gym.agents.base_agent``, ...) still import.
"""

import importlib
import sys

from kac_gym.agents.api.ac import ACAgent
from kac_gym.agents.api.base_agent import BaseAgent, TrialsResult
from kac_gym.agents.api.controls import FrozenAgent, RandomAgent
from kac_gym.agents.api.fast_ahc import FastAHCAgent
from kac_gym.agents.api.kac import KACAgent, KACFixedPointAgent
from kac_gym.agents.api.serialization import CorruptModelError
from kac_gym.agents.critic_kind import CriticKind
from kac_gym.agents.kernels.cmac import CMAC

#: the flat module paths of earlier versions -> where the modules are now
MOVED_MODULES = {
    **{name: f"kernels.{name}" for name in ("actor", "cmac", "kalman_critic", "kalman_lambda_critic",
                                            "residual_td_critic", "rls_td_critic", "sparse_dphi", "td_critic",
                                            "td_error")},
    "agent_step": "loops.step", "fused_loop": "loops.fused_loop",
    **{name: f"api.{name}" for name in ("ac", "base_agent", "controls", "env_checks", "fast_ahc",
                                        "generic_preset", "kac", "logger", "params_doc", "presets",
                                        "serialization", "observation_checks", "parameter_checks",
                                        "sb3_signature")},
}
for _old, _new in MOVED_MODULES.items():
    sys.modules[f"{__name__}.{_old}"] = importlib.import_module(f"{__name__}.{_new}")

#: benchmark names of the agents
ALGOS = {"kac": KACAgent, "kac-fp": KACFixedPointAgent, "fast-ahc": FastAHCAgent, "ac": ACAgent}
#: benchmark names of the no-learning controls (:mod:`kac_gym.agents.api.controls`)
CONTROLS = {"frozen": FrozenAgent, "random": RandomAgent}


def make_agent(algo: str, env, **kwargs):
    """Build the agent or control named ``algo`` (a key of ``ALGOS`` or ``CONTROLS``) on ``env``."""
    cls = ALGOS.get(algo) or CONTROLS.get(algo)
    if cls is None:
        raise ValueError(f"unknown algo {algo!r}; choose from {sorted(ALGOS) + sorted(CONTROLS)}")
    return cls(env, **kwargs)


__all__ = ["ALGOS", "ACAgent", "BaseAgent", "CMAC", "CONTROLS", "CorruptModelError", "CriticKind", "FastAHCAgent",
           "FrozenAgent", "KACAgent", "KACFixedPointAgent", "RandomAgent", "TrialsResult", "make_agent"]
