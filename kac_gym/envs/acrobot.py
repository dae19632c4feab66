"""KACAcrobot-v0: the acrobot swing-up task of Wang & Zhao (IJCNN 2014), section IV.B.

Dynamics: Sutton & Barto's "book" acrobot (as Gymnasium ``Acrobot-v1``), in
the corrected form of ``docs/physics.md`` (see
:mod:`kac_gym.envs.acrobot_dynamics`), integrated over one decision step of
0.2 s by four semi-implicit Euler sub-steps of 0.05 s (the default, the
book's time step), Gymnasium's RK4 step (bit for bit) or four explicit Euler
sub-steps. The step itself is the numba kernel
:func:`~kac_gym.envs.acrobot_dynamics.acrobot_step`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from gymnasium import spaces

from kac_gym.envs.acrobot_dynamics import GOAL_MODES, INTEGRATOR_MODES, acrobot_step, make_acrobot_params
from kac_gym.envs.kernel_env import KernelEnv
from kac_gym.envs.acrobot_start import check_goal_free_bounds
from kac_gym.envs.validation import ACROBOT_CONSTANTS, check_positive_finite, reset_bounds, validate_constants


class KACAcrobotEnv(KernelEnv):
    """
    ## Description

    The acrobot of Sutton & Barto's book, as used by Wang & Zhao (2014) to
    test the Kalman filter-based actor-critic (KAC): two links hang from a
    fixed pivot; only the joint between them is actuated, with a continuous
    torque. Starting at rest hanging down, the task is to swing link 1 over
    the top (``|theta1| >= pi``, the paper's goal) or, with ``goal="tip"``,
    to raise the tip above the line one link length over the pivot (the
    book's and Gymnasium's goal).

    Book dynamics (m1 = m2 = 1 kg, l1 = l2 = 1 m, lc1 = lc2 = 0.5 m,
    I1 = I2 = 1 kg m^2, g = 9.8 m/s^2)::

        d1     = m1 lc1^2 + m2 (l1^2 + lc2^2 + 2 l1 lc2 cos(t2)) + I1 + I2
        d2     = m2 (lc2^2 + l1 lc2 cos(t2)) + I2
        phi2   = m2 lc2 g cos(t1 + t2 - pi/2)
        phi1   = -m2 l1 lc2 dt2^2 sin(t2) - 2 m2 l1 lc2 dt2 dt1 sin(t2) + (m1 lc1 + m2 l1) g cos(t1 - pi/2) + phi2
        ddt2   = (tau + d2 / d1 phi1 - m2 l1 lc2 dt1^2 sin(t2) - phi2) / (m2 lc2^2 + I2 - d2^2 / d1)
        ddt1   = -(d2 ddt2 + phi1) / d1

    One action every ``dt = 0.2 s``, held constant over the step, integrated
    by one RK4 step over [0, dt] as Gymnasium does (``integrator="rk4"``;
    identical state sequence to ``Acrobot-v1`` from the same state), or by four
    sub-steps of 0.05 s, the book's time step (Sutton & Barto, Figure 11.5):
    explicit Euler (``integrator="euler4"``) or semi-implicit Euler,
    velocities first, then positions with the new velocities
    (``integrator="semi_euler4"``, the RL-Glue acrobot's scheme).

    ## Action Space

    ``Box(-1, 1, (1,), float32)``: the torque on joint 2 is
    ``tau = max_torque * clip(a, -1, 1)``, ``max_torque = 1.0 N m`` by default (the book's)
    (an argument; see "Differences from the paper"). A float64
    action is accepted and cast; a NaN or infinite action, or one of the wrong
    shape, raises ``ValueError``.

    ## Observation Space

    ``Box(float32, shape (4,))``, the state itself (Wang & Zhao eq. (22)):

    | Num | Observation                          | Min             | Max            | Unit  |
    |-----|--------------------------------------|-----------------|----------------|-------|
    | 0   | theta1, link 1 from hanging down     | -pi             | pi             | rad   |
    | 1   | theta2, link 2 relative to link 1    | -pi             | pi             | rad   |
    | 2   | dtheta1, angular velocity of link 1  | -4 pi (-12.566) | 4 pi (12.566)  | rad/s |
    | 3   | dtheta2, angular velocity of joint 2 | -9 pi (-28.274) | 9 pi (28.274)  | rad/s |

    Angles are wrapped to [-pi, pi], velocities clipped, after every step.

    ## Rewards

    +100 on the step that reaches the goal, -1 on every other step
    (Wang & Zhao eq. (23)).

    ## Starting State

    At rest hanging straight down, ``[0, 0, 0, 0]`` ("from the stable
    equilibrium"); no randomness is drawn. ``reset(options={"low": l,
    "high": h})`` adds ``uniform(l, h)`` noise to each of the four variables
    (scalars; a missing bound is 0; ``l > h`` raises ``ValueError``; each
    bound must lie within +-pi, the angles' range, so the first observation
    is inside the observation space; bounds that allow a start at the goal,
    or one step from it whatever the action, raise ``ValueError``:
    :mod:`kac_gym.envs.acrobot_start`). The
    internal state ``env.unwrapped.state`` (float64, observation layout) may be
    set before ``step``.

    ## Episode End

    1. Termination (goal), tested after each 0.2 s step:
       ``goal="theta1"`` (default): ``|theta1| >= pi`` on the integrated
       angle before it is wrapped, i.e. link 1 reaches or passes upright;
       ``goal="tip"``: ``-cos(theta1) - cos(theta1 + theta2) > 1`` on the
       wrapped state (Gymnasium's test).
    2. Truncation: 300 steps (60 s), the paper's trial length, through the
       ``TimeLimit`` wrapper of ``gymnasium.make("KACAcrobot-v0")``.

    ## Arguments

    | Parameter     | Type          | Default    | Description                                           |
    |---------------|---------------|------------|-------------------------------------------------------|
    | `goal`        | **str**       | `"theta1"` | `"theta1"` (paper) or `"tip"` (book / Gymnasium)       |
    | `integrator`  | **str**       | `"semi_euler4"` | `"semi_euler4"` (semi-implicit Euler, 4 x 0.05 s, RL-Glue's), `"rk4"` (Gymnasium) or `"euler4"` (explicit Euler, 4 x 0.05 s) |
    | `max_torque`  | **float**     | `1.0`      | torque bound, N m: ``tau = max_torque * clip(a, -1, 1)`` (finite, > 0) |
    | `render_mode` | **str, None** | `None`     | `"human"` or `"rgb_array"` (needs `kac-gym[render]`)  |

    ```python
    >>> import gymnasium as gym
    >>> import kac_gym  # registers the environments
    >>> env = gym.make("KACAcrobot-v0", goal="tip", integrator="rk4", max_torque=1.0)
    >>> obs, info = env.reset(seed=0)
    ```

    The physical constants are plain attributes (``link_length_1``,
    ``link_mass_1``, ``link_com_pos_1``, ``link_moi_1``, ... ``gravity``,
    ``dt``, ``max_torque``, ``max_vel_1``, ``max_vel_2``); the compiled step
    reads them from ``self.params``, which is rebuilt on every ``reset()``.

    ## Differences from the paper

    - Eq. (21) as printed misses the minus sign in
      ``theta1_acc = -(d2 theta2_acc + phi1) / d1`` (without it the hanging
      position would be unstable) and writes ``(m1 lc1 + m1 l1)`` for
      ``(m1 lc1 + m2 l1)`` in ``phi1``; the book's equations are used.
    - The integration scheme and the torque bound are not given in the paper.
      The defaults are the book's acrobot: semi-implicit Euler over 4 x 0.05 s
      (``integrator="semi_euler4"``, the scheme of Sutton's own simulator)
      and ``max_torque=1.0`` N m, with the paper's goal ``|theta1| >= pi``.
      There neither the frozen initial policy nor uniform random torques
      reach the goal. Explicit Euler (``"euler4"``) pumps energy into the
      unforced acrobot, so that even the frozen policy reaches the goal in
      99.7% of trials; torque bounds >= 3 N m let uniform random torques
      reach it in >= 21% (``benchmarks/REPLICATION.md``).
      ``goal="tip", integrator="rk4", max_torque=1.0`` is Gymnasium's
      ``Acrobot-v1`` with a continuous torque.
    - The goal ``|theta1| >= pi`` can never hold for a wrapped angle, so it is
      tested on the angle before wrapping.
    - Velocities are clipped once per 0.2 s step with ``"rk4"`` and
      ``"euler4"``, after every 0.05 s sub-step with ``"semi_euler4"``.

    ## Version History

    * v0: Initial version (before the first release the defaults were
      ``integrator="rk4"``, ``max_torque=1.0``, then ``"semi_euler4"``,
      ``max_torque=2.5``).

    ## References

    - X. Wang, D. Zhao (2014). A Kalman filter-based actor-critic learning
      approach. IJCNN 2014, pp. 3657-3662. doi:10.1109/IJCNN.2014.6889527
    - R. S. Sutton, A. G. Barto (1998). Reinforcement Learning: An
      Introduction, section 11.3. MIT Press.
    - R. S. Sutton (1996). Generalization in reinforcement learning:
      successful examples using sparse coarse coding. NIPS 8.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 15}
    _step_kernel = staticmethod(acrobot_step)
    _window = (500, 500, "KACAcrobot-v0")

    def __init__(self, goal: str = "theta1", integrator: str = "semi_euler4", max_torque: float = 1.0,
                 render_mode: str | None = None):
        if goal not in GOAL_MODES:
            raise ValueError(f"goal must be one of {sorted(GOAL_MODES)}, got {goal!r}")
        if integrator not in INTEGRATOR_MODES:
            raise ValueError(f"integrator must be one of {sorted(INTEGRATOR_MODES)}, got {integrator!r}")
        max_torque = check_positive_finite("max_torque", max_torque)
        self._init_render(render_mode)

        self.goal = goal
        self.integrator = integrator
        self.dt = 0.2  # [s] time between decisions
        self.link_length_1 = 1.0  # [m]
        self.link_length_2 = 1.0  # [m]
        self.link_mass_1 = 1.0  # [kg]
        self.link_mass_2 = 1.0  # [kg]
        self.link_com_pos_1 = 0.5  # [m] joint 1 to the centre of mass of link 1
        self.link_com_pos_2 = 0.5  # [m] joint 2 to the centre of mass of link 2
        self.link_moi_1 = 1.0  # [kg m^2] moment of inertia of link 1
        self.link_moi_2 = 1.0  # [kg m^2] moment of inertia of link 2
        self.gravity = 9.8  # [m/s^2]
        self.max_torque = max_torque  # [N m] torque for action +1 (the bound of |tau|)
        self.max_vel_1 = 4 * math.pi  # [rad/s]
        self.max_vel_2 = 9 * math.pi  # [rad/s]
        self.params = self._make_params()

        high = np.array([math.pi, math.pi, self.max_vel_1, self.max_vel_2], dtype=np.float32)
        self.observation_space = spaces.Box(-high, high, dtype=np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)

    def _make_params(self) -> np.ndarray:
        return make_acrobot_params(
            link_length_1=self.link_length_1,
            link_length_2=self.link_length_2,
            link_mass_1=self.link_mass_1,
            link_mass_2=self.link_mass_2,
            link_com_pos_1=self.link_com_pos_1,
            link_com_pos_2=self.link_com_pos_2,
            link_moi_1=self.link_moi_1,
            link_moi_2=self.link_moi_2,
            gravity=self.gravity,
            dt=self.dt,
            max_torque=self.max_torque,
            max_vel_1=self.max_vel_1,
            max_vel_2=self.max_vel_2,
            goal=self.goal,
            integrator=self.integrator,
        )

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        validate_constants(self, ACROBOT_CONSTANTS)
        self.params = self._make_params()
        self.state = np.zeros(4, dtype=np.float64)
        if options is not None and ("low" in options or "high" in options):
            low, high = reset_bounds(options, 0.0, 0.0, self.observation_space)
            check_goal_free_bounds(self.params, low, high)
            self.state = self.state + self.np_random.uniform(low=low, high=high, size=(4,))
        return self._after_reset()

    def _draw(self, pygame, surface, state: np.ndarray) -> None:
        from kac_gym.envs.rendering import draw_acrobot

        draw_acrobot(pygame, surface, state, link_length_1=self.link_length_1,
                     link_length_2=self.link_length_2, goal=self.goal)
