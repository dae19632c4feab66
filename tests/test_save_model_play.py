"""--save-model on the table commands, then ``kac-bench play`` on a saved agent."""

import importlib.util

import gymnasium as gym
import numpy as np
import pytest
from bench_helpers import TINY_ACROBOT, TINY_CARTPOLE, run_cli, usage_error

import kac_gym  # noqa: F401
from kac_gym.agents import BaseAgent, make_agent
from kac_gym.benchmarks.execution import run_seed


def test_save_model_writes_each_runs_trained_agent(tmp_path):
    assert run_cli(*TINY_CARTPOLE, "--algos", "kac,fast-ahc,random", "--save-model",
                   "--workers", 2, "--out", tmp_path) == 0
    names = sorted(p.name for p in (tmp_path / "models").iterdir())
    assert names == [f"cartpole_{a}_run{r}.zip" for a in ("fast-ahc", "kac") for r in range(3)]
    # the saved agent is the run's: the same seed and protocol give the same weights
    for algo in ("kac", "fast-ahc"):
        saved = BaseAgent.load(tmp_path / "models" / f"cartpole_{algo}_run1.zip")
        env = gym.make("KACCartPole-v0", max_episode_steps=200)
        agent = make_agent(algo, env, seed=run_seed(0, 1))
        agent.learn_trials(max_trials=30, max_steps=200, stop_on_success=True)
        assert type(saved) is type(agent)
        for name in ("w", "v", "P", "z"):
            np.testing.assert_array_equal(getattr(saved, name), getattr(agent, name), err_msg=name)
    assert not list(tmp_path.glob("models/.*.tmp"))  # atomic writes leave no temporary file


def test_save_model_acrobot(tmp_path):
    assert run_cli(*TINY_ACROBOT, "--algos", "kac,frozen", "--save-model", "--workers", 1,
                   "--out", tmp_path) == 0
    assert len(list((tmp_path / "models").glob("acrobot_*_run*.zip"))) == 4


def test_no_models_without_the_flag(tmp_path):
    run_cli(*TINY_CARTPOLE, "--algos", "kac", "--workers", 1, "--out", tmp_path)
    assert not (tmp_path / "models").exists()


def test_save_model_refused_on_sb3_tables(tmp_path, capsys):
    err = usage_error(capsys, "gym", "--env", "Pendulum-v1", "--algos", "kac", "--runs", 1,
                      "--budget", 200, "--eval-every", 100, "--save-model", "--out", tmp_path)
    assert "--save-model: the cartpole and acrobot commands only" in err


@pytest.fixture(scope="module")
def model(tmp_path_factory):
    out = tmp_path_factory.mktemp("play")
    run_cli("cartpole", "--runs", 1, "--algos", "kac", "--save-model", "--quiet", "--no-plots",
            "--workers", 1, "--out", out)
    return out / "models" / "cartpole_kac_run0.zip"


def test_play_a_saved_agent(model, capsys):
    assert run_cli("play", model, "--env", "KACCartPoleSurvival-v0", "--episodes", 2,
                   "--max-episode-steps", 500) == 0
    out = capsys.readouterr().out
    assert "episode 1: return 500, length 500, truncated" in out   # it balances
    assert "KACCartPoleSurvival-v0: mean return 500 +/- 0 over 2 episodes" in out


def test_play_usage_errors(model, tmp_path, capsys):
    err = usage_error(capsys, "play", model, "--env", "KACAcrobot-v0")
    assert "does not fit --env KACAcrobot-v0" in err and "observation spaces do not match" in err
    assert "no such model file" in usage_error(capsys, "play", tmp_path / "none.zip", "--env",
                                               "KACCartPole-v0")
    bad = tmp_path / "bad.zip"
    bad.write_bytes(b"not a zip")
    assert str(bad) in usage_error(capsys, "play", bad, "--env", "KACCartPole-v0")
    assert "--env NoSuchEnv-v0" in usage_error(capsys, "play", model, "--env", "NoSuchEnv-v0")
    assert "--episodes must be >= 1" in usage_error(capsys, "play", model, "--env",
                                                    "KACCartPole-v0", "--episodes", 0)


@pytest.mark.skipif(importlib.util.find_spec("av") is None, reason="needs PyAV (video extra)")
def test_video_of_a_saved_agent(model, tmp_path):
    pytest.importorskip("pygame")
    assert run_cli("play", model, "--env", "KACCartPole-v0", "--max-episode-steps", 50,
                   "--video", tmp_path / "videos") == 0
    videos = list((tmp_path / "videos").glob("*.mp4"))
    assert len(videos) == 1 and videos[0].stat().st_size > 0


def test_save_model_folder_errors(tmp_path, capsys):
    """A file where OUT/models should be, a folder where a model should be: one-line errors."""
    out = tmp_path / "out"
    assert run_cli(*TINY_CARTPOLE, "--runs", 1, "--algos", "kac", "--workers", 1, "--out", out) == 0
    (out / "models").write_text("not a folder")
    err = usage_error(capsys, *TINY_CARTPOLE, "--runs", 2, "--algos", "kac", "--save-model",
                      "--workers", 1, "--out", out)
    assert f"--save-model's folder {out / 'models'}: not a folder" in err
    (out / "models").unlink()
    (out / "models" / "cartpole_kac_run1.zip").mkdir(parents=True)
    err = usage_error(capsys, *TINY_CARTPOLE, "--runs", 2, "--algos", "kac", "--save-model",
                      "--workers", 1, "--out", out)
    assert f"cannot save the trained agent {out / 'models' / 'cartpole_kac_run1.zip'} (Is a directory)" in err


def test_a_full_disk_while_saving_a_model_is_an_error_then_resumes(tmp_path, capsys, monkeypatch):
    import errno
    import os

    from kac_gym.benchmarks import store

    real_write = store.write_bytes_atomic

    def full_disk(path, data, **kwargs):
        if str(path).endswith(".zip"):
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real_write(path, data, **kwargs)

    monkeypatch.setattr(store, "write_bytes_atomic", full_disk)
    argv = [*TINY_CARTPOLE, "--runs", 2, "--algos", "kac", "--save-model", "--workers", 1,
            "--out", tmp_path]
    err = usage_error(capsys, *argv)
    assert "cannot save the trained agent" in err and "(No space left on device)" in err
    assert not list((tmp_path / "models").iterdir())  # no partial model
    monkeypatch.setattr(store, "write_bytes_atomic", real_write)
    assert run_cli(*argv) == 0  # the disk has room again: the rerun resumes
    assert sorted(p.name for p in (tmp_path / "models").iterdir()) == [
        "cartpole_kac_run0.zip", "cartpole_kac_run1.zip"]
