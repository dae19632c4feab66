"""Trajectory CSVs only with --trajectories: the main job's folder stays small."""

from bench_helpers import TINY_ACROBOT, TINY_CARTPOLE, read, run_cli


def test_no_trajectories_by_default(tmp_path):
    run_cli(*TINY_CARTPOLE, "--workers", 1, "--out", tmp_path / "c")
    run_cli(*TINY_ACROBOT, "--workers", 1, "--out", tmp_path / "a")
    assert not list(tmp_path.rglob("*_trajectory*"))
    assert len(read(tmp_path / "c", "cartpole_runs.csv")) == 9


def test_trajectories_on_request_leave_the_other_files_equal(tmp_path):
    run_cli(*TINY_CARTPOLE, "--algos", "kac", "--workers", 1, "--out", tmp_path / "plain")
    run_cli(*TINY_CARTPOLE, "--algos", "kac", "--trajectories", "--workers", 1,
            "--out", tmp_path / "traj")
    assert [p.name for p in (tmp_path / "traj").glob("*_trajectory*")] == [
        "cartpole_trajectory_kac.csv"]
    for name in ("cartpole_trials.csv",):
        assert (tmp_path / "plain" / name).read_bytes() == (tmp_path / "traj" / name).read_bytes()
    # the flag is not part of the protocol: a folder takes both
    assert run_cli(*TINY_CARTPOLE, "--algos", "kac", "--workers", 1, "--out", tmp_path / "traj") == 0
