"""What an agent accepts as its env and its spaces: a Gymnasium env, an env id, or a vector env.

The agents step one Gymnasium env directly (``learn``) or its dynamics
kernel (``learn_trials``), so an SB3 ``DummyVecEnv`` holding one env is
unwrapped to that env, as SB3 wraps a Gymnasium env in one. Any other SB3
``VecEnv`` (several envs, a ``SubprocVecEnv``, a ``VecEnvWrapper``) and
Gymnasium's vector envs are stepped as they are, all their envs at once
(:mod:`kac_gym.agents.api.vec_envs`, :mod:`kac_gym.agents.api.vec_learn`).

:func:`check_spaces_match` is SB3's ``check_for_correct_spaces``: an env
given to ``set_env`` / ``load(env=...)`` must have the agent's observation
and action spaces (shape, dtype and bounds).

:func:`check_box` and :func:`check_action_space` are the spaces an agent
is built on: a 1-D Box observation; a 1-D Box or a ``Discrete(n)`` action.

stable-baselines3 is an optional extra and importing it imports torch, so
nothing here imports it: an object can only be an SB3 ``VecEnv`` if SB3's
``vec_env`` module is already imported (``sys.modules``).
"""

from __future__ import annotations

import sys

import gymnasium as gym
import numpy as np

from kac_gym.agents.limits import MAX_DISCRETE_ACTIONS, MIN_DISCRETE_ACTIONS

_VEC_ENV_MODULE = "stable_baselines3.common.vec_env.base_vec_env"
_DUMMY_VEC_ENV_MODULE = "stable_baselines3.common.vec_env.dummy_vec_env"


def _sb3_class(module: str, name: str):
    """The class ``name`` of an SB3 module if that module is imported, else None."""
    return getattr(sys.modules.get(module), name, None)


def is_vec_env(env) -> bool:
    """Whether ``env`` is an SB3 ``VecEnv`` (without importing SB3)."""
    vec_env = _sb3_class(_VEC_ENV_MODULE, "VecEnv")
    return vec_env is not None and isinstance(env, vec_env)


def unwrap_vec_env(env):
    """The one Gymnasium env inside an SB3 ``DummyVecEnv`` of one env; any other object unchanged."""
    if not is_vec_env(env) or env.num_envs != 1:
        return env
    dummy = _sb3_class(_DUMMY_VEC_ENV_MODULE, "DummyVecEnv")
    if dummy is None or not isinstance(env, dummy):
        return env
    return env.envs[0]


def check_box(name: str, space) -> gym.spaces.Box:
    if not isinstance(space, gym.spaces.Box):
        raise ValueError(f"{name} must be a gymnasium.spaces.Box, got {type(space).__name__}")
    if len(space.shape) != 1:
        raise ValueError(f"{name} must be 1-D, got shape {space.shape}")
    return space


#: what the agents take as an action space, for the error of any other
SUPPORTED_ACTION_SPACES = (f"a 1-D gymnasium.spaces.Box (bounded) or Discrete(n) with "
                           f"{MIN_DISCRETE_ACTIONS} <= n <= {MAX_DISCRETE_ACTIONS}")


def check_action_space(space):
    """``space`` if the agents take it (a 1-D Box, or Discrete(n) with 2 <= n <= 64), else ``ValueError``.

    The message names what is supported: MultiDiscrete, MultiBinary, Dict,
    Tuple and the rest are refused.
    """
    if isinstance(space, gym.spaces.Discrete):
        n = int(space.n)
        if not MIN_DISCRETE_ACTIONS <= n <= MAX_DISCRETE_ACTIONS:
            raise ValueError(f"action_space Discrete({n}) is not supported: the softmax actor takes Discrete(n) "
                             f"with {MIN_DISCRETE_ACTIONS} <= n <= {MAX_DISCRETE_ACTIONS}")
        return space
    if not isinstance(space, gym.spaces.Box):
        raise ValueError(f"action_space {type(space).__name__} is not supported: the agents take "
                         f"{SUPPORTED_ACTION_SPACES}, got {space!r}")
    return check_box("action_space", space)


def check_spaces_match(env, observation_space: gym.spaces.Box, action_space) -> None:
    """Raise ``ValueError`` unless ``env``'s spaces equal the agent's (SB3's ``check_for_correct_spaces``).

    Equal means what ``gymnasium.spaces.Box.__eq__`` checks: same class,
    shape and dtype, and bounds equal up to ``numpy.allclose``.
    """
    for kind, agent_space, env_space in (("observation", observation_space, env.observation_space),
                                         ("action", action_space, env.action_space)):
        difference = space_difference(agent_space, env_space)
        if difference:
            shown = f"the agent's {format_space(agent_space)}, the env's {format_space(env_space)}"
            note = f"; {MAX_NOTE}" if _shows_max(agent_space) or _shows_max(env_space) else ""
            raise ValueError(
                f"{kind} spaces do not match: {shown} ({difference}{note}); an agent can only "
                f"continue on an env with its own spaces")


def space_difference(expected, got) -> str:
    """How space ``got`` differs from ``expected`` (a Box or a Discrete; ``""`` if it does not)."""
    if isinstance(expected, gym.spaces.Discrete):
        if not isinstance(got, gym.spaces.Discrete):
            return f"the env's space is a {type(got).__name__}, not a Discrete"
        if (int(got.n), int(got.start)) != (int(expected.n), int(expected.start)):
            return f"Discrete(n={int(got.n)}, start={int(got.start)}) != Discrete(n={int(expected.n)}, start={int(expected.start)})"
        return ""
    if not isinstance(got, gym.spaces.Box):
        return f"the env's space is a {type(got).__name__}, not a Box"
    if got.shape != expected.shape:
        return f"shape {got.shape} != {expected.shape}"
    if got.dtype != expected.dtype:
        return f"dtype {got.dtype} != {expected.dtype}"
    for name in ("low", "high"):
        want, have = getattr(expected, name), getattr(got, name)
        if not np.allclose(want, have):
            where = np.flatnonzero(~np.isclose(want, have))
            return (f"{name} differs at index {', '.join(map(str, where[:SHOWN].tolist()))}"
                    f"{', ...' if where.size > SHOWN else ''}: the env's {_numbers(have.ravel()[where])}, "
                    f"the agent's {_numbers(want.ravel()[where])}")
    return ""


#: how many numbers of a bound a message shows
SHOWN = 8


#: the largest float32, Gymnasium's "unbounded" in a float32 Box (CartPole's velocities)
_F32_MAX = float(np.finfo(np.float32).max)
#: what a message says after it showed ``max``
MAX_NOTE = "max = float32's largest, 3.4e+38"


def _number(x: float) -> str:
    """A bound as a person reads it: ``inf``, ``-4.8``, ``-max`` (float32's largest); 7 digits."""
    if abs(x) == _F32_MAX:
        return "max" if x > 0 else "-max"
    return f"{x:.7g}"


def _numbers(values) -> str:
    """A list of bounds, the first :data:`SHOWN` of them; one value if they are all equal."""
    flat = np.asarray(values, dtype=np.float64).ravel()
    if flat.size > 1 and np.all(flat == flat[0]):
        return f"{_number(flat[0])} (all {flat.size})"
    more = f", ... ({flat.size} values)" if flat.size > SHOWN else ""
    return f"[{', '.join(_number(x) for x in flat[:SHOWN])}{more}]"


def _shows_max(space) -> bool:
    """Whether :func:`format_space` writes ``max`` for a bound of ``space``."""
    return isinstance(space, gym.spaces.Box) and bool(
        np.any(np.abs(np.concatenate([space.low.ravel(), space.high.ravel()]).astype(np.float64)) == _F32_MAX))


def format_space(space) -> str:
    """A Box as a person reads it: ``Box(low=[-4.8, -inf], high=[4.8, inf], shape (2,), float32)``."""
    if not isinstance(space, gym.spaces.Box):
        return repr(space)
    return (f"Box(low={_numbers(space.low)}, high={_numbers(space.high)}, shape {space.shape}, "
            f"{space.dtype})")
