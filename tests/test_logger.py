"""learn()'s log, as SB3's off-policy algorithms write it: keys, the 100-episode window, dump times."""

import importlib.util

import gymnasium as gym
import numpy as np
import pandas as pd
import pytest

import kac_gym  # noqa: F401
from kac_gym.agents import ACAgent, FastAHCAgent, KACAgent
from kac_gym.agents.api import base_agent

AGENTS = [KACAgent, FastAHCAgent, ACAgent]
KEYS = {"step", "time/episodes", "rollout/ep_rew_mean", "rollout/ep_len_mean", "time/fps",
        "time/time_elapsed", "time/total_timesteps", "train/td_error", "train/sigma", "train/value"}


class EndlessEnv(gym.Env):
    """A 1-D random walk that never ends an episode (reward -|x|)."""

    observation_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)
    action_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.x = 0.0
        return np.zeros(1, np.float32), {}

    def step(self, action):
        self.x = float(np.clip(0.9 * self.x + 0.1 * float(action[0]), -1.0, 1.0))
        return np.array([self.x], np.float32), -abs(self.x), False, False, {}


def _episodes(agent, total, **learn_kwargs):
    """learn(total) and the (reward, length, step) of every episode, seen by a callback."""
    episodes = []

    def collect(locals_, globals_):
        info = locals_["infos"][0]
        if "episode" in info:
            episodes.append((info["episode"]["r"], info["episode"]["l"], locals_["self"].num_timesteps))

    agent.learn(total, callback=collect, **learn_kwargs)
    return episodes


@pytest.mark.parametrize("cls", AGENTS)
def test_keys(cls):
    agent = cls("KACCartPole-v0", seed=0)
    agent.learn(500, log_interval=1)
    assert agent.logger.history, "no dump"
    for row in agent.logger.history:
        assert set(row) == KEYS
    last = agent.logger.history[-1]
    assert last["time/total_timesteps"] == last["step"] == agent.num_timesteps - agent._ep_len
    assert last["time/episodes"] == agent._episode_num
    assert isinstance(last["time/fps"], int) and last["time/fps"] > 0
    assert 0.0 < last["train/sigma"] <= agent.hyperparameters["k1"]


def test_rollout_means_over_the_last_100_episodes():
    agent = KACAgent(gym.make("KACCartPole-v0", max_episode_steps=30), seed=0)
    episodes = _episodes(agent, 5_000, log_interval=1)
    assert len(episodes) > 150
    assert len(agent.ep_info_buffer) == 100
    for row in agent.logger.history[-3:]:
        window = [e for e in episodes if e[2] <= row["step"]][-100:]
        assert row["rollout/ep_rew_mean"] == pytest.approx(np.mean([e[0] for e in window]))
        assert row["rollout/ep_len_mean"] == pytest.approx(np.mean([e[1] for e in window]))
    # the window carries over when learning continues, and starts afresh when the count resets
    more = _episodes(agent, 100, log_interval=1, reset_num_timesteps=False)
    window = [e[1] for e in (episodes + more)][-100:]
    assert agent.logger.history[-1]["rollout/ep_len_mean"] == pytest.approx(np.mean(window))
    first = _episodes(agent, 100, log_interval=1)
    assert len(agent.ep_info_buffer) == len(first)


def test_train_means_are_means_since_the_last_dump(monkeypatch):
    """train/* are the means of each step's delta, sigma and V(s), spied on the step kernel's inputs / result."""
    seen = {"td_error": [], "sigma": [], "value": []}
    learn_step_kernel = base_agent.learn_step_kernel

    def spy(*args):
        v, cells, sigma = args[3], args[11], args[-1]  # learn_step_packed(next_obs, r, terminal, v, ..., w, cells, ...)
        seen["value"].append(v[cells[1]].sum())  # V(s) from the critic cells of s, before the update
        seen["sigma"].append(sigma)
        delta = learn_step(*args)
        seen["td_error"].append(delta)
        return delta

    learn_step = None

    def spy_kernel(kind):
        nonlocal learn_step
        learn_step = learn_step_kernel(kind)
        return spy

    monkeypatch.setattr(base_agent, "learn_step_kernel", spy_kernel)
    # the paper's step (the generic preset's options off), whose kernel the spy wraps
    agent = KACAgent(EndlessEnv(), seed=0, obs_low=[-1.0], obs_high=[1.0], step_size_per_tiling=False,
                     td_scale_rate=0.0, clip_aware=False, lam=0.0)
    agent.learn(2_000, log_interval=1)
    first, second = agent.logger.history
    for name, values in seen.items():
        assert len(values) == 2_000
        assert first[f"train/{name}"] == pytest.approx(np.mean(values[:1000]))
        assert second[f"train/{name}"] == pytest.approx(np.mean(values[1000:]))
    assert np.std(seen["value"]) > 0  # the critic learned: V(s) varies


@pytest.mark.parametrize(("log_interval", "steps"), [(1, [1000, 2000, 3000]), (2, [2000]), (None, [])])
def test_dumps_inside_a_long_episode(log_interval, steps):
    agent = ACAgent(EndlessEnv(), seed=0, obs_low=[-1.0], obs_high=[1.0])
    agent.learn(3_500, log_interval=log_interval)
    assert [row["step"] for row in agent.logger.history] == steps
    assert all("rollout/ep_rew_mean" not in row for row in agent.logger.history)  # no episode ended


def test_sb3_logger_formats(tmp_path):
    logger_module = pytest.importorskip("stable_baselines3.common.logger")
    agent = KACAgent("KACCartPole-v0", seed=0)
    agent.set_logger(logger_module.configure(str(tmp_path), ["csv"]))
    agent.learn(400, log_interval=2)
    agent.logger.close()
    progress = pd.read_csv(tmp_path / "progress.csv")
    assert KEYS - {"step"} <= set(progress.columns)
    assert len(progress) >= 1 and progress["time/total_timesteps"].iloc[-1] <= 400


def test_set_logger_refuses_a_non_logger():
    with pytest.raises(ValueError, match="record"):
        KACAgent("KACCartPole-v0").set_logger(print)


@pytest.mark.skipif(importlib.util.find_spec("tensorboard") is not None, reason="tensorboard is installed")
def test_tensorboard_log_without_tensorboard_names_the_extra(tmp_path):
    with pytest.raises(ImportError, match=r'kac-gym\[sb3,tensorboard\]'):
        KACAgent("KACCartPole-v0", tensorboard_log=str(tmp_path))


def test_tensorboard_log_writes_runs(tmp_path):
    pytest.importorskip("tensorboard")
    pytest.importorskip("stable_baselines3")
    agent = KACAgent("KACCartPole-v0", seed=0, tensorboard_log=str(tmp_path))
    agent.learn(300, log_interval=1, tb_log_name="kac")
    agent.learn(300, log_interval=1, tb_log_name="kac")
    agent.learn(300, log_interval=1, tb_log_name="kac", reset_num_timesteps=False)
    runs = sorted(p.name for p in tmp_path.iterdir())
    assert runs == ["kac_1", "kac_2"]
    assert any(p.name.startswith("events.out.tfevents") for p in (tmp_path / "kac_2").iterdir())


@pytest.mark.parametrize("cls", AGENTS)
def test_progress_bar_counts_every_step(cls, capsys):
    """learn(progress_bar=True) shows a tqdm bar on stderr that reaches total_timesteps."""
    agent = cls("KACCartPole-v0", seed=0)
    assert agent.learn(300, progress_bar=True) is agent
    assert agent.num_timesteps == 300
    assert "300/300" in capsys.readouterr().err
