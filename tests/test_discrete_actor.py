"""The softmax actor for Discrete(n) actions (kac_gym.agents.loops.discrete_step): a step by hand,
learn() against a readable reference loop, every critic kind, predict's shapes / dtypes / ties,
Discrete(n, start), save / load, the refused spaces."""

import io
import math

import gymnasium as gym
import numpy as np
import pytest

from kac_gym.agents import ACAgent, FastAHCAgent, FrozenAgent, KACAgent
from kac_gym.agents.critic_kind import CriticKind
from kac_gym.agents.kernels.cmac import cmac_active_cells_pair_reference
from kac_gym.agents.kernels.softmax_actor import (policy_entropy, sample_action_reference,
                                                  softmax_actor_update_reference, softmax_policy_reference)
from kac_gym.agents.kernels.td_critic import td_lambda_update_reference
from kac_gym.agents.kernels.td_error import scaled_td_error_reference
from kac_gym.agents.loops.discrete_step import act_discrete
from kac_gym.agents.loops.step import IP_ADDR_CONST_A, IP_ADDR_CONST_C


class Corridor(gym.Env):
    """A walk on [0, 1] moved by Discrete(n, start) actions: ``x += 0.1 (a - start - 1)`` (clipped),
    reward -1 per step, the goal x = 1 terminal (reward 0), 30 steps at most. Records the actions it got."""

    def __init__(self, n=3, start=0):
        self.observation_space = gym.spaces.Box(0.0, 1.0, (1,), np.float64)
        self.action_space = gym.spaces.Discrete(n, start=start)
        self.actions = []

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.x = float(self.np_random.uniform(0.0, 0.5))
        self.t = 0
        return np.array([self.x]), {}

    def step(self, action):
        assert self.action_space.contains(action), action
        self.actions.append(int(action))
        self.x = min(1.0, max(0.0, self.x + 0.1 * (int(action) - self.action_space.start - 1)))
        self.t += 1
        goal = self.x >= 1.0
        return np.array([self.x]), 0.0 if goal else -1.0, goal, self.t >= 30, {}


SMALL = dict(hashing="hash", n_tilings=4, n_partitions=4, actor_cells=64, critic_cells=64,
             obs_low=[0.0], obs_high=[1.0])
PLAIN = dict(td_scale_rate=0.0, step_size_per_tiling=False)


def test_act_discrete_is_the_softmax_twins():
    rng = np.random.default_rng(3)
    for n in (2, 5, 64):
        w = rng.normal(size=(n, 16)) * 3
        idx = rng.integers(0, 16, 4)
        u = float(rng.random())
        prefs, probs = np.empty(n), np.empty(n)
        a, greedy, entropy = act_discrete(w, idx, 0.7, u, prefs, probs)
        ref_prefs, ref_probs = np.empty(n), np.empty(n)
        assert greedy == softmax_policy_reference(w, idx, 0.7, ref_prefs, ref_probs)
        np.testing.assert_allclose(probs, ref_probs, rtol=1e-14)
        assert a == sample_action_reference(probs, u)
        assert entropy == policy_entropy(probs) and 0.0 <= entropy <= math.log(n) + 1e-12


def test_the_softmax_is_stable_for_huge_preferences():
    w = np.array([[1e300, 0.0], [1e300 * 0.5, 0.0], [-1e300, 0.0]])
    prefs, probs = np.empty(3), np.empty(3)
    assert act_discrete(w, np.array([0, 0]), 1.0, 0.999, prefs, probs)[:2] == (0, 0)  # 2e300 - 1e300: no overflow
    np.testing.assert_array_equal(probs, [1.0, 0.0, 0.0])


def test_one_learn_step_by_hand():
    """From w = v = 0: pi = 1/3 each, a = floor(3 u), delta = r, w[b, cells] = alpha r (1[b = a] - 1/3)."""
    kwargs = dict(SMALL, **PLAIN, alpha=0.2, lam=0.0, critic_lr=0.1, gamma=0.9, tau=0.5)
    agent, twin = ACAgent(Corridor(), seed=5, **kwargs), ACAgent(Corridor(), seed=5, **kwargs)
    obs, _ = twin.env.reset(seed=twin._env_seed)
    u = twin.rng.random()
    a = 0 if u < 1 / 3 else (1 if u < 1 / 3 + 1 / 3 else 2)
    _, reward, *_ = twin.env.step(a)
    cells = twin.actor_cmac.active_cells(obs)
    expected = np.zeros((3, 64))
    for b in range(3):
        np.add.at(expected[b], cells, 0.2 * reward * ((b == a) - 1 / 3))
    agent.learn(1)
    assert agent.env.actions == [a]
    np.testing.assert_allclose(agent.w, expected, rtol=1e-15, atol=1e-300)
    np.testing.assert_allclose(agent.w.sum(axis=0), 0.0, atol=1e-15)  # the update sums to zero over b
    expected_v = np.zeros(64)
    np.add.at(expected_v, twin.critic_cmac.active_cells(obs), 0.1 * reward)  # TD(0): v += critic_lr delta phi(s)
    np.testing.assert_allclose(agent.v, expected_v, rtol=1e-15)


@pytest.mark.parametrize("td_rate,start", [(0.0, 0), (1e-2, -2)])
def test_learn_equals_a_readable_reference_loop(td_rate, start):
    """AC (TD(lambda) critic) on Discrete(4, start) through learn(), against the twins step by step."""
    kwargs = dict(SMALL, td_scale_rate=td_rate, lam=0.8, critic_lr=0.05, alpha=0.3, gamma=0.95, tau=0.7)
    agent = ACAgent(Corridor(4, start), seed=11, **kwargs)
    twin = ACAgent(Corridor(4, start), seed=11, **kwargs)
    agent.learn(300)   # about ten episodes: goals, truncations, trace restarts
    h = twin.hyperparameters
    lam, critic_lr, alpha = twin._critic_scalars()
    a_cm, c = twin.actor_cmac, twin.critic_cmac
    iparams, _ = twin._pack_params()
    consts = (int(iparams[IP_ADDR_CONST_A]), int(iparams[IP_ADDR_CONST_C]))
    w, v, trace, stats = np.zeros((4, a_cm.num_cells)), np.zeros(c.num_cells), np.zeros(c.num_cells), np.zeros(2)
    idx_a, idx_c = np.empty(c.C, np.int64), np.empty(c.C, np.int64)
    nxt_a, nxt_c = np.empty(c.C, np.int64), np.empty(c.C, np.int64)
    prefs, probs = np.empty(4), np.empty(4)
    env = twin.env
    obs, _ = env.reset(seed=twin._env_seed)
    cmac_active_cells_pair_reference(obs, c.low, c.high, c.offsets, c.M, a_cm.N, c.N, c.mode, *consts, idx_a, idx_c)
    for _ in range(300):
        softmax_policy_reference(w, idx_a, h["tau"], prefs, probs)
        a = sample_action_reference(probs, twin.rng.random())
        obs, reward, terminated, truncated, _ = env.step(start + a)
        cmac_active_cells_pair_reference(obs, c.low, c.high, c.offsets, c.M, a_cm.N, c.N, c.mode, *consts,
                                         nxt_a, nxt_c)
        delta = td_lambda_update_reference(v, trace, idx_c, nxt_c, reward, h["gamma"], lam, critic_lr, terminated)
        softmax_actor_update_reference(w, idx_a, scaled_td_error_reference(delta, stats, td_rate), probs, a, alpha)
        if terminated or truncated:
            obs, _ = env.reset()
            trace[:] = 0.0
            cmac_active_cells_pair_reference(obs, c.low, c.high, c.offsets, c.M, a_cm.N, c.N, c.mode, *consts,
                                             idx_a, idx_c)
        else:
            idx_a[:], idx_c[:] = nxt_a, nxt_c
    assert sorted(set(env.actions)) == [start, start + 1, start + 2, start + 3]
    assert np.abs(w).max() > 0.01
    np.testing.assert_allclose(agent.w, w, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(agent.v, v, rtol=1e-9, atol=1e-12)
    assert agent.env.actions == env.actions


RESIDUAL = {"objective": "residual"}
CRITICS = [(KACAgent, {"covariance": "full", "lam": 0.0, **RESIDUAL}, CriticKind.KALMAN),
           (KACAgent, {"covariance": "diagonal", "lam": 0.0, **RESIDUAL}, CriticKind.DIAGONAL_KALMAN),
           (KACAgent, {"covariance": "full", "lam": 0.9, **RESIDUAL}, CriticKind.KALMAN_LAMBDA),
           (KACAgent, {"covariance": "diagonal", "lam": 0.9, **RESIDUAL}, CriticKind.DIAGONAL_KALMAN_LAMBDA),
           (KACAgent, {"covariance": "full", "lam": 0.9}, CriticKind.FIXED_POINT_KALMAN),
           (KACAgent, {"covariance": "diagonal", "lam": 0.0}, CriticKind.DIAGONAL_FIXED_POINT_KALMAN),
           (FastAHCAgent, {"lam": 0.6}, CriticKind.RLS_TD),
           (ACAgent, {"lam": 0.9}, CriticKind.TD),
           (ACAgent, {"lam": 0.9, "objective": "residual"}, CriticKind.RESIDUAL_TD)]


@pytest.mark.parametrize("cls,extra,kind", CRITICS, ids=[k.label for *_, k in CRITICS])
def test_every_critic_runs_the_softmax_actor_and_is_seed_deterministic(cls, extra, kind):
    runs = [cls(Corridor(), seed=2, **SMALL, **extra).learn(150) for _ in range(2)]
    assert runs[0].critic_kind == kind and runs[0].w.shape == (3, 64)
    assert np.isfinite(runs[0].w).all() and np.abs(runs[0].w).max() > 0.0 and np.abs(runs[0].v).max() > 0.0
    for name in ("w", "v", "P", "p_diag", "trace"):
        np.testing.assert_array_equal(getattr(runs[0], name), getattr(runs[1], name))
    assert runs[0].env.actions == runs[1].env.actions


def test_predict_shapes_dtypes_ties_and_samples():
    agent = ACAgent(Corridor(5, start=3), seed=0, **SMALL, tau=0.5)
    obs = np.array([0.3])
    cells = agent.actor_cmac.active_cells(obs)
    w = np.zeros((5, 64))
    w[2, cells] = w[4, cells] = 1.0 / len(cells)   # h = (0, 0, 1, 0, 1): actions 2 and 4 tie
    w[1, cells] = -0.5 / len(cells)
    agent.set_parameters({"w": w}, exact_match=False)
    action, state = agent.predict(obs, deterministic=True)
    assert isinstance(action, np.ndarray) and action.shape == () and action.dtype == np.int64 and state is None
    assert int(action) == 3 + 2   # the lowest index of the tie, mapped by start
    batch, _ = agent.predict(np.array([[0.3], [0.3]]), deterministic=True)
    assert batch.shape == (2,) and batch.dtype == np.int64 and batch.tolist() == [5, 5]
    assert agent.predict(np.array([[0.3]]))[0].shape == (1,)
    samples = np.array([int(agent.predict(obs)[0]) for _ in range(4000)])
    assert agent.action_space.contains(np.int64(samples.min())) and agent.action_space.contains(np.int64(samples.max()))
    h = np.array([0.0, -0.5, 1.0, 0.0, 1.0])
    pi = np.exp(h / 0.5) / np.exp(h / 0.5).sum()
    freq = np.bincount(samples - 3, minlength=5) / 4000
    assert np.all(np.abs(freq - pi) <= 4 * np.sqrt(pi * (1 - pi) / 4000) + 1e-3), (freq, pi)
    again = ACAgent(Corridor(5, start=3), seed=0, **SMALL, tau=0.5)
    again.set_parameters({"w": w}, exact_match=False)
    again.predict(np.array([[0.3]]))   # the one stochastic call above
    assert [int(again.predict(obs)[0]) for _ in range(4000)] == samples.tolist()   # the agent's Generator
    with pytest.raises(ValueError, match="Unexpected observation shape"):
        agent.predict(np.zeros(2))


def test_save_load_parameters_and_spaces_round_trip():
    agent = KACAgent(Corridor(4, start=-1), seed=1, **SMALL, lam=0.9, tau=0.8).learn(120)
    buffer = io.BytesIO()
    agent.save(buffer)
    buffer.seek(0)
    loaded = KACAgent.load(buffer, env=Corridor(4, start=-1))
    assert loaded.discrete and loaded.n_actions == 4 and loaded.action_start == -1
    assert loaded.action_space == gym.spaces.Discrete(4, start=-1) and loaded.hyperparameters["tau"] == 0.8
    for name, array in agent.get_parameters().items():
        np.testing.assert_array_equal(loaded.get_parameters()[name], array)
    batch = np.linspace(0.0, 1.0, 7)[:, None]
    np.testing.assert_array_equal(loaded.predict(batch, deterministic=True)[0],
                                  agent.predict(batch, deterministic=True)[0])
    np.testing.assert_array_equal(loaded.predict(batch)[0], agent.predict(batch)[0])  # the Generator's state too
    loaded.learn(50)
    with pytest.raises(ValueError, match=r"parameter 'w' has shape \(64,\), expected \(4, 64\)"):
        agent.set_parameters({"w": np.zeros(64)}, exact_match=False)
    with pytest.raises(ValueError, match=r"action spaces do not match.*Discrete\(n=3, start=-1\) != "
                                         r"Discrete\(n=4, start=-1\)"):
        agent.set_env(Corridor(3, start=-1))


def test_callbacks_and_logs_see_the_discrete_actions():
    seen = []

    def callback(locals_, globals_):
        seen.append(locals_["actions"].copy())
        return len(seen) < 40

    agent = ACAgent(Corridor(3, start=1), seed=4, **SMALL).learn(100, callback=callback, log_interval=1)
    assert agent.num_timesteps == 40 and len(seen) == 40
    assert all(a.shape == (1,) and a.dtype == np.int64 and 1 <= a[0] <= 3 for a in seen)
    assert [int(a[0]) for a in seen] == agent.env.actions
    logged = [row for row in agent.logger.history if "train/entropy" in row]
    assert logged and all(0.0 < row["train/entropy"] <= math.log(3) + 1e-12 for row in logged)
    assert not any("train/sigma" in row for row in agent.logger.history)


def test_the_frozen_control_is_the_uniform_policy():
    agent = FrozenAgent(Corridor(), seed=0, **SMALL).learn(200)
    assert not agent.w.any() and not agent.v.any()
    assert set(agent.env.actions) == {0, 1, 2}


class _Spaces(gym.Env):
    observation_space = gym.spaces.Box(0.0, 1.0, (1,), np.float64)

    def __init__(self, action_space):
        self.action_space = action_space


@pytest.mark.parametrize("space,match", [
    (gym.spaces.MultiDiscrete([2, 3]), "action_space MultiDiscrete is not supported: the agents take a 1-D "
                                       r"gymnasium.spaces.Box \(bounded\) or Discrete\(n\) with 2 <= n <= 64"),
    (gym.spaces.MultiBinary(3), "action_space MultiBinary is not supported"),
    (gym.spaces.Dict({"a": gym.spaces.Discrete(2)}), "action_space Dict is not supported"),
    (gym.spaces.Discrete(1), r"Discrete\(1\) is not supported: the softmax actor takes Discrete\(n\) with 2 <= n <= 64"),
    (gym.spaces.Discrete(65), r"Discrete\(65\) is not supported"),
])
def test_refused_action_spaces_name_what_is_supported(space, match):
    with pytest.raises(ValueError, match=match):
        ACAgent(_Spaces(space), **SMALL)


def test_tau_is_checked_and_only_for_discrete_spaces():
    assert ACAgent(Corridor(), **SMALL).hyperparameters["tau"] == 1.0
    for bad in (0.0, -1.0, math.inf, "1"):
        with pytest.raises(ValueError, match="tau must be"):
            ACAgent(Corridor(), **SMALL, tau=bad)
    box = gym.make("KACCartPole-v0")
    with pytest.raises(ValueError, match="tau is the softmax actor's temperature, for Discrete action spaces"):
        ACAgent(box, tau=1.0)
    assert "tau" not in ACAgent(box).hyperparameters   # a Box agent's hyperparameters are unchanged


def test_learn_trials_refuses_a_discrete_action():
    class Discretized(gym.ActionWrapper):
        def __init__(self, env):
            super().__init__(env)
            self.action_space = gym.spaces.Discrete(3)

        def action(self, action):
            return np.array([float(action) - 1.0], dtype=np.float32)

    agent = ACAgent(Discretized(gym.make("KACCartPole-v0")), seed=0)
    agent.learn(20)
    with pytest.raises(ValueError, match="learn_trials runs the paper's envs with their Box action"):
        agent.learn_trials(1)
