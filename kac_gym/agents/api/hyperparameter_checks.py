"""The agents' input checks: one-line ``ValueError`` messages naming the argument at fault."""

from __future__ import annotations

import math
import numbers

import gymnasium as gym
import numpy as np

from kac_gym.agents.limits import MAX_DISCRETE_ACTIONS, MAX_TIMESTEPS, MIN_DISCRETE_ACTIONS, check_int

__all__ = ["check_action_space", "check_box", "check_choice", "check_float", "check_timesteps", "finite_observation",
           "if_missing", "resolve_ranges"]


def if_missing(h: dict, name: str, default):
    """``h[name]``, or ``default`` if it is missing or None (a model file saved before the option).

    Only a missing value takes the default: a wrong-typed value that happens to
    be falsy (``{}``, ``''``, ``0``, ``[]``) is returned as it is, for the
    caller's type check to refuse.
    """
    value = h.get(name)
    return default if value is None else value


def check_float(name: str, value, low: float, high: float, low_open: bool, high_open: bool = False) -> float:
    try:
        finite = not isinstance(value, bool) and isinstance(value, numbers.Real) and math.isfinite(value)
    except OverflowError:  # an int too large for a float
        finite = False
    if not finite:
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    value = float(value)
    bad_low = value <= low if low_open else value < low
    bad_high = value >= high if high_open else value > high
    if bad_low or bad_high:
        lo, hi = "(" if low_open else "[", ")" if high_open else "]"
        raise ValueError(f"{name} must be in {lo}{low}, {high}{hi}, got {value!r}")
    return value


def check_timesteps(name: str, value) -> int:
    """A step count >= 0: an integer, or an integral float as SB3 users write it (``1e5``)."""
    if isinstance(value, numbers.Real) and not isinstance(value, (bool, numbers.Integral)):
        if not (math.isfinite(value) and float(value).is_integer()):
            raise ValueError(f"{name} must be a whole number of steps, got {value!r}")
        value = int(value)
    return check_int(name, value, minimum=0, maximum=MAX_TIMESTEPS)


def check_choice(name: str, value, choices) -> str:
    if value not in choices:
        raise ValueError(f"{name} must be one of {list(choices)}, got {value!r}")
    return value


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


def resolve_ranges(obs_space, low, high, n):
    """The CMAC input ranges: ``obs_low`` / ``obs_high`` as given, else the observation space's (finite) bounds."""
    if low is None:
        low = obs_space.low
    if high is None:
        high = obs_space.high
    low = np.asarray(low, dtype=np.float64)
    high = np.asarray(high, dtype=np.float64)
    for name, arr in (("obs_low", low), ("obs_high", high)):
        if arr.shape != (n,):
            raise ValueError(f"{name} must have one value per observation dimension ({n}), got shape {arr.shape}")
        # Gymnasium spaces often write "unbounded" as +-float32 max
        if not np.all(np.isfinite(arr)) or np.any(np.abs(arr) >= np.finfo(np.float32).max):
            raise ValueError(
                f"{name} is not finite ({arr.tolist()}): the observation space is unbounded, so pass "
                f"explicit CMAC input ranges obs_low=[...] and obs_high=[...] ({n} values each)")
    if not np.all(low < high):
        raise ValueError(f"obs_low must be < obs_high elementwise, got {low.tolist()} and {high.tolist()}")
    return [float(x) for x in low], [float(x) for x in high]


def finite_observation(obs) -> np.ndarray:
    """``obs`` as float64, or ``ValueError`` if it is not finite (learn() never trains on NaN).

    The test is ``isfinite(sum(obs))`` (a NaN or an infinity makes the sum
    non-finite; a float64 sum of float32 values can not overflow), a single
    cheap reduction: it runs once per ``learn()`` step.
    """
    obs64 = np.asarray(obs, dtype=np.float64)
    if not math.isfinite(obs64.sum()) and not np.isfinite(obs64).all():
        raise ValueError(f"the env returned a non-finite observation {obs64.tolist()}; "
                         f"learning stopped (check the env's dynamics and constants)")
    return obs64
