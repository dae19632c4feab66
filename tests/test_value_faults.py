"""Silent wrong results become errors (issue 19, item 5): reset bounds, resumed CSV cells."""

import gymnasium as gym
import numpy as np
import pytest

import kac_gym  # noqa: F401
from bench_helpers import TINY_CARTPOLE, read, run_cli, usage_error
from kac_gym.agents import KACAgent
from kac_gym.benchmarks.csv_checks import cell_error

KAC_ONLY = [*TINY_CARTPOLE, "--algos", "kac", "--workers", 1]


# ----------------------------------------------------------------------------- reset bounds

@pytest.mark.parametrize("env_id", ["KACAcrobot-v0", "KACCartPole-v0"])
@pytest.mark.parametrize("bound", [1e12, 1e300, 4.0])
def test_huge_reset_bounds_are_refused_by_learn_trials(env_id, bound):
    """learn_trials(5, reset_options=+-1e12) "succeeded" after 1 step on the acrobot, 20 of 20 seeds."""
    for seed in range(3):
        agent = KACAgent(env_id, seed=seed)
        with pytest.raises(ValueError, match="must be within"):
            agent.learn_trials(5, reset_options={"low": -bound, "high": bound})


@pytest.mark.parametrize("env_id,limit", [("KACAcrobot-v0", np.pi), ("KACCartPole-v0", np.radians(10))])
def test_reset_bounds_in_range_start_inside_the_observation_space(env_id, limit):
    env = gym.make(env_id)
    assert limit == pytest.approx(float(env.observation_space.high.min()), rel=1e-7)
    limit = float(env.observation_space.high.min())  # the float32 bound
    start = limit
    if env_id == "KACAcrobot-v0":  # +-pi allows a start at the goal (issue 30, case 4)
        with pytest.raises(ValueError, match="allow a start at the goal"):
            env.reset(seed=0, options={"low": -limit, "high": limit})
        start = 2.5
    for seed in range(20):
        obs, _ = env.reset(seed=seed, options={"low": -start, "high": start})
        assert env.observation_space.contains(obs), obs
    with pytest.raises(ValueError, match="must be within"):
        env.reset(options={"low": -1e300, "high": 1e300})
    with pytest.raises(ValueError, match="'high' must be within"):
        env.reset(options={"low": 0.0, "high": limit * 1.01})


def test_acrobot_wide_start_is_not_a_one_step_success():
    """Within the range, no trial of 20 seeds succeeds at its first step from a start at rest +-0.5."""
    for seed in range(20):
        res = KACAgent("KACAcrobot-v0", seed=seed).learn_trials(3, reset_options={"low": -0.5, "high": 0.5},
                                                                 stop_on_success=False)
        assert (res.trial_steps > 1).all()


def test_sweep_with_huge_reset_bounds_is_a_usage_error(tmp_path, capsys):
    text = """
protocol = "cartpole"
algos = ["kac"]
runs = 2
max_trials = 5
success_steps = 50
[grid]
reset.low = [-1e12]
reset.high = [1e12]
"""
    path = tmp_path / "sweep.toml"
    path.write_text(text)
    err = usage_error(capsys, "sweep", path, "--out", tmp_path / "out", "--quiet", "--no-plots")
    assert "bad reset setting" in err and "must be within" in err
    assert not list((tmp_path / "out").glob("cells/*/*_runs.csv"))


# ----------------------------------------------------------------------------- resumed CSVs

@pytest.mark.parametrize("column,text", [
    ("success", "maybe"), ("success", "1"), ("success", "true"), ("success", ""),
    ("env_steps", "nan"), ("env_steps", "-1"), ("env_steps", "3.7"), ("env_steps", "1e999"),
    ("env_steps", "1e3"), ("wall_s", "abc"), ("wall_s", "-0.5"), ("wall_s", "inf"), ("trials", "x"),
])
def test_a_bad_cell_in_a_resumed_runs_csv_is_a_usage_error(tmp_path, capsys, column, text):
    assert run_cli(*KAC_ONLY, "--out", tmp_path) == 0
    path = tmp_path / "cartpole_runs.csv"
    lines = path.read_text().splitlines()
    header = lines[0].split(",")
    row = lines[2].split(",")
    row[header.index(column)] = text
    lines[2] = ",".join(row)
    edited = "\n".join(lines) + "\n"
    path.write_text(edited)
    err = usage_error(capsys, *KAC_ONLY, "--out", tmp_path)
    assert f"row 2, {column}={text!r}" in err and "invalid cell" in err, err
    assert len(err.strip().splitlines()[-1]) > 0 and "Traceback" not in err
    assert path.read_text() == edited  # refused: nothing counted or rewritten


def test_a_bad_cell_in_a_resumed_trials_csv_is_a_usage_error(tmp_path, capsys):
    assert run_cli(*KAC_ONLY, "--out", tmp_path) == 0
    path = tmp_path / "cartpole_trials.csv"
    lines = path.read_text().splitlines()
    lines[1] = lines[1].rsplit(",", 1)[0] + ",-3"
    path.write_text("\n".join(lines) + "\n")
    err = usage_error(capsys, *KAC_ONLY, "--out", tmp_path)
    assert "cartpole_trials.csv" in err and "steps='-3'" in err


def test_valid_resumed_rows_still_resume(tmp_path):
    assert run_cli(*KAC_ONLY, "--out", tmp_path) == 0
    before = read(tmp_path, "cartpole_runs.csv")
    assert run_cli(*KAC_ONLY, "--out", tmp_path) == 0
    assert read(tmp_path, "cartpole_runs.csv").drop(columns="wall_s").equals(before.drop(columns="wall_s"))


@pytest.mark.parametrize("kind,text,ok", [
    ("count", "0", True), ("count", "12000", True), ("count", "+1", False), ("count", "١", False),
    ("real", "-1286.141598", True), ("real", "1e-5", True), ("real", "NaN", False),
    ("seconds", "0.0", True), ("seconds", "-0.0", True), ("seconds", "-1e-9", False),
    ("?count", "", True), ("?seconds", "", True), ("?count", " ", False), ("bool", "False", True),
    ("?seconds", "nan", True), ("?count", "nan", False), ("seconds", "nan", False),  # older folders' no value
    ("name", "kac", True), ("name", "", False), ("name", " kac", False),
])
def test_cell_kinds(kind, text, ok):
    assert (cell_error(kind, text) is None) == ok
