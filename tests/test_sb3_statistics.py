"""The SB3 comparison's measures: Wilson interval, IQM and its bootstrap CI, goal fractions."""

import numpy as np
import pandas as pd
import pytest

from kac_gym.benchmarks.execution import Job
from kac_gym.benchmarks.protocols.sb3_plots import episode_curve, solved_fraction
from kac_gym.benchmarks.protocols.sb3 import schedule_jobs
from kac_gym.benchmarks.protocols.sb3_report import goal_fractions, summarize_comparison
from kac_gym.benchmarks.statistics import iqm, iqm_ci, wilson_interval


@pytest.mark.parametrize("k, n, expected", [(0, 10, (0.0, 0.2775)), (5, 10, (0.2366, 0.7634)),
                                            (10, 10, (0.7225, 1.0)), (1, 2, (0.0945, 0.9055))])
def test_wilson_interval_known_values(k, n, expected):
    assert wilson_interval(k, n) == pytest.approx(expected, abs=1e-4)


def test_iqm_is_the_mean_of_the_middle_half():
    assert iqm([1, 2, 3, 4, 5, 6, 7, 8]) == 4.5
    assert iqm([0, 0, 1, 1000]) == 0.5          # robust to the outlier
    assert np.isnan(iqm([]))


def test_iqm_ci_is_deterministic_and_brackets_the_iqm():
    x = np.random.default_rng(1).exponential(size=12)
    low, high = iqm_ci(x)
    assert (low, high) == iqm_ci(x)
    assert low <= iqm(x) <= high
    assert np.isnan(iqm_ci([3.0])[0]) and iqm_ci([2.0, 2.0]) == (2.0, 2.0)


def test_goal_fractions_drop_the_cut_episode_and_find_the_last_tenth():
    # budget 1000, episodes of <= 300 steps ending at 300 (limit), 400 (goal), 700 (limit),
    # 950 (goal) and 1000 (cut by the budget, dropped); the last 10% = ends after 900
    trials = pd.DataFrame({"algo": "a", "run": 0, "trial": [1, 2, 3, 4, 5],
                           "success": [False, True, False, True, False],
                           "steps": [300, 100, 300, 250, 50]})
    g = goal_fractions(trials, budget=1000, episode_steps=300).iloc[0]
    assert g["goal_fraction"] == 0.5                # 2 of the 4 complete episodes
    assert g["goal_fraction_last10"] == 1.0         # episode 4 only
    trials.loc[3, ["success", "steps"]] = [False, 300]   # now ends at 1000: a complete failure
    trials = trials.iloc[:4]
    g = goal_fractions(trials, budget=1000, episode_steps=300).iloc[0]
    assert g["goal_fraction"] == 0.25 and g["goal_fraction_last10"] == 0.0


def test_summary_rows_follow_the_algorithms():
    runs = pd.DataFrame({"algo": ["a", "a", "b"], "run": [0, 1, 0], "success": [True, False, True],
                         "env_steps": [10, 20, 5], "wall_s": 1.0, "cpu_s": 0.5,
                         "steps_per_s": [10.0, 20.0, 5.0], "success_trial": [2, np.nan, 1],
                         "success_env_steps": [8, np.nan, 5], "success_wall_s": [0.4, np.nan, 1.0],
                         "success_cpu_s": [0.2, np.nan, 0.5]})
    s = summarize_comparison(runs, None, ["b", "a"], env="cartpole", budget=20, episode_steps=5)
    assert list(s["algo"]) == ["b", "a"] and list(s["successes"]) == [1, 1]
    assert s.loc[1, "success_env_steps_iqm"] == 8     # successful runs only
    assert s.loc[1, "steps_per_s_iqm"] == 15           # every run


def test_schedule_runs_the_slow_algorithms_last_run_major():
    jobs = [Job(algo=a, run=r, seed=r) for r in range(3) for a in ("sac", "ppo", "td3", "kac")]
    order = [(j.algo, j.run) for j in schedule_jobs(jobs, off_policy_runs=2)]
    assert order == [("ppo", 0), ("kac", 0), ("ppo", 1), ("kac", 1), ("ppo", 2), ("kac", 2),
                     ("sac", 0), ("td3", 0), ("sac", 1), ("td3", 1)]


def test_episode_curve_and_solved_fraction():
    grid = np.array([5, 10, 15, 30, 100])
    curve = episode_curve(np.array([10, 20]), np.array([1.0, 2.0]), grid, carry=9.0)
    np.testing.assert_array_equal(curve, [np.nan, 1.0, 1.0, 9.0, 9.0])
    np.testing.assert_array_equal(solved_fraction(np.array([1.0, np.nan, 3.0, 2.0]), 4,
                                                  np.array([0.5, 1.0, 2.5, 10.0])),
                                  [0.0, 0.25, 0.5, 0.75])
