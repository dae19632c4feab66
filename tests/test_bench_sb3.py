"""kac-bench sb3 and throughput with tiny budgets (SB3 runs ~100 steps/s here)."""

import pytest

from bench_helpers import read, run_cli

pytest.importorskip("stable_baselines3")

pytestmark = pytest.mark.slow  # SB3 training runs (CI runs them; deselect with -m "not slow")

from kac_gym.benchmarks.protocols.sb3 import RUN_COLUMNS as SB3_RUNS  # noqa: E402


def test_sb3_cartpole_table(tmp_path):
    run_cli("sb3", "--env", "cartpole", "--algos", "ppo,sac,kac", "--runs", 2, "--budget", 200,
            "--success-steps", 40, "--workers", 1, "--out", tmp_path, "--quiet", "--no-plots")
    runs = read(tmp_path, "sb3_cartpole_runs.csv")
    assert list(runs.columns) == SB3_RUNS
    assert list(runs["algo"]) == ["ppo", "ppo", "sac", "sac", "kac", "kac"]
    summary = read(tmp_path, "sb3_cartpole_summary.csv")
    assert {"env_steps", "wall_s", "cpu_s", "steps_per_s_iqm", "success_env_steps_iqm",
            "success_ci_low", "success_ci_high"} <= set(summary.columns)
    trials = read(tmp_path, "sb3_cartpole_trials.csv")
    assert list(trials.columns) == ["algo", "run", "trial", "success", "steps"]
    # a success stops the run: its last trial is the successful one, at success-steps
    for row in runs[runs["success"]].itertuples():
        mine = trials[(trials["algo"] == row.algo) & (trials["run"] == row.run)]
        assert mine["success"].iloc[-1] and len(mine) == row.trials
        assert mine["steps"].iloc[-1] >= 40
        assert row.success_trial == row.trials and row.success_env_steps == row.env_steps
    assert (runs.loc[runs["algo"] == "sac", "env_steps"] <= 200).all()


def test_throughput_table(tmp_path):
    run_cli("throughput", "--algos", "kac", "--compiled-steps", 5000, "--gym-steps", 300,
            "--sb3-steps", 120, "--numpy-steps", 200, "--repeat", 2, "--out", tmp_path, "--quiet")
    table = read(tmp_path, "throughput.csv")
    assert list(table.columns) == ["algo", "path", "steps", "repeats", "wall_s", "steps_per_s",
                                   "median_steps_per_s", "vs_fastest", "vs_sb3", "vs_numpy"]
    assert list(table["path"]) == ["compiled", "compiled-acrobot", "gymnasium", "sb3", "sb3", "numpy"]
    assert table.loc[table["path"] == "numpy", "vs_numpy"].tolist() == [1.0]
    assert (table["repeats"] == 2).all()
    # the best repeat is at least as fast as the median one
    assert (table["steps_per_s"] >= table["median_steps_per_s"]).all()
    assert table["vs_fastest"].max() == 1.0
