"""The fused training loop: env dynamics kernel + agent kernels in one compiled function.

``run_trials`` runs consecutive trials (episodes) of one of the two built-in
envs with one learning agent, entirely inside numba: no Python, no Gymnasium
wrapper, no allocation per step. It performs exactly the arithmetic of the
Gymnasium path (``BaseAgent.learn``): the observation the agent sees is the
float32 cast of the env state, the exploration noise is drawn from the
agent's own ``numpy.random.Generator`` (numba shares its state) and resets
draw from the env's ``np_random`` in the env's own order. A test checks that
both paths give identical weights.

``run_trials`` is specialized at compile time (:func:`run_trials_kernel`):
one compiled loop per env, critic kind and CMAC address mode, holding only
the kernels that run uses, so that a run compiles (or loads from numba's
disk cache) only what it needs. See docs/ARCHITECTURE.md, "Compile time".
"""

from __future__ import annotations

import functools

import numpy as np
from numba import njit

from kac_gym.agents.actor import actor_update
from kac_gym.agents.agent_step import (
    CRITIC_KALMAN,
    CRITIC_NAMES,
    CRITIC_RLS_TD,
    act,
    critic_update,
    specialized,
)
from kac_gym.agents.cmac import HASHING_MODES, cmac_active_cells_pair, cmac_address_constant
from kac_gym.agents.generic_step import (CRITIC_DIAGONAL_KALMAN_LAMBDA, CRITIC_KALMAN_LAMBDA,
                                         CRITIC_RESIDUAL_TD, GP_Q, GP_TD_RATE, act_generic,
                                         generic_actor_update, scaled_td_error)
from kac_gym.agents.kalman_lambda_critic import (diagonal_kalman_lambda_td_update,
                                                 kalman_lambda_td_update)
from kac_gym.agents.residual_td_critic import residual_td_lambda_update
from kac_gym.envs.acrobot_dynamics import acrobot_step
from kac_gym.envs.cartpole_dynamics import cartpole_step
from kac_gym.jit import kernel

ENV_CARTPOLE = 0
ENV_ACROBOT = 1
ENV_NAMES = {ENV_CARTPOLE: "cartpole", ENV_ACROBOT: "acrobot"}
#: CMAC address modes by the name of their specialization (``cmac.HASHING_MODES``)
MODE_NAMES = {mode: name.replace("-", "_") for name, mode in HASHING_MODES.items()}
#: every critic kind of the loop: the paper's, and those of the generic step
LOOP_CRITIC_NAMES = {**CRITIC_NAMES, CRITIC_KALMAN_LAMBDA: "kalman_lambda",
                     CRITIC_DIAGONAL_KALMAN_LAMBDA: "diagonal_kalman_lambda",
                     CRITIC_RESIDUAL_TD: "residual_td"}
#: the kinds whose ``z`` is an eligibility trace, reset at every trial (as ``learn()`` does)
TRACE_IN_Z = (CRITIC_RLS_TD, 3, CRITIC_RESIDUAL_TD)


@kernel(inline=False)
def _reset(state, env_rng, reset_low, reset_high, draw_reset, cast_reset_float32):
    """Initial state of a trial: uniform(low, high) per variable, or zeros."""
    for i in range(state.shape[0]):
        if draw_reset:
            x = env_rng.uniform(reset_low[i], reset_high[i])
            state[i] = np.float32(x) if cast_reset_float32 else x
        else:
            state[i] = 0.0


@kernel
def _observe(state, obs):
    """The float32 observation the Gymnasium env returns, as float64."""
    for i in range(state.shape[0]):
        obs[i] = np.float64(np.float32(state[i]))


@kernel(inline=False)
def keep_trajectory(traj, traj_actions, traj_buf, act_buf, steps):
    """Copy a finished trial's ``steps + 1`` observations and ``steps`` actions out of the buffers."""
    for t in range(steps + 1):
        for i in range(traj.shape[1]):
            traj[t, i] = traj_buf[t, i]
    for t in range(steps):
        traj_actions[t] = act_buf[t]


def aligned_zeros(rows: int, cols: int) -> np.ndarray:
    """float64[rows, cols] of zeros whose data starts on a 64-byte boundary (a cache line).

    Rows of 8k doubles then never straddle cache lines: NumPy's 16-byte
    alignment makes every other 32-byte vector load / store of the
    covariance update a split access (measured: about 25% slower).
    """
    buf = np.zeros(rows * cols + 8)
    start = (-buf.ctypes.data % 64) // 8
    return buf[start: start + rows * cols].reshape(rows, cols)


def loop_buffers(kind: int, P: np.ndarray, work_len: int, n_obs: int, C_a: int, C_c: int):
    """The arrays :func:`run_trials` works on: ``(P_work, work, obs, idx_a, idx_c, idx_a_next, idx_next)``.

    ``P_work`` is an aligned copy of ``P`` whose rows a full covariance
    (KAC, Fast-AHC) pads with zeros to a multiple of 8 columns: no scalar
    remainder in the row loops, and the N x N block is updated exactly as in
    place; copy ``P_work[:, :P.shape[1]]`` back afterwards. ``work`` is the
    critics' scratch (>= 2 rows of ``P_work``), the rest the loop's
    observation and cell scratch (the cells of s and of s').
    """
    L = P.shape[1]
    if kind == CRITIC_KALMAN or kind == CRITIC_RLS_TD:
        L = (L + 7) // 8 * 8
    P_work = aligned_zeros(P.shape[0], L)
    P_work[:, : P.shape[1]] = P
    work = aligned_zeros(1, max(2 * L, work_len))[0]
    return (P_work, work, np.empty(n_obs), np.empty(C_a, dtype=np.int64), np.empty(C_c, dtype=np.int64),
            np.empty(C_a, dtype=np.int64), np.empty(C_c, dtype=np.int64))


def run_trials_kernel(env_kind: int, kind: int, mode: int, generic: bool = False):
    """The compiled fused loop :func:`run_trials` of one env, critic kind and CMAC address mode.

    ``env_kind`` (``ENV_*``), ``kind`` (``CRITIC_*`` of ``agent_step`` or
    ``generic_step``), ``mode`` (``cmac.HASH_*``) and ``generic`` (the step of
    :mod:`kac_gym.agents.generic_step`, else the paper's) are compile-time
    constants of the returned dispatcher:
    numba prunes the branches of the other env and critics before typing, and
    LLVM those of the other address modes after inlining, so a run compiles
    (or loads from the disk cache) only the loop it uses. The dispatcher is
    built once per process (its compiled code is kept).
    """
    if env_kind not in ENV_NAMES:
        raise ValueError(f"unknown env kind {env_kind}")
    if kind not in (LOOP_CRITIC_NAMES if generic else CRITIC_NAMES):
        raise ValueError(f"unknown critic kind {kind}")
    if mode not in MODE_NAMES:
        raise ValueError(f"unknown CMAC address mode {mode}")
    return _run_trials_kernel(int(env_kind), int(kind), int(mode), bool(generic))


@functools.lru_cache(maxsize=None)
def _run_trials_kernel(env_kind: int, kind: int, mode: int, generic: bool):
    """Build the dispatcher of one (env, critic kind) loop (see :func:`run_trials_kernel`).

    The three constants are closure variables (numba's disk cache keys a
    closure's entries on their values); each loop is named after them
    (``run_trials_cartpole_kalman_paper``, ...), so that each has its own
    cache files.
    """

    def run_trials(env_params, state, env_rng, reset_low, reset_high, draw_reset,
                   cast_reset_float32, first_reset_done,
                   v, P, z, work, w,
                   low, high, offsets, M, N_a, N_c,
                   gamma, lam, critic_lr, alpha, k1, k2, sigma_is_variance, action_scale,
                   agent_rng, max_trials, max_steps, stop_on_success, success_on_goal, total_timesteps,
                   trial_steps, trial_success, traj, traj_actions, traj_buf, act_buf,
                   obs, idx_a, idx_c, idx_a_next, idx_next, trace, stats, gparams, fparams):
        """Run up to ``max_trials`` trials of at most ``max_steps`` steps each.

        A trial ends at a terminal (failure / goal) or after ``max_steps`` steps
        (truncation: the last update bootstraps from V(s')). A trial succeeds by
        reaching the goal (``success_on_goal``, acrobot) or by lasting
        ``max_steps`` steps (cart-pole). Stops after the first success if
        ``stop_on_success``, or once ``total_timesteps`` env steps are done (if
        > 0). The eligibility traces are reset at every trial: ``z`` of the
        trace-based critics (``TRACE_IN_Z``) and, with the generic step,
        KAC(lambda)'s ``trace``.

        With ``generic`` (a closure constant) the step is that of
        ``generic_step.learn_step_generic``: the clipping-aware exploration of
        ``act_generic`` (``fparams``, ``gparams`` as ``learn()`` packs them), the
        KAC(lambda) and residual-TD critics, the running TD-error scale
        (``stats``) and the clipping-aware actor update; else the paper's step.

        The actor's and the critic's CMACs share their tiles (``low``, ``high``,
        ``offsets``, ``M`` and the address ``mode`` of the closure: the agents'
        always do, the caller checks it with ``cmacs_share_tiles``) and have
        ``N_a`` / ``N_c`` cells.

        ``traj`` / ``traj_actions`` receive the observations and env actions of
        the last successful trial (or of the last trial if none succeeded).
        ``P``, ``work`` and the last five arrays come from :func:`loop_buffers`.
        Returns ``(n_trials, env_steps, traj_len, reached_total)``.

        Compiled without numba's reference counting (``_nrt=False``): it
        allocates nothing, and the inlined kernels' array arguments would
        otherwise cost an atomic increment / decrement each per step (locked
        instructions that also drain the store buffer; they made a KAC step
        about 1.6x slower). ``error_model="numpy"`` drops the zero-divisor checks
        of float division (no divisor here can be 0: S >= 1, sigma > 0 is
        checked, tile widths > 0 are validated).
        """
        n_obs = state.shape[0]
        C_a = idx_a.shape[0]
        C_c = idx_c.shape[0]
        # the features are a pure function of the observation: the cells of s'
        # are the cells of s at the next step of a trial (computed once per step);
        # the actor's and the critic's CMACs share their tiles (checked by the
        # caller), which are computed once for both
        # the mode as an int64 (not a literal type): the kernels' one compiled signature
        address_mode = np.int64(mode)
        K_a = cmac_address_constant(M, n_obs, N_a, address_mode)
        K_c = cmac_address_constant(M, n_obs, N_c, address_mode)
        env_steps = 0
        n_trials = 0
        traj_len = 0
        have_success = False
        reached_total = False
        for trial in range(max_trials):
            if trial > 0 or not first_reset_done:
                _reset(state, env_rng, reset_low, reset_high, draw_reset, cast_reset_float32)
            if kind == TRACE_IN_Z[0] or kind == TRACE_IN_Z[1] or kind == TRACE_IN_Z[2]:
                for i in range(z.shape[0]):
                    z[i] = 0.0
            if generic:
                for i in range(trace.shape[0]):
                    trace[i] = 0.0
            _observe(state, obs)
            cmac_active_cells_pair(obs, low, high, offsets, M, N_a, N_c, address_mode, K_a, K_c, idx_a, idx_c)
            steps = 0
            success = False
            for i in range(n_obs):
                traj_buf[0, i] = obs[i]
            while True:
                noise = agent_rng.standard_normal()
                if generic:
                    a_mean, a_noisy, sigma = act_generic(w, v, idx_a, idx_c, fparams, gparams, noise)
                else:
                    a_mean, a_noisy, sigma = act(w, v, idx_a, idx_c, k1, k2, sigma_is_variance, noise)
                # the float32 action the Gymnasium path sends to the env (BaseAgent._env_action)
                # min(1.0, max(-1.0, u)) with Python's semantics (NaN -> -1.0), as selects
                # (numba's builtin min / max on floats are slow)
                u = a_noisy * action_scale
                u = u if u > -1.0 else -1.0
                u = u if u < 1.0 else 1.0
                action = np.float64(np.float32(u))
                if env_kind == ENV_CARTPOLE:  # a constant: numba compiles one branch
                    reward, terminated = cartpole_step(state, action, env_params)
                else:
                    reward, terminated = acrobot_step(state, action, env_params)
                steps += 1
                env_steps += 1
                _observe(state, obs)
                act_buf[steps - 1] = action
                for i in range(n_obs):
                    traj_buf[steps, i] = obs[i]
                # critic cells of s' (here with the actor's), critic update, actor update
                cmac_active_cells_pair(obs, low, high, offsets, M, N_a, N_c, address_mode, K_a, K_c,
                                       idx_a_next, idx_next)
                if not generic:
                    delta = critic_update(kind, v, P, z, idx_c, idx_next, reward, gamma, lam, critic_lr,
                                          terminated, work)
                    actor_update(w, idx_a, delta, a_noisy, a_mean, sigma, alpha)
                else:  # generic_step.learn_step_generic, without learn()'s log sums
                    if kind == CRITIC_KALMAN_LAMBDA:
                        delta = kalman_lambda_td_update(v, P, trace, idx_c, idx_next, reward, gamma, lam,
                                                        gparams[GP_Q], terminated, work)
                    elif kind == CRITIC_DIAGONAL_KALMAN_LAMBDA:
                        delta = diagonal_kalman_lambda_td_update(v, z, trace, idx_c, idx_next, reward, gamma,
                                                                 lam, gparams[GP_Q], terminated)
                    elif kind == CRITIC_RESIDUAL_TD:
                        delta = residual_td_lambda_update(v, z, idx_c, idx_next, reward, gamma, lam,
                                                          critic_lr, terminated)
                    else:
                        delta = critic_update(kind, v, P, z, idx_c, idx_next, reward, gamma, lam, critic_lr,
                                              terminated, work)
                    d = scaled_td_error(delta, stats, gparams[GP_TD_RATE])
                    generic_actor_update(w, idx_a, d, a_noisy, a_mean, sigma, alpha, gparams)
                if terminated:
                    # a goal (acrobot), never a non-finite state (which also terminates)
                    success = success_on_goal and reward > 0.0
                    break
                if steps >= max_steps:
                    success = not success_on_goal
                    break
                if total_timesteps > 0 and env_steps >= total_timesteps:
                    break
                for k in range(C_a):
                    idx_a[k] = idx_a_next[k]
                for k in range(C_c):
                    idx_c[k] = idx_next[k]
            trial_steps[trial] = steps
            trial_success[trial] = success
            n_trials += 1
            if success or not have_success:
                traj_len = steps
                keep_trajectory(traj, traj_actions, traj_buf, act_buf, steps)
                have_success = have_success or success
            if total_timesteps > 0 and env_steps >= total_timesteps:
                reached_total = True
                break
            if success and stop_on_success:
                break
        return n_trials, env_steps, traj_len, reached_total

    step = "_generic" if generic else ""
    name = f"run_trials_{ENV_NAMES[env_kind]}_{LOOP_CRITIC_NAMES[kind]}_{MODE_NAMES[mode]}{step}"
    return njit(cache=True, _nrt=False, error_model="numpy")(specialized(run_trials, name))
