"""Resume: an interrupted run continues and ends with the same results."""

from bench_helpers import TINY_CARTPOLE, read, run_cli, without_wall


def _truncate(path, keep_rows: int, partial: str) -> None:
    """Keep the header and ``keep_rows`` rows, then a half-written line."""
    lines = path.read_text().splitlines(keepends=True)
    path.write_text("".join(lines[: 1 + keep_rows]) + partial)


def test_resume_after_interruption_equals_uninterrupted(tmp_path):
    full, cut = tmp_path / "full", tmp_path / "cut"
    run_cli(*TINY_CARTPOLE, "--trajectories", "--workers", 1, "--out", full)
    run_cli(*TINY_CARTPOLE, "--trajectories", "--workers", 1, "--out", cut)
    _truncate(cut / "cartpole_runs.csv", 4, "fast-ahc,2,12")
    _truncate(cut / "cartpole_trials.csv", 7, "ac,1,")   # trial rows of unfinished runs too
    run_cli(*TINY_CARTPOLE, "--trajectories", "--workers", 1, "--out", cut)
    for name in ("cartpole_runs.csv", "cartpole_summary.csv", "cartpole_trials.csv"):
        assert without_wall(read(cut, name)).equals(without_wall(read(full, name))), name
    for algo in ("kac", "fast-ahc", "ac"):
        name = f"cartpole_trajectory_{algo}.csv"
        assert read(cut, name).equals(read(full, name)), name


def test_rerun_skips_finished_runs(tmp_path):
    run_cli(*TINY_CARTPOLE, "--workers", 1, "--out", tmp_path)
    before = (tmp_path / "cartpole_runs.csv").read_text()
    run_cli(*TINY_CARTPOLE, "--workers", 1, "--out", tmp_path)
    assert (tmp_path / "cartpole_runs.csv").read_text() == before   # wall_s untouched


def test_more_runs_and_algos_extend_a_folder(tmp_path):
    base = [a for a in TINY_CARTPOLE if a not in ("--runs", "3")]
    run_cli(*base, "--runs", 2, "--algos", "kac", "--workers", 1, "--out", tmp_path / "ext")
    run_cli(*base, "--runs", 3, "--algos", "kac,ac", "--workers", 1, "--out", tmp_path / "ext")
    run_cli(*base, "--runs", 3, "--algos", "kac,ac", "--workers", 1, "--out", tmp_path / "one")
    for name in ("cartpole_runs.csv", "cartpole_trials.csv", "cartpole_summary.csv"):
        a, b = read(tmp_path / "ext", name), read(tmp_path / "one", name)
        assert without_wall(a).equals(without_wall(b)), name
