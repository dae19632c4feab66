"""kac_gym: the Kalman filter-based actor-critic (Wang & Zhao, IJCNN 2014) for Gymnasium.

Importing the package registers ``KACCartPole-v0`` and ``KACAcrobot-v0`` with
Gymnasium. It never imports torch or stable-baselines3.
"""

from kac_gym.version import __version__
from kac_gym.agents import (
    ALGOS,
    CMAC,
    CONTROLS,
    ACAgent,
    BaseAgent,
    FastAHCAgent,
    FrozenAgent,
    KACAgent,
    KACFixedPointAgent,
    RandomAgent,
    TrialsResult,
    make_agent,
)
from kac_gym.envs import KACAcrobotEnv, KACCartPoleEnv

__all__ = [
    "ALGOS",
    "ACAgent",
    "BaseAgent",
    "CMAC",
    "CONTROLS",
    "FastAHCAgent",
    "FrozenAgent",
    "KACAcrobotEnv",
    "KACAgent",
    "KACCartPoleEnv",
    "KACFixedPointAgent",
    "RandomAgent",
    "TrialsResult",
    "__version__",
    "make_agent",
]
