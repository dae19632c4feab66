"""kac-bench gym with tiny budgets: files, resume, determinism, errors."""

import pytest

from bench_helpers import read, run_cli

GYM_RUNS = ["algo", "run", "seed", "success", "trials", "env_steps", "final_return", "best_return",
            "steps_to_target", "train_wall_to_target_s", "train_wall_s", "wall_s", "steps_per_s"]
WALL = ["train_wall_to_target_s", "train_wall_s", "wall_s", "steps_per_s"]
TINY = ["gym", "--env", "Pendulum-v1", "--runs", 2, "--budget", 400, "--eval-every", 200,
        "--eval-episodes", 2, "--workers", 1, "--quiet", "--no-plots"]


def test_gym_files_resume_and_determinism(tmp_path, capsys):
    out1, out2 = tmp_path / "a", tmp_path / "b"
    run_cli(*TINY, "--algos", "kac,ac", "--out", out1)
    runs = read(out1, "gym_runs.csv")
    assert list(runs.columns) == GYM_RUNS
    assert list(runs["algo"]) == ["kac", "kac", "ac", "ac"] and (runs["env_steps"] == 400).all()
    evals = read(out1, "gym_trials.csv")
    assert list(evals.columns) == ["algo", "run", "eval", "env_steps", "return_mean", "return_std",
                                   "train_wall_s"]
    assert list(evals["env_steps"][:2]) == [200, 400] and len(evals) == 8
    summary = read(out1, "gym_summary.csv")
    assert list(summary["algo"]) == ["kac", "ac"] and {"final_ci_low", "final_ci_high"} <= set(summary)
    before = (out1 / "gym_runs.csv").read_text()
    run_cli(*TINY, "--algos", "kac,ac", "--out", out1)  # resume: nothing to do
    assert (out1 / "gym_runs.csv").read_text() == before
    # fresh folder, algorithms added one at a time: same numbers, same row order
    run_cli(*TINY, "--algos", "ac", "--out", out2)
    capsys.readouterr()
    run_cli(*TINY, "--algos", "kac", "--out", out2)
    log = capsys.readouterr().err
    assert "running 2 runs" in log and "resuming" not in log  # ac's runs are not kac's
    a, b = read(out1, "gym_runs.csv"), read(out2, "gym_runs.csv")
    assert a.drop(columns=WALL).equals(b.drop(columns=WALL))
    assert read(out1, "gym_trials.csv").drop(columns="train_wall_s").equals(
        read(out2, "gym_trials.csv").drop(columns="train_wall_s"))
    run_cli(*TINY, "--algos", "kac", "--runs", 3, "--out", out2)
    assert "resuming, 2 of 3 runs already done" in capsys.readouterr().err


def test_gym_refuses_another_protocol_and_bad_envs(tmp_path, capsys):
    run_cli(*TINY, "--algos", "ac", "--runs", 1, "--out", tmp_path)
    with pytest.raises(SystemExit):
        run_cli(*TINY, "--algos", "ac", "--budget", 600, "--out", tmp_path)
    assert "budget" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        run_cli("gym", "--env", "Blackjack-v1", "--algos", "ac", "--out", tmp_path / "c", "--quiet")
    assert "needs a Box observation" in capsys.readouterr().err


def test_gym_sb3_run(tmp_path):
    pytest.importorskip("stable_baselines3")
    run_cli("gym", "--env", "Pendulum-v1", "--algos", "sac", "--runs", 1, "--budget", 200,
            "--eval-every", 100, "--eval-episodes", 1, "--workers", 1, "--quiet", "--out", tmp_path)
    runs = read(tmp_path, "gym_runs.csv")
    assert list(runs["algo"]) == ["sac"] and runs["trials"].iloc[0] == 2
    assert (tmp_path / "gym_learning_curve.png").exists()


def test_gym_sb3_algorithm_added_to_a_folder(tmp_path):
    pytest.importorskip("stable_baselines3")
    run_cli(*TINY, "--algos", "ac", "--runs", 1, "--out", tmp_path)
    run_cli("gym", "--env", "Pendulum-v1", "--algos", "sac", "--runs", 1, "--budget", 400,
            "--eval-every", 200, "--eval-episodes", 2, "--workers", 1, "--quiet", "--no-plots",
            "--out", tmp_path)
    assert list(read(tmp_path, "gym_runs.csv")["algo"]) == ["ac", "sac"]


def test_plot_command_redraws_a_gym_folder(tmp_path):
    pytest.importorskip("matplotlib")
    run_cli(*TINY, "--algos", "ac", "--runs", 1, "--out", tmp_path)
    assert not (tmp_path / "gym_learning_curve.png").exists()  # --no-plots
    run_cli("plot", tmp_path, "--quiet")
    assert (tmp_path / "gym_learning_curve.png").exists()


def test_gym_records_the_env_entries_in_its_protocol(tmp_path):
    import json

    run_cli(*TINY, "--runs", 1, "--algos", "kac,ac", "--out", tmp_path)
    protocol = json.loads((tmp_path / "config.json").read_text())["commands"]["gym"]["protocol"]
    import gymnasium as gym

    from kac_gym.agents import KACAgent
    from kac_gym.agents.api.preset_lookup import entry_for

    assert protocol["env_entry_kac"] == entry_for(gym.make("Pendulum-v1"), KACAgent)
    assert protocol["env_entry_kac"]["gamma"] == 0.95
    assert "env_entry_ac" not in protocol   # no AC entry for Pendulum-v1


def test_gym_refuses_to_resume_runs_made_with_another_entry(tmp_path, capsys, monkeypatch):
    from bench_helpers import usage_error
    from kac_gym.hyperparams import lookup

    real = lookup.env_entry
    monkeypatch.setattr(lookup, "env_entry", lambda name, env_id: None)   # runs made without the entry
    run_cli(*TINY, "--runs", 1, "--algos", "kac", "--out", tmp_path)
    monkeypatch.setattr(lookup, "env_entry", real)
    err = usage_error(capsys, *TINY, "--runs", 2, "--algos", "kac", "--out", tmp_path)
    assert 'env_entry_kac: null in the folder, {' in err and '"gamma": 0.95' in err


def test_gym_runs_our_agents_on_a_vector_action(tmp_path, capsys):
    """LunarLanderContinuous-v3 (2 actions): ours beside the controls; a matrix action is refused for them."""
    import gymnasium as gym
    import numpy as np

    from bench_helpers import usage_error

    pytest.importorskip("Box2D")
    run_cli("gym", "--env", "LunarLanderContinuous-v3", "--algos", "ac,random", "--runs", 1, "--budget", 200,
            "--eval-every", 100, "--eval-episodes", 1, "--workers", 1, "--quiet", "--no-plots", "--out", tmp_path)
    runs = read(tmp_path, "gym_runs.csv")
    assert list(runs["algo"]) == ["ac", "random"] and (runs["trials"] == 2).all()

    class MatrixAction(gym.Env):
        observation_space = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)
        action_space = gym.spaces.Box(-1.0, 1.0, (2, 2), np.float32)

    gym.register("MatrixActionGymTest-v0", entry_point=MatrixAction)
    err = usage_error(capsys, *TINY[:1], "--env", "MatrixActionGymTest-v0", "--algos", "kac,ppo",
                      "--out", tmp_path / "m", "--quiet")
    assert "--env 'MatrixActionGymTest-v0': action_space must have shape (D,), got (2, 2)" in err
    assert "sac,ppo" in err


def test_gym_on_inverted_pendulum_with_controls(tmp_path):
    import json

    pytest.importorskip("mujoco")
    from kac_gym.benchmarks.protocols.gym import default_target

    assert default_target("InvertedPendulum-v5") == 950.0 and default_target("Pendulum-v1") == -250.0
    run_cli("gym", "--env", "InvertedPendulum-v5", "--algos", "kac,random,frozen", "--runs", 1, "--budget", 200,
            "--eval-every", 100, "--eval-episodes", 2, "--workers", 1, "--quiet", "--no-plots", "--out", tmp_path)
    runs = read(tmp_path, "gym_runs.csv")
    assert list(runs["algo"]) == ["kac", "frozen", "random"] and (runs["trials"] == 2).all()
    random_row = runs[runs["algo"] == "random"].iloc[0]
    assert random_row["train_wall_s"] == 0.0 and random_row["steps_per_s"] != random_row["steps_per_s"]  # nan
    protocol = json.loads((tmp_path / "config.json").read_text())["commands"]["gym"]["protocol"]
    assert protocol["target"] == 950.0 and len(protocol["env_entry_kac"]["obs_low"]) == 4
    assert protocol["env_entry_frozen"] == protocol["env_entry_kac"] and "env_entry_random" not in protocol


def test_gym_controls_resume(tmp_path):
    """A control trains for 0 s: its steps_per_s is empty (no value), and a rerun resumes the folder."""
    run_cli(*TINY, "--algos", "random", "--out", tmp_path)
    before = (tmp_path / "gym_runs.csv").read_text()
    run_cli(*TINY, "--algos", "random", "--out", tmp_path)  # exited 2: "steps_per_s='nan'" (issue 29)
    assert (tmp_path / "gym_runs.csv").read_text() == before and "nan" not in before
    runs = read(tmp_path, "gym_runs.csv")
    assert (runs["train_wall_s"] == 0.0).all() and runs["steps_per_s"].isna().all()
    # a folder an older version wrote ('nan' for no value) resumes too
    legacy = before.replace(",\n", ",nan\n")
    (tmp_path / "gym_runs.csv").write_text(legacy)
    run_cli(*TINY, "--algos", "random", "--out", tmp_path)
    assert (tmp_path / "gym_runs.csv").read_text() == legacy


def test_gym_runs_discrete_actions_for_ours_the_controls_and_dqn(tmp_path, capsys):
    """CartPole-v1 (Discrete(2)): the softmax actor, the controls and DQN; SAC is refused there, DQN on a Box."""
    from bench_helpers import usage_error

    pytest.importorskip("stable_baselines3")
    run_cli("gym", "--env", "CartPole-v1", "--algos", "ac,frozen,random,dqn", "--runs", 1, "--budget", 300,
            "--eval-every", 150, "--eval-episodes", 2, "--workers", 1, "--quiet", "--no-plots", "--out", tmp_path)
    runs = read(tmp_path, "gym_runs.csv")
    assert list(runs["algo"]) == ["ac", "frozen", "random", "dqn"] and (runs["trials"] == 2).all()
    assert (runs["final_return"] > 0).all()
    err = usage_error(capsys, "gym", "--env", "CartPole-v1", "--algos", "ac,sac", "--out", tmp_path / "s", "--quiet")
    assert "--env 'CartPole-v1' has a Discrete action space, which sac can not take" in err
    err = usage_error(capsys, *TINY, "--algos", "dqn", "--out", tmp_path / "d")
    assert "--env 'Pendulum-v1' has a Box action space, which dqn can not take" in err
