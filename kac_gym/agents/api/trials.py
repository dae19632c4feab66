"""The trial protocol of the built-in envs: ``learn_trials`` in the fused loop, and what it returns."""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from kac_gym.agents.loops.fused_loop import (ENV_ACROBOT, ENV_CARTPOLE, loop_buffers, protocol_params,
                                       run_trials_kernel, trial_buffers)
from kac_gym.agents.limits import MAX_STEPS, MAX_TIMESTEPS, MAX_TRIALS, check_int
from kac_gym.jit import ensure_compiled

__all__ = ["TrialsResult", "reset_distribution", "run_learn_trials", "trial_protocol"]


@dataclass(frozen=True)
class TrialsResult:
    """What :meth:`BaseAgent.learn_trials` measured.

    Attributes:
        trial_steps: steps of each trial run, int64[k].
        trial_success: whether each trial succeeded, bool[k] (cart-pole:
            lasted ``max_steps``; acrobot: reached the goal).
        env_steps: total env steps of the call.
        trajectory: observations of the last successful trial (of the last
            trial if none succeeded), float64[T + 1, obs_dim], or None.
        actions: the env actions of that trial, float64[T], or None.
        wall_s: wall-clock seconds of the compiled loop (compilation excluded).
        compile_s: seconds spent compiling the loop, or loading it from
            numba's disk cache, before it ran (0.0 once it ran in this process).
        diverged: the weights became inf / NaN (a RuntimeWarning was issued).
    """

    trial_steps: np.ndarray
    trial_success: np.ndarray
    env_steps: int
    trajectory: np.ndarray | None
    actions: np.ndarray | None
    wall_s: float
    diverged: bool = False
    compile_s: float = 0.0

    @property
    def first_success(self) -> int | None:
        """1-based index of the first successful trial, or None."""
        hits = np.flatnonzero(self.trial_success)
        return int(hits[0]) + 1 if hits.size else None


def trial_protocol(base, caller: str) -> tuple[int, bool, int]:
    """``(env_kind, success_on_goal, default max_steps)`` of a built-in env, or ``ValueError``."""
    from kac_gym.envs import KACAcrobotEnv, KACCartPoleEnv

    if isinstance(base, KACCartPoleEnv):
        return ENV_CARTPOLE, False, 12000
    if isinstance(base, KACAcrobotEnv):
        return ENV_ACROBOT, True, 300
    raise ValueError(f"{caller} runs the compiled loop of KACCartPole-v0 / KACAcrobot-v0 only, "
                     f"not {base!r}; use learn(total_timesteps) for other envs")


def run_learn_trials(agent, max_trials, max_steps, stop_on_success, record_trajectory, total_timesteps,
                     reset_options) -> TrialsResult:
    """:meth:`BaseAgent.learn_trials <kac_gym.agents.api.base_agent.BaseAgent.learn_trials>` of ``agent``."""
    from kac_gym.hyperparams.obs_ranges import space_changed

    env = agent._require_env()
    base = env.unwrapped
    env_kind, success_on_goal, default_steps = trial_protocol(base, "learn_trials")
    if getattr(agent, "discrete", False):
        raise ValueError("learn_trials runs the paper's envs with their Box action; this agent's action space is "
                         "Discrete (its env's wrappers change the action space): use learn(total_timesteps)")
    if space_changed(env.observation_space, base.observation_space):
        raise ValueError("learn_trials steps the env's dynamics kernel, past its wrappers, and a wrapper of "
                         "this env changes the observation space (e.g. NormalizeObservation), so the agent's "
                         "CMAC ranges are not in the kernel's units: use learn(total_timesteps)")
    if agent.action_dim != 1:
        raise ValueError(f"learn_trials runs the paper's envs with their one-dimensional action; this agent has "
                         f"{agent.action_dim} action dimensions (its env's wrappers change the action space): "
                         f"use learn(total_timesteps)")
    max_trials = check_int("max_trials", max_trials, maximum=MAX_TRIALS)
    if max_steps is None:
        spec = getattr(env, "spec", None)
        max_steps = spec.max_episode_steps if spec is not None and spec.max_episode_steps else default_steps
    max_steps = check_int("max_steps", max_steps, maximum=MAX_STEPS)
    total = 0 if total_timesteps is None else check_int("total_timesteps", total_timesteps,
                                                         maximum=MAX_TIMESTEPS)
    reset_low, reset_high, draw, cast32 = reset_distribution(env_kind, base, reset_options)
    agent._reset_env(reset_options)  # seeds the env on the first call, draws the first initial state
    n_obs = agent.observation_space.shape[0]
    buffers = trial_buffers(max_trials, max_steps, n_obs)
    trial_steps, trial_success, traj, traj_actions = buffers[:4]
    state = np.array(base.state, dtype=np.float64)
    P, p_diag, trace, support = agent._critic_arrays()
    P_work, work, *scratch = loop_buffers(agent.critic_kind, P, agent._work.shape[0], n_obs,
                                          agent.actor_cmac.C, agent.critic_cmac.C)
    # _reset_env drew the first trial's state
    lparams = protocol_params(max_trials, max_steps, total, stop_on_success, success_on_goal, draw, cast32)
    cells, low, high, offsets, iparams, fparams = agent._packed_args()
    args = (base.params, state, base.np_random, reset_low, reset_high, agent.rng,
            agent.v, P_work, p_diag, trace, support, agent.stats, work, agent.w, low, high, offsets, iparams, fparams,
            lparams, *buffers, *scratch)
    loop = run_trials_kernel(env_kind, agent.critic_kind, agent.critic_cmac.mode)
    compile_s = ensure_compiled(loop, args)
    start = time.perf_counter()
    n_trials, env_steps, traj_len, _ = loop(*args)
    wall = time.perf_counter() - start
    P[...] = P_work[:, : P.shape[1]]
    base.state = state
    agent.num_timesteps += int(env_steps)
    agent._episode_num += int(n_trials)
    agent._last_obs = None
    diverged = agent._warn_if_diverged()
    return TrialsResult(
        trial_steps=trial_steps[:n_trials].copy(), trial_success=trial_success[:n_trials].copy(),
        env_steps=int(env_steps), diverged=diverged,
        trajectory=traj[: traj_len + 1].copy() if record_trajectory else None,
        actions=traj_actions[:traj_len].copy() if record_trajectory else None, wall_s=wall,
        compile_s=compile_s)


def reset_distribution(env_kind: int, base, options: dict | None):
    """How the env's ``reset(options=options)`` draws a trial's initial state.

    Returns ``(low, high, draw, cast_float32)`` for the fused loop's reset,
    mirroring the envs' own ``reset``: cart-pole draws ``uniform(low, high)``
    per variable from ``np_random`` (default bounds -0.05, 0.05, as
    Gymnasium's CartPole); the acrobot starts at rest, plus uniform(low,
    high) noise when options give bounds. The test of the fused loop against
    ``learn()`` guards that the two agree.
    """
    from kac_gym.envs.validation import reset_bounds

    n = base.observation_space.shape[0]
    if env_kind == ENV_CARTPOLE:
        low, high = reset_bounds(options, -0.05, 0.05)
        return np.full(n, float(low)), np.full(n, float(high)), True, False
    if options is not None and ("low" in options or "high" in options):
        low, high = reset_bounds(options, 0.0, 0.0)
        return np.full(n, float(low)), np.full(n, float(high)), True, False
    return np.zeros(n), np.zeros(n), False, False
