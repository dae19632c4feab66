"""The committed Table II and Table III runs reproduce at today's code, bit for bit (every column but wall_s).

The first runs of each algorithm of ``benchmarks/results/cartpole`` (Table II)
and ``benchmarks/results/acrobot`` (Table III), rerun with the seeds and
protocol their config.json records: any change to the one-dimensional step
body (the vector actor's refactor included) that moves one rounding shows here.
"""

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import kac_gym  # noqa: F401
from kac_gym.agents import make_agent
from kac_gym.benchmarks.execution import make_env, run_seed

RESULTS = Path(__file__).resolve().parents[1] / "benchmarks" / "results"


def _protocol(table: str) -> dict:
    return json.loads((RESULTS / table / "config.json").read_text())["commands"][table]["protocol"]


@pytest.mark.parametrize("algo", ["kac", "fast-ahc", "ac"])
@pytest.mark.parametrize("run", [0, 1])
def test_table_ii_runs_reproduce(algo, run):
    protocol = _protocol("cartpole")
    stored = pd.read_csv(RESULTS / "cartpole" / "cartpole_runs.csv")
    row = stored[(stored["algo"] == algo) & (stored["run"] == run)].iloc[0]
    seed = run_seed(protocol["seed"], run)
    assert row["seed"] == seed
    agent = make_agent(algo, make_env("cartpole", protocol["success_steps"], {}), seed=seed)
    res = agent.learn_trials(max_trials=protocol["max_trials"], max_steps=protocol["success_steps"],
                             stop_on_success=True, record_trajectory=False)
    assert (bool(res.first_success), len(res.trial_steps), res.env_steps) == \
        (bool(row["success"]), row["trials"], row["env_steps"])
    trials = pd.read_csv(RESULTS / "cartpole" / "cartpole_trials.csv")
    mine = trials[(trials["algo"] == algo) & (trials["run"] == run)]
    np.testing.assert_array_equal(mine["steps"].to_numpy(), res.trial_steps)


@pytest.mark.parametrize("algo", ["kac", "ac"])
def test_table_iii_run_reproduces(algo):
    protocol = _protocol("acrobot")
    seed = run_seed(protocol["seed"], 0)
    agent = make_agent(algo, make_env("acrobot", protocol["max_steps"], {}), seed=seed)
    res = agent.learn_trials(max_trials=protocol["trials"], max_steps=protocol["max_steps"],
                             stop_on_success=False, record_trajectory=False)
    trials = pd.read_csv(RESULTS / "acrobot" / "acrobot_trials.csv")
    mine = trials[(trials["algo"] == algo) & (trials["seed"] == seed)]
    assert len(mine) == protocol["trials"]
    np.testing.assert_array_equal(mine["steps"].to_numpy(), res.trial_steps)
    np.testing.assert_array_equal(mine["success"].to_numpy(bool), res.trial_success)
