"""A results command rerun with nothing left to run rewrites nothing: every byte and mtime stays."""

import io
import json
import shutil
from pathlib import Path

import pytest
from bench_helpers import TINY_ACROBOT, TINY_CARTPOLE, run_cli

from kac_gym.atomic_write import write_bytes_atomic, write_text_atomic


def _snapshot(folder):
    return {p.relative_to(folder): (p.read_bytes(), p.stat().st_mtime_ns)
            for p in sorted(folder.rglob("*")) if p.is_file()}


def _with_plots(argv):
    return [a for a in argv if a != "--no-plots"]


@pytest.mark.parametrize("argv", [TINY_CARTPOLE, TINY_ACROBOT], ids=["cartpole", "acrobot"])
def test_rerun_into_a_copied_folder_changes_no_file(tmp_path, capsys, argv):
    pytest.importorskip("matplotlib")
    argv = _with_plots(argv)
    first = tmp_path / "first" / "out"
    assert run_cli(*argv, "--workers", 1, "--out", first) == 0
    copy = tmp_path / "copy" / "out"  # same name: the sweep plots' titles hold it
    shutil.copytree(first, copy)  # copy2: bytes and modification times
    before = _snapshot(copy)
    assert any(p.suffix == ".svg" for p in before) and any(p.suffix == ".png" for p in before)
    capsys.readouterr()
    assert run_cli(*argv, "--workers", 1, "--out", copy) == 0
    after = _snapshot(copy)
    assert sorted(after) == sorted(before)
    changed = [str(p) for p in before if after[p] != before[p]]
    assert changed == []
    err = capsys.readouterr().err
    assert "nothing to run" in err and "wrote no files" in err
    assert "Warning" not in err and "warnings.warn" not in err


def test_a_rerun_that_adds_runs_records_its_invocation(tmp_path):
    base = [a for a in TINY_CARTPOLE if a not in ("--runs", "3")]
    run_cli(*base, "--runs", 2, "--workers", 1, "--out", tmp_path)
    run_cli(*base, "--runs", 2, "--workers", 1, "--out", tmp_path)
    config = json.loads((tmp_path / "config.json").read_text())
    assert len(config["commands"]["cartpole"]["invocations"]) == 1
    run_cli(*base, "--runs", 3, "--workers", 1, "--out", tmp_path)
    config = json.loads((tmp_path / "config.json").read_text())
    assert [i["runs"] for i in config["commands"]["cartpole"]["invocations"]] == [2, 3]


def test_warnings_are_one_line(tmp_path, capsys):
    base = [a for a in TINY_CARTPOLE if a not in ("--runs", "3")]
    run_cli(*base, "--runs", 2, "--workers", 1, "--out", tmp_path)
    path = tmp_path / "config.json"
    config = json.loads(path.read_text())
    config["commands"]["cartpole"]["git"] = {"commit": "0" * 40, "dirty": False}
    path.write_text(json.dumps(config))
    capsys.readouterr()
    run_cli(*base, "--runs", 3, "--workers", 1, "--out", tmp_path)
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.startswith("kac-bench: warning")]
    assert len(lines) == 1, err
    assert lines[0].startswith("kac-bench: warning: ") and "another git commit" in lines[0]
    assert "UserWarning" not in err and "record_config" not in err and "Warning:" not in err


def test_svg_and_png_bytes_are_reproducible(tmp_path):
    pytest.importorskip("matplotlib")
    from kac_gym.benchmarks.plots import pyplot, save

    plt = pyplot()
    blobs = []
    for name in ("a", "b"):
        fig, ax = plt.subplots()
        ax.plot([1, 2, 3], [3, 1, 2], label="x")
        ax.legend()
        paths = save(fig, tmp_path, name)
        blobs.append([p.read_bytes() for p in paths])
        plt.close("all")
    assert blobs[0] == blobs[1]
    svg = blobs[0][1].decode()
    assert "<dc:date>" not in svg


def test_write_if_changed(tmp_path):
    path = tmp_path / "f.txt"
    assert write_text_atomic(path, "one", if_changed=True)
    stamp = path.stat().st_mtime_ns
    assert not write_text_atomic(path, "one", if_changed=True)
    assert path.stat().st_mtime_ns == stamp
    assert write_bytes_atomic(path, b"two", if_changed=True) and path.read_bytes() == b"two"
    assert write_text_atomic(path, "two")  # without if_changed: always written
    assert not write_bytes_atomic(path, io.BytesIO(b"two").getvalue(), if_changed=True)


def test_sweep_rerun_changes_no_file(tmp_path, capsys):
    pytest.importorskip("matplotlib")
    config = tmp_path / "sweep.toml"
    config.write_text('protocol = "cartpole"\nalgos = ["kac"]\nruns = 2\nmax_trials = 20\n'
                      'success_steps = 100\n[grid]\nkac.beta = [0.04, 25.0]\n')
    first = tmp_path / "first" / "out"
    assert run_cli("sweep", config, "--out", first, "--quiet", "--workers", 1) == 0
    copy = tmp_path / "copy" / "out"  # same name: the sweep plots' titles hold it
    shutil.copytree(first, copy)
    before = _snapshot(copy)
    assert any(p.suffix == ".svg" for p in before)
    capsys.readouterr()
    assert run_cli("sweep", config, "--out", copy, "--quiet", "--workers", 1) == 0
    after = _snapshot(copy)
    assert sorted(after) == sorted(before)
    assert [str(p) for p in before if after[p] != before[p]] == []
    assert "nothing to run" in capsys.readouterr().err


GYM_TINY = ["gym", "--env", "Pendulum-v1", "--runs", 2, "--budget", 400, "--eval-every", 200,
            "--eval-episodes", 1, "--workers", 1, "--quiet"]
SB3_TINY = ["sb3", "--env", "cartpole", "--algos", "kac,ppo", "--runs", 2, "--budget", 200,
            "--success-steps", 40, "--workers", 1, "--quiet"]
TUNE_TINY = ["tune", "--env", "Pendulum-v1", "--algo", "kac", "--trials", 2, "--budget", 400,
             "--eval-every", 200, "--eval-episodes", 1, "--selection-seeds", 1, "--startup-trials", 1,
             "--quiet"]


def _rerun_changes_nothing(tmp_path, capsys, monkeypatch, command, logs=True):
    """``command(out)`` (its argv) run into a folder, then rerun into a copy: no file changes
    (and, with ``logs``, the log says so). ``out`` is the relative path ``out`` in both runs
    (titles and recorded commands may hold it)."""
    first = tmp_path / "first" / "out"
    first.parent.mkdir()
    monkeypatch.chdir(first.parent)
    assert run_cli(*command(Path("out"))) == 0
    copy = tmp_path / "copy" / "out"
    shutil.copytree(first, copy)
    before = _snapshot(copy)
    capsys.readouterr()
    monkeypatch.chdir(copy.parent)
    assert run_cli(*command(Path("out"))) == 0
    after = _snapshot(copy)
    assert sorted(after) == sorted(before)
    assert [str(p) for p in before if after[p] != before[p]] == []
    err = capsys.readouterr().err
    assert "wrote no files" in err or not logs, err
    return err


def test_gym_rerun_changes_no_file(tmp_path, capsys, monkeypatch):
    pytest.importorskip("matplotlib")
    argv = [*GYM_TINY, "--algos", "kac,random", "--out"]
    err = _rerun_changes_nothing(tmp_path, capsys, monkeypatch, lambda out: [*argv, out])
    assert "nothing to run" in err


def test_sb3_rerun_changes_no_file(tmp_path, capsys, monkeypatch):
    pytest.importorskip("stable_baselines3")
    pytest.importorskip("matplotlib")
    err = _rerun_changes_nothing(tmp_path, capsys, monkeypatch, lambda out: [*SB3_TINY, "--out", out])
    assert "nothing to run" in err


def test_tune_rerun_changes_no_file(tmp_path, capsys, monkeypatch):
    """It rewrote config.json, tune_trials.csv, best.json and best.toml (issue 29)."""
    pytest.importorskip("optuna")
    err = _rerun_changes_nothing(tmp_path, capsys, monkeypatch, lambda out: [*TUNE_TINY, "--out", out])
    assert "nothing to run" in err


def test_aggregate_rerun_changes_no_file(tmp_path, capsys, monkeypatch):
    """It rewrote config.json (issue 29)."""
    pytest.importorskip("matplotlib")
    gym_folder = tmp_path / "gym"
    assert run_cli(*GYM_TINY, "--algos", "kac,random", "--no-plots", "--out", gym_folder) == 0
    argv = ["aggregate", gym_folder, "--quiet", "--out"]
    _rerun_changes_nothing(tmp_path, capsys, monkeypatch, lambda out: [*argv, out])


def test_plot_rerun_changes_no_file(tmp_path, capsys, monkeypatch):
    pytest.importorskip("matplotlib")
    table = [*[a for a in TINY_CARTPOLE if a != "--no-plots"], "--workers", 1, "--out"]

    def plot(out):
        if not out.exists():  # the first run: the table, then its plots
            assert run_cli(*table, out) == 0
        return ["plot", out]

    _rerun_changes_nothing(tmp_path, capsys, monkeypatch, plot, logs=False)  # it prints the plots' paths
