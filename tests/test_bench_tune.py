"""kac-bench tune with tiny budgets: reproducible from its seed, resumable, records, usage errors."""

import importlib.util
import json

import pytest

from bench_helpers import read, run_cli, usage_error

pytest.importorskip("optuna")

TINY = ["tune", "--env", "Pendulum-v1", "--algo", "kac", "--budget", 400, "--eval-every", 200,
        "--eval-episodes", 1, "--selection-seeds", 2, "--startup-trials", 2, "--quiet"]


def _trials(out):
    return read(out, "tune_trials.csv").drop(columns="wall_s")


def test_tune_is_reproducible_from_its_seed_and_resumes(tmp_path, capsys):
    a, b, c = tmp_path / "a", tmp_path / "b", tmp_path / "c"
    run_cli(*TINY, "--trials", 4, "--out", a)
    run_cli(*TINY, "--trials", 4, "--out", b)
    assert _trials(a).equals(_trials(b))
    best_a, best_b = (json.loads((o / "best.json").read_text()) for o in (a, b))
    assert best_a["params"] == best_b["params"] and best_a["value"] == best_b["value"]
    trials = _trials(a)
    assert list(trials["trial"]) == [0, 1, 2, 3] and set(trials["state"]) <= {"complete", "pruned"}
    assert {"gamma", "alpha", "k1", "lam", "beta"} <= set(trials.columns)
    # trial 0: the starting point, Pendulum-v1's KAC entry over the generic preset
    assert trials.iloc[0][["gamma", "alpha", "k1", "lam", "beta"]].tolist() == [0.95, 0.1, 1.0, 0.9, 1.0]
    # a study of 2 trials extended to 4 = the study of 4
    run_cli(*TINY, "--trials", 2, "--out", c)
    capsys.readouterr()
    run_cli(*TINY, "--trials", 4, "--out", c)
    assert "resuming, trials 3..4 of 4" in capsys.readouterr().err
    assert _trials(c).equals(trials)
    assert json.loads((c / "best.json").read_text())["params"] == best_a["params"]
    run_cli(*TINY, "--trials", 4, "--out", c)   # done: nothing to run
    assert "nothing to run" in capsys.readouterr().err
    # another seed: another study
    run_cli(*TINY, "--trials", 2, "--seed", 1, "--out", tmp_path / "d")
    assert not _trials(tmp_path / "d").equals(trials.head(2))


def test_an_interrupted_trial_is_run_again_on_resume(tmp_path, monkeypatch):
    from kac_gym.benchmarks.tune import objective

    straight = tmp_path / "straight"
    run_cli(*TINY, "--trials", 3, "--out", straight)
    real, calls = objective.run_trial, []

    def interrupt_second(setup, params, report):
        calls.append(params)
        if len(calls) == 2:
            raise KeyboardInterrupt
        return real(setup, params, report)

    monkeypatch.setattr(objective, "run_trial", interrupt_second)
    out = tmp_path / "resumed"
    assert run_cli(*TINY, "--trials", 3, "--out", out) == 130
    monkeypatch.setattr(objective, "run_trial", real)
    run_cli(*TINY, "--trials", 3, "--out", out)
    resumed = _trials(out)
    assert list(resumed["trial"]) == [0, 2, 3]  # trial 1 was interrupted (failed, not counted)
    assert resumed.drop(columns="trial").equals(_trials(straight).drop(columns="trial"))


def test_best_toml_is_an_entry_the_agent_takes(tmp_path):
    import gymnasium as gym

    from kac_gym.agents import KACAgent
    from kac_gym.hyperparams import load_file

    run_cli(*TINY, "--trials", 2, "--agent-arg", "gamma=0.95", "--out", tmp_path)
    entry = load_file(tmp_path / "best.toml")["Pendulum-v1"]
    best = json.loads((tmp_path / "best.json").read_text())
    assert entry["status"] == "tuned" and entry["source"].startswith("kac-bench tune --env Pendulum-v1")
    assert entry["gamma"] == 0.95 and "gamma" not in best["params"]  # fixed, not searched
    assert "obs_low" not in entry   # Pendulum's ranges are its space's bounds
    params = {k: v for k, v in entry.items() if k not in ("status", "source")}
    agent = KACAgent(gym.make("Pendulum-v1"), **params)
    assert agent.hyperparameters["lam"] == best["params"]["lam"]
    protocol = json.loads((tmp_path / "config.json").read_text())["commands"]["tune"]["protocol"]
    assert "gamma" not in protocol["space"] and protocol["fixed"]["gamma"] == 0.95
    assert "trials" not in protocol


def test_warmup_ranges_are_resolved_once_and_written(tmp_path):
    run_cli(*TINY, "--trials", 1, "--budget", 200, "--eval-every", 200, "--agent-arg",
            'obs_range="warmup"', "--out", tmp_path)
    import gymnasium as gym

    from kac_gym.benchmarks.tune.objective import selection_seeds
    from kac_gym.hyperparams import warmup_ranges

    entry = json.loads((tmp_path / "best.json").read_text())["entry"]
    fixed = json.loads((tmp_path / "config.json").read_text())["commands"]["tune"]["protocol"]["fixed"]
    assert "obs_range" not in entry and "obs_range" not in fixed
    low, high = warmup_ranges(gym.make("Pendulum-v1"), seed=selection_seeds(0, 2)[0])
    assert (fixed["obs_low"], fixed["obs_high"]) == (low, high)   # the first selection seed's warm-up


def test_selection_seeds_are_never_confirmation_seeds():
    from kac_gym.benchmarks.execution import run_seed
    from kac_gym.benchmarks.protocols.gym import eval_seeds
    from kac_gym.benchmarks.tune.objective import selection_seeds, tune_eval_seeds

    sel = selection_seeds(10**6, 1000) + selection_seeds(0, 1000)
    assert min(sel) >= 2**40 > max(run_seed(0, i) for i in range(100))
    assert min(tune_eval_seeds(0, 1)) > max(eval_seeds(10**6, 1000)) and max(sel) < min(tune_eval_seeds(0, 1))


def test_tune_usage_errors(tmp_path, capsys, monkeypatch):
    assert "--algo must be one of kac, kac-fp, fast-ahc, ac" in usage_error(
        capsys, *TINY, "--trials", 1, "--algo", "sac", "--out", tmp_path / "x")
    assert "--trials must be >= 1" in usage_error(capsys, *TINY, "--trials", 0, "--out", tmp_path / "x")
    assert "Box observation" in usage_error(capsys, *TINY, "--trials", 1, "--env", "Blackjack-v1",
                                            "--out", tmp_path / "x")
    import gymnasium as gym
    import numpy as np

    class Unbounded(gym.Env):
        observation_space = gym.spaces.Box(-np.inf, np.inf, (2,), np.float64)
        action_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)

    gym.register("UnboundedTuneTest-v0", entry_point=Unbounded)
    assert "obs_range='warmup'" in usage_error(capsys, *TINY, "--trials", 1, "--env", "UnboundedTuneTest-v0",
                                               "--out", tmp_path / "x")

    class MatrixAction(gym.Env):
        observation_space = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)
        action_space = gym.spaces.Box(-1.0, 1.0, (2, 2), np.float32)

    gym.register("MatrixActionTuneTest-v0", entry_point=MatrixAction)
    assert "action_space must be 1-D, got shape (2, 2)" in usage_error(
        capsys, *TINY, "--trials", 1, "--env", "MatrixActionTuneTest-v0", "--out", tmp_path / "x")
    run_cli(*TINY, "--trials", 1, "--out", tmp_path / "s")
    assert "budget" in usage_error(capsys, *TINY, "--trials", 1, "--budget", 600, "--out", tmp_path / "s")
    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "optuna" else real(name, *a))
    assert 'pip install "kac-gym[tune]"' in usage_error(capsys, *TINY, "--trials", 1, "--out", tmp_path / "y")


def test_a_discrete_action_searches_tau_in_the_place_of_k1():
    from kac_gym.benchmarks.tune.space import SPACES, search_space

    for algo in SPACES:
        box, discrete = search_space(algo, {}), search_space(algo, {}, discrete=True)
        assert box == {name: list(spec) for name, spec in SPACES[algo].items()} and "tau" not in box
        assert list(discrete) == [("tau" if name == "k1" else name) for name in box]
        assert discrete["tau"] == ["log", 0.1, 10.0] and discrete["alpha"] == box["alpha"]
    assert "tau" not in search_space("ac", {"tau": 0.5}, discrete=True)
