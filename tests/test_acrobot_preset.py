"""The acrobot's studies, through benchmarks/choose_preset.py and the rules of benchmarks/preset_rules.toml:
the default preset is, per agent, the point the pre-registered rule chose in the committed sweeps; the
reading rule chooses the committed reading; the tool prints REPLICATION.md's tables byte for byte."""

import importlib.util
import json
from pathlib import Path

import gymnasium as gym
import pytest

import kac_gym  # noqa: F401
from kac_gym.agents import make_agent

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results"
SWEEPS = [RESULTS / "sweeps" / name
          for name in ("acrobot_book_ingredients", "acrobot_book_build", "acrobot_book_fastahc")]
READING_SWEEPS = [RESULTS / "sweeps" / name for name in ("acrobot_integrator_torque", "acrobot_goal_sigma_torque")]


@pytest.fixture(scope="module")
def tool():
    spec = importlib.util.spec_from_file_location("choose_preset", ROOT / "benchmarks" / "choose_preset.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def preset_candidates(tool):
    import pandas as pd

    rule = tool.load_rule("acrobot_preset")
    return rule, pd.concat([tool.candidates(folder, rule) for folder in SWEEPS], ignore_index=True)


@pytest.mark.parametrize("algo", ["kac", "fast-ahc", "ac"])
def test_the_default_acrobot_preset_is_the_rule_choice(tool, preset_candidates, algo):
    rule, table = preset_candidates
    chosen = tool.choose_agent_preset(table, algo, rule)
    from_cell = make_agent(algo, gym.make("KACAcrobot-v0"), seed=0, **chosen["agent_kwargs"])
    default = make_agent(algo, gym.make("KACAcrobot-v0"), seed=0)
    assert default.hyperparameters == from_cell.hyperparameters, json.dumps(chosen["agent_kwargs"])
    assert chosen["success"] > 0.15  # the rule picked a point where the agent learns


def test_the_reading_rule_chooses_the_committed_reading(tool):
    """REPLICATION.md, "An amendment to the criteria": as committed rk4 / unbounded / tip / std; amended
    (the default of that study) semi_euler4 / 2.5 N m / theta1 / std."""
    import pandas as pd

    rule = tool.load_rule("acrobot_reading")
    table = pd.concat([tool.readings(f, rule) for f in READING_SWEEPS], ignore_index=True)
    table = table.drop_duplicates(["integrator", "max_torque", "goal", "sigma"])
    keys = ["integrator", "max_torque", "goal", "sigma"]
    assert list(tool.choose_reading(table, rule, "degenerate_as_committed")[keys]) == ["rk4", 1000.0, "tip", "std"]
    assert list(tool.choose_reading(table, rule)[keys]) == ["semi_euler4", 2.5, "theta1", "std"]


@pytest.mark.parametrize("study,folders", [
    ("acrobot_reading", READING_SWEEPS[:1]), ("acrobot_reading", READING_SWEEPS[1:]),
    ("acrobot_preset", [SWEEPS[1], SWEEPS[0], SWEEPS[2]])])
def test_the_tool_prints_the_tables_of_replication_md(tool, capsys, study, folders):
    tool.main([study, "--markdown", *map(str, folders)])
    table = capsys.readouterr().out.strip()
    assert table.count("\n") > 20 and table in (ROOT / "benchmarks" / "REPLICATION.md").read_text()


def test_a_rule_with_a_missing_or_unknown_key_is_refused(tool, tmp_path):
    text = (ROOT / "benchmarks" / "preset_rules.toml").read_text()
    (tmp_path / "rules.toml").write_text(text.replace("success_tie = 0.02", "succes_tie = 0.02"))
    with pytest.raises(ValueError, match=r"\[acrobot_preset\]"):
        tool.load_rule("acrobot_preset", tmp_path / "rules.toml")


def test_preset_paper_keeps_the_papers_agents():
    paper = make_agent("kac", gym.make("KACAcrobot-v0"), seed=0, preset="paper").hyperparameters
    assert (paper["hashing"], paper["n_tilings"], paper["critic_cells"], paper["actor_cells"]) == ("paper", 4, 80, 100)
    assert (paper["gamma"], paper["alpha"], paper["beta"], paper["lam"]) == (0.9, 0.2, 0.01, 0.0)
    with pytest.raises(ValueError, match="preset"):
        make_agent("kac", gym.make("KACAcrobot-v0"), preset="book")
    with pytest.raises(ValueError, match="KACCartPole-v0 and KACAcrobot-v0 only"):
        make_agent("kac", gym.make("Pendulum-v1"), preset="paper")


@pytest.mark.parametrize("name,algo", [("T", "kac"), ("lambda 0 (the paper's TD(0) critic)", "kac"), ("T", "ac")])
def test_the_committed_ablation_reproduces_at_todays_code(name, algo):
    """Seed 0 of three ablation cells (recorded before the agents' restructure): the same trials."""
    import numpy as np
    import pandas as pd

    from kac_gym.benchmarks.execution import make_env, run_seed
    from kac_gym.benchmarks.sweep.config import load_sweep

    config = load_sweep(str(ROOT / "benchmarks" / "sweeps" / "acrobot_book_ingredients.toml"))
    cell = config.cell(next(p for p in config.points if p.name == name), algo)
    agent = make_agent(algo, make_env("acrobot", 300, cell.env_kwargs), seed=run_seed(0, 0), **cell.agent_kwargs)
    res = agent.learn_trials(max_trials=1000, max_steps=300, stop_on_success=False, record_trajectory=False)
    stored = pd.read_csv(SWEEPS[0] / "cells" / cell.key / "acrobot_trials.csv")
    stored = stored[stored["seed"] == run_seed(0, 0)]
    assert np.array_equal(stored["steps"].to_numpy(), res.trial_steps)
