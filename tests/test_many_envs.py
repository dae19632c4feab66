"""learn() on n envs at once (kac_gym.agents.api.vec_learn): one env is today's learn() bit for bit,
n envs apply their transitions in the order 0..n-1 with one trace each (against a readable reference
loop), runs are deterministic, DummyVecEnv == SubprocVecEnv == Gymnasium's SAME_STEP vector env."""

import functools

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

import gymnasium as gym  # noqa: E402
from gymnasium.vector import AutoresetMode, SyncVectorEnv  # noqa: E402
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecMonitor  # noqa: E402

import kac_gym  # noqa: E402,F401
from kac_gym.agents import ACAgent, FastAHCAgent, KACAgent  # noqa: E402
from kac_gym.agents.kernels.cmac import cmac_active_cells_pair_reference  # noqa: E402
from kac_gym.agents.kernels.softmax_actor import (sample_action_reference, softmax_actor_update_reference,  # noqa: E402
                                                  softmax_policy_reference)
from kac_gym.agents.kernels.td_critic import td_lambda_update_reference  # noqa: E402
from kac_gym.agents.loops.step import IP_ADDR_CONST_A, IP_ADDR_CONST_C  # noqa: E402
from test_discrete_actor import SMALL, Corridor  # noqa: E402

CARTPOLE = functools.partial(gym.make, "kac_gym:KACCartPole-v0")  # importable in a subprocess
#: (class, keyword arguments): a critic without a trace, and three with one (one trace per env)
AGENTS = [(KACAgent, {}), (KACAgent, {"lam": 0.9, "covariance": "diagonal"}), (FastAHCAgent, {}), (ACAgent, {})]
IDS = ["kac", "kac_lambda_diagonal", "fast_ahc", "ac"]


@pytest.fixture(scope="module")
def subproc_cartpoles():
    """Four cart-poles in an SB3 SubprocVecEnv, shared by the tests of this file (each agent seeds their
    resets, so a second agent on them steps what it would step on fresh ones; 4 process start-ups, not 10)."""
    sub = SubprocVecEnv([CARTPOLE] * 4)
    yield sub
    sub.close()


def _arrays(agent):
    return {name: array.copy() for name, array in agent.get_parameters().items()}


def _assert_same(a, b):
    for name, array in _arrays(a).items():
        np.testing.assert_array_equal(array, _arrays(b)[name], err_msg=name)


@pytest.mark.parametrize("cls,kwargs", AGENTS, ids=IDS)
def test_one_env_through_the_vector_loop_is_learn_on_the_env_bit_for_bit(cls, kwargs):
    """VecMonitor(DummyVecEnv([env])) takes the loop of n envs with n = 1; the plain env today's loop."""
    plain = cls(CARTPOLE(), seed=3, **kwargs).learn(3000)
    vec = cls(VecMonitor(DummyVecEnv([CARTPOLE])), seed=3, **kwargs)
    assert vec.env.num_envs == 1 and type(vec.env).__name__ == "VecEnvs"
    vec.learn(3000)
    assert vec.num_timesteps == plain.num_timesteps == 3000 and vec._episode_num == plain._episode_num > 0
    _assert_same(vec, plain)
    vec.learn(500, reset_num_timesteps=False)   # continues the same episodes, as learn() on the env does
    plain.learn(500, reset_num_timesteps=False)
    _assert_same(vec, plain)


def _corridors(n, start=0):
    return [functools.partial(Corridor, 3, start)] * n


def test_n_envs_apply_their_transitions_in_order_with_one_trace_each():
    """Three Corridors through learn(), against the twins: act for env 0, 1, 2 (one uniform each), step,
    then env 0's, 1's, 2's update, each on its own trace (restarted at its own episode end)."""
    kwargs = dict(SMALL, td_scale_rate=0.0, lam=0.8, critic_lr=0.05, alpha=0.3, gamma=0.95, tau=0.7)
    n = 3
    agent = ACAgent(DummyVecEnv(_corridors(n, start=2)), seed=4, **kwargs).learn(300)
    twin = ACAgent(DummyVecEnv(_corridors(n, start=2)), seed=4, **kwargs)
    h = twin.hyperparameters
    lam, critic_lr, alpha = twin._critic_scalars()
    a_cm, c = twin.actor_cmac, twin.critic_cmac
    iparams, _ = twin._pack_params()
    consts = (int(iparams[IP_ADDR_CONST_A]), int(iparams[IP_ADDR_CONST_C]))
    w, v = np.zeros((3, a_cm.num_cells)), np.zeros(c.num_cells)
    traces = [np.zeros(c.num_cells) for _ in range(n)]
    envs = twin.env.venv.envs
    obs = [env.reset(seed=twin._env_seed + i)[0] for i, env in enumerate(envs)]
    prefs, probs = np.empty(3), [np.empty(3) for _ in range(n)]
    cells = [np.empty(c.C, np.int64) for _ in range(2)]
    steps = 0
    while steps < 300:
        chosen = []
        for i in range(n):
            cmac_active_cells_pair_reference(obs[i], c.low, c.high, c.offsets, c.M, a_cm.N, c.N, c.mode, *consts, *cells)
            softmax_policy_reference(w, cells[0], h["tau"], prefs, probs[i])
            chosen.append((cells[0].copy(), cells[1].copy(), sample_action_reference(probs[i], twin.rng.random())))
        for i in range(n):
            idx_a, idx_c, a = chosen[i]
            s2, reward, terminated, truncated, _ = envs[i].step(2 + a)
            steps += 1
            cmac_active_cells_pair_reference(s2, c.low, c.high, c.offsets, c.M, a_cm.N, c.N, c.mode, *consts, *cells)
            delta = td_lambda_update_reference(v, traces[i], idx_c, cells[1], reward, h["gamma"], lam, critic_lr,
                                               terminated)
            softmax_actor_update_reference(w, idx_a, delta, probs[i], a, alpha)
            obs[i] = s2
            if terminated or truncated:
                obs[i] = envs[i].reset()[0]
                traces[i][:] = 0.0
    assert agent.num_timesteps == 300
    np.testing.assert_allclose(agent.w, w, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(agent.v, v, rtol=1e-9, atol=1e-12)
    np.testing.assert_array_equal(agent.trace, agent._vec_state.traces[0])
    for i in range(n):   # env i's trace (env 0's is the agent's)
        np.testing.assert_allclose(agent._vec_state.traces[i], traces[i], rtol=1e-9, atol=1e-12)
    assert not np.array_equal(traces[0], traces[1])


@pytest.mark.parametrize("cls,kwargs", AGENTS, ids=IDS)
def test_four_envs_are_deterministic_and_sb3_equals_gymnasium_same_step(cls, kwargs):
    runs = [cls(DummyVecEnv([CARTPOLE] * 4), seed=7, **kwargs).learn(2001) for _ in range(2)]
    assert runs[0].num_timesteps == 2004   # counted over all envs, whole steps of the 4 (as SB3)
    _assert_same(runs[0], runs[1])
    assert np.abs(runs[0].w).max() > 0.0 and runs[0]._episode_num > 4
    same_step = SyncVectorEnv([CARTPOLE] * 4, autoreset_mode=AutoresetMode.SAME_STEP)
    _assert_same(cls(same_step, seed=7, **kwargs).learn(2001), runs[0])


@pytest.mark.parametrize("cls,kwargs", [AGENTS[0], AGENTS[3]], ids=[IDS[0], IDS[3]])
def test_four_envs_learn_the_same_in_a_dummy_and_a_subproc_vec_env(subproc_cartpoles, cls, kwargs):
    dummy = cls(DummyVecEnv([CARTPOLE] * 4), seed=7, **kwargs).learn(1200)
    _assert_same(cls(subproc_cartpoles, seed=7, **kwargs).learn(1200), dummy)


PENDULUM = functools.partial(gym.make, "Pendulum-v1")  # rewards that float32 rounds


def test_dummy_and_subproc_agree_where_float32_rounds_the_rewards():
    """DummyVecEnv stores rewards as float32, SubprocVecEnv passes float64 on: both are read as float32."""
    dummy = ACAgent(DummyVecEnv([PENDULUM] * 2), seed=3).learn(600)
    sub = SubprocVecEnv([PENDULUM] * 2)
    try:
        _assert_same(ACAgent(sub, seed=3).learn(600), dummy)
    finally:
        sub.close()


def test_gymnasium_next_step_resets_make_no_transition():
    env = SyncVectorEnv(_corridors(2), autoreset_mode=AutoresetMode.NEXT_STEP)
    agent = ACAgent(env, seed=1, **SMALL).learn(400)
    moved = sum(len(e.actions) for e in env.envs)
    assert agent.num_timesteps == moved >= 400   # the reset steps are not env steps
    assert agent._episode_num == sum(1 for _ in agent.ep_info_buffer) > 2
    runs = [ACAgent(SyncVectorEnv(_corridors(2), autoreset_mode=AutoresetMode.NEXT_STEP), seed=1, **SMALL).learn(400)
            for _ in range(2)]
    _assert_same(runs[0], runs[1])
    _assert_same(runs[0], agent)
    with pytest.raises(ValueError, match="autoreset_mode DISABLED is not supported"):
        ACAgent(SyncVectorEnv(_corridors(2), autoreset_mode=AutoresetMode.DISABLED), **SMALL)


def test_callbacks_logs_and_the_sb3_surface_on_n_envs():
    seen = []

    def callback(locals_, globals_):
        seen.append((locals_["actions"].copy(), locals_["dones"].copy(), len(locals_["infos"])))
        return len(seen) < 50

    venv = DummyVecEnv(_corridors(3, start=-1))
    agent = ACAgent(venv, seed=2, **SMALL).learn(1000, callback=callback, log_interval=1)
    assert agent.num_timesteps == 150 and len(seen) == 50
    assert all(a.shape == (3,) and a.dtype == np.int64 and set(a.tolist()) <= {-1, 0, 1} for a, _, _ in seen)
    assert all(d.shape == (3,) and k == 3 for _, d, k in seen)
    assert any("train/entropy" in row for row in agent.logger.history)
    assert agent.get_env() is venv
    with pytest.raises(ValueError, match="learn_trials runs one built-in env in the fused loop, not a DummyVecEnv "
                                         "of 3 envs"):
        agent.learn_trials(1)
    agent.set_env(DummyVecEnv(_corridors(2, start=-1)))   # another vector env: new episodes, two traces
    agent.learn(100)
    assert agent.num_timesteps == 100 and len(agent._vec_state.cells) == 2
    with pytest.raises(ValueError, match="action spaces do not match"):
        agent.set_env(DummyVecEnv(_corridors(2, start=0)))


def test_the_preset_and_entries_are_found_through_a_vector_env(subproc_cartpoles):
    agent = KACAgent(DummyVecEnv([CARTPOLE] * 2), seed=0)
    assert agent.hyperparameters == KACAgent(CARTPOLE(), seed=0).hyperparameters   # the paper's preset
    assert KACAgent(subproc_cartpoles, seed=0).hyperparameters == agent.hyperparameters   # through the env's copy
    with pytest.raises(ValueError, match="obs_range='warmup' steps one env in this process"):
        ACAgent(subproc_cartpoles, obs_range="warmup")
    warm = ACAgent(DummyVecEnv([functools.partial(gym.make, "CartPole-v1")] * 2), seed=0, obs_range="warmup")
    assert warm.hyperparameters["obs_low"] == ACAgent("CartPole-v1", seed=0, obs_range="warmup").hyperparameters["obs_low"]
