"""KACCartPole-v0: the cart-pole balancing task of Wang & Zhao (IJCNN 2014), section IV.A.

Dynamics: Barto, Sutton & Anderson (1983) with cart and pole friction, in the
corrected form of ``docs/physics.md`` (see :mod:`kac_gym.envs.cartpole_dynamics`),
Florian's (2007) friction model, or Gymnasium ``CartPole-v1``'s frictionless
equations (bit for bit). The step itself is the numba kernel
:func:`~kac_gym.envs.cartpole_dynamics.cartpole_step`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from gymnasium import spaces

from kac_gym.envs.cartpole_dynamics import FRICTION_MODES, REWARD_MODES, cartpole_step, make_cartpole_params
from kac_gym.envs.kernel_env import KernelEnv
from kac_gym.envs.validation import CARTPOLE_CONSTANTS, check_positive_finite, reset_bounds, validate_constants


class KACCartPoleEnv(KernelEnv):
    """
    ## Description

    The cart-pole balancing problem of Barto, Sutton & Anderson (1983), as
    used by Wang & Zhao (2014) to test the Kalman filter-based actor-critic
    (KAC): a pole is hinged on a cart that moves on a bounded track; a
    continuous horizontal force on the cart must keep the pole within
    +-5 degrees of upright and the cart within +-2.4 m. Unlike Gymnasium's
    ``CartPole-v1`` the force is continuous, the track and hinge have
    friction, the angle limit is 5 degrees, and the reward is a failure signal.

    Dynamics (``friction="barto1983"``, explicit Euler, ``tau = 0.02 s``)::

        theta_acc = [ g sin(th) + cos(th) ((-F - m l th_dot^2 sin(th) + mu_c sgn(x_dot)) / (m_c + m))
                      - mu_p th_dot / (m l) ] / [ l (4/3 - m cos^2(th) / (m_c + m)) ]
        x_acc     = [ F + m l (th_dot^2 sin(th) - theta_acc cos(th)) - mu_c sgn(x_dot) ] / (m_c + m)

    ``friction="florian"`` uses Florian's (2007) friction model instead: cart
    friction ``mu_c N_c sgn(N_c x_dot)`` proportional to the normal force
    ``N_c = (m_c + m) g - m l (theta_acc sin(th) + th_dot^2 cos(th))``
    (first computed assuming ``N_c > 0``, recomputed once if ``N_c < 0``;
    ``mu_c`` is then a dimensionless coefficient, so the same value 0.0005
    gives a friction force about 10.8 times larger than ``"barto1983"``'s).
    The closed form solves the Newton-Euler equations of cart and pole
    exactly; it is written out in :mod:`kac_gym.envs.cartpole_dynamics`.
    ``friction="none"`` is Gymnasium ``CartPole-v1``'s frictionless step,
    with the same floating-point operation order. ``sgn(0) = 0``.

    ## Action Space

    ``Box(-1, 1, (1,), float32)``: the force on the cart is
    ``F = force_mag * clip(a, -1, 1)`` newtons, ``force_mag = 10 N`` by default
    (the bound of the discrete two-force task of Barto et al.; the paper's
    actor states none; ``gym.make("KACCartPole-v0", force_mag=...)``); positive
    pushes towards +x. A float64 action is accepted and cast; a NaN or
    infinite action, or one of the wrong shape, raises ``ValueError``.

    ## Observation Space

    ``Box(float32, shape (4,))``:

    | Num | Observation           | Min                      | Max                    | Unit  |
    |-----|-----------------------|--------------------------|------------------------|-------|
    | 0   | Cart position x       | -2 x_threshold (-4.8)    | 2 x_threshold (4.8)    | m     |
    | 1   | Cart velocity x_dot   | -3.4e38 (unbounded)      | 3.4e38 (unbounded)     | m/s   |
    | 2   | Pole angle theta      | -2 theta_threshold (-10°)| 2 theta_threshold (10°)| rad   |
    | 3   | Pole angular velocity | -3.4e38 (unbounded)      | 3.4e38 (unbounded)     | rad/s |

    theta is measured from upright, positive when the pole leans towards +x.
    The position and angle bounds are twice the failure thresholds (as in
    Gymnasium) so that a failing observation is still inside the space. The
    velocities are unbounded; their bound is the largest float32 rather than
    infinity only because Gymnasium's env checker warns about infinite bounds.
    Do not use these bounds as tile-coding ranges.

    ## Rewards

    ``reward="failure"`` (default, Wang & Zhao eq. (20)): 0 for every step
    that stays within bounds, -1 on the failure step; the return of an
    episode is -1 if it fails, 0 if it is truncated.

    ``reward="survival"``: +1 for every step, the failure step included, as
    Gymnasium's ``CartPole-v1``; the return is the episode's length, 12000
    for an episode balanced to the time limit. Registered as
    ``KACCartPoleSurvival-v0`` with ``reward_threshold=12000`` (every
    evaluation episode balanced for the paper's 240 s: its success), the
    value ``EvalCallback`` / ``StopTrainingOnRewardThreshold`` can take from
    ``env.spec.reward_threshold``. ``KACCartPole-v0`` has no threshold, as
    Gymnasium's spec holds one per registration and its return is 0 for a
    success. The reward is part of the dynamics kernel, so the compiled
    ``learn_trials`` loop learns from the same reward as ``learn``.

    The agents' cart-pole presets were chosen with the failure reward, and
    learn far worse from the survival reward (KAC: 2 of 20 seeds balance
    within 1000 trials, against 18 of 20). Train on ``KACCartPole-v0`` and
    evaluate on ``KACCartPoleSurvival-v0``, e.g. as ``EvalCallback``'s
    ``eval_env`` with ``StopTrainingOnRewardThreshold(reward_threshold=
    eval_env.spec.reward_threshold)``.

    ## Starting State

    Each of the four state variables uniform in ``(-0.05, 0.05)``, as
    Gymnasium's cart-pole (the paper's "randomly initialized between [0, 0.5]"
    can not be meant literally: 0.5 rad is far outside the +-5 degree bound).
    ``reset(options={"low": l, "high": h})`` draws from ``uniform(l, h)``
    instead (scalars; ``l > h`` raises ``ValueError``; each bound must lie within
    +-2 theta_threshold, 0.1745 rad by default, the smallest bound of the
    observation space, so the first observation is inside the space and a
    start beyond a threshold fails at the first step). The internal state
    ``env.unwrapped.state`` (float64, observation layout) may be set before
    ``step``.

    ## Episode End

    1. Termination (failure): ``|theta| > theta_threshold_deg`` (5°) or
       ``|x| > x_threshold`` (2.4 m), Wang & Zhao eq. (19).
    2. Truncation: 12000 steps (240 s), the paper's success length, through
       the ``TimeLimit`` wrapper of ``gymnasium.make("KACCartPole-v0")``.

    ## Arguments

    | Parameter             | Type          | Default       | Description                                           |
    |-----------------------|---------------|---------------|-------------------------------------------------------|
    | `friction`            | **str**       | `"barto1983"` | `"barto1983"`, `"florian"` or `"none"` (see above)    |
    | `theta_threshold_deg` | **float**     | `5.0`         | failure angle, degrees                                |
    | `x_threshold`         | **float**     | `2.4`         | failure cart position, metres                         |
    | `force_mag`           | **float**     | `10.0`        | force bound, newtons: ``F = force_mag * clip(a, -1, 1)`` (finite, > 0) |
    | `reward`              | **str**       | `"failure"`   | `"failure"` (0 / -1, the paper's) or `"survival"` (+1 a step) |
    | `render_mode`         | **str, None** | `None`        | `"human"` or `"rgb_array"` (needs `kac-gym[render]`)  |

    ```python
    >>> import gymnasium as gym
    >>> import kac_gym  # registers the environments
    >>> env = gym.make("KACCartPole-v0", friction="florian")
    >>> obs, info = env.reset(seed=0)
    ```

    The physical constants are plain attributes (``gravity``, ``masscart``,
    ``masspole``, ``length``, ``force_mag``, ``tau``, ``mu_c``, ``mu_p``); the
    compiled step reads them from ``self.params``, which is rebuilt on every
    ``reset()``, so a change takes effect at the next reset.

    ## Differences from the paper

    - Eq. (18) as printed drops the ``/(m_c + m)`` of the force term in
      ``theta_acc`` and flips the sign of the ``mu_c sgn(x_dot)`` term; this
      environment implements the correct Barto et al. (1983) form above.
    - The start state "randomly initialized between [0, 0.5]" is impossible
      with a 5 degree failure angle; starts are uniform in (-0.05, 0.05).
    - The observation is in Gymnasium's order ``[x, x_dot, theta, theta_dot]``.

    ## Version History

    * v0: Initial version.

    ## References

    - X. Wang, D. Zhao (2014). A Kalman filter-based actor-critic learning
      approach. IJCNN 2014, pp. 3657-3662. doi:10.1109/IJCNN.2014.6889527
    - A. G. Barto, R. S. Sutton, C. W. Anderson (1983). Neuronlike adaptive
      elements that can solve difficult learning control problems. IEEE Trans.
      Systems, Man, and Cybernetics 13(5), 834-846.
    - R. V. Florian (2007). Correct equations for the dynamics of the
      cart-pole system. Center for Cognitive and Neural Studies (Coneural),
      Romania.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 50}
    _step_kernel = staticmethod(cartpole_step)
    _window = (600, 400, "KACCartPole-v0")

    def __init__(
        self,
        friction: str = "barto1983",
        theta_threshold_deg: float = 5.0,
        x_threshold: float = 2.4,
        force_mag: float = 10.0,
        render_mode: str | None = None,
        reward: str = "failure",
    ):
        if friction not in FRICTION_MODES:
            raise ValueError(f"friction must be one of {sorted(FRICTION_MODES)}, got {friction!r}")
        if not isinstance(reward, str) or reward not in REWARD_MODES:
            raise ValueError(f"reward must be one of {sorted(REWARD_MODES)}, got {reward!r}")
        for name, value in (("theta_threshold_deg", theta_threshold_deg), ("x_threshold", x_threshold)):
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a positive finite number, got {value!r}")
        force_mag = check_positive_finite("force_mag", force_mag)
        self._init_render(render_mode)

        self.friction = friction
        self.reward = reward
        self.gravity = 9.8  # [m/s^2], downwards
        self.masscart = 1.0  # [kg]
        self.masspole = 0.1  # [kg]
        self.length = 0.5  # [m] half the pole's length (pivot to centre of mass)
        self.force_mag = force_mag  # [N] force for action +1 (the bound of |F|)
        self.tau = 0.02  # [s] time between state updates (explicit Euler)
        self.mu_c = 0.0005  # cart-track friction: [N] ("barto1983"), coefficient ("florian")
        self.mu_p = 0.000002  # [N m s] pole-hinge friction
        self.theta_threshold_deg = float(theta_threshold_deg)  # [deg]
        # same expression as Gymnasium (12 * 2 * math.pi / 360), so the bound is bit-identical
        self.theta_threshold_radians = theta_threshold_deg * 2 * math.pi / 360  # [rad]
        self.x_threshold = float(x_threshold)  # [m]
        self.params = self._make_params()

        # velocities are unbounded; the largest float32 stands for infinity (an infinite
        # bound makes Gymnasium's env checker warn)
        unbounded = np.finfo(np.float32).max
        high = np.array(
            [2 * self.x_threshold, unbounded, 2 * self.theta_threshold_radians, unbounded],
            dtype=np.float32,
        )
        self.observation_space = spaces.Box(-high, high, dtype=np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)

    def _make_params(self) -> np.ndarray:
        return make_cartpole_params(
            gravity=self.gravity,
            masscart=self.masscart,
            masspole=self.masspole,
            length=self.length,
            force_mag=self.force_mag,
            tau=self.tau,
            mu_c=self.mu_c,
            mu_p=self.mu_p,
            friction=self.friction,
            x_threshold=self.x_threshold,
            theta_threshold_radians=self.theta_threshold_radians,
            reward=self.reward,
        )

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        low, high = reset_bounds(options, -0.05, 0.05, self.observation_space)
        validate_constants(self, CARTPOLE_CONSTANTS)
        self.params = self._make_params()
        self.state = self.np_random.uniform(low=low, high=high, size=(4,))
        return self._after_reset()

    def _draw(self, pygame, surface, state: np.ndarray) -> None:
        from kac_gym.envs.rendering import draw_cartpole

        draw_cartpole(pygame, surface, state, x_threshold=self.x_threshold, half_length=self.length)
