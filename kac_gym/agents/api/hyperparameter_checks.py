"""The checks of an agent's hyperparameters: one-line ``ValueError`` messages naming the argument at fault.

The constructor's values (numbers in their ranges, choices, the CMAC input
ranges ``obs_low`` / ``obs_high``), the options a model file saved before
they existed (:func:`if_missing`) and the keys a model file may name
(:func:`unknown_hyperparameters`). The other subjects have their own
modules: the env and its spaces :mod:`~kac_gym.agents.api.env_checks`, the
observations and rewards of ``learn()`` :mod:`~kac_gym.agents.api.observation_checks`,
the learned parameter arrays :mod:`~kac_gym.agents.api.parameter_checks`,
every size and its cap :mod:`kac_gym.agents.limits`.
"""

from __future__ import annotations

import math
import numbers

import numpy as np

__all__ = ["check_choice", "check_float", "if_missing", "resolve_ranges", "unknown_hyperparameters"]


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


def check_choice(name: str, value, choices) -> str:
    if value not in choices:
        raise ValueError(f"{name} must be one of {list(choices)}, got {value!r}")
    return value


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


def unknown_hyperparameters(cls, hyperparameters: dict) -> list[str]:
    """The keys of ``hyperparameters`` that are not keyword arguments of the agent class ``cls``.

    A model file's hyperparameters may only name the agent class' own
    arguments (``load()`` refuses others). Missing optional ones (options
    added after the file was saved) take the class' defaults, as the
    constructor would give them.
    """
    import inspect

    from kac_gym.agents.api.generic_preset import ADAPTATION_DEFAULTS, DISCRETE_DEFAULTS

    known: set[str] = set()
    for klass in cls.__mro__:
        init = klass.__dict__.get("__init__")
        if init is not None:
            known |= set(inspect.signature(init).parameters)
    known |= set(getattr(cls, "_own_hyperparameters", ())) | set(ADAPTATION_DEFAULTS) | set(DISCRETE_DEFAULTS)
    known -= {"self", "env", "seed", "verbose", "tensorboard_log", "own"}
    return sorted(str(key) for key in hyperparameters if key not in known)
