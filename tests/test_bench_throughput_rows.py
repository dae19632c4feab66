"""kac-bench throughput --rows: only the chosen paths are timed; a bad selection is a usage error."""

from bench_helpers import read, run_cli, usage_error


def test_rows_times_only_the_chosen_paths(tmp_path):
    run_cli("throughput", "--rows", "compiled-acrobot,compiled", "--algos", "kac", "--compiled-steps", 2000,
            "--repeat", 1, "--out", tmp_path, "--quiet")
    table = read(tmp_path, "throughput.csv")
    assert list(table["path"]) == ["compiled", "compiled-acrobot"]  # the table's order, not --rows'
    assert table["vs_sb3"].isna().all() and table["vs_numpy"].isna().all()


def test_unknown_row(tmp_path, capsys):
    err = usage_error(capsys, "throughput", "--rows", "compiled,gpu", "--out", tmp_path)
    assert "unknown row(s) gpu in --rows" in err and "Traceback" not in err
    assert not (tmp_path / "throughput.csv").exists()


def test_rows_that_select_nothing(tmp_path, capsys):
    err = usage_error(capsys, "throughput", "--rows", "compiled-acrobot", "--algos", "ac", "--out", tmp_path)
    assert "selects no row" in err and "compiled-acrobot needs kac" in err
    assert "selects no row" in usage_error(capsys, "throughput", "--rows", "sb3", "--sb3-steps", 0,
                                           "--out", tmp_path)
    assert not (tmp_path / "throughput.csv").exists()
