"""kac-bench end to end with tiny budgets: schemas, tables, plots."""

import json

import pytest

from bench_helpers import TINY_ACROBOT, TINY_CARTPOLE, read, run_cli

CARTPOLE_RUNS = ["algo", "run", "seed", "success", "trials", "env_steps", "wall_s"]
CARTPOLE_SUMMARY = ["algo", "runs", "successes", "success_rate", "min_trials", "max_trials",
                    "mean_trials", "median_trials", "mean_ci_low", "mean_ci_high", "env_steps",
                    "wall_s"]
ACROBOT_TRIALS = ["algo", "seed", "trial", "success", "steps"]
ACROBOT_SUMMARY = ["algo", "seeds", "trials", "successes", "success_rate", "min_steps",
                   "max_steps", "mean_steps", "median_steps", "env_steps", "wall_s"]


def test_cartpole_files_and_schemas(tmp_path, capsys):
    assert run_cli(*TINY_CARTPOLE, "--trajectories", "--workers", 1, "--out", tmp_path) == 0
    runs = read(tmp_path, "cartpole_runs.csv")
    assert list(runs.columns) == CARTPOLE_RUNS
    assert list(runs["algo"]) == ["kac"] * 3 + ["fast-ahc"] * 3 + ["ac"] * 3
    assert list(runs["run"]) == [0, 1, 2] * 3
    assert (runs["trials"] <= 30).all()
    # paired comparison: the same seed for every algorithm of a run index
    assert runs.groupby("run")["seed"].nunique().eq(1).all()
    summary = read(tmp_path, "cartpole_summary.csv")
    assert list(summary.columns) == CARTPOLE_SUMMARY
    assert list(summary["runs"]) == [3, 3, 3]
    trials = read(tmp_path, "cartpole_trials.csv")
    assert list(trials.columns) == ["algo", "run", "trial", "steps"]
    assert trials.groupby(["algo", "run"]).size().sum() == len(trials)
    for algo in ("kac", "fast-ahc", "ac"):
        traj = read(tmp_path, f"cartpole_trajectory_{algo}.csv")
        assert list(traj.columns[:6]) == ["algo", "run", "trial", "success", "step", "time_s"]
        assert {"x", "theta", "action"} <= set(traj.columns)
    config = json.loads((tmp_path / "config.json").read_text())
    entry = config["commands"]["cartpole"]
    assert entry["protocol"]["runs"] == 3
    assert {"numpy", "numba", "gymnasium", "kac-gym"} <= set(entry["versions"])
    assert "commit" in entry["git"]
    out = capsys.readouterr().out
    assert "Table II" in out and "11/954/192" in out


def test_acrobot_files_and_schemas(tmp_path, capsys):
    assert run_cli(*TINY_ACROBOT, "--workers", 1, "--out", tmp_path) == 0
    trials = read(tmp_path, "acrobot_trials.csv")
    assert list(trials.columns) == ACROBOT_TRIALS
    assert len(trials) == 5 * 2 * 20  # the three agents and, by default, the two controls
    assert (trials["steps"] <= 100).all()
    summary = read(tmp_path, "acrobot_summary.csv")
    assert list(summary.columns) == ACROBOT_SUMMARY
    assert list(summary["algo"]) == ["kac", "fast-ahc", "ac", "frozen", "random"]
    assert list(summary["trials"]) == [40] * 5
    assert list(summary["seeds"]) == [2] * 5
    assert "56/290/157" in capsys.readouterr().out


def test_plot_command_writes_png_and_svg(tmp_path):
    pytest.importorskip("matplotlib")
    run_cli(*TINY_CARTPOLE, "--trajectories", "--workers", 1, "--out", tmp_path)
    run_cli(*TINY_ACROBOT, "--trajectories", "--workers", 1, "--out", tmp_path)
    assert run_cli("plot", tmp_path, "--quiet") == 0
    for name in ("cartpole_trials_to_success", "cartpole_learning_curve", "cartpole_trajectory",
                 "acrobot_steps_per_success", "acrobot_learning_curve", "acrobot_trajectory"):
        png, svg = tmp_path / f"{name}.png", tmp_path / f"{name}.svg"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
        assert b"<svg" in svg.read_bytes()[:2000], name


def test_table_command_writes_plots_unless_disabled(tmp_path):
    pytest.importorskip("matplotlib")
    args = [a for a in TINY_CARTPOLE if a != "--no-plots"]
    run_cli(*args, "--runs", 2, "--algos", "kac", "--workers", 1, "--out", tmp_path)
    assert (tmp_path / "cartpole_trials_to_success.png").stat().st_size > 0
