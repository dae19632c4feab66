"""Acrobot start bounds that allow a start at the goal are refused (issue 30, case 4)."""

import math

import numpy as np
import pytest

from kac_gym.agents import FrozenAgent, KACAgent
from kac_gym.envs import KACAcrobotEnv


@pytest.mark.parametrize("goal, bound", [("theta1", math.pi), ("theta1", 3.0), ("tip", 2.0),
                                          ("tip", math.pi)])
def test_bounds_that_allow_a_goal_start_are_refused(goal, bound):
    env = KACAcrobotEnv(goal=goal)
    with pytest.raises(ValueError, match="allow a start at the goal"):
        env.reset(seed=0, options={"low": -bound, "high": bound})


def test_learn_trials_refuses_them_before_any_trial():
    agent = FrozenAgent("KACAcrobot-v0", seed=0)
    with pytest.raises(ValueError, match="allow a start at the goal"):
        agent.learn_trials(5, reset_options={"low": -math.pi, "high": math.pi})


@pytest.mark.parametrize("goal, bound", [("theta1", 2.0), ("tip", 1.0)])
def test_accepted_bounds_never_start_at_the_goal(goal, bound):
    env = KACAcrobotEnv(goal=goal)
    for seed in range(300):
        env.reset(seed=seed, options={"low": -bound, "high": bound})
        for action in (-1.0, 0.0, 1.0):
            env.unwrapped.state = env.unwrapped.state.copy()
            saved = env.unwrapped.state.copy()
            _, reward, terminated, _, _ = env.step(np.array([action], np.float32))
            assert not (terminated and reward > 0), (seed, saved, action)
            env.unwrapped.state = saved


def test_small_bounds_still_train():
    res = KACAgent("KACAcrobot-v0", seed=0).learn_trials(2, max_steps=20,
                                                         reset_options={"low": -0.5, "high": 0.5})
    assert res.first_success is None


def test_sweep_with_goal_start_bounds_is_a_usage_error(tmp_path, capsys):
    from bench_helpers import usage_error

    path = tmp_path / "sweep.toml"
    path.write_text('protocol = "acrobot"\nalgos = ["frozen"]\nruns = 1\ntrials = 2\nmax_steps = 20\n'
                    '[grid]\nreset.low = [-3.1]\nreset.high = [3.1]\n')
    err = usage_error(capsys, "sweep", path, "--out", tmp_path / "out", "--quiet", "--no-plots")
    assert "allow a start at the goal" in err
    assert not list((tmp_path / "out").glob("cells/*/*_runs.csv"))
