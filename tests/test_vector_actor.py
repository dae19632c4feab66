"""The D-dimensional diagonal Gaussian actor (kac_gym.agents.loops.vector_step): twins, a step by hand,
learn() against a readable reference loop, shapes, save / load, the refused action spaces."""

import io
import math

import gymnasium as gym
import numpy as np
import pytest

from kac_gym.agents import ACAgent, FastAHCAgent, KACAgent
from kac_gym.agents.kernels.cmac import cmac_active_cells_pair_reference
from kac_gym.agents.kernels.td_critic import td_lambda_update_reference
from kac_gym.agents.kernels.td_error import scaled_td_error_reference
from kac_gym.agents.loops.step import IP_ADDR_CONST_A, IP_ADDR_CONST_C
from kac_gym.agents.loops.vector_step import (act_vector, act_vector_reference, actor_update_vector,
                                              actor_update_vector_reference)


class PointMass(gym.Env):
    """A point in the plane moved by a D-dimensional action: ``x += 0.1 * a``, reward ``-|x|^2``, 20 steps."""

    def __init__(self, dim=2, act_shape=None):
        self.dim = dim
        self.observation_space = gym.spaces.Box(-2.0, 2.0, (dim,), np.float64)
        self.action_space = (gym.spaces.Box(-1.0, 1.0, act_shape, np.float32) if act_shape else
                             gym.spaces.Box(np.linspace(-1.0, -0.5, dim).astype(np.float32),
                                            np.linspace(1.0, 2.0, dim).astype(np.float32), (dim,), np.float32))

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.x = self.np_random.uniform(-1.0, 1.0, self.dim)
        self.t = 0
        return self.x.copy(), {}

    def step(self, action):
        self.x = np.clip(self.x + 0.1 * np.asarray(action, dtype=np.float64), -2.0, 2.0)
        self.t += 1
        return self.x.copy(), -float(self.x @ self.x), False, self.t >= 20, {}


SMALL = dict(hashing="hash", n_tilings=4, n_partitions=4, actor_cells=64, critic_cells=64,
             obs_low=[-2.0, -2.0], obs_high=[2.0, 2.0])


def test_act_and_update_vector_equal_their_twins_and_the_rows_one_at_a_time():
    from kac_gym.agents.kernels.actor import act, actor_update

    rng = np.random.default_rng(0)
    for clip in (False, True):
        w = rng.normal(size=(3, 16))
        v = rng.normal(size=16)
        idx_a, idx_c = rng.integers(0, 16, 4), rng.integers(0, 16, 4)
        noise = rng.normal(size=3)
        a_mean, a_noisy = np.empty(3), np.empty(3)
        sigma = act_vector(w, v, idx_a, idx_c, 0.7, 0.3, False, clip, -0.5, 0.5, noise, a_mean, a_noisy)
        ref_mean, ref_noisy, ref_sigma = act_vector_reference(w, v, idx_a, idx_c, 0.7, 0.3, False, clip, -0.5, 0.5,
                                                              noise)
        np.testing.assert_allclose(a_mean, ref_mean, rtol=1e-14)
        np.testing.assert_allclose(a_noisy, ref_noisy, rtol=1e-13)
        assert sigma == pytest.approx(ref_sigma, rel=1e-13)
        for d in range(3):  # row d is the one-dimensional actor on w[d] with noise[d], bit for bit
            assert (a_mean[d], a_noisy[d], sigma) == act(w[d].copy(), v, idx_a, idx_c, 0.7, 0.3, False, clip,
                                                         -0.5, 0.5, noise[d])
        w1, w2, rows = w.copy(), w.copy(), w.copy()
        actor_update_vector(w1, idx_a, 0.9, a_noisy, a_mean, sigma, 0.25, clip, -0.5, 0.5)
        actor_update_vector_reference(w2, idx_a, 0.9, a_noisy, a_mean, sigma, 0.25, clip, -0.5, 0.5)
        for d in range(3):
            actor_update(rows[d], idx_a, 0.9, a_noisy[d], a_mean[d], sigma, 0.25, clip, -0.5, 0.5)
        np.testing.assert_array_equal(w1, w2)
        np.testing.assert_array_equal(w1, rows)
        assert not np.array_equal(w1, w)


def test_one_learn_step_by_hand():
    """From w = v = 0: a = 0, sigma = k1 / 2, a'_d = sigma n_d, delta = r, w[d, cells] = alpha r a'_d / sigma."""
    env = PointMass()
    agent = ACAgent(env, seed=5, **SMALL, td_scale_rate=0.0, clip_aware=False, step_size_per_tiling=False,
                    alpha=0.2, k1=0.8, k2=0.0, lam=0.0, critic_lr=0.1, gamma=0.9, action_scale=1.0)
    twin = ACAgent(PointMass(), seed=5, **SMALL, td_scale_rate=0.0, clip_aware=False, step_size_per_tiling=False,
                   alpha=0.2, k1=0.8, k2=0.0, lam=0.0, critic_lr=0.1, gamma=0.9, action_scale=1.0)
    obs, _ = twin.env.reset(seed=twin._env_seed)
    noise = twin.rng.standard_normal(2)
    sigma = 0.8 / (1.0 + math.exp(0.0))
    a_noisy = sigma * noise
    u = np.clip(a_noisy, -1.0, 1.0)
    low, high = env.action_space.low.astype(np.float64), env.action_space.high.astype(np.float64)
    action = ((high + low) / 2 + u * (high - low) / 2).astype(np.float32)
    _, reward, *_ = twin.env.step(action)
    cells = twin.actor_cmac.active_cells(obs)
    expected = np.zeros((2, 64))
    for d in range(2):
        np.add.at(expected[d], cells, 0.2 * reward * a_noisy[d] / sigma)  # (13), delta = r + 0.9 * 0 - 0
    agent.learn(1)
    np.testing.assert_allclose(agent.w, expected, rtol=1e-13, atol=1e-300)
    assert agent.w.shape == (2, 64) and np.count_nonzero(agent.w[0]) == len(set(cells.tolist()))
    critic_cells = twin.critic_cmac.active_cells(obs)
    expected_v = np.zeros(64)
    np.add.at(expected_v, critic_cells, 0.1 * reward)  # TD(0): v += critic_lr delta phi(s)
    np.testing.assert_allclose(agent.v, expected_v, rtol=1e-13)


@pytest.mark.parametrize("clip_aware,td_rate", [(False, 0.0), (True, 1e-2)])
def test_learn_equals_a_readable_reference_loop(clip_aware, td_rate):
    """AC (TD(lambda) critic) with D = 2 through learn(), against the kernels' readable twins step by step."""
    kwargs = dict(SMALL, td_scale_rate=td_rate, clip_aware=clip_aware, lam=0.8, critic_lr=0.05, alpha=0.1,
                  gamma=0.95, action_scale=1.3)
    agent = ACAgent(PointMass(), seed=11, **kwargs)
    twin = ACAgent(PointMass(), seed=11, **kwargs)
    agent.learn(250)   # 12 episodes and a half: resets, truncations, trace restarts
    h = twin.hyperparameters
    lam, critic_lr, alpha = twin._critic_scalars()
    a, c = twin.actor_cmac, twin.critic_cmac
    iparams, _ = twin._pack_params()
    consts = (int(iparams[IP_ADDR_CONST_A]), int(iparams[IP_ADDR_CONST_C]))
    w, v, trace, stats = np.zeros((2, a.num_cells)), np.zeros(c.num_cells), np.zeros(c.num_cells), np.zeros(2)
    idx_a, idx_c = np.empty(c.C, np.int64), np.empty(c.C, np.int64)
    nxt_a, nxt_c = np.empty(c.C, np.int64), np.empty(c.C, np.int64)
    env = twin.env
    obs, _ = env.reset(seed=twin._env_seed)
    cmac_active_cells_pair_reference(obs, c.low, c.high, c.offsets, c.M, a.N, c.N, c.mode, *consts, idx_a, idx_c)
    bound = 1.0 / h["action_scale"]
    low, high = env.action_space.low.astype(np.float64), env.action_space.high.astype(np.float64)
    for _ in range(250):
        noise = twin.rng.standard_normal(2)
        a_mean, a_noisy, sigma = act_vector_reference(w, v, idx_a, idx_c, h["k1"], h["k2"], False, clip_aware,
                                                      -bound, bound, noise)
        u = np.clip(a_noisy * h["action_scale"], -1.0, 1.0)
        obs, reward, terminated, truncated, _ = env.step(((high + low) / 2 + u * (high - low) / 2)
                                                         .astype(np.float32))
        cmac_active_cells_pair_reference(obs, c.low, c.high, c.offsets, c.M, a.N, c.N, c.mode, *consts,
                                         nxt_a, nxt_c)
        delta = td_lambda_update_reference(v, trace, idx_c, nxt_c, reward, h["gamma"], lam, critic_lr, terminated)
        actor_update_vector_reference(w, idx_a, scaled_td_error_reference(delta, stats, td_rate), a_noisy, a_mean,
                                      sigma, alpha, clip_aware, -bound, bound)
        if terminated or truncated:
            obs, _ = env.reset()
            trace[:] = 0.0
            cmac_active_cells_pair_reference(obs, c.low, c.high, c.offsets, c.M, a.N, c.N, c.mode, *consts,
                                             idx_a, idx_c)
        else:
            idx_a[:], idx_c[:] = nxt_a, nxt_c
    assert np.abs(w).max() > 0.01 and not np.allclose(w[0], w[1])   # both rows learned, differently
    np.testing.assert_allclose(agent.w, w, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(agent.v, v, rtol=1e-9, atol=1e-12)


def test_the_other_critics_run_the_vector_actor_and_are_seed_deterministic():
    for cls, extra in ((KACAgent, {}), (KACAgent, {"covariance": "diagonal", "lam": 0.9}), (FastAHCAgent, {}),
                       (KACAgent, {"objective": "fixed_point"}),
                       (KACAgent, {"objective": "fixed_point", "covariance": "diagonal", "lam": 0.9})):
        runs = [cls(PointMass(3), seed=2, **{**SMALL, "obs_low": [-2.0] * 3, "obs_high": [2.0] * 3}, **extra)
                .learn(120) for _ in range(2)]
        assert runs[0].w.shape == (3, 64)
        assert np.isfinite(runs[0].w).all() and np.abs(runs[0].w).max() > 0.0
        np.testing.assert_array_equal(runs[0].w, runs[1].w)
        np.testing.assert_array_equal(runs[0].v, runs[1].v)


def test_predict_shapes_bounds_and_determinism():
    env = PointMass(3)
    agent = KACAgent(env, seed=0, **{**SMALL, "obs_low": [-2.0] * 3, "obs_high": [2.0] * 3}).learn(200)
    obs = np.array([0.3, -0.2, 0.1])
    action, state = agent.predict(obs, deterministic=True)
    assert action.shape == (3,) and action.dtype == np.float32 and state is None
    assert env.action_space.contains(action)
    batch, _ = agent.predict(np.stack([obs, -obs, obs * 2]), deterministic=True)
    assert batch.shape == (3, 3)
    np.testing.assert_array_equal(batch[0], action)
    noisy = np.stack([agent.predict(obs)[0] for _ in range(50)])
    assert noisy.shape == (50, 3) and all(env.action_space.contains(x) for x in noisy)
    assert noisy.std(axis=0).min() > 0.0   # every dimension explores, independently
    assert abs(np.corrcoef(noisy[:, 0], noisy[:, 1])[0, 1]) < 0.5


def test_save_load_and_parameters_round_trip():
    agent = ACAgent(PointMass(), seed=1, **SMALL).learn(100)
    buffer = io.BytesIO()
    agent.save(buffer)
    buffer.seek(0)
    loaded = ACAgent.load(buffer, env=PointMass())
    assert loaded.action_dim == 2 and loaded.w.shape == (2, 64)
    for name, array in agent.get_parameters().items():
        np.testing.assert_array_equal(loaded.get_parameters()[name], array)
    obs = np.array([0.5, -0.5])
    np.testing.assert_array_equal(loaded.predict(obs, deterministic=True)[0], agent.predict(obs, deterministic=True)[0])
    loaded.learn(50)
    agent.learn(50, reset_num_timesteps=True)
    with pytest.raises(ValueError, match=r"parameter 'w' has shape \(64,\), expected \(2, 64\)"):
        agent.set_parameters({"w": np.zeros(64)}, exact_match=False)


def test_refused_action_spaces_name_the_problem():
    with pytest.raises(ValueError, match=r"action_space must be 1-D, got shape \(2, 1\)"):
        KACAgent(PointMass(2, act_shape=(2, 1)), **SMALL)
    with pytest.raises(ValueError, match=r"action dimensions must be <= 64"):
        KACAgent(PointMass(65), hashing="hash", obs_low=[-2.0] * 65, obs_high=[2.0] * 65)
    with pytest.raises(ValueError, match=r"cap of 512 MiB"):
        ACAgent(PointMass(64), hashing="hash", actor_cells=2**21, obs_low=[-2.0] * 64, obs_high=[2.0] * 64)


def test_learn_trials_refuses_a_vector_action():
    from gymnasium.wrappers import TransformAction

    env = TransformAction(gym.make("KACCartPole-v0"), lambda a: a[:1],
                          gym.spaces.Box(-1.0, 1.0, (2,), np.float32))
    agent = KACAgent(env, seed=0)
    with pytest.raises(ValueError, match="learn_trials runs the paper's envs with their one-dimensional action"):
        agent.learn_trials(1)
