"""Every numeric kac-bench option has a documented cap, and the probe's bad inputs are usage errors
(issue 19, item 6)."""

import argparse
import re
from pathlib import Path

import pytest

from bench_helpers import TINY_CARTPOLE, usage_error
from kac_gym.benchmarks import protocols
from kac_gym.benchmarks.option_checks import FLOAT_RANGES, OPTION_CAPS
from kac_gym.benchmarks.cli import build_parser

ROOT = Path(__file__).resolve().parent.parent
COMMANDS = [*protocols.TABLES, "throughput", "sweep", "energy", "plot", "aggregate", "tune"]


def _numeric_options():
    """(command, dest, option string, type) of every option parsed as a number."""
    found = []
    for command in COMMANDS:
        parser = build_parser(command)
        sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
        for action in sub.choices[command]._actions:
            if action.type is int or action.type is float or getattr(action.type, "__name__", "").endswith(" value"):
                found.append((command, action.dest, action.option_strings[0], action.type))
    return found


def test_every_numeric_option_has_a_cap():
    options = _numeric_options()
    assert len(options) >= 20
    uncapped = [(c, d) for c, d, _, t in options
                if d != "seed" and d not in OPTION_CAPS and d not in FLOAT_RANGES]
    assert not uncapped, uncapped
    floats = [(c, d) for c, d, _, t in options if t is float]
    assert not floats, f"float options must use checks.float_option: {floats}"


def test_the_caps_are_documented():
    text = (ROOT / "docs" / "robustness.md").read_text()
    for name, cap in OPTION_CAPS.items():
        option = "--" + name.replace("_", "-")
        assert re.search(rf"`{option}`[^\n]*\| {cap:,}", text), (option, cap)
    for name in FLOAT_RANGES:
        assert f"`--{name}`" in text


@pytest.mark.parametrize("command,dest,option,kind", _numeric_options())
def test_one_above_each_cap_is_a_usage_error(tmp_path, capsys, command, dest, option, kind):
    if dest == "seed":
        value, message = str(2**63), "--seed must be in"
    elif dest in FLOAT_RANGES:
        value, message = str(FLOAT_RANGES[dest][1] * 2), f"argument {option}: must be a finite number"
    else:
        value, message = str(OPTION_CAPS[dest] + 1), f"{option} must be <= {OPTION_CAPS[dest]}"
    sweep_file = tmp_path / "sweep.toml"
    sweep_file.write_text('protocol = "cartpole"\nalgos = ["kac"]\nruns = 1\nmax_trials = 2\n'
                          'success_steps = 10\n[grid]\nagent.alpha = [0.1]\n')
    argv = {"sweep": ["sweep", sweep_file], "plot": ["plot", tmp_path]}.get(command, [command])
    if command in ("sb3", "gym"):
        argv += ["--env", "Pendulum-v1" if command == "gym" else "cartpole"]
    if command == "tune":
        argv += ["--env", "Pendulum-v1", "--algo", "kac", "--trials", "1"]
    err = usage_error(capsys, *argv, option, value, "--out", tmp_path / "out", "--quiet")
    assert message in err, err


@pytest.mark.parametrize("argv,message", [
    (["gym", "--env", "Pendulum-v1", "--env-arg", "g=nan", "--algos", "kac", "--runs", "1",
      "--budget", "1000"], "bad --env-arg: g='nan': Pendulum-v1 takes a number for g"),
    (["gym", "--env", "Pendulum-v1", "--env-arg", "g=NaN", "--algos", "kac", "--runs", "1",
      "--budget", "1000"], "non-finite observation"),
    (["gym", "--env", "Pendulum-v1", "--target", "nan", "--algos", "kac"], "argument --target"),
    (["energy", "--steps", str(10**11)], "--steps must be <= 100000"),
    (["energy", "--theta1", "nan"], "argument --theta1"),
    ([*TINY_CARTPOLE, "--out", ""], "--out is empty"),
])
def test_probe_inputs_are_usage_errors(tmp_path, capsys, argv, message):
    if "--out" not in argv:
        argv = [*argv, "--out", tmp_path / "out"]
    err = usage_error(capsys, *argv, "--quiet")
    assert message in err, err
    assert len([line for line in err.splitlines() if "error:" in line]) == 1


def test_throughput_with_a_non_utf8_hyperparameter_file(tmp_path, capsys):
    pytest.importorskip("stable_baselines3")
    bad = tmp_path / "hp.toml"
    bad.write_bytes(b"\xff\xfe[sac]\n")
    err = usage_error(capsys, "throughput", "--hyperparams", bad, "--out", tmp_path / "out", "--quiet")
    assert "not UTF-8" in err
    assert not (tmp_path / "out" / "throughput.csv").exists()


@pytest.mark.parametrize("files,message", [
    ({"config.json": b'{"format": 1, "commands": {}}', "cartpole_runs.csv": b"algo,run\n\xff\n"}, "not UTF-8"),
    ({"config.json": b"{bad", "cartpole_runs.csv": b"x\n"}, "config.json is not valid UTF-8 JSON"),
    ({"config.json": b"\xff\xff", "cartpole_runs.csv": b"x\n"}, "config.json is not valid UTF-8 JSON"),
    ({"config.json": b'{"format": 1, "commands": {}}', "cartpole_runs.csv": b"a,b\n1,2\n"}, "lacks the column"),
])
def test_plot_on_a_foreign_folder_is_a_usage_error(tmp_path, capsys, files, message):
    for name, data in files.items():
        (tmp_path / name).write_bytes(data)
    err = usage_error(capsys, "plot", tmp_path)
    assert message in err, err
