"""Terminal tables: at most 100 columns, no ``nan``, complete headings, compact numbers."""

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from bench_helpers import run_cli

from kac_gym.benchmarks.protocols.acrobot import PAPER_TABLE_III, format_steps_table
from kac_gym.benchmarks.protocols.cartpole import PAPER_TABLE_II, format_trials_table
from kac_gym.benchmarks.protocols.gym_report import format_gym_table, gym_title
from kac_gym.benchmarks.protocols.sb3_report import format_comparison
from kac_gym.benchmarks.text_table import WIDTH, compact, fit_table, wrap

RESULTS = Path(__file__).resolve().parents[1] / "benchmarks" / "results"


def _check(text):
    assert max(len(line) for line in text.splitlines()) <= WIDTH, text
    assert "nan" not in text.lower().replace("nans", ""), text
    assert "e+0" not in text, text


def _summary(folder, name):
    path = RESULTS / folder / name
    if not path.exists():
        pytest.skip(f"{path} is not in this checkout")
    return pd.read_csv(path)


def test_compact_numbers():
    assert [compact(v) for v in (21900.0, 1.13e6, 1560.0, 453.2, 0.0169, 0.0, -1180.3)] == \
        ["21.9k", "1.13M", "1560", "453", "0.0169", "0", "-1180"]
    assert compact(float("nan")) == compact(None) == compact(float("inf")) == "-"


def test_fit_table_splits_and_repeats_the_key():
    frame = pd.DataFrame({"algo": ["kac", "sac"], **{f"column_{i}": ["x" * 20, np.nan]
                                                    for i in range(8)}})
    text = fit_table(frame)
    _check(text)
    groups = text.split("\n\n")
    assert len(groups) > 1 and all(g.split("\n")[0].split()[0] == "algo" for g in groups)
    for i in range(8):
        assert text.count(f"column_{i}") == 1
    assert " - " in text or text.rstrip().endswith("-")


def test_wrap_heading():
    heading = wrap("word " * 60)
    assert max(map(len, heading.splitlines())) <= WIDTH and len(heading.splitlines()) > 1


def test_paper_tables_fit():
    _check(format_trials_table(_summary("cartpole", "cartpole_summary.csv"), PAPER_TABLE_II))
    _check(format_steps_table(_summary("acrobot", "acrobot_summary.csv"), PAPER_TABLE_III))


@pytest.mark.parametrize("env", ["cartpole", "acrobot"])
def test_sb3_tables_fit(env):
    text = format_comparison(_summary(f"sb3_{env}", f"sb3_{env}_summary.csv"), env)
    _check(text)
    assert "success_env_steps" in text and "steps_per_s" in text


def test_gym_table_fits_and_shows_missing_values_as_dashes():
    summary = _summary("gym_pendulum", "gym_summary.csv")
    assert summary["median_steps_to_target"].isna().any()  # kac never reached the target
    text = format_gym_table(summary, -250.0)
    _check(text)
    assert "kac" in text and " - " in text


def test_gym_title_counts_runs():
    summary = pd.DataFrame({"runs": [10, 10]})
    assert gym_title("Pendulum-v1", summary, 10000, 10, 5000).startswith(
        "Pendulum-v1: 10 runs x 10000 env steps")
    mixed = gym_title("Pendulum-v1", pd.DataFrame({"runs": [10, 5]}), 10000, 10, 5000)
    assert mixed.startswith("Pendulum-v1: 5-10 runs (per algorithm: 'reached') x 10000 env steps")


def test_gym_command_heading(tmp_path, capsys):
    run_cli("gym", "--env", "Pendulum-v1", "--runs", 2, "--budget", 400, "--eval-every", 200,
            "--eval-episodes", 1, "--algos", "kac", "--quiet", "--no-plots", "--out", tmp_path)
    out = capsys.readouterr().out
    assert "Pendulum-v1: 2 runs x 400 env steps" in out
    _check(out)


def test_cartpole_command_output_fits(tmp_path, capsys):
    run_cli("cartpole", "--runs", 2, "--max-trials", 5, "--success-steps", 10,
            "--quiet", "--no-plots", "--out", tmp_path)
    _check(capsys.readouterr().out)
    json.loads((tmp_path / "config.json").read_text())
