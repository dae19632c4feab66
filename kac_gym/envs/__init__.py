"""Gymnasium environments of Wang & Zhao (IJCNN 2014): cart-pole and acrobot.

Importing this package registers ``KACCartPole-v0`` (12000-step limit, the
paper's success length), ``KACCartPoleSurvival-v0`` (the same with
``reward="survival"``, +1 a step, and ``reward_threshold=12000``) and
``KACAcrobot-v0`` (300-step limit, the paper's trial length) with Gymnasium;
``gymnasium.make("kac_gym:KACCartPole-v0")`` imports it on demand.
"""

from gymnasium.envs.registration import register, registry

from kac_gym.envs.acrobot import KACAcrobotEnv
from kac_gym.envs.cartpole import KACCartPoleEnv

__all__ = ["SURVIVAL_REWARD_THRESHOLD", "KACAcrobotEnv", "KACCartPoleEnv"]

#: ``KACCartPoleSurvival-v0``'s ``reward_threshold``: the return of an episode balanced
#: for the whole 12000-step limit (+1 a step), so a mean >= it means every episode succeeded.
SURVIVAL_REWARD_THRESHOLD = 12000.0

_REGISTRATIONS = (
    ("KACCartPole-v0", "kac_gym.envs.cartpole:KACCartPoleEnv", 12000, {}, None),
    ("KACCartPoleSurvival-v0", "kac_gym.envs.cartpole:KACCartPoleEnv", 12000,
     {"reward": "survival"}, SURVIVAL_REWARD_THRESHOLD),
    ("KACAcrobot-v0", "kac_gym.envs.acrobot:KACAcrobotEnv", 300, {}, None),
)

for _env_id, _entry_point, _max_episode_steps, _kwargs, _threshold in _REGISTRATIONS:
    if _env_id not in registry:  # importing twice (e.g. after a reload) must not re-register
        register(id=_env_id, entry_point=_entry_point, max_episode_steps=_max_episode_steps,
                 kwargs=_kwargs, reward_threshold=_threshold)
