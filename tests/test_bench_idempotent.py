"""A results command rerun with nothing left to run rewrites nothing: every byte and mtime stays."""

import io
import json
import shutil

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
