"""The acrobot's default preset is, per agent, the point the pre-registered rule chose in the committed sweeps."""

import importlib.util
import json
from pathlib import Path

import gymnasium as gym
import pytest

import kac_gym  # noqa: F401
from kac_gym.agents import make_agent

ROOT = Path(__file__).resolve().parents[1]
SWEEPS = [ROOT / "benchmarks" / "results" / "sweeps" / name
          for name in ("acrobot_book_ingredients", "acrobot_book_build", "acrobot_book_fastahc")]


def _rule():
    spec = importlib.util.spec_from_file_location("choose_acrobot_preset",
                                                  ROOT / "benchmarks" / "choose_acrobot_preset.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("algo", ["kac", "fast-ahc", "ac"])
def test_the_default_acrobot_preset_is_the_rule_choice(algo):
    rule = _rule()
    import pandas as pd

    table = pd.concat([rule.candidates(folder) for folder in SWEEPS], ignore_index=True)
    chosen = rule.choose(table, algo)
    from_cell = make_agent(algo, gym.make("KACAcrobot-v0"), seed=0, **chosen["agent_kwargs"])
    default = make_agent(algo, gym.make("KACAcrobot-v0"), seed=0)
    assert default.hyperparameters == from_cell.hyperparameters, json.dumps(chosen["agent_kwargs"])
    assert chosen["success"] > 0.15  # the rule picked a point where the agent learns


def test_preset_paper_keeps_the_papers_agents():
    paper = make_agent("kac", gym.make("KACAcrobot-v0"), seed=0, preset="paper").hyperparameters
    assert (paper["hashing"], paper["n_tilings"], paper["critic_cells"], paper["actor_cells"]) == ("paper", 4, 80, 100)
    assert (paper["gamma"], paper["alpha"], paper["beta"], paper["lam"]) == (0.9, 0.2, 0.01, 0.0)
    with pytest.raises(ValueError, match="preset"):
        make_agent("kac", gym.make("KACAcrobot-v0"), preset="book")
    with pytest.raises(ValueError, match="KACCartPole-v0 and KACAcrobot-v0 only"):
        make_agent("kac", gym.make("Pendulum-v1"), preset="paper")
