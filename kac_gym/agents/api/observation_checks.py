"""The checks ``learn()`` runs on what the env returns at every step: observation and reward.

The compiled feature kernels (:mod:`kac_gym.agents.cmac`) index the CMAC's
arrays (``low``, ``high``, ``offsets``, one entry per input) with the
observation's own length, without bounds checks. So every observation that
reaches them must have the observation space's shape: a longer one would
read and write outside the arrays (a segfault or silent garbage), a shorter
one would train on a truncated input. These checks are what makes the
kernels safe for every input the Python side accepts.

Observation, per step (a tuple comparison, a dtype test and one reduction):

- the shape equals the observation space's shape (``ValueError`` otherwise,
  naming both shapes; the usual cause is an ``ObservationWrapper`` that does
  not update ``observation_space``);
- the dtype is a real number kind (float, signed or unsigned int). The
  space's exact dtype is not required (a float64 observation of a float32
  Box is accepted, as SB3 accepts it); complex, bool, object and string
  arrays are refused, so no imaginary part is dropped with only a warning;
- the values are finite (``isfinite(sum(obs))``, one cheap reduction; the
  elementwise test only when the sum overflows). Finite values outside the
  space's bounds are accepted: the CMAC clips every input to its range.

Reward, per step: a real number that is finite (``ValueError`` at the step
that produced it, so NaN never reaches the weights). A finite but huge
reward is accepted; if it drives the weights to inf / NaN, ``learn()``
warns (``RuntimeWarning``) at its end, as for any divergence.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["checked_observation", "checked_reward"]


def checked_observation(obs, shape: tuple[int, ...], source: str = "the env") -> np.ndarray:
    """``obs`` as float64 after the shape, dtype and finiteness checks above, or ``ValueError``.

    ``shape`` is the observation space's shape; ``source`` names where the
    observation came from in the error message.
    """
    array = obs if isinstance(obs, np.ndarray) else _as_array(obs, source)
    if array.shape != shape:
        raise ValueError(
            f"{source} returned an observation of shape {array.shape}, but the observation space has "
            f"shape {shape}; learning stopped (an ObservationWrapper must also set observation_space)")
    if array.dtype.kind not in "fiu":
        raise ValueError(f"{source} returned an observation of dtype {array.dtype}; learning needs real "
                         f"numbers (float or int), as the observation space's {shape} Box holds")
    obs64 = array.astype(np.float64, copy=False)
    if not math.isfinite(obs64.sum()) and not np.isfinite(obs64).all():
        raise ValueError(f"{source} returned a non-finite observation {obs64.tolist()}; "
                         f"learning stopped (check the env's dynamics and constants)")
    return obs64


def _as_array(obs, source: str) -> np.ndarray:
    try:
        return np.asarray(obs)
    except (TypeError, ValueError) as exc:  # ragged lists
        raise ValueError(f"{source} returned an observation that is not an array: {obs!r}") from exc


def checked_reward(reward, step: int, source: str = "the env") -> float:
    """``float(reward)`` if it is a finite real number, else ``ValueError`` naming the step.

    Accepted: Python / NumPy floats, ints and bools, and real arrays of one
    element; refused: strings, None, complex numbers, arrays of several values.

    ``step`` is the agent's step count (``num_timesteps``) of the step that
    returned the reward.
    """
    if isinstance(reward, (float, int, np.floating, np.integer, np.bool_)):  # int includes bool
        value = float(reward)
    elif isinstance(reward, np.ndarray) and reward.size == 1 and reward.dtype.kind in "fiub":
        value = float(reward.reshape(()))
    else:  # str, None, complex, arrays of several values
        raise ValueError(f"{source} returned a reward that is not a real number, {reward!r}, at step {step}")
    if not math.isfinite(value):
        raise ValueError(f"{source} returned a non-finite reward {value!r} at step {step}; learning stopped "
                         f"before it reached the weights (check the env's reward)")
    return value
