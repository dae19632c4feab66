"""Sweep files pin what they depend on; a sweep folder recorded at another commit is not topped up silently."""

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from bench_helpers import read, run_cli, usage_error
from kac_gym.benchmarks.sweep.config import REQUIRED_PINS, load_sweep

ROOT = Path(__file__).resolve().parents[1]
SWEEP_FILES = sorted((ROOT / "benchmarks" / "sweeps").glob("*.toml"))
RESULTS = ROOT / "benchmarks" / "results" / "sweeps"


def _folder_of(path: Path) -> Path | None:
    """The committed results folder a sweep file produced (its config.json names the file)."""
    for config in RESULTS.glob("*/config.json"):
        entry = json.loads(config.read_text())["commands"]["sweep"]
        if entry["runtime"].get("file") == f"benchmarks/sweeps/{path.name}":
            return config.parent
    return None


@pytest.mark.parametrize("path", SWEEP_FILES, ids=lambda p: p.stem)
def test_every_committed_sweep_file_states_its_physics_and_preset(path):
    config = load_sweep(str(path))
    stated = set(config.pinned) | {k for p in config.points for k in p.settings}
    missing = [k for k in REQUIRED_PINS[config.protocol] if k not in stated]
    assert not missing, f"{path.name} does not pin {missing}"


@pytest.mark.parametrize("path", [p for p in SWEEP_FILES if _folder_of(p) is not None], ids=lambda p: p.stem)
def test_pins_keep_the_cells_of_the_committed_folder(path):
    """[pinned] is not part of a cell's id: the committed folder's cells are the file's cells."""
    config = load_sweep(str(path))
    keys = {config.cell(p, a).key for p in config.points for a in config.algos}
    on_disk = {d.name for d in (_folder_of(path) / "cells").iterdir()}
    assert keys <= on_disk, sorted(keys - on_disk)[:3]


def test_a_pinned_old_sweep_regenerates_its_committed_numbers_at_todays_code(tmp_path):
    """acrobot_goal ran at rk4 / 1 N m / sigma as a std (the defaults then): its pins give the same
    trials at today's defaults, which are other (semi-implicit Euler)."""
    from kac_gym.agents import make_agent
    from kac_gym.benchmarks.execution import make_env, run_seed

    config = load_sweep(str(ROOT / "benchmarks" / "sweeps" / "acrobot_goal.toml"))
    cell = config.cell(config.points[0], "kac")
    assert cell.env_kwargs["integrator"] == "rk4" and cell.agent_kwargs["preset"] == "paper"
    env = make_env("acrobot", 300, cell.env_kwargs)
    agent = make_agent("kac", env, seed=run_seed(0, 0), **cell.agent_kwargs)
    res = agent.learn_trials(max_trials=1000, max_steps=300, stop_on_success=False)
    stored = read(RESULTS / "acrobot_goal" / "cells" / cell.key, "acrobot_trials.csv")
    stored = stored[stored["seed"] == run_seed(0, 0)]
    assert np.array_equal(stored["steps"].to_numpy(), res.trial_steps)
    assert np.array_equal(stored["success"].to_numpy(dtype=bool), res.trial_success)


TINY = """
protocol = "acrobot"
algos = ["kac", "random"]
runs = 2
trials = 3
max_steps = 20

[pinned]
env.max_torque = 2.5
agent.preset = "paper"

[grid]
agent.alpha = [0.2, 0.1]
"""


def test_pinned_settings_apply_to_every_cell_but_not_to_its_id(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text(TINY)
    config = load_sweep(str(path))
    kac = config.cell(config.points[0], "kac")
    assert kac.env_kwargs == {"max_torque": 2.5}
    assert kac.agent_kwargs == {"preset": "paper", "alpha": 0.2}
    unpinned = load_sweep(str(path)).cell(config.points[0], "kac")
    object.__setattr__(unpinned, "pinned", frozenset())
    assert kac.key != unpinned.key  # the pins are excluded from the id, not ignored
    # the random control takes no agent settings; a point overrides a pin
    assert config.cell(config.points[0], "random").agent_kwargs == {}
    path.write_text(TINY.replace("agent.alpha = [0.2, 0.1]", "env.max_torque = [1.0, 2.0]"))
    assert load_sweep(str(path)).cell(load_sweep(str(path)).points[0], "kac").env_kwargs == {"max_torque": 1.0}


def _partial_sweep_at(tmp_path, commit: str) -> tuple[Path, Path]:
    """A finished tiny sweep whose config.json says ``commit``, with one run removed."""
    path = tmp_path / "s.toml"
    path.write_text(TINY)
    out = tmp_path / "out"
    assert run_cli("sweep", path, "--out", out, "--quiet", "--no-plots", "--workers", 1) == 0
    cell_json = json.loads(next((out / "cells").glob("kac-*/cell.json")).read_text())
    assert cell_json["pinned"] == ["agent.preset", "env.max_torque"]
    config = json.loads((out / "config.json").read_text())
    config["commands"]["sweep"]["git"]["commit"] = commit
    (out / "config.json").write_text(json.dumps(config))
    runs = next((out / "cells").glob("kac-*/acrobot_runs.csv"))
    frame = pd.read_csv(runs)
    frame[frame["run"] == 0].to_csv(runs, index=False)
    return path, out


def test_topping_up_a_folder_of_another_commit_is_refused_naming_both(tmp_path, capsys):
    from kac_gym.benchmarks.store import git_commit

    current = git_commit()["commit"]
    if current is None:
        pytest.skip("not a git checkout")
    path, out = _partial_sweep_at(tmp_path, "0123456789abcdef" * 2 + "01234567")
    err = usage_error(capsys, "sweep", path, "--out", out, "--quiet", "--no-plots", "--workers", 1)
    assert "0123456789ab" in err and current[:12] in err and "--allow-commit-change" in err
    again = json.loads((out / "config.json").read_text())["commands"]["sweep"]
    assert again["git"]["commit"].startswith("0123456789ab")  # the refused resume recorded nothing
    assert run_cli("sweep", path, "--out", out, "--quiet", "--no-plots", "--workers", 1,
                   "--allow-commit-change") == 0
    runs = pd.read_csv(next((out / "cells").glob("kac-*/acrobot_runs.csv")))
    assert sorted(runs["run"]) == [0, 1]


def test_a_complete_folder_of_another_commit_still_resumes(tmp_path):
    path, out = _partial_sweep_at(tmp_path, "f" * 40)
    assert run_cli("sweep", path, "--out", out, "--quiet", "--no-plots", "--workers", 1,
                   "--allow-commit-change") == 0  # completes it
    config = json.loads((out / "config.json").read_text())
    config["commands"]["sweep"]["git"]["commit"] = "e" * 40
    (out / "config.json").write_text(json.dumps(config))
    assert run_cli("sweep", path, "--out", out, "--quiet", "--no-plots", "--workers", 1) == 0


def test_table_commands_give_the_controls_only_the_common_args_they_take():
    from kac_gym.benchmarks.execution import kwargs_for

    args = {"*": {"preset": "paper", "lam": 0.9}, "kac": {"beta": 1.0}, "random": {}}
    assert kwargs_for("random", args) == {}
    assert kwargs_for("frozen", args) == {"preset": "paper"}  # frozen fixes lam
    assert kwargs_for("kac", args) == {"preset": "paper", "lam": 0.9, "beta": 1.0}
    # AC's critic_lr is not an argument of KAC (nor of the frozen control built on it): dropped, as in sweeps
    args = {"*": {"critic_lr": 0.1, "gamma": 0.9}}
    assert kwargs_for("frozen", args) == {"gamma": 0.9}
    assert kwargs_for("ac", args) == {"critic_lr": 0.1, "gamma": 0.9}
