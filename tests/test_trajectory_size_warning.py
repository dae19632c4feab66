"""--trajectories warns up front when a trajectory CSV may be large (issue 30, case 16)."""

from types import SimpleNamespace

import pytest

from kac_gym.benchmarks.cli import TRAJECTORY_WARN_BYTES, warn_trajectory_size
from kac_gym.benchmarks.protocols.cartpole import CARTPOLE_OUTPUT


def _table(steps, algos=("kac", "ac")):
    return SimpleNamespace(params={"success_steps": steps, "max_trials": 10}, spec=CARTPOLE_OUTPUT,
                           algos=list(algos))


def test_the_largest_cap_warns_with_the_size():
    with pytest.warns(UserWarning, match=r"may reach about 512 MiB \(4,194,305 rows.*2 files.*1,024 MiB"):
        warn_trajectory_size(_table(4_194_304))


def test_the_paper_protocol_does_not_warn(recwarn):
    warn_trajectory_size(_table(12_000))
    assert not recwarn.list
    assert 12_001 * 128 < TRAJECTORY_WARN_BYTES


def test_cli_prints_one_warning_line(tmp_path, capsys, monkeypatch):
    from bench_helpers import run_cli
    from kac_gym.benchmarks import cli

    monkeypatch.setattr(cli, "TRAJECTORY_WARN_BYTES", 1000)
    run_cli("cartpole", "--runs", 1, "--max-trials", 2, "--success-steps", 20, "--algos", "kac",
            "--workers", 1, "--trajectories", "--quiet", "--no-plots", "--out", tmp_path)
    err = capsys.readouterr().err
    assert "kac-bench: warning: --trajectories: each trajectory CSV may reach about" in err
