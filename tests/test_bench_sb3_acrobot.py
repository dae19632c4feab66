"""kac-bench sb3 --env acrobot: the whole-budget protocol, with tiny budgets."""

import numpy as np
import pandas as pd
import pytest

from bench_helpers import read, run_cli

from kac_gym.benchmarks.protocols.sb3 import RUN_COLUMNS, TRIAL_COLUMNS

pytestmark = pytest.mark.slow  # SB3 training runs (CI runs them; deselect with -m "not slow")

TIMING = ["wall_s", "cpu_s", "steps_per_s", "success_wall_s", "success_cpu_s"]
BUDGET, MAX_STEPS = 1500, 100


def _acrobot(out, algos: str, runs: int = 2, workers: int = 1, *extra):
    """A tiny ``kac-bench sb3 --env acrobot`` into ``out``."""
    run_cli("sb3", "--env", "acrobot", "--algos", algos, "--runs", runs, "--budget", BUDGET,
            "--max-steps", MAX_STEPS, "--workers", workers, "--out", out, "--quiet",
            "--no-plots", *extra)
    return read(out, "sb3_acrobot_runs.csv"), read(out, "sb3_acrobot_trials.csv")


def _check_episodes(runs: pd.DataFrame, trials: pd.DataFrame) -> None:
    """The acrobot protocol's invariants between the runs and the trials files."""
    for row in runs.itertuples():
        mine = trials[(trials["algo"] == row.algo) & (trials["run"] == row.run)]
        steps, success = mine["steps"].to_numpy(), mine["success"].to_numpy(bool)
        # the whole budget is spent, episode after episode, each of <= MAX_STEPS steps
        assert row.env_steps == BUDGET == steps.sum() and len(mine) == row.trials
        assert list(mine["trial"]) == list(range(1, row.trials + 1))
        assert steps.max() <= MAX_STEPS
        # an acrobot episode ends early only at the goal: every short episode but a
        # last one cut by the budget is a success, and every success is one
        short = steps[:-1] < MAX_STEPS
        assert (success[:-1] == short).all()
        assert row.success == success.any()
        if row.success:
            first = int(np.flatnonzero(success)[0])
            assert row.success_trial == first + 1
            assert row.success_env_steps == steps[: first + 1].sum()
            assert 0 < row.success_wall_s <= row.wall_s and 0 <= row.success_cpu_s <= row.cpu_s
        else:
            assert np.isnan(row.success_trial) and np.isnan(row.success_wall_s)


def test_acrobot_csv_schema_and_goal_is_success(tmp_path):
    pytest.importorskip("stable_baselines3")
    # the 2.5 N m acrobot with the paper's agents, where these seeds reach the goal in this budget
    runs, trials = _acrobot(tmp_path, "a2c,kac,fast-ahc", 2, 1, "--env-arg", "max_torque=2.5",
                            "--agent-arg", "kac:preset=\"paper\"", "--agent-arg", "fast-ahc:preset=\"paper\"")
    assert list(runs.columns) == RUN_COLUMNS
    assert list(trials.columns) == TRIAL_COLUMNS
    assert list(runs["algo"]) == ["a2c", "a2c", "kac", "kac", "fast-ahc", "fast-ahc"]
    _check_episodes(runs, trials)
    # with these seeds some runs reach the goal and do not stop there
    assert runs["success"].any()
    assert (trials.groupby(["algo", "run"])["success"].sum() >= 1).any()
    summary = read(tmp_path, "sb3_acrobot_summary.csv")
    assert {"goal_fraction_iqm", "goal_fraction_last10_iqm", "success_cpu_s_iqm"} <= set(summary)
    assert list(summary["runs"]) == [2, 2, 2]


def test_callback_counts_the_goal_as_success_and_goes_on():
    pytest.importorskip("stable_baselines3")
    from kac_gym.benchmarks.protocols.sb3 import trial_callback

    cb = trial_callback("acrobot", episode_steps=3, budget=100)

    def step(done: bool, truncated: bool = False) -> bool:
        cb.locals = {"dones": [done], "infos": [{"TimeLimit.truncated": truncated} if done else {}]}
        return cb._on_step()

    assert step(False) and step(False) and step(True, truncated=True)   # 3 steps, time limit
    assert step(False) and step(True)                                  # the goal after 2 steps
    assert cb.successes == [False, True] and cb.lengths == [3, 2]
    assert cb.first_success is not None
    assert step(True)                           # the acrobot run goes on after its success
    cart = trial_callback("cartpole", episode_steps=2, budget=100)
    cart.locals = {"dones": [False], "infos": [{}]}
    cart._on_step()
    cart.locals = {"dones": [True], "infos": [{"TimeLimit.truncated": True}]}
    assert cart._on_step() is False             # the cart-pole run stops at its success
    budget = trial_callback("acrobot", episode_steps=300, budget=2)
    budget.locals = {"dones": [False], "infos": [{}]}
    assert budget._on_step() and not budget._on_step()      # the budget stops PPO / A2C too
    budget.close_partial_episode()
    assert budget.lengths == [2] and budget.successes == [False]


def test_acrobot_resume_after_an_interrupted_run(tmp_path):
    pytest.importorskip("stable_baselines3")
    fresh_runs, fresh_trials = _acrobot(tmp_path / "fresh", "a2c,kac")
    out = tmp_path / "resumed"
    _acrobot(out, "a2c,kac")
    # interrupt: the last run's row is lost after its trial rows were written
    lines = (out / "sb3_acrobot_runs.csv").read_text().splitlines(keepends=True)
    (out / "sb3_acrobot_runs.csv").write_text("".join(lines[:-1]))
    (out / "sb3_acrobot_summary.csv").unlink()
    runs, trials = _acrobot(out, "a2c,kac")
    pd.testing.assert_frame_equal(runs.drop(columns=TIMING), fresh_runs.drop(columns=TIMING))
    pd.testing.assert_frame_equal(trials, fresh_trials)


def test_acrobot_agent_rows_do_not_depend_on_workers(tmp_path):
    one_runs, one_trials = _acrobot(tmp_path / "one", "kac,fast-ahc,ac", 3, 1)
    two_runs, two_trials = _acrobot(tmp_path / "two", "kac,fast-ahc,ac", 3, 2)
    pd.testing.assert_frame_equal(one_runs.drop(columns=TIMING), two_runs.drop(columns=TIMING))
    pd.testing.assert_frame_equal(one_trials, two_trials)
    _check_episodes(one_runs, one_trials)


@pytest.mark.parametrize("algo", ["kac", "fast-ahc", "ac"])
def test_split_at_first_success_gives_the_same_episodes(algo):
    """The protocol's two learn_trials calls equal one stop_on_success=False call."""
    from kac_gym.agents import make_agent
    from kac_gym.benchmarks.execution import make_env

    kw = dict(max_steps=300, record_trajectory=False)
    env_kw = {"max_torque": 2.5}  # the paper's agents reach the goal there within 6000 steps
    one = make_agent(algo, make_env("acrobot", 300, env_kw), seed=3, preset="paper").learn_trials(
        6000, stop_on_success=False, total_timesteps=6000, **kw)
    agent = make_agent(algo, make_env("acrobot", 300, env_kw), seed=3, preset="paper")
    first = agent.learn_trials(6000, stop_on_success=True, total_timesteps=6000, **kw)
    rest = agent.learn_trials(6000, stop_on_success=False, total_timesteps=6000 - first.env_steps,
                              **kw)
    assert first.trial_success.any()
    np.testing.assert_array_equal(np.r_[first.trial_steps, rest.trial_steps], one.trial_steps)
    np.testing.assert_array_equal(np.r_[first.trial_success, rest.trial_success], one.trial_success)


def test_plot_reports_a_stopped_comparison(tmp_path):
    """``kac-bench plot DIR`` sorts the CSVs and writes the summary and plots of the finished runs."""
    pytest.importorskip("matplotlib")
    _acrobot(tmp_path, "kac,ac", 3)
    runs_csv = tmp_path / "sb3_acrobot_runs.csv"
    lines = runs_csv.read_text().splitlines(keepends=True)
    runs_csv.write_text("".join([lines[0], *reversed(lines[1:-1])]))   # stopped: 5 of 6, unsorted
    (tmp_path / "sb3_acrobot_summary.csv").unlink()
    run_cli("plot", tmp_path, "--quiet")
    summary = read(tmp_path, "sb3_acrobot_summary.csv")
    assert list(summary["algo"]) == ["kac", "ac"] and list(summary["runs"]) == [3, 2]
    runs = read(tmp_path, "sb3_acrobot_runs.csv")
    assert list(zip(runs["algo"], runs["run"])) == [("kac", 0), ("kac", 1), ("kac", 2),
                                                    ("ac", 0), ("ac", 1)]
    for name in ("success_curve", "cost", "env_steps_to_success"):
        assert (tmp_path / f"sb3_acrobot_{name}.png").stat().st_size > 0
