"""Cart-pole dynamics: one explicit-Euler step of Barto, Sutton & Anderson (1983).

Sources of the equations:

- ``FRICTION_NONE``: the frictionless equations of Gymnasium ``CartPole-v1``
  (``gymnasium/envs/classic_control/cartpole.py``, itself from Sutton's
  ``pole.c``), with Gymnasium's exact floating-point operation order, so
  that the state sequence is bit-for-bit identical.
- ``FRICTION_BARTO1983`` (default): Barto, Sutton & Anderson (1983), "Neuronlike
  adaptive elements that can solve difficult learning control problems",
  IEEE Trans. SMC 13(5), with cart-track friction ``mu_c sgn(x_dot)`` (a force)
  and pole-hinge friction ``mu_p theta_dot`` (a torque), in the corrected form
  of ``docs/physics.md`` (Wang & Zhao 2014 print eq. (18) without the
  ``/(m_c + m)`` and with the sign of the ``mu_c`` term flipped)::

      theta_acc = [ g sin(th) + cos(th) ((-F - m l th_dot^2 sin(th) + mu_c sgn(x_dot)) / (m_c + m))
                    - mu_p th_dot / (m l) ] / [ l (4/3 - m cos^2(th) / (m_c + m)) ]
      x_acc     = [ F + m l (th_dot^2 sin(th) - theta_acc cos(th)) - mu_c sgn(x_dot) ] / (m_c + m)

- ``FRICTION_FLORIAN``: R. V. Florian (2007), "Correct equations for the
  dynamics of the cart-pole system", Center for Cognitive and Neural Studies
  (Coneural), Romania: the cart friction is Coulomb friction
  ``mu_c N_c sgn(N_c x_dot)`` proportional to the normal force ``N_c`` of the
  track on the cart (here ``mu_c`` is dimensionless)::

      s         = sgn(N_c x_dot)
      theta_acc = [ g sin(th) + cos(th) ((-F - m l th_dot^2 (sin(th) + mu_c s cos(th))) / (m_c + m) + mu_c g s)
                    - mu_p th_dot / (m l) ] / [ l (4/3 - m cos(th) (cos(th) - mu_c s sin(th)) / (m_c + m)) ]
      N_c       = (m_c + m) g - m l (theta_acc sin(th) + th_dot^2 cos(th))
      x_acc     = [ F + m l (th_dot^2 sin(th) - theta_acc cos(th)) - mu_c N_c s ] / (m_c + m)

  This closed form is the solution of the Newton-Euler equations of cart
  and pole (pole inertia ``m l^2 / 3``) with that friction law; the tests
  check it against a direct linear solve of those equations. Note the
  ``sin(th)`` in the denominator: it comes from the ``theta_acc`` term of
  ``N_c``; without it (``(cos(th) - mu_c s)``) the formula does not solve the
  equations of motion. The printed report was not at hand when this was
  written, so the Newton-Euler test, not a transcription, is the reference.

  ``N_c`` depends on ``theta_acc`` and vice versa. As Florian suggests, the
  step first assumes ``sgn(N_c) = +1`` (the cart presses on the track; true
  in the whole balancing regime, N_c ~ 10.8 N), computes ``theta_acc`` and
  ``N_c``, and if ``N_c < 0`` recomputes ``theta_acc`` and ``N_c`` once with
  ``sgn(N_c) = -1``. ``sgn(0) = 0`` (no friction at exactly zero velocity).

Conventions (all three modes): ``theta`` is the pole angle from upright
(positive clockwise, pole leaning to +x), ``x`` the cart position, ``g =
+9.8``; explicit Euler with step ``tau`` (positions use the old velocities).
A step fails when ``|x| > x_threshold`` or ``|theta| > theta_threshold``.
The reward follows ``params[P_REWARD]``: ``REWARD_FAILURE`` (default) is 0
within bounds and -1 on a failure step (Wang & Zhao eq. (20));
``REWARD_SURVIVAL`` is +1 on every step, the failure step included
(Gymnasium ``CartPole-v1``'s reward).

The compiled kernel :func:`cartpole_step` and its readable twin
:func:`cartpole_step_reference` read their constants from a float64
``params`` array indexed by the ``P_*`` module constants; build it with
:func:`make_cartpole_params`.
"""

from __future__ import annotations

import math

import numpy as np

from kac_gym.jit import kernel

# Friction modes (value of params[P_FRICTION]).
FRICTION_NONE, FRICTION_BARTO1983, FRICTION_FLORIAN = 0, 1, 2
FRICTION_MODES = {
    "none": FRICTION_NONE,
    "barto1983": FRICTION_BARTO1983,
    "florian": FRICTION_FLORIAN,
}

# Reward modes (value of params[P_REWARD]).
REWARD_FAILURE, REWARD_SURVIVAL = 0, 1
REWARD_MODES = {
    "failure": REWARD_FAILURE,
    "survival": REWARD_SURVIVAL,
}

# Indices into the float64 params array.
(
    P_GRAVITY,  # g [m/s^2]
    P_MASSCART,  # m_c [kg]
    P_MASSPOLE,  # m [kg]
    P_LENGTH,  # l, half the pole length [m]
    P_FORCE_MAG,  # force for action 1.0 [N]
    P_TAU,  # Euler step [s]
    P_MU_C,  # cart-track friction (force [N] for barto1983, coefficient for florian)
    P_MU_P,  # pole-hinge friction [N m s]
    P_FRICTION,  # friction mode, one of FRICTION_*
    P_X_THRESHOLD,  # failure when |x| > this [m]
    P_THETA_THRESHOLD,  # failure when |theta| > this [rad]
    P_REWARD,  # reward mode, one of REWARD_*
) = range(12)
N_PARAMS = 12


def make_cartpole_params(
    *,
    gravity: float = 9.8,
    masscart: float = 1.0,
    masspole: float = 0.1,
    length: float = 0.5,
    force_mag: float = 10.0,
    tau: float = 0.02,
    mu_c: float = 0.0005,
    mu_p: float = 0.000002,
    friction: str | int = "barto1983",
    x_threshold: float = 2.4,
    theta_threshold_radians: float = 5.0 * 2 * math.pi / 360,
    reward: str = "failure",
) -> np.ndarray:
    """Return the float64[N_PARAMS] array that :func:`cartpole_step` reads.

    ``friction`` is a name of ``FRICTION_MODES`` or one of the ``FRICTION_*``
    integers. The defaults are the paper's (Wang & Zhao 2014, after Barto et
    al. 1983), with the 5 degree angle threshold; ``reward`` is a name of
    ``REWARD_MODES``.
    """
    if reward not in REWARD_MODES:
        raise ValueError(f"reward must be one of {sorted(REWARD_MODES)}, got {reward!r}")
    if isinstance(friction, str):
        if friction not in FRICTION_MODES:
            raise ValueError(f"friction must be one of {sorted(FRICTION_MODES)}, got {friction!r}")
        mode = FRICTION_MODES[friction]
    elif friction in FRICTION_MODES.values():
        mode = int(friction)
    else:
        raise ValueError(f"friction must be one of {sorted(FRICTION_MODES)}, got {friction!r}")
    params = np.empty(N_PARAMS, dtype=np.float64)
    params[P_GRAVITY] = gravity
    params[P_MASSCART] = masscart
    params[P_MASSPOLE] = masspole
    params[P_LENGTH] = length
    params[P_FORCE_MAG] = force_mag
    params[P_TAU] = tau
    params[P_MU_C] = mu_c
    params[P_MU_P] = mu_p
    params[P_FRICTION] = mode
    params[P_X_THRESHOLD] = x_threshold
    params[P_THETA_THRESHOLD] = theta_threshold_radians
    params[P_REWARD] = REWARD_MODES[reward]
    return params


@kernel
def _sgn(value):
    """sgn(value) in {-1.0, 0.0, 1.0}."""
    if value > 0.0:
        return 1.0
    if value < 0.0:
        return -1.0
    return 0.0


@kernel
def _florian_theta_acc(force, sintheta, costheta, theta_dot, s, params):
    """Florian (2007) eq. (21): theta_acc for s = sgn(N_c x_dot)."""
    g = params[P_GRAVITY]
    m = params[P_MASSPOLE]
    l = params[P_LENGTH]
    mu_c = params[P_MU_C]
    mu_p = params[P_MU_P]
    total_mass = params[P_MASSCART] + m
    # theta_acc = [g sin + cos((-F - m l th_dot^2 (sin + mu_c s cos)) / (m_c + m) + mu_c g s)
    #              - mu_p th_dot / (m l)] / [l (4/3 - m cos (cos - mu_c s sin) / (m_c + m))]
    numerator = (
        g * sintheta
        + costheta
        * ((-force - m * l * (theta_dot * theta_dot) * (sintheta + mu_c * s * costheta)) / total_mass + mu_c * g * s)
        - mu_p * theta_dot / (m * l)
    )
    denominator = l * (4.0 / 3.0 - m * costheta * (costheta - mu_c * s * sintheta) / total_mass)
    return numerator / denominator


@kernel
def cartpole_step(state, action, params):
    """Advance ``state = [x, x_dot, theta, theta_dot]`` (float64[4]) in place by one step.

    ``action`` is a float already clipped to [-1, 1]; the force is
    ``F = force_mag * action``. Accelerations follow the friction mode in
    ``params[P_FRICTION]`` (module docstring), then explicit Euler::

        x += tau x_dot;  x_dot += tau x_acc;  theta += tau theta_dot;  theta_dot += tau theta_acc

    Returns ``(reward, terminated)``: terminated when the new state has
    ``|x| > x_threshold`` or ``|theta| > theta_threshold`` or x or theta is
    NaN (Wang & Zhao eq. (19)); with ``REWARD_FAILURE`` the reward is -1.0
    then, else 0.0 (eq. (20)); with ``REWARD_SURVIVAL`` it is 1.0 always.
    """
    x = state[0]
    x_dot = state[1]
    theta = state[2]
    theta_dot = state[3]

    g = params[P_GRAVITY]
    masspole = params[P_MASSPOLE]
    length = params[P_LENGTH]
    tau = params[P_TAU]
    mode = int(params[P_FRICTION])
    total_mass = masspole + params[P_MASSCART]
    force = params[P_FORCE_MAG] * action
    costheta = math.cos(theta)
    sintheta = math.sin(theta)

    if mode == FRICTION_NONE:
        # Gymnasium CartPole-v1, same operation order (np.square(v) == v * v):
        polemass_length = masspole * length
        temp = (force + polemass_length * (theta_dot * theta_dot) * sintheta) / total_mass
        thetaacc = (g * sintheta - costheta * temp) / (
            length * (4.0 / 3.0 - masspole * (costheta * costheta) / total_mass)
        )
        xacc = temp - polemass_length * thetaacc * costheta / total_mass
    elif mode == FRICTION_BARTO1983:
        mu_c = params[P_MU_C]
        mu_p = params[P_MU_P]
        sgn_x_dot = _sgn(x_dot)
        # theta_acc = [g sin + cos((-F - m l th_dot^2 sin + mu_c sgn(x_dot)) / (m_c + m))
        #              - mu_p th_dot / (m l)] / [l (4/3 - m cos^2 / (m_c + m))]
        thetaacc = (
            g * sintheta
            + costheta * ((-force - masspole * length * (theta_dot * theta_dot) * sintheta + mu_c * sgn_x_dot) / total_mass)
            - mu_p * theta_dot / (masspole * length)
        ) / (length * (4.0 / 3.0 - masspole * (costheta * costheta) / total_mass))
        # x_acc = [F + m l (th_dot^2 sin - theta_acc cos) - mu_c sgn(x_dot)] / (m_c + m)
        xacc = (
            force
            + masspole * length * ((theta_dot * theta_dot) * sintheta - thetaacc * costheta)
            - mu_c * sgn_x_dot
        ) / total_mass
    else:  # FRICTION_FLORIAN
        mu_c = params[P_MU_C]
        sgn_x_dot = _sgn(x_dot)
        # first guess sgn(N_c) = +1, so s = sgn(N_c x_dot) = sgn(x_dot)
        sgn_nc = 1.0
        thetaacc = _florian_theta_acc(force, sintheta, costheta, theta_dot, sgn_nc * sgn_x_dot, params)
        # N_c = (m_c + m) g - m l (theta_acc sin + th_dot^2 cos)
        normal = total_mass * g - masspole * length * (thetaacc * sintheta + (theta_dot * theta_dot) * costheta)
        if normal < 0.0:
            sgn_nc = -1.0
            thetaacc = _florian_theta_acc(force, sintheta, costheta, theta_dot, sgn_nc * sgn_x_dot, params)
            normal = total_mass * g - masspole * length * (thetaacc * sintheta + (theta_dot * theta_dot) * costheta)
        # x_acc = [F + m l (th_dot^2 sin - theta_acc cos) - mu_c N_c sgn(N_c x_dot)] / (m_c + m)
        xacc = (
            force
            + masspole * length * ((theta_dot * theta_dot) * sintheta - thetaacc * costheta)
            - mu_c * normal * (sgn_nc * sgn_x_dot)
        ) / total_mass

    # explicit Euler (Gymnasium's "euler" integrator)
    x = x + tau * x_dot
    x_dot = x_dot + tau * xacc
    theta = theta + tau * theta_dot
    theta_dot = theta_dot + tau * thetaacc
    state[0] = x
    state[1] = x_dot
    state[2] = theta
    state[3] = theta_dot

    x_threshold = params[P_X_THRESHOLD]
    theta_threshold = params[P_THETA_THRESHOLD]
    # written as "not inside" so that a NaN state terminates too
    inside = -x_threshold <= x <= x_threshold and -theta_threshold <= theta <= theta_threshold
    if params[P_REWARD] == REWARD_SURVIVAL:
        return 1.0, not inside
    if not inside:
        return -1.0, True
    return 0.0, False


def _accelerations_reference(state, force, params):
    """(theta_acc, x_acc) of the friction mode in params, written as the equations read."""
    _, x_dot, theta, theta_dot = (float(v) for v in state)
    g = params[P_GRAVITY]
    m_c = params[P_MASSCART]
    m = params[P_MASSPOLE]
    l = params[P_LENGTH]
    mu_c = params[P_MU_C]
    mu_p = params[P_MU_P]
    mode = int(params[P_FRICTION])
    sin, cos = np.sin(theta), np.cos(theta)

    if mode == FRICTION_NONE:
        # Gymnasium CartPole-v1
        temp = (force + m * l * np.square(theta_dot) * sin) / (m + m_c)
        theta_acc = (g * sin - cos * temp) / (l * (4.0 / 3.0 - m * np.square(cos) / (m + m_c)))
        x_acc = temp - m * l * theta_acc * cos / (m + m_c)
        return theta_acc, x_acc

    if mode == FRICTION_BARTO1983:
        friction_c = mu_c * np.sign(x_dot)
        theta_acc = (
            g * sin + cos * ((-force - m * l * np.square(theta_dot) * sin + friction_c) / (m + m_c)) - mu_p * theta_dot / (m * l)
        ) / (l * (4.0 / 3.0 - m * np.square(cos) / (m + m_c)))
        x_acc = (force + m * l * (np.square(theta_dot) * sin - theta_acc * cos) - friction_c) / (m + m_c)
        return theta_acc, x_acc

    def theta_acc_given(s):
        return (
            g * sin
            + cos * ((-force - m * l * np.square(theta_dot) * (sin + mu_c * s * cos)) / (m + m_c) + mu_c * g * s)
            - mu_p * theta_dot / (m * l)
        ) / (l * (4.0 / 3.0 - m * cos * (cos - mu_c * s * sin) / (m + m_c)))

    def normal_force(theta_acc):
        return (m + m_c) * g - m * l * (theta_acc * sin + np.square(theta_dot) * cos)

    sgn_nc = 1.0
    theta_acc = theta_acc_given(sgn_nc * np.sign(x_dot))
    n_c = normal_force(theta_acc)
    if n_c < 0.0:
        sgn_nc = -1.0
        theta_acc = theta_acc_given(sgn_nc * np.sign(x_dot))
        n_c = normal_force(theta_acc)
    x_acc = (force + m * l * (np.square(theta_dot) * sin - theta_acc * cos) - mu_c * n_c * sgn_nc * np.sign(x_dot)) / (m + m_c)
    return theta_acc, x_acc


def cartpole_step_reference(state: np.ndarray, action: float, params: np.ndarray) -> tuple[float, bool]:
    """Readable NumPy twin of :func:`cartpole_step` (same contract, same results)."""
    theta_acc, x_acc = _accelerations_reference(state, params[P_FORCE_MAG] * action, params)
    x, x_dot, theta, theta_dot = (float(v) for v in state)
    tau = params[P_TAU]
    state[:] = (x + tau * x_dot, x_dot + tau * x_acc, theta + tau * theta_dot, theta_dot + tau * theta_acc)
    terminated = not bool(abs(state[0]) <= params[P_X_THRESHOLD] and abs(state[2]) <= params[P_THETA_THRESHOLD])
    if params[P_REWARD] == REWARD_SURVIVAL:
        return 1.0, terminated
    return (-1.0 if terminated else 0.0), terminated
