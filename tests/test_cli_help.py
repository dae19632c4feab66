"""kac-bench's own surface: --version, a help text for every option, the list of written files."""

import argparse

import pytest

import kac_gym
from bench_helpers import TINY_CARTPOLE, run_cli
from kac_gym.benchmarks.cli import build_parser


def _parsers(parser, name="kac-bench"):
    yield name, parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub_name, sub in action.choices.items():
                yield from _parsers(sub, f"{name} {sub_name}")


def test_version(capsys):
    with pytest.raises(SystemExit) as exit_info:
        run_cli("--version")
    assert exit_info.value.code == 0
    assert capsys.readouterr().out.strip() == f"kac-bench {kac_gym.__version__}"


def test_every_option_has_help():
    missing = [(name, action.option_strings or action.dest)
               for name, parser in _parsers(build_parser()) for action in parser._actions
               if not isinstance(action, argparse._SubParsersAction) and not action.help]
    assert not missing


def test_wrote_line_lists_every_file(tmp_path, capsys):
    assert run_cli(*TINY_CARTPOLE, "--trajectories", "--workers", 1, "--out", tmp_path) == 0
    wrote = [line for line in capsys.readouterr().err.splitlines() if line.startswith("kac-bench: wrote ")]
    assert len(wrote) == 1
    listed = set(wrote[0].split(f"{tmp_path}: ", 1)[1].split(", "))
    # every result file; the folder's lock file (.kac-bench.lock) is not a result
    on_disk = {p.name for p in tmp_path.iterdir() if p.is_file() and not p.name.startswith(".")}
    assert listed == on_disk
    assert {"cartpole_runs.csv", "cartpole_trials.csv", "cartpole_summary.csv",
            "cartpole_trajectory_kac.csv", "config.json"} <= listed
