"""Units of the benchmark: seeds, bootstrap CI, the crash-tolerant CSV log."""

import numpy as np
import pytest

from kac_gym.benchmarks.store import CsvHeaderMismatch, CsvLog
from kac_gym.benchmarks.store import compare_protocols
from kac_gym.benchmarks.execution import run_seed
from kac_gym.benchmarks.statistics import bootstrap_mean_ci


def test_run_seed_depends_on_base_seed_and_index_only():
    assert run_seed(0, 3) == run_seed(0, 3)
    assert len({run_seed(0, i) for i in range(100)}) == 100
    assert run_seed(0, 0) != run_seed(1, 0)


def test_bootstrap_ci_is_deterministic_and_brackets_the_mean():
    x = np.arange(1, 51)
    low, high = bootstrap_mean_ci(x)
    assert (low, high) == bootstrap_mean_ci(x)
    assert low < x.mean() < high
    assert np.isnan(bootstrap_mean_ci([])[0])


def test_csv_log_drops_partial_and_malformed_lines(tmp_path):
    log = CsvLog(tmp_path / "a.csv", ["k", "v"])
    assert log.load() == []
    log.append([["a", 1], ["b", 2.5]])
    with open(log.path, "a") as f:
        f.write("c,3,extra\nd,")
    with pytest.warns(UserWarning, match="dropped 2"):
        rows = log.load()
    assert rows == [["a", "1"], ["b", "2.5"]]
    assert log.path.read_text() == "k,v\na,1\nb,2.5\n"


def test_csv_log_refuses_another_header(tmp_path):
    (tmp_path / "a.csv").write_text("x,y\n")
    with pytest.raises(CsvHeaderMismatch):
        CsvLog(tmp_path / "a.csv", ["k", "v"]).load()


def test_protocol_extensions():
    old = {"runs": 3, "algos": ["kac"], "max_trials": 30}
    assert compare_protocols(old, {"runs": 5, "algos": ["ac", "kac"], "max_trials": 30}) == []
    assert compare_protocols(old, {"runs": 2, "algos": ["kac"], "max_trials": 30})
    assert compare_protocols(old, {"runs": 3, "algos": ["ac"], "max_trials": 30})


def test_cluster_bootstrap_resamples_seeds_not_trials():
    from kac_gym.benchmarks.statistics import bootstrap_mean_ci, cluster_bootstrap_mean_ci

    # every seed has the same pooled mean: any resample of seeds gives exactly 5.0
    values = np.array([4.0, 6.0, 5.0, 3.0, 7.0, 5.0])
    groups = np.array([0, 0, 1, 2, 2, 2])
    assert cluster_bootstrap_mean_ci(values, groups) == (5.0, 5.0)
    # two seeds of 1000 identical trials each: the trial bootstrap is overconfident, the
    # seed bootstrap spans both seeds' means
    values = np.r_[np.full(1000, 100.0), np.full(1000, 200.0)]
    groups = np.r_[np.zeros(1000), np.ones(1000)]
    low, high = cluster_bootstrap_mean_ci(values, groups)
    assert low == 100.0 and high == 200.0
    t_low, t_high = bootstrap_mean_ci(values)
    assert 145 < t_low < t_high < 155
    assert np.isnan(cluster_bootstrap_mean_ci([], [])[0])


def test_energy_command_writes_the_table_and_plot(tmp_path):
    import pandas as pd

    from bench_helpers import run_cli

    assert run_cli("energy", "--steps", "50", "--out", tmp_path, "--quiet") == 0
    frame = pd.read_csv(tmp_path / "energy.csv")
    assert list(frame.columns) == ["step", "time_s", "rk4", "euler4", "semi_euler4"]
    assert len(frame) == 51 and (tmp_path / "energy.png").stat().st_size > 0
    assert frame["euler4"].iloc[-1] > frame["semi_euler4"].iloc[-1]
