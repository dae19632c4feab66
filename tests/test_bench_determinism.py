"""Same command and seed give the same CSVs, whatever --workers."""

from bench_helpers import TINY_CARTPOLE, read, run_cli, without_wall


def test_workers_1_and_2_give_the_same_csvs(tmp_path):
    run_cli(*TINY_CARTPOLE, "--trajectories", "--workers", 1, "--out", tmp_path / "w1")
    run_cli(*TINY_CARTPOLE, "--trajectories", "--workers", 2, "--out", tmp_path / "w2")
    for name in ("cartpole_runs.csv", "cartpole_summary.csv", "cartpole_trials.csv",
                 "cartpole_trajectory_kac.csv"):
        a, b = read(tmp_path / "w1", name), read(tmp_path / "w2", name)
        assert without_wall(a).equals(without_wall(b)), name


def test_other_seed_other_results(tmp_path):
    run_cli(*TINY_CARTPOLE, "--algos", "kac", "--workers", 1, "--out", tmp_path / "s0")
    run_cli(*TINY_CARTPOLE, "--algos", "kac", "--seed", 1, "--workers", 1, "--out", tmp_path / "s1")
    assert not read(tmp_path / "s0", "cartpole_runs.csv")["seed"].equals(
        read(tmp_path / "s1", "cartpole_runs.csv")["seed"])
