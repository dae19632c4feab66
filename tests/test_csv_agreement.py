"""Resume refuses well-formed but impossible run rows: columns that must agree, the protocol's caps."""

import pytest
from bench_helpers import TINY_ACROBOT, TINY_CARTPOLE, run_cli, usage_error

from kac_gym.benchmarks.csv_checks import run_problems

CARTPOLE_LIMITS = {"max_trials": 30, "success_steps": 200}
ACROBOT_LIMITS = {"trials": 3, "max_steps": 100}
SB3_LIMITS = {"env": "cartpole", "budget": 1000, "episode_steps": 200}


def _trials(*steps, success=None):
    rows = [{"trial": str(i), "steps": str(s)} for i, s in enumerate(steps, start=1)]
    for row, hit in zip(rows, success or []):
        row["success"] = str(hit)
    return rows


def test_consistent_rows_pass():
    assert run_problems({"success": "True", "trials": "2", "env_steps": "210"},
                        _trials(10, 200), CARTPOLE_LIMITS) == []
    assert run_problems({"success": "False", "trials": "30", "env_steps": "300"},
                        _trials(*[10] * 30), CARTPOLE_LIMITS) == []
    assert run_problems({"trials": "3", "successes": "1", "env_steps": "250"},
                        _trials(100, 50, 100, success=[False, True, False]), ACROBOT_LIMITS) == []
    assert run_problems({"success": "True", "trials": "2", "env_steps": "210",
                         "success_trial": "2"},
                        _trials(10, 200, success=[False, True]), SB3_LIMITS) == []


@pytest.mark.parametrize("run, trials, limits, words", [
    ({"success": "True", "trials": "30", "env_steps": "300"}, _trials(*[10] * 30),
     CARTPOLE_LIMITS, "not success_steps=200"),
    ({"success": "False", "trials": "2", "env_steps": "20"}, _trials(10, 10),
     CARTPOLE_LIMITS, "runs all max_trials=30"),
    ({"success": "False", "trials": "30", "env_steps": "1" + "0" * 30}, _trials(*[10] * 30),
     CARTPOLE_LIMITS, "add up to 300"),
    ({"success": "True", "trials": "1", "env_steps": "5000"}, _trials(5000),
     CARTPOLE_LIMITS, "a trial of 5000 steps"),
    ({"success": "True", "trials": "40", "env_steps": "590"}, _trials(*[10] * 39, 200),
     CARTPOLE_LIMITS, "over max_trials=30"),
    ({"trials": "3", "successes": "3", "env_steps": "250"},
     _trials(100, 50, 100, success=[False, True, False]), ACROBOT_LIMITS, "successes=3"),
    ({"success": "True", "trials": "2", "env_steps": "210", "success_trial": "2"},
     _trials(10, 200, success=[False, False]), SB3_LIMITS, "0 of its trial rows succeed"),
    ({"success": "True", "trials": "2", "env_steps": "1210", "success_trial": "1"},
     _trials(1010, 200, success=[False, True]), SB3_LIMITS, "over the budget"),
])
def test_impossible_rows_are_named(run, trials, limits, words):
    assert any(words in p for p in run_problems(run, trials, limits)), run_problems(run, trials,
                                                                                   limits)


def _edit_cell(path, line: int, column: str, value: str) -> None:
    lines = path.read_text().splitlines()
    header = lines[0].split(",")
    cells = lines[line].split(",")
    cells[header.index(column)] = value
    lines[line] = ",".join(cells)
    path.write_text("\n".join(lines) + "\n")


def test_cartpole_folder_with_a_flipped_success_is_refused(tmp_path, capsys):
    run_cli(*TINY_CARTPOLE, "--workers", 1, "--out", tmp_path)
    runs = tmp_path / "cartpole_runs.csv"
    lines = runs.read_text().splitlines()
    line = next(i for i, text in enumerate(lines) if ",False," in text)  # a run that used all trials
    _edit_cell(runs, line, "success", "True")
    before = runs.read_text()
    err = usage_error(capsys, *TINY_CARTPOLE, "--workers", 1, "--out", tmp_path)
    assert f"row {line} (" in err and "not success_steps=200" in err
    assert runs.read_text() == before


def test_acrobot_folder_with_huge_env_steps_is_refused(tmp_path, capsys):
    run_cli(*TINY_ACROBOT, "--algos", "kac", "--workers", 1, "--out", tmp_path)
    runs = tmp_path / "acrobot_runs.csv"
    _edit_cell(runs, 1, "env_steps", "1" + "0" * 30)
    err = usage_error(capsys, *TINY_ACROBOT, "--algos", "kac", "--workers", 1, "--out", tmp_path)
    assert "row 1 (kac run 0)" in err and "add up to" in err


def test_a_cell_over_the_csv_field_limit_is_a_usage_error(tmp_path, capsys):
    """A 200,000-byte cell raised _csv.Error (field larger than field limit) as a traceback (issue 30, case 15)."""
    run_cli(*TINY_CARTPOLE, "--algos", "kac", "--workers", 1, "--out", tmp_path)
    trials = tmp_path / "cartpole_trials.csv"
    with trials.open("a") as f:
        f.write(f'kac,0,99,"{"9" * 200_000}"\n')
    err = usage_error(capsys, *TINY_CARTPOLE, "--algos", "kac", "--workers", 1, "--out", tmp_path)
    assert "cartpole_trials.csv, line" in err and "field larger than field limit" in err


def _committed_limits(folder, prefix):
    """The limits a committed folder's runs were made with (a sweep cell's cell.json, or config.json)."""
    import json

    if (folder / "cell.json").exists():
        return json.loads((folder / "cell.json").read_text())
    protocol = json.loads((folder / "config.json").read_text())["commands"][prefix]["protocol"]
    keys = {"cartpole": ("max_trials", "success_steps"), "acrobot": ("trials", "max_steps")}.get(
        prefix, ("env", "budget", "episode_steps"))
    return {k: protocol[k] for k in keys}


def test_every_committed_folder_meets_the_cross_checks():
    """No false refusal: the checks are necessary conditions of what kac-bench writes."""
    import csv
    from pathlib import Path

    from kac_gym.benchmarks.csv_checks import PREFIXES, check_agreement
    from kac_gym.benchmarks.protocols import acrobot, cartpole, sb3

    root = Path(__file__).resolve().parents[1] / "benchmarks" / "results"
    checked, sweeps = 0, set()
    for runs in sorted(root.rglob("*_runs.csv")):
        prefix = runs.name.removesuffix("_runs.csv")
        sweep = runs.parents[2] if runs.parent.parent.name == "cells" else None
        if prefix not in PREFIXES or sweep in sweeps:  # every table folder, one cell per sweep
            continue
        if sweep is not None:
            sweeps.add(sweep)
        spec = {"cartpole": cartpole.CARTPOLE_OUTPUT, "acrobot": acrobot.ACROBOT_OUTPUT}.get(
            prefix) or sb3.sb3_output(prefix.removeprefix("sb3_"))
        trials_path = runs.parent / f"{prefix}_trials.csv"
        if not trials_path.exists():  # some committed sweep cells keep their run rows only
            continue
        rows = list(csv.reader(runs.open()))
        trials = list(csv.reader(trials_path.open()))
        check_agreement(runs, rows[0], rows[1:], trials[0], trials[1:], spec.trial_key,
                        _committed_limits(runs.parent, prefix))
        checked += 1
    assert checked >= 15
