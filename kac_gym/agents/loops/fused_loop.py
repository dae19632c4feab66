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

from kac_gym.agents.kernels.actor import act, env_action
from kac_gym.agents.loops.step import (FP_A_HIGH, FP_A_LOW, FP_ACTION_SCALE, FP_CLIP_AWARE, FP_K1, FP_K2,
                                       FP_SIGMA_IS_VARIANCE, IP_ADDR_CONST_A, IP_ADDR_CONST_C, IP_M, IP_N_A, IP_N_C, learn_step,
                                       specialized, unpack_hyper)
from kac_gym.agents.kernels.traces import clear_support
from kac_gym.agents.kernels.cmac import HASHING_MODES, cmac_active_cells_pair
from kac_gym.agents.critic_kind import CriticKind
from kac_gym.envs.acrobot_dynamics import acrobot_step
from kac_gym.envs.cartpole_dynamics import cartpole_step
from kac_gym.jit import kernel

ENV_CARTPOLE = 0
ENV_ACROBOT = 1
ENV_NAMES = {ENV_CARTPOLE: "cartpole", ENV_ACROBOT: "acrobot"}
#: CMAC address modes by the name of their specialization (``cmac.HASHING_MODES``)
MODE_NAMES = {mode: name.replace("-", "_") for name, mode in HASHING_MODES.items()}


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


#: lparams layout (int64) of run_trials: the trial protocol and the reset distribution's flags (0 / 1)
(LP_MAX_TRIALS, LP_MAX_STEPS, LP_TOTAL_TIMESTEPS, LP_STOP_ON_SUCCESS, LP_SUCCESS_ON_GOAL, LP_DRAW_RESET,
 LP_CAST_RESET_FLOAT32, LP_FIRST_RESET_DONE) = range(8)


def protocol_params(max_trials: int, max_steps: int, total_timesteps: int, stop_on_success: bool,
                    success_on_goal: bool, draw_reset: bool, cast_reset_float32: bool) -> np.ndarray:
    """The ``lparams`` of :func:`run_trials` (the caller has drawn the first trial's state: env.reset)."""
    lparams = np.zeros(8, dtype=np.int64)
    lparams[[LP_MAX_TRIALS, LP_MAX_STEPS, LP_TOTAL_TIMESTEPS]] = max_trials, max_steps, total_timesteps
    lparams[[LP_STOP_ON_SUCCESS, LP_SUCCESS_ON_GOAL, LP_DRAW_RESET, LP_CAST_RESET_FLOAT32]] = (
        bool(stop_on_success), bool(success_on_goal), bool(draw_reset), bool(cast_reset_float32))
    lparams[LP_FIRST_RESET_DONE] = 1
    return lparams


def trial_buffers(max_trials: int, max_steps: int, n_obs: int) -> tuple[np.ndarray, ...]:
    """``(trial_steps, trial_success, traj, traj_actions, traj_buf, act_buf)`` of :func:`run_trials`."""
    return (np.zeros(max_trials, dtype=np.int64), np.zeros(max_trials, dtype=np.bool_),
            np.zeros((max_steps + 1, n_obs)), np.zeros(max_steps), np.zeros((max_steps + 1, n_obs)),
            np.zeros(max_steps))


def aligned_zeros(rows: int, cols: int) -> np.ndarray:
    """float64[rows, cols] of zeros whose data starts on a 64-byte boundary (a cache line).

    Rows of 8k doubles then never straddle cache lines: NumPy's 16-byte
    alignment makes every other 32-byte vector load / store of the
    covariance update a split access (measured: about 25% slower).
    """
    buf = np.zeros(rows * cols + 8)
    start = (-buf.ctypes.data % 64) // 8
    return buf[start: start + rows * cols].reshape(rows, cols)


def loop_buffers(kind: CriticKind, P: np.ndarray, work_len: int, n_obs: int, C_a: int, C_c: int):
    """The arrays :func:`run_trials` works on: ``(P_work, work, obs, idx_a, idx_c, idx_a_next, idx_next)``.

    ``P_work`` is an aligned copy of ``P`` whose rows a full covariance
    (KAC, Fast-AHC: ``CriticKind.padded_rows``) pads with zeros to a multiple of 8 columns: no scalar
    remainder in the row loops, and the N x N block is updated exactly as in
    place; copy ``P_work[:, :P.shape[1]]`` back afterwards. ``work`` is the
    critics' scratch (>= 2 rows of ``P_work``), the rest the loop's
    observation and cell scratch (the cells of s and of s').
    """
    L = P.shape[1]
    if CriticKind(kind).padded_rows:
        L = (L + 7) // 8 * 8
    P_work = aligned_zeros(P.shape[0], L)
    P_work[:, : P.shape[1]] = P
    work = aligned_zeros(1, max(2 * L, work_len))[0]
    return (P_work, work, np.empty(n_obs), np.empty(C_a, dtype=np.int64), np.empty(C_c, dtype=np.int64),
            np.empty(C_a, dtype=np.int64), np.empty(C_c, dtype=np.int64))


def run_trials_kernel(env_kind: int, kind: int, mode: int, random_actions: bool = False):
    """The compiled fused loop :func:`run_trials` of one env, critic kind and CMAC address mode.

    ``random_actions=True``: the loop of the random control
    (:class:`~kac_gym.agents.api.controls.RandomAgent`): env actions uniform in
    [-1, 1] from ``agent_rng``, no learning (the agent's arrays are not
    touched; ``kind`` and ``mode`` are ignored).

    ``env_kind`` (``ENV_*``), ``kind`` (:class:`~kac_gym.agents.critic_kind.CriticKind`)
    and ``mode`` (``cmac.HASH_*``) are compile-time constants of the returned
    dispatcher: numba prunes the branches of the other env and critics before
    typing, and LLVM those of the other address modes after inlining, so a
    run compiles (or loads from the disk cache) only the loop it uses. The
    dispatcher is built once per process (its compiled code is kept).
    """
    if env_kind not in ENV_NAMES:
        raise ValueError(f"unknown env kind {env_kind}")
    if mode not in MODE_NAMES:
        raise ValueError(f"unknown CMAC address mode {mode}")
    if random_actions:
        return _run_trials_kernel(int(env_kind), CriticKind.KALMAN, 0, True)
    return _run_trials_kernel(int(env_kind), CriticKind.of(kind), int(mode), False)


@functools.lru_cache(maxsize=None)
def _run_trials_kernel(env_kind: int, kind: CriticKind, mode: int, random_actions: bool):
    """Build the dispatcher of one (env, critic kind, address mode) loop (see :func:`run_trials_kernel`).

    The constants are closure variables (numba's disk cache keys a closure's
    entries on their values); each loop is named after them
    (``run_trials_cartpole_kalman_paper``, ...), so that each has its own
    cache files.
    """
    kind_value = int(kind)
    has_trace = kind.has_trace and not random_actions
    learning = not random_actions

    def run_trials(env_params, state, env_rng, reset_low, reset_high, agent_rng,
                   v, P, p_diag, trace, support, stats, work, w,
                   low, high, offsets, iparams, fparams, lparams,
                   trial_steps, trial_success, traj, traj_actions, traj_buf, act_buf,
                   obs, idx_a, idx_c, idx_a_next, idx_next):
        """Run up to ``lparams[LP_MAX_TRIALS]`` trials of at most ``lparams[LP_MAX_STEPS]`` steps each.

        A trial ends at a terminal (failure / goal) or after max_steps steps
        (truncation: the last update bootstraps from V(s')). A trial succeeds
        by reaching the goal (``success_on_goal``, acrobot) or by lasting
        max_steps steps (cart-pole). Stops after the first success if
        ``stop_on_success``, or once ``total_timesteps`` env steps are done
        (if > 0). The eligibility trace of the traced critics
        (``CriticKind.has_trace``) is reset at every trial.

        Each step is :func:`~kac_gym.agents.kernels.actor.act`, the env kernel and
        :func:`~kac_gym.agents.loops.step.learn_step`, the step body of
        ``learn()``. The hyperparameters come packed (``iparams`` /
        ``fparams`` of :func:`~kac_gym.agents.loops.step.pack_params`,
        ``lparams`` the protocol) and are unpacked once, before the loops,
        so they stay in registers. The actor's and the critic's CMACs share
        their tiles (``low``, ``high``, ``offsets``, M and the closure's
        address ``mode``; the caller checks it with ``cmacs_share_tiles``).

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
        # the packed scalars, once: locals stay in registers (array loads in the
        # loop would be redone after every store to v / w / P)
        hyper = unpack_hyper(fparams)
        k1 = fparams[FP_K1]
        k2 = fparams[FP_K2]
        sigma_is_variance = fparams[FP_SIGMA_IS_VARIANCE] != 0.0
        clip_aware = fparams[FP_CLIP_AWARE] != 0.0
        a_low = fparams[FP_A_LOW]
        a_high = fparams[FP_A_HIGH]
        action_scale = fparams[FP_ACTION_SCALE]
        N_a = iparams[IP_N_A]
        N_c = iparams[IP_N_C]
        max_trials = lparams[LP_MAX_TRIALS]
        max_steps = lparams[LP_MAX_STEPS]
        total_timesteps = lparams[LP_TOTAL_TIMESTEPS]
        stop_on_success = lparams[LP_STOP_ON_SUCCESS] != 0
        success_on_goal = lparams[LP_SUCCESS_ON_GOAL] != 0
        draw_reset = lparams[LP_DRAW_RESET] != 0
        cast_reset_float32 = lparams[LP_CAST_RESET_FLOAT32] != 0
        first_reset_done = lparams[LP_FIRST_RESET_DONE] != 0
        M = iparams[IP_M]
        addr_const_a = iparams[IP_ADDR_CONST_A]
        addr_const_c = iparams[IP_ADDR_CONST_C]
        n_obs = state.shape[0]
        C_a = idx_a.shape[0]
        C_c = idx_c.shape[0]
        # the features are a pure function of the observation: the cells of s'
        # are the cells of s at the next step of a trial (computed once per step);
        # the actor's and the critic's CMACs share their tiles (checked by the
        # caller), which are computed once for both
        # the mode as an int64 (not a literal type): the kernels' one compiled signature
        address_mode = np.int64(mode)
        tiles = (M, N_a, N_c, address_mode, addr_const_a, addr_const_c)
        env_steps = 0
        n_trials = 0
        traj_len = 0
        have_success = False
        reached_total = False
        for trial in range(max_trials):
            if trial > 0 or not first_reset_done:
                _reset(state, env_rng, reset_low, reset_high, draw_reset, cast_reset_float32)
            if has_trace:
                for i in range(trace.shape[0]):
                    trace[i] = 0.0
                clear_support(support)
            _observe(state, obs)
            if learning:
                cmac_active_cells_pair(obs, low, high, offsets, M, N_a, N_c, address_mode, addr_const_a, addr_const_c,
                                       idx_a, idx_c)
            steps = 0
            success = False
            for i in range(n_obs):
                traj_buf[0, i] = obs[i]
            while True:
                if learning:  # a constant: numba compiles one branch
                    noise = agent_rng.standard_normal()
                    a_mean, a_noisy, sigma = act(w, v, idx_a, idx_c, k1, k2, sigma_is_variance, clip_aware,
                                                 a_low, a_high, noise)
                    # the float32 action the Gymnasium path sends to the env (BaseAgent._env_action)
                    action = env_action(a_noisy, action_scale)
                else:
                    action = np.float64(np.float32(agent_rng.uniform(-1.0, 1.0)))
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
                if learning:
                    learn_step(kind_value, obs, reward, terminated, v, P, p_diag, trace, support, stats, work, w,
                               idx_a, idx_c, idx_a_next, idx_next, low, high, offsets, tiles, hyper,
                               a_mean, a_noisy, sigma)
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

    name = (f"run_trials_{ENV_NAMES[env_kind]}_random" if random_actions else
            f"run_trials_{ENV_NAMES[env_kind]}_{kind.label}_{MODE_NAMES[mode]}")
    return kernel(inline=False)(specialized(run_trials, name))
