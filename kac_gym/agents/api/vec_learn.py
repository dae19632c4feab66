"""``learn()`` on n envs at once (:class:`~kac_gym.agents.api.vec_envs.VecEnvs`): the order of the updates.

One iteration of the loop steps all n envs once:

1. for env 0, 1, ..., n-1 in this order: draw its noise (one
   ``rng.standard_normal`` / ``rng.random`` per env, from the agent's one
   Generator) and act in its state with the current weights;
2. step the vector env with the n actions;
3. for env 0, 1, ..., n-1 in this order: apply its transition with the
   step body of a single env (the critic update with the weights left by
   envs 0..i-1, the actor update with the policy its action was drawn
   from), with **env i's own eligibility trace** (the critic kinds that
   have one: env 0's is ``agent.trace``, the others live in the loop's
   state; each restarts at its env's episode end), its own cached cells,
   its own episode's return and length.

The critic's other state (v, P / diag(P), the actor's TD-error scale) is
shared by all envs. With one env this is ``learn()`` on that env, bit for
bit (tested), where the vector env passes the rewards on unchanged (SB3's
VecEnvs store them as float32). ``total_timesteps`` counts env steps over all envs, as in SB3 (an
iteration adds n, so the count may end up to n - 1 past the target);
Gymnasium's NEXT_STEP reset steps make no transition and are not counted.
Callbacks are called once per iteration with the n envs' ``new_obs``,
``rewards``, ``dones``, ``infos`` and ``actions``, as SB3 calls them.
"""

from __future__ import annotations

import time

import numpy as np

from kac_gym.agents.api.observation_checks import checked_observation, checked_reward
from kac_gym.agents.critic_kind import CriticKind
from kac_gym.agents.kernels.traces import trace_support
from kac_gym.agents.loops.step import FP_SUM_SIGMA, FP_SUM_STEPS, FP_SUM_TD_ERROR, FP_SUM_VALUE

__all__ = ["VecLearnState", "learn_vec_envs"]


class VecLearnState:
    """What a ``learn()`` on n envs leaves for the next one (``reset_num_timesteps=False``)."""

    def __init__(self, agent, n: int) -> None:
        C = agent.hyperparameters["n_tilings"]
        self.obs = None  # the n envs' current observations (None: reset first)
        self.cells = [np.zeros((4, C), dtype=np.int64) for _ in range(n)]
        self.cached = np.zeros(n, dtype=bool)
        self.ep_reward = np.zeros(n)
        self.ep_len = np.zeros(n, dtype=np.int64)
        self.traces = [None] * n  # env i's trace and its support (env 0: the agent's)
        self.supports = [None] * n

    def critic_arrays(self, agent, i: int):
        """``(P, p_diag, trace, support)`` of env i (env 0: :meth:`BaseAgent._critic_arrays`)."""
        if i == 0:
            P, p_diag, trace, support = agent._critic_arrays()
            self.traces[0], self.supports[0] = trace, support
            return P, p_diag, trace, support
        if self.traces[i] is None or self.traces[i].shape != agent.trace.shape:
            self.traces[i] = np.zeros_like(agent.trace)
        self.supports[i] = trace_support(self.traces[i])
        return agent.P, agent.p_diag, self.traces[i], self.supports[i]

    def start_episode(self, agent, i: int) -> None:
        """Env i's episode restarts: its trace and support are zeroed, its cells are not cached."""
        if CriticKind(agent.critic_kind).has_trace:
            self.traces[i][:] = 0.0
            self.supports[i][:] = 0
        self.cached[i] = False
        self.ep_reward[i], self.ep_len[i] = 0.0, 0


def learn_vec_envs(agent, target: int, cb, bar, log_interval: int, dump_steps: int, next_dump: int) -> None:
    """The loop of ``agent.learn()`` on ``agent.env``, a :class:`VecEnvs` (module docstring)."""
    envs = agent.env
    n = envs.num_envs
    state = agent._vec_state
    if state is None or len(state.cells) != n or agent._last_obs is None:
        state = agent._vec_state = VecLearnState(agent, n)
    _, low, high, offsets, iparams, fparams = agent._packed_args()
    functions = [agent._step_functions() for _ in range(n)]  # one output buffer per env
    draw, size = functions[0][4], functions[0][5]
    arrays = [state.critic_arrays(agent, i) for i in range(n)]
    spread = "entropy" if agent.discrete else "sigma"
    obs_shape = agent.observation_space.shape
    if state.obs is None:
        state.obs = envs.reset(agent._env_seed)
        agent._env_seed = None
        for i in range(n):
            state.start_episode(agent, i)
    dtype = np.int64 if agent.discrete else np.float32
    actions = np.zeros((n,) if agent.discrete else (n, agent.action_dim), dtype=dtype)
    chosen = [None] * n
    start = time.perf_counter()
    try:
        while agent.num_timesteps < target:
            for i in range(n):
                if envs.resetting[i]:
                    continue  # Gymnasium's NEXT_STEP reset: the action is ignored
                act, policy, *_ = functions[i]
                cells = state.cells[i]
                if state.cached[i]:
                    chosen[i] = act(agent.w, agent.v, cells, fparams, draw(size))
                else:
                    chosen[i] = policy(checked_observation(state.obs[i], obs_shape), agent.w, agent.v, cells, low,
                                       high, offsets, iparams, fparams, draw(size))
                actions[i] = functions[i][3](chosen[i][1])
            obs, next_obs, rewards, terminated, dones, infos, moved = envs.step(actions)
            dump = False
            for i in range(n):
                if not moved[i]:
                    state.start_episode(agent, i)
                    continue
                agent.num_timesteps += 1
                reward = checked_reward(rewards[i], agent.num_timesteps)
                P, p_diag, trace, support = arrays[i]
                functions[i][2](checked_observation(next_obs[i], obs_shape), reward, bool(terminated[i]), agent.v,
                                P, p_diag, trace, support, agent.stats, agent._work, agent.w, state.cells[i], low,
                                high, offsets, iparams, fparams, *chosen[i])
                state.cached[i] = True
                state.ep_reward[i] += reward
                state.ep_len[i] += 1
                if bar is not None:
                    bar.update(1)
                if dones[i]:
                    info = infos[i]
                    info.setdefault("episode", {"r": float(state.ep_reward[i]), "l": int(state.ep_len[i]),
                                                "t": round(time.perf_counter() - start, 6)})
                    agent.ep_info_buffer.append(info["episode"])
                    agent._episode_num += 1
                    dump = dump or bool(log_interval and agent._episode_num % log_interval == 0)
                    state.start_episode(agent, i)
            state.obs = obs
            if dump or agent.num_timesteps >= next_dump:
                sums = fparams
                agent.dump_logs({"td_error": sums[FP_SUM_TD_ERROR], spread: sums[FP_SUM_SIGMA],
                                 "value": sums[FP_SUM_VALUE]}, int(sums[FP_SUM_STEPS]))
                sums[FP_SUM_TD_ERROR:] = 0.0
                next_dump = agent.num_timesteps + dump_steps if log_interval else next_dump
            if cb is not None:
                cb.update_locals({"new_obs": obs, "rewards": np.asarray(rewards), "dones": np.asarray(dones),
                                  "infos": infos, "actions": actions.copy(), "self": agent})
                if not cb.on_step():
                    break
    finally:
        if bar is not None:
            bar.close()
        agent._last_obs = state.obs
