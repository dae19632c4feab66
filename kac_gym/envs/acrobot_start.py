"""Acrobot start bounds that let a trial begin at the goal are refused.

``reset(options={"low": l, "high": h})`` draws every state variable from
``uniform(l, h)``. Near ``|theta1| = pi`` (the paper's goal) or with the tip
already high (``goal="tip"``), a start can be at the goal, or reach it on the
first step whatever the agent does: with bounds of +-pi, 50 of 1000 random
starts reach ``|theta1| >= pi`` on their first step, and an agent that has
learnt nothing "succeeds" on its first trial.

:func:`check_goal_free_bounds` refuses such bounds: from each start of a
grid of 5 values per state variable over ``[low, high]`` (625 starts, the
box's corners included), neither the start itself nor the state after one
step with torque ``-max``, ``0`` or ``+max`` may satisfy the goal. The
first step's reach is largest at the box's corners (the largest angle and
velocity in one direction), so the grid refuses bounds from the same width
as 5,000 random starts do, or a little narrower. The result is cached per
(dynamics parameters, bounds): ``reset`` runs the test once.
"""

from __future__ import annotations

import functools
import itertools
import math

import numpy as np

from kac_gym.envs.acrobot_dynamics import GOAL_TIP, P_GOAL, acrobot_step

__all__ = ["check_goal_free_bounds", "goal_start"]

#: grid values per state variable
GRID_POINTS = 5
#: the actions of the first step tried from each start
FIRST_ACTIONS = (-1.0, 0.0, 1.0)


def _at_goal(state, params: np.ndarray) -> bool:
    """Whether ``state`` (unwrapped) satisfies the env's goal."""
    if int(params[P_GOAL]) == GOAL_TIP:
        return -math.cos(state[0]) - math.cos(state[0] + state[1]) > 1.0
    return abs(state[0]) >= math.pi


@functools.lru_cache(maxsize=64)
def _goal_start(params: tuple, low: float, high: float) -> tuple | None:
    arr = np.array(params, dtype=np.float64)
    state = np.empty(4)
    for start in itertools.product(np.linspace(low, high, GRID_POINTS), repeat=4):
        if _at_goal(start, arr):
            return start, None
        for action in FIRST_ACTIONS:
            state[:] = start
            reward, terminated = acrobot_step(state, action, arr)
            if terminated and reward > 0.0:
                return start, action
    return None


def goal_start(params: np.ndarray, low: float, high: float) -> tuple | None:
    """A grid start in ``[low, high]^4`` at the goal or one step from it, with that step's action; or None."""
    return _goal_start(tuple(float(x) for x in params), float(low), float(high))


def check_goal_free_bounds(params: np.ndarray, low: float, high: float) -> None:
    """Raise ``ValueError`` if start bounds ``[low, high]`` allow a trial that begins at the goal."""
    found = goal_start(params, low, high)
    if found is None:
        return
    start, action = found
    where = "is at the goal" if action is None else f"reaches the goal on its first step (action {action:g})"
    raise ValueError(
        f"reset bounds low={low!r}, high={high!r} allow a start at the goal: the start "
        f"[{', '.join(f'{x:.4g}' for x in start)}] (theta1, theta2, dtheta1, dtheta2) {where}, so a "
        f"trial could succeed without any learning; narrow the bounds")
