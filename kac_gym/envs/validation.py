"""Input checks shared by the kac_gym environments: actions, reset bounds, constants, states.

Each raises ``ValueError`` naming the value at fault, so no NaN, infinity
or non-number reaches the compiled dynamics.
"""

from __future__ import annotations

import math
import numbers

import numpy as np


def _real_array(value) -> np.ndarray | None:
    """``value`` as an array if it is real and numeric (int / float kinds), else None."""
    if isinstance(value, (bool, np.bool_)):
        return None
    if not isinstance(value, (np.ndarray, numbers.Real, list, tuple)):
        return None  # str, bytes, complex, datetime, None, ...
    try:
        array = np.asarray(value)
    except (TypeError, ValueError, OverflowError):
        return None
    if array.dtype.kind not in "fiu":  # bool, complex, object (huge ints), str, datetime
        return None
    return array


def _finite_real(value) -> float | None:
    """``float(value)`` if ``value`` is a real number (not a bool) and finite, else None.

    Python ints too large for a float (``10**400``) are not finite here.
    """
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        return None
    try:
        value = float(value)
    except OverflowError:
        return None
    return value if math.isfinite(value) else None


def validate_action(action, low: float = -1.0, high: float = 1.0) -> float:
    """Return ``clip(float64(action), low, high)`` as a Python float.

    Accepts a real number of size one, of shape ``(1,)`` or ``()``: a float32
    array from the action space, a float64 or integer array, a NumPy or
    Python int / float. Raises ``ValueError`` for other shapes, for what is
    not a real number (str, bytes, bool, complex, datetime, object arrays),
    NaN and infinity; values outside ``[low, high]`` are clipped.
    """
    if isinstance(action, np.ndarray) and action.shape == (1,) and action.dtype.kind in "fiu":
        value = float(action[0])  # fast path: what the action space samples
    else:
        array = _real_array(action)
        if array is None:
            raise ValueError(f"action must be a real number or a real array of shape (1,), got {action!r}")
        if array.shape not in ((1,), ()):
            raise ValueError(f"action must have shape (1,), got shape {array.shape}: {action!r}")
        value = float(array.reshape(()))
    if not math.isfinite(value):
        raise ValueError(f"action must be finite, got {value!r}")
    return min(max(value, low), high)


def check_positive_finite(name: str, value) -> float:
    """Return ``float(value)`` if it is a real, finite number > 0; else raise ``ValueError`` naming ``name``.

    Used for the env arguments that are physical bounds (``max_torque``,
    ``force_mag``): bools, strings, NaN, infinities, zero and negative values
    are refused.
    """
    number = _finite_real(value)
    if number is None or not number > 0.0:
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    return number


def reset_bounds(options: dict | None, default_low: float, default_high: float,
                 observation_space=None) -> tuple[float, float]:
    """Gymnasium's ``maybe_parse_reset_bounds`` plus: both bounds are finite real numbers in range.

    The envs draw every state variable from ``uniform(low, high)``, so with
    ``observation_space`` given both bounds must lie within
    ``[-b, b]``, ``b`` the smallest bound of the space (cart-pole:
    ``2 theta_threshold``, 10 degrees = 0.1745 rad by default; acrobot: pi):
    the first observation is always inside the space, and a start beyond a
    failure threshold fails at the first step. Larger bounds would start
    outside the space (``1e300`` gives an infinite float32 observation; the
    acrobot's unwrapped angle of ``1e12`` "reached the goal" after one step).

    Raises ``ValueError`` (Gymnasium's own error for ``low > high``; ours for
    NaN, infinity, non-numbers, which NumPy's ``uniform`` would reject with
    ``OverflowError`` or accept as NaN, and bounds out of that range).
    """
    from gymnasium.envs.classic_control import utils

    if options is not None and not isinstance(options, dict):
        raise ValueError(f"options must be a dict or None, got {options!r}")
    limit = None if observation_space is None else reset_limit(observation_space)
    for key in ("low", "high"):
        value = None if options is None else options.get(key)
        if value is None:
            continue
        if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
            raise ValueError(f"reset option {key!r} must be a real number, got {value!r}")
        if _finite_real(value) is None:
            raise ValueError(f"reset option {key!r} must be finite, got {value!r}")
        if limit is not None and abs(float(value)) > limit:
            raise ValueError(f"reset option {key!r} must be within +-{limit:.6g} (every state variable is "
                             f"drawn from uniform(low, high), and {limit:.6g} is the smallest bound of the "
                             f"observation space), got {value!r}")
    low, high = utils.maybe_parse_reset_bounds(options, default_low, default_high)
    return float(low), float(high)


def reset_limit(observation_space) -> float:
    """The largest ``|low|``, ``|high|`` of a reset: the smallest bound of the observation space."""
    return float(np.min(np.minimum(-observation_space.low.astype(np.float64),
                                   observation_space.high.astype(np.float64))))


#: attribute -> (lowest allowed, low bound open) of the cart-pole's physical constants
CARTPOLE_CONSTANTS = {
    "gravity": (-math.inf, False), "masscart": (0.0, True), "masspole": (0.0, True),
    "length": (0.0, True), "force_mag": (0.0, True), "tau": (0.0, True),
    "mu_c": (0.0, False), "mu_p": (0.0, False),
    "x_threshold": (0.0, True), "theta_threshold_radians": (0.0, True),
}

#: the same for the acrobot
ACROBOT_CONSTANTS = {
    "dt": (0.0, True), "link_length_1": (0.0, True), "link_length_2": (0.0, True),
    "link_mass_1": (0.0, True), "link_mass_2": (0.0, True),
    "link_com_pos_1": (0.0, False), "link_com_pos_2": (0.0, False),
    "link_moi_1": (0.0, True), "link_moi_2": (0.0, True), "gravity": (-math.inf, False),
    "max_torque": (0.0, True), "max_vel_1": (0.0, True), "max_vel_2": (0.0, True),
}


def validate_constants(env, rules: dict[str, tuple[float, bool]]) -> None:
    """Each attribute of ``env`` named in ``rules`` is a finite real number above its bound.

    ``rules[name] = (lowest, open)``: the value must be ``> lowest`` (open)
    or ``>= lowest``. Called at every ``reset``, so edited attributes
    (``env.unwrapped.masspole = -1``) fail there, not as NaN steps later.
    """
    for name, (lowest, low_open) in rules.items():
        value = getattr(env, name)
        number = _finite_real(value)
        if number is None or not (number > lowest if low_open else number >= lowest):
            relation = ">" if low_open else ">="
            bound = "a finite number" if lowest == -math.inf else f"a finite number {relation} {lowest}"
            raise ValueError(f"{type(env).__name__}.{name} must be {bound}, got {value!r}")


def check_finite_state(state: np.ndarray, after_step: bool = False) -> None:
    """``state`` (or the observation of it) is finite, else ``ValueError`` (no silent NaN).

    Fast path: ``isfinite(sum(state))`` (NaN and infinities make the sum non-finite);
    only a sum that overflows, of huge finite values, needs the elementwise test.
    """
    if math.isfinite(state.sum()) or np.isfinite(state).all():
        return
    if after_step:
        raise ValueError(f"the dynamics produced a state that is not finite in float32 "
                         f"({state.tolist()}); check the env's constants and state")
    raise ValueError(f"the env state is not finite ({state.tolist()}); set a finite "
                     f"env.unwrapped.state or call reset()")
