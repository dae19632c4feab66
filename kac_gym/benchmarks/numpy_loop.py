"""KAC on the cart-pole in plain Python + NumPy: the yardstick row of ``kac-bench throughput``.

The same maths as the compiled loop, one step at a time through the readable
``*_reference`` twins of the kernels (env dynamics, CMAC, Kalman critic,
actor), with no numba. It is slow on purpose: its steps per second measure
the speed of the machine at the time of the run, a rough yardstick for
comparing runs on a shared machine whose speed drifts (it tracks the drift
only in part: the README's throughput section). Not bit for
bit equal to the compiled loop (the dense critic reference agrees to
rounding), and not used for any result.
"""

from __future__ import annotations

import numpy as np

from kac_gym.agents.kernels.actor import actor_update_reference, exploration_sigma_reference, linear_output_reference
from kac_gym.agents.kernels.cmac import cmac_active_cells_pair_reference
from kac_gym.agents.kernels.kalman_critic import kalman_td_update_reference
from kac_gym.envs.cartpole_dynamics import cartpole_step_reference


def run_numpy_kac(steps: int, seed: int = 0, max_steps: int = 12000) -> int:
    """Train KAC (cart-pole preset) for ``steps`` env steps in plain Python + NumPy; returns the trials run.

    Trials start from uniform(-0.05, 0.05) per variable, as the env's reset,
    and end at a failure or after ``max_steps`` steps.
    """
    from kac_gym.agents import KACAgent
    from kac_gym.envs import KACCartPoleEnv

    env = KACCartPoleEnv()
    agent = KACAgent(env, seed=seed)  # the preset, the CMACs, w, v and P0 = beta I
    h = agent.hyperparameters
    a, c = agent.actor_cmac, agent.critic_cmac
    w, v, P = agent.w.copy(), agent.v.copy(), agent.P.copy()
    rng = np.random.default_rng(seed)
    params = env.params
    idx_a, idx_c = np.empty(c.C, dtype=np.int64), np.empty(c.C, dtype=np.int64)
    next_a, next_c = np.empty(c.C, dtype=np.int64), np.empty(c.C, dtype=np.int64)
    done_steps = trials = 0
    while done_steps < steps:
        state = rng.uniform(-0.05, 0.05, size=4)
        obs = state.astype(np.float32).astype(np.float64)
        cmac_active_cells_pair_reference(obs, c.low, c.high, c.offsets, c.M, a.N, c.N, c.mode, 0, 0, idx_a, idx_c)
        trials += 1
        for t in range(max_steps):
            a_mean = linear_output_reference(w, idx_a)  # (10)
            sigma = exploration_sigma_reference(linear_output_reference(v, idx_c), h["k1"], h["k2"])  # (12)
            std = np.sqrt(sigma) if h["sigma_reading"] == "variance" else sigma
            a_noisy = a_mean + std * rng.standard_normal()  # (11)
            action = float(np.float32(np.clip(a_noisy * h["action_scale"], -1.0, 1.0)))
            reward, terminated = cartpole_step_reference(state, action, params)
            obs = state.astype(np.float32).astype(np.float64)
            cmac_active_cells_pair_reference(obs, c.low, c.high, c.offsets, c.M, a.N, c.N, c.mode, 0, 0,
                                             next_a, next_c)
            delta = kalman_td_update_reference(v, P, idx_c, next_c, reward, h["gamma"], terminated, None)  # (4)-(9)
            actor_update_reference(w, idx_a, delta, a_noisy, a_mean, sigma, h["alpha"])  # (13)
            idx_a[:], idx_c[:] = next_a, next_c
            done_steps += 1
            if terminated or done_steps >= steps:
                break
    return trials
