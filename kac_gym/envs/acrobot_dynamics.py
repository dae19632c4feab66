"""Acrobot dynamics: one decision step (dt = 0.2 s) of Sutton & Barto's "book" acrobot.

Source of the equations: Sutton & Barto, *Reinforcement Learning: An
Introduction* (1998), section 11.3 (after Spong 1995 / DeJong & Spong 1994),
as implemented by Gymnasium ``Acrobot-v1``
(``gymnasium/envs/classic_control/acrobot.py``, from RLPy), in the corrected
form of ``docs/physics.md``::

    d1     = m1 lc1^2 + m2 (l1^2 + lc2^2 + 2 l1 lc2 cos(t2)) + I1 + I2
    d2     = m2 (lc2^2 + l1 lc2 cos(t2)) + I2
    phi2   = m2 lc2 g cos(t1 + t2 - pi/2)
    phi1   = -m2 l1 lc2 dt2^2 sin(t2) - 2 m2 l1 lc2 dt2 dt1 sin(t2) + (m1 lc1 + m2 l1) g cos(t1 - pi/2) + phi2
    ddt2   = (tau + d2 / d1 phi1 - m2 l1 lc2 dt1^2 sin(t2) - phi2) / (m2 lc2^2 + I2 - d2^2 / d1)
    ddt1   = -(d2 ddt2 + phi1) / d1

(Wang & Zhao 2014 print eq. (21) without the minus sign of ``ddt1`` and with
``(m1 lc1 + m1 l1)`` for ``(m1 lc1 + m2 l1)``.) ``t1`` is the angle of link 1
from hanging straight down, ``t2`` the angle of link 2 relative to link 1.

Integration over one decision step ``dt`` (``params[P_INTEGRATOR]``):

- ``INTEGRATOR_RK4`` (default): one classical Runge-Kutta step over
  ``[0, dt]``, with Gymnasium's ``rk4`` operation order (the state is
  augmented with the torque, whose derivative is 0)::

      k1 = f(y);  k2 = f(y + dt/2 k1);  k3 = f(y + dt/2 k2);  k4 = f(y + dt k3)
      y  = y + dt / 6 (k1 + 2 k2 + 2 k3 + k4)

- ``INTEGRATOR_EULER4``: four explicit-Euler steps of ``h = dt / 4 = 0.05 s``,
  ``y = y + h f(y)`` (positions advance with the old velocities).
- ``INTEGRATOR_SEMI_EULER4``: four semi-implicit (symplectic) Euler steps of
  ``h = 0.05 s``: velocities first, clipped, then positions with the new
  velocities::

      dq = clip(dq + h ddq(q, dq), -max_vel, max_vel);  q = q + h dq

  the scheme of Sutton's own simulator (a copy of his Macintosh Common Lisp
  acrobot, ``world-transition``: four sub-steps of ``delta-t / 4`` with
  ``delta-t = 0.2 s``, each ``q-dot += h q-acc``, bound, ``q += h q-dot``;
  Sutton & Barto, Figure 11.5: "a time step of 0.05 seconds ... actions
  chosen after every four time steps") and of the RL-Glue / RL-Library
  acrobot (Adam White, Brian Tanner). Sutton's code also tests the goal
  after every sub-step; here it is tested after the 0.2 s step. Explicit
  Euler pumps energy into an undamped pendulum (``|1 + i h w| > 1``), the
  semi-implicit scheme keeps its energy error bounded (see
  :mod:`kac_gym.envs.acrobot_energy`).

After integration: goal test (``GOAL_THETA1``: ``|t1| >= pi`` on the
unwrapped angle, Wang & Zhao's goal), then angles wrapped to ``[-pi, pi]``
and velocities clipped to ``[-4 pi, 4 pi]`` and ``[-9 pi, 9 pi]``, then goal
test ``GOAL_TIP`` (``-cos(t1) - cos(t1 + t2) > 1``, Sutton & Barto /
Gymnasium) on the wrapped state. Reward +100 on the goal step (terminal),
-1 otherwise (Wang & Zhao eq. (23)).

Every square is computed as ``pow(v, 2.0)`` with the exponent read from
``params[P_SQUARE_EXPONENT]`` at run time: Gymnasium's ``v**2`` on NumPy
scalars calls libm ``pow``, which on glibc differs from ``v * v`` in the last
bit for about 0.1 % of arguments, and LLVM folds ``pow(v, 2.0)`` with a
constant exponent into ``v * v``. Keeping the exponent a run-time value keeps
the state sequence bit-for-bit identical to Gymnasium's.
"""

from __future__ import annotations

import math

import numpy as np

from kac_gym.jit import kernel

GOAL_THETA1, GOAL_TIP = 0, 1
GOAL_MODES = {"theta1": GOAL_THETA1, "tip": GOAL_TIP}
INTEGRATOR_RK4, INTEGRATOR_EULER4, INTEGRATOR_SEMI_EULER4 = 0, 1, 2
INTEGRATOR_MODES = {"rk4": INTEGRATOR_RK4, "euler4": INTEGRATOR_EULER4, "semi_euler4": INTEGRATOR_SEMI_EULER4}

# Indices into the float64 params array.
(
    P_LINK_LENGTH_1,  # l1 [m]
    P_LINK_LENGTH_2,  # l2 [m] (used only for rendering and the tip height)
    P_LINK_MASS_1,  # m1 [kg]
    P_LINK_MASS_2,  # m2 [kg]
    P_LINK_COM_POS_1,  # lc1, joint to centre of mass of link 1 [m]
    P_LINK_COM_POS_2,  # lc2 [m]
    P_LINK_MOI_1,  # I1, moment of inertia of link 1 [kg m^2]
    P_LINK_MOI_2,  # I2 [kg m^2]
    P_GRAVITY,  # g [m/s^2]
    P_DT,  # decision step [s]
    P_MAX_TORQUE,  # torque for action 1.0 [N m]
    P_MAX_VEL_1,  # |dtheta1| clip [rad/s]
    P_MAX_VEL_2,  # |dtheta2| clip [rad/s]
    P_GOAL,  # one of GOAL_*
    P_INTEGRATOR,  # one of INTEGRATOR_*
    P_SQUARE_EXPONENT,  # always 2.0, see the module docstring
) = range(16)
N_PARAMS = 16


def _mode(value: str | int, modes: dict[str, int], name: str) -> int:
    if isinstance(value, str) and value in modes:
        return modes[value]
    if not isinstance(value, str) and value in modes.values():
        return int(value)
    raise ValueError(f"{name} must be one of {sorted(modes)}, got {value!r}")


def make_acrobot_params(
    *,
    link_length_1: float = 1.0,
    link_length_2: float = 1.0,
    link_mass_1: float = 1.0,
    link_mass_2: float = 1.0,
    link_com_pos_1: float = 0.5,
    link_com_pos_2: float = 0.5,
    link_moi_1: float = 1.0,
    link_moi_2: float = 1.0,
    gravity: float = 9.8,
    dt: float = 0.2,
    max_torque: float = 1.0,
    max_vel_1: float = 4 * math.pi,
    max_vel_2: float = 9 * math.pi,
    goal: str | int = "theta1",
    integrator: str | int = "rk4",
) -> np.ndarray:
    """Return the float64[N_PARAMS] array that :func:`acrobot_step` reads.

    ``goal`` / ``integrator`` are names of ``GOAL_MODES`` / ``INTEGRATOR_MODES``
    or the matching integers. Defaults are the book's and Gymnasium's.
    """
    params = np.empty(N_PARAMS, dtype=np.float64)
    params[P_LINK_LENGTH_1] = link_length_1
    params[P_LINK_LENGTH_2] = link_length_2
    params[P_LINK_MASS_1] = link_mass_1
    params[P_LINK_MASS_2] = link_mass_2
    params[P_LINK_COM_POS_1] = link_com_pos_1
    params[P_LINK_COM_POS_2] = link_com_pos_2
    params[P_LINK_MOI_1] = link_moi_1
    params[P_LINK_MOI_2] = link_moi_2
    params[P_GRAVITY] = gravity
    params[P_DT] = dt
    params[P_MAX_TORQUE] = max_torque
    params[P_MAX_VEL_1] = max_vel_1
    params[P_MAX_VEL_2] = max_vel_2
    params[P_GOAL] = _mode(goal, GOAL_MODES, "goal")
    params[P_INTEGRATOR] = _mode(integrator, INTEGRATOR_MODES, "integrator")
    params[P_SQUARE_EXPONENT] = 2.0
    return params


@kernel
def _dsdt(theta1, theta2, dtheta1, dtheta2, torque, params):
    """Book equations of motion (module docstring): (dt1, dt2, ddt1, ddt2).

    Written in Gymnasium's ``AcrobotEnv._dsdt`` operation order; ``sq(v)`` is
    ``pow(v, 2.0)`` like Gymnasium's ``v**2``.
    """
    two = params[P_SQUARE_EXPONENT]
    m1 = params[P_LINK_MASS_1]
    m2 = params[P_LINK_MASS_2]
    l1 = params[P_LINK_LENGTH_1]
    lc1 = params[P_LINK_COM_POS_1]
    lc2 = params[P_LINK_COM_POS_2]
    I1 = params[P_LINK_MOI_1]
    I2 = params[P_LINK_MOI_2]
    g = params[P_GRAVITY]
    half_pi = math.pi / 2.0
    sin_theta2 = math.sin(theta2)
    cos_theta2 = math.cos(theta2)
    # d1 = m1 lc1^2 + m2 (l1^2 + lc2^2 + 2 l1 lc2 cos(t2)) + I1 + I2
    d1 = m1 * math.pow(lc1, two) + m2 * (math.pow(l1, two) + math.pow(lc2, two) + 2.0 * l1 * lc2 * cos_theta2) + I1 + I2
    # d2 = m2 (lc2^2 + l1 lc2 cos(t2)) + I2
    d2 = m2 * (math.pow(lc2, two) + l1 * lc2 * cos_theta2) + I2
    # phi2 = m2 lc2 g cos(t1 + t2 - pi/2)
    phi2 = m2 * lc2 * g * math.cos(theta1 + theta2 - half_pi)
    # phi1 = -m2 l1 lc2 dt2^2 sin(t2) - 2 m2 l1 lc2 dt2 dt1 sin(t2) + (m1 lc1 + m2 l1) g cos(t1 - pi/2) + phi2
    phi1 = (
        -m2 * l1 * lc2 * math.pow(dtheta2, two) * sin_theta2
        - 2.0 * m2 * l1 * lc2 * dtheta2 * dtheta1 * sin_theta2
        + (m1 * lc1 + m2 * l1) * g * math.cos(theta1 - half_pi)
        + phi2
    )
    # ddt2 = (tau + d2 / d1 phi1 - m2 l1 lc2 dt1^2 sin(t2) - phi2) / (m2 lc2^2 + I2 - d2^2 / d1)
    ddtheta2 = (torque + d2 / d1 * phi1 - m2 * l1 * lc2 * math.pow(dtheta1, two) * sin_theta2 - phi2) / (
        m2 * math.pow(lc2, two) + I2 - math.pow(d2, two) / d1
    )
    # ddt1 = -(d2 ddt2 + phi1) / d1
    ddtheta1 = -(d2 * ddtheta2 + phi1) / d1
    return dtheta1, dtheta2, ddtheta1, ddtheta2


#: beyond this many periods from [m, M], ``_wrap`` reduces with ``fmod`` first (O(1))
_WRAP_LOOP_PERIODS = 8.0


@kernel
def _wrap(x, m, big_m):
    """Gymnasium's ``wrap`` (add / subtract (M - m) until m <= x <= M), in O(1).

    Within ``_WRAP_LOOP_PERIODS`` periods of [m, M] (every value the dynamics
    produce) it is Gymnasium's loop, bit for bit; farther out (a state set to
    1e12) ``fmod`` brings x into [m, M) first, so the loop runs at most once.
    NaN and +-inf give NaN (the step then ends the episode).
    """
    diff = big_m - m
    if not (x - m <= _WRAP_LOOP_PERIODS * diff and big_m - x <= _WRAP_LOOP_PERIODS * diff):
        x = m + np.fmod(x - m, diff)  # in (m - diff, M); NaN for NaN and +-inf
        if x < m:
            x = x + diff
    while x > big_m:
        x = x - diff
    while x < m:
        x = x + diff
    return x


@kernel
def _bound(x, m, big_m):
    """Gymnasium's ``bound``: min(max(x, m), M)."""
    if m > x:
        x = m
    if x > big_m:
        x = big_m
    return x


@kernel
def acrobot_step(state, action, params):
    """Advance ``state = [theta1, theta2, dtheta1, dtheta2]`` (float64[4]) in place by ``dt``.

    ``action`` is a float already clipped to [-1, 1]; the torque on joint 2
    is ``tau = max_torque * action``, held for the whole step. Integrates
    with RK4 or 4 x Euler (module docstring), tests the goal, wraps the
    angles and clips the velocities (``"semi_euler4"`` also after every
    sub-step). Returns ``(reward, terminated)``: ``(100.0, True)`` on the
    goal step, ``(-1.0, True)`` when the new state is not finite (never a
    goal), else ``(-1.0, False)`` (eq. (23)).
    No allocation: the RK4 stages are local scalars.
    """
    y0 = state[0]
    y1 = state[1]
    y2 = state[2]
    y3 = state[3]
    torque = params[P_MAX_TORQUE] * action
    dt = params[P_DT]

    if int(params[P_INTEGRATOR]) == INTEGRATOR_RK4:
        dt2 = dt / 2.0
        # k1 = f(y)
        a0, a1, a2, a3 = _dsdt(y0, y1, y2, y3, torque, params)
        # k2 = f(y + dt/2 k1)
        b0, b1, b2, b3 = _dsdt(y0 + dt2 * a0, y1 + dt2 * a1, y2 + dt2 * a2, y3 + dt2 * a3, torque, params)
        # k3 = f(y + dt/2 k2)
        c0, c1, c2, c3 = _dsdt(y0 + dt2 * b0, y1 + dt2 * b1, y2 + dt2 * b2, y3 + dt2 * b3, torque, params)
        # k4 = f(y + dt k3)
        e0, e1, e2, e3 = _dsdt(y0 + dt * c0, y1 + dt * c1, y2 + dt * c2, y3 + dt * c3, torque, params)
        # y = y + dt / 6 (k1 + 2 k2 + 2 k3 + k4)
        h = dt / 6.0
        y0 = y0 + h * (a0 + 2.0 * b0 + 2.0 * c0 + e0)
        y1 = y1 + h * (a1 + 2.0 * b1 + 2.0 * c1 + e1)
        y2 = y2 + h * (a2 + 2.0 * b2 + 2.0 * c2 + e2)
        y3 = y3 + h * (a3 + 2.0 * b3 + 2.0 * c3 + e3)
    elif int(params[P_INTEGRATOR]) == INTEGRATOR_EULER4:
        h = dt / 4.0
        for _ in range(4):
            # y = y + dt/4 f(y)
            a0, a1, a2, a3 = _dsdt(y0, y1, y2, y3, torque, params)
            y0 = y0 + h * a0
            y1 = y1 + h * a1
            y2 = y2 + h * a2
            y3 = y3 + h * a3
    else:  # INTEGRATOR_SEMI_EULER4
        h = dt / 4.0
        for _ in range(4):
            # dq = clip(dq + h ddq, -max_vel, max_vel);  q = q + h dq (the new dq)
            _, _, a2, a3 = _dsdt(y0, y1, y2, y3, torque, params)
            y2 = _bound(y2 + h * a2, -params[P_MAX_VEL_1], params[P_MAX_VEL_1])
            y3 = _bound(y3 + h * a3, -params[P_MAX_VEL_2], params[P_MAX_VEL_2])
            y0 = y0 + h * y2
            y1 = y1 + h * y3

    # Wang & Zhao's goal |theta1| >= pi, on the angle before wrapping
    reached = int(params[P_GOAL]) == GOAL_THETA1 and abs(y0) >= math.pi

    y0 = _wrap(y0, -math.pi, math.pi)
    y1 = _wrap(y1, -math.pi, math.pi)
    y2 = _bound(y2, -params[P_MAX_VEL_1], params[P_MAX_VEL_1])
    y3 = _bound(y3, -params[P_MAX_VEL_2], params[P_MAX_VEL_2])
    state[0] = y0
    state[1] = y1
    state[2] = y2
    state[3] = y3
    if not (math.isfinite(y0) and math.isfinite(y1) and math.isfinite(y2) and math.isfinite(y3)):
        return -1.0, True  # a non-finite state ends the episode (never a goal)

    if int(params[P_GOAL]) == GOAL_TIP:
        # tip above the line: -cos(t1) - cos(t1 + t2) > 1
        reached = -math.cos(y0) - math.cos(y1 + y0) > 1.0
    if reached:
        return 100.0, True
    return -1.0, False


def _dsdt_reference(s: np.ndarray, params: np.ndarray) -> np.ndarray:
    """Derivative of the torque-augmented state ``[t1, t2, dt1, dt2, tau]`` (book equations)."""
    m1, m2 = params[P_LINK_MASS_1], params[P_LINK_MASS_2]
    l1, lc1, lc2 = params[P_LINK_LENGTH_1], params[P_LINK_COM_POS_1], params[P_LINK_COM_POS_2]
    I1, I2, g = params[P_LINK_MOI_1], params[P_LINK_MOI_2], params[P_GRAVITY]
    theta1, theta2, dtheta1, dtheta2, tau = s
    d1 = m1 * lc1**2 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * np.cos(theta2)) + I1 + I2
    d2 = m2 * (lc2**2 + l1 * lc2 * np.cos(theta2)) + I2
    phi2 = m2 * lc2 * g * np.cos(theta1 + theta2 - np.pi / 2.0)
    phi1 = (
        -m2 * l1 * lc2 * dtheta2**2 * np.sin(theta2)
        - 2 * m2 * l1 * lc2 * dtheta2 * dtheta1 * np.sin(theta2)
        + (m1 * lc1 + m2 * l1) * g * np.cos(theta1 - np.pi / 2)
        + phi2
    )
    ddtheta2 = (tau + d2 / d1 * phi1 - m2 * l1 * lc2 * dtheta1**2 * np.sin(theta2) - phi2) / (
        m2 * lc2**2 + I2 - d2**2 / d1
    )
    ddtheta1 = -(d2 * ddtheta2 + phi1) / d1
    return np.array([dtheta1, dtheta2, ddtheta1, ddtheta2, 0.0])


def _wrap_reference(x: float, m: float, big_m: float) -> float:
    diff = big_m - m
    far = _WRAP_LOOP_PERIODS * diff
    if not (x - m <= far and big_m - x <= far):  # far out of range, or NaN / inf
        x = m + math.fmod(x - m, diff) if math.isfinite(x) else math.nan
        if x < m:
            x = x + diff
    while x > big_m:
        x = x - diff
    while x < m:
        x = x + diff
    return x


def acrobot_step_reference(state: np.ndarray, action: float, params: np.ndarray) -> tuple[float, bool]:
    """Readable NumPy twin of :func:`acrobot_step` (same contract, same results)."""
    dt = params[P_DT]
    y = np.append(np.asarray(state, dtype=np.float64), params[P_MAX_TORQUE] * action)
    if int(params[P_INTEGRATOR]) == INTEGRATOR_RK4:
        k1 = _dsdt_reference(y, params)
        k2 = _dsdt_reference(y + dt / 2.0 * k1, params)
        k3 = _dsdt_reference(y + dt / 2.0 * k2, params)
        k4 = _dsdt_reference(y + dt * k3, params)
        y = y + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    elif int(params[P_INTEGRATOR]) == INTEGRATOR_EULER4:
        for _ in range(4):
            y = y + dt / 4.0 * _dsdt_reference(y, params)
    else:  # semi-implicit Euler: velocities first (clipped), then positions with the new velocities
        h = dt / 4.0
        max_vel = np.array([params[P_MAX_VEL_1], params[P_MAX_VEL_2]])
        for _ in range(4):
            acc = _dsdt_reference(y, params)[2:4]
            y[2:4] = np.clip(y[2:4] + h * acc, -max_vel, max_vel)
            y[0:2] = y[0:2] + h * y[2:4]
    theta1, theta2, dtheta1, dtheta2 = y[:4]
    goal = int(params[P_GOAL])
    reached = goal == GOAL_THETA1 and abs(theta1) >= np.pi
    state[0] = _wrap_reference(theta1, -np.pi, np.pi)
    state[1] = _wrap_reference(theta2, -np.pi, np.pi)
    state[2] = min(max(dtheta1, -params[P_MAX_VEL_1]), params[P_MAX_VEL_1])
    state[3] = min(max(dtheta2, -params[P_MAX_VEL_2]), params[P_MAX_VEL_2])
    if not np.all(np.isfinite(state)):
        return -1.0, True
    if goal == GOAL_TIP:
        reached = bool(-np.cos(state[0]) - np.cos(state[1] + state[0]) > 1.0)
    return (100.0 if reached else -1.0), bool(reached)
