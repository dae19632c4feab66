"""The bootstrap CIs (scipy.stats.bootstrap's resamples) equal the committed summaries' bit for bit
(the cluster one: the hand-written code it replaced); the hand-written Wilson interval agrees with
scipy's binomtest to 1e-12 (why it stays: statistics.py)."""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from kac_gym.benchmarks.protocols.cartpole import summarize_runs
from kac_gym.benchmarks.protocols.gym_report import summarize_gym
from kac_gym.benchmarks.statistics import cluster_bootstrap_mean_ci, wilson_interval

RESULTS = Path(__file__).resolve().parents[1] / "benchmarks" / "results"


def _csv(path):
    if not path.exists():
        pytest.skip(f"{path} is not in this checkout")
    return pd.read_csv(path)  # pandas 3 reads the committed repr() values exactly


def _same(ours, committed):
    assert ours.tolist() == committed.tolist() or np.array_equal(ours, committed, equal_nan=True)


def test_cartpole_trials_ci_is_the_committed_one():
    folder = RESULTS / "cartpole"
    committed = _csv(folder / "cartpole_summary.csv")
    summary = summarize_runs(_csv(folder / "cartpole_runs.csv"), list(committed["algo"]))
    for column in ("mean_ci_low", "mean_ci_high"):
        _same(summary[column].to_numpy(float), committed[column].to_numpy(float))


@pytest.mark.parametrize("folder", ["gym_pendulum", "gym_mountaincar", "gym_reacher_ours",
                                    "gym_lunar_lander_sac10k"])
def test_gym_return_cis_are_the_committed_ones(folder):
    committed = _csv(RESULTS / folder / "gym_summary.csv")
    summary = summarize_gym(_csv(RESULTS / folder / "gym_runs.csv"), list(committed["algo"]))
    for column in ("final_ci_low", "final_ci_high", "best_ci_low", "best_ci_high"):
        _same(summary[column].to_numpy(float), committed[column].to_numpy(float))


def _hand_cluster_ci(values, groups, samples=10_000, seed=20140706):
    """The hand-written cluster bootstrap scipy's replaced (no committed summary holds one yet)."""
    _, group_index = np.unique(groups, return_inverse=True)
    sums = np.bincount(group_index, weights=values)
    counts = np.bincount(group_index).astype(np.float64)
    pick = np.random.default_rng(seed).integers(0, sums.size, size=(samples, sums.size))
    means = sums[pick].sum(axis=1) / counts[pick].sum(axis=1)
    return tuple(float(q) for q in np.quantile(means, [0.025, 0.975]))


def test_cluster_ci_is_the_hand_written_one():
    rng = np.random.default_rng(0)
    for n, n_groups in ((2, 2), (30, 3), (500, 20), (2000, 10)):
        values = rng.integers(50, 300, n).astype(np.float64)
        groups = rng.integers(0, n_groups, n)
        assert cluster_bootstrap_mean_ci(values, groups) == _hand_cluster_ci(values, groups)
    assert cluster_bootstrap_mean_ci([3.0, 5.0], [7, 7]) == (4.0, 4.0)  # one group


def test_wilson_interval_agrees_with_scipy():
    for n in (1, 2, 5, 20, 100, 1000, 20000):
        for k in sorted({0, 1, n // 3, n // 2, n - 1, n}):
            ci = stats.binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
            assert wilson_interval(k, n) == pytest.approx((ci.low, ci.high), abs=1e-12)
