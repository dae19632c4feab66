"""CMAC input ranges: the unbounded-space error, the seeded warm-up, re-ranging under observation wrappers."""

import warnings

import gymnasium as gym
import numpy as np
import pytest

import kac_gym  # noqa: F401
from kac_gym.agents import ACAgent, KACAgent
from kac_gym.agents.presets import ACROBOT_PRESET, CARTPOLE_PRESET
from kac_gym.hyperparams import WARMUP_STEPS, warmup_ranges


class Ramp(gym.Env):
    """obs = [t, -2 t, 5] at step t of an episode of 4 steps; actions ignored; unbounded space."""

    def __init__(self, act_shape=(1,)):
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (3,), np.float64)
        self.action_space = gym.spaces.Box(-1.0, 1.0, act_shape, np.float32)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.t = 0
        return self._obs(), {}

    def _obs(self):
        return np.array([self.t, -2.0 * self.t, 5.0])

    def step(self, action):
        self.t += 1
        return self._obs(), 0.0, self.t >= 4, False, {}


def test_unbounded_space_error_says_what_to_pass():
    with pytest.raises(ValueError, match=r"unbounded in dimension\(s\) \[0, 1, 2\].*obs_low=\[\.\.\.\] and "
                                         r"obs_high=\[\.\.\.\] \(3 values each\), or obs_range='warmup'"):
        KACAgent(Ramp())


def test_warmup_range_by_hand():
    """min / max of every observation, widened by 10% of the width (1.0 for a constant dimension)."""
    low, high = warmup_ranges(Ramp(), steps=10, seed=0)
    assert low == pytest.approx([0 - 0.4, -8 - 0.8, 4.0])
    assert high == pytest.approx([4 + 0.4, 0 + 0.8, 6.0])
    low, high = warmup_ranges(Ramp(), steps=2, seed=0, margin=0.0)   # one unfinished episode: t = 0, 1, 2
    assert low == pytest.approx([0.0, -4.0, 4.0]) and high == pytest.approx([2.0, 0.0, 6.0])


def test_warmup_is_seeded_and_clipped_to_the_space():
    env = gym.make("Pendulum-v1")   # Box([-1, -1, -8], [1, 1, 8])
    a = warmup_ranges(env, steps=500, seed=3)
    assert warmup_ranges(gym.make("Pendulum-v1"), steps=500, seed=3) == a
    assert warmup_ranges(gym.make("Pendulum-v1"), steps=500, seed=4) != a
    low, high = a
    assert low[:2] == [-1.0, -1.0] and high[1] == 1.0   # widened beyond +-1: clipped to the space
    assert all(-1.0 <= x <= 1.0 for x in high[:2])
    assert -8.0 <= low[2] < 0.0 < high[2] <= 8.0


def test_agent_warmup_leaves_its_training_streams_unchanged():
    """obs_range='warmup' = passing the same ranges by hand, bit for bit (the env is re-seeded)."""
    warm = ACAgent("Pendulum-v1", obs_range="warmup", seed=5)
    low, high = warmup_ranges(gym.make("Pendulum-v1"), seed=5)
    assert warm.hyperparameters["obs_low"] == low and warm.hyperparameters["obs_high"] == high
    assert ACAgent("Pendulum-v1", obs_range="warmup", seed=5).hyperparameters == warm.hyperparameters
    by_hand = ACAgent("Pendulum-v1", obs_low=low, obs_high=high, seed=5)
    warm.learn(400)
    by_hand.learn(400)
    np.testing.assert_array_equal(warm.w, by_hand.w)
    np.testing.assert_array_equal(warm.v, by_hand.v)


def test_warmup_default_steps_on_an_unbounded_space():
    agent = KACAgent(Ramp(), obs_range="warmup", seed=0)
    assert agent.hyperparameters["obs_low"] == pytest.approx([-0.4, -8.8, 4.0])
    assert WARMUP_STEPS == 10_000


def test_bad_obs_range_arguments():
    with pytest.raises(ValueError, match="obs_range must be None or 'warmup'"):
        KACAgent("Pendulum-v1", obs_range="auto")
    with pytest.raises(ValueError, match="either obs_range='warmup' or obs_low / obs_high"):
        KACAgent("Pendulum-v1", obs_range="warmup", obs_low=[-1, -1, -8])


def test_matrix_action_refused_with_the_action_error():
    with pytest.raises(ValueError, match=r"action_space must be 1-D, got shape \(2, 2\)"):
        KACAgent(Ramp(act_shape=(2, 2)))


def test_vector_action_gets_the_same_range_rules():
    with pytest.raises(ValueError, match=r"unbounded in dimension\(s\) \[0, 1, 2\]"):
        KACAgent(Ramp(act_shape=(2,)))
    agent = KACAgent(Ramp(act_shape=(2,)), obs_range="warmup", seed=0)
    assert agent.hyperparameters["obs_low"] == pytest.approx([-0.4, -8.8, 4.0])


def _assert_no_warning(make):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        return make()


def test_wrapper_that_changes_the_space_re_ranges_with_a_warning():
    # an unbounded wrapped space -> the warm-up
    unbounded = gym.spaces.Box(-np.inf, np.inf, (4,), np.float32)
    with pytest.warns(UserWarning, match=r"^KACCartPole-v0: a wrapper changes the observation space .*"
                                         r"warm-up \(obs_range='warmup'\); pass obs_low / obs_high"):
        agent = KACAgent(gym.wrappers.TransformObservation(gym.make("KACCartPole-v0"), lambda o: o, unbounded),
                         seed=0)
    assert agent.hyperparameters["obs_low"] != list(CARTPOLE_PRESET["obs_low"])
    # a rescaling TransformObservation stating its (bounded) space -> that space's bounds
    base = gym.make("KACAcrobot-v0")
    space = gym.spaces.Box(2 * base.observation_space.low, 2 * base.observation_space.high, dtype=np.float32)
    with pytest.warns(UserWarning, match="the wrapped space's bounds") as record:
        agent = KACAgent(gym.wrappers.TransformObservation(base, lambda o: 2 * o, space), seed=0)
    assert len(record) == 1 and "\n" not in str(record[0].message)
    assert record[0].filename == __file__  # the user's line, not kac_gym's (it named sb3_signature.py)
    np.testing.assert_allclose(agent.hyperparameters["obs_low"], space.low)
    np.testing.assert_allclose(agent.hyperparameters["obs_high"], space.high)


def test_no_warning_when_the_space_is_kept_or_ranges_are_given():
    agent = _assert_no_warning(lambda: KACAgent(gym.wrappers.TimeLimit(gym.make("KACCartPole-v0"), 100)))
    assert agent.hyperparameters["obs_low"] == pytest.approx(CARTPOLE_PRESET["obs_low"])
    wrapped = gym.wrappers.NormalizeObservation(gym.make("KACAcrobot-v0"))
    agent = _assert_no_warning(lambda: KACAgent(wrapped, obs_low=[-5] * 4, obs_high=[5] * 4))
    assert agent.hyperparameters["obs_high"] == [5.0] * 4
    agent = _assert_no_warning(lambda: KACAgent("KACAcrobot-v0"))
    assert agent.hyperparameters["obs_high"] == pytest.approx(ACROBOT_PRESET["obs_high"])
    # a generic-preset env (no preset ranges) under a wrapper: the wrapped space, no warning
    space = gym.spaces.Box(np.array([-2, -2, -16.0]), np.array([2, 2, 16.0]), dtype=np.float64)
    agent = _assert_no_warning(lambda: ACAgent(gym.wrappers.TransformObservation(
        gym.make("Pendulum-v1"), lambda o: 2 * o, space)))
    assert agent.hyperparameters["obs_high"] == [2.0, 2.0, 16.0]


def test_an_updating_normalize_observation_is_refused_naming_the_fixes():
    """Under gymnasium's NormalizeObservation the agents did not learn (10.6-step cart-pole episodes
    after 50k steps, issue 29): its statistics move every CMAC tile while the agent learns."""
    for obs_range in (None, "warmup"):
        with pytest.raises(ValueError) as exc:
            KACAgent(gym.wrappers.NormalizeObservation(gym.make("KACCartPole-v0")), seed=0,
                     obs_range=obs_range)
        message = str(exc.value)
        assert message.startswith("KACCartPole-v0: gymnasium's NormalizeObservation updates its statistics")
        assert "drop the wrapper" in message and "env.update_running_mean = False" in message
        assert "\n" not in message


def test_learn_trials_refuses_a_wrapper_that_changes_the_space():
    env = gym.wrappers.NormalizeObservation(gym.make("KACCartPole-v0"))
    env.update_running_mean = False
    agent = KACAgent(env, seed=0)
    with pytest.raises(ValueError, match="a wrapper of this env changes the observation space"):
        agent.learn_trials(max_trials=2)


@pytest.mark.slow
@pytest.mark.parametrize("algo", ["kac", "fast-ahc"])
def test_a_frozen_normalize_observation_learns_as_the_raw_env(algo):
    """Statistics frozen after a warm-up: the raw ranges are mapped through them (the same tiles, in
    normalised units), and the agent balances the pole as on the raw env."""
    from kac_gym.agents import make_agent

    env = gym.wrappers.NormalizeObservation(gym.make("KACCartPole-v0", max_episode_steps=12000))
    warmup_ranges(env, seed=0)  # the statistics of 10000 random-policy steps
    env.update_running_mean = False
    stats = env.obs_rms.mean.copy(), np.sqrt(env.obs_rms.var + env.epsilon)
    agent = _assert_no_warning(lambda: make_agent(algo, env, seed=0))
    np.testing.assert_allclose(agent.hyperparameters["obs_low"],
                               (np.array(CARTPOLE_PRESET["obs_low"]) - stats[0]) / stats[1])
    raw = make_agent(algo, gym.make("KACCartPole-v0", max_episode_steps=12000), seed=0)
    for a in (agent, raw):
        a.learn(50_000)
    lengths = [e["l"] for e in agent.ep_info_buffer]
    assert np.mean(lengths[-5:]) > 1000, lengths[-10:]  # the raw env's agent: the same
    assert lengths == [e["l"] for e in raw.ep_info_buffer]
