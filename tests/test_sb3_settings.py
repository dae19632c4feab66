"""SB3 settings of --hyperparams are checked against the algorithm's signature and a cap table (issue 30, cases 6, 9, 13)."""

import inspect
import math
import tomllib

import pytest

from bench_helpers import usage_error
from kac_gym.benchmarks.protocols.sb3_models import HyperparamsError, default_path, load_hyperparams
from kac_gym.benchmarks.protocols.sb3_settings import ACCEPTED, RULES, settings_problem


def test_accepted_keys_are_arguments_of_the_installed_sb3():
    sb3 = pytest.importorskip("stable_baselines3")
    for algo, keys in ACCEPTED.items():
        params = inspect.signature(getattr(sb3, algo.upper()).__init__).parameters
        assert set(keys) <= set(params), (algo, set(keys) - set(params))


def test_the_committed_file_passes():
    table = tomllib.loads(default_path().read_text())
    for env, section in table.items():
        load_hyperparams(env, list(section))


@pytest.mark.parametrize("algo, key, value, words", [
    ("sac", "buffer_size", -1, "buffer_size must be a whole number in [1, 10000000]"),
    ("sac", "buffer_size", 0, "buffer_size"),
    ("sac", "buffer_size", 10**12, "buffer_size"),
    ("sac", "buffer_size", 1e5, "buffer_size"),
    ("sac", "batch_size", 0, "batch_size"),
    ("ppo", "batch_size", 0, "batch_size"),
    ("sac", "gradient_steps", 10**9, "gradient_steps must be a whole number in [1, 1000] (or -1)"),
    ("sac", "learning_rate", math.nan, "learning_rate must be a finite number"),
    ("sac", "learning_rate", math.inf, "learning_rate"),
    ("sac", "learning_rate", -1e-3, "learning_rate"),
    ("sac", "learning_rate", "fast", "learning_rate"),
    ("sac", "colour", 1, "'colour' is not a setting"),
    ("sac", "device", "cuda", "'device' is not a setting"),
    ("sac", "seed", 3, "'seed' is not a setting"),
    ("ppo", "gamma", math.nan, "gamma"),
    ("td3", "noise_std", -1, "noise_std"),
    ("sac", "train_freq", -5, "train_freq"),
    ("sac", "train_freq", [4, "minute"], "train_freq"),
    ("sac", "policy_kwargs", "x", "policy_kwargs must be a table"),
    ("sac", "policy_kwargs", {"net_arch": [100000, 100000]}, "net_arch"),
    ("ppo", "policy_kwargs", {"net_arch": [4096, 4096, 4096]}, "more than the cap"),
    ("ppo", "policy_kwargs", {"net_arch": {"pi": [64], "zz": [1]}}, "'zz'"),
    ("ppo", "policy_kwargs", {"activation_fn": "ReLU"}, "activation_fn"),
    ("sac", "ent_coef", "auto_x", "ent_coef"),
    ("ppo", "ent_coef", "auto", "ent_coef"),
    ("a2c", "batch_size", 64, "'batch_size' is not a setting"),
    ("ppo", "use_sde", 1, "use_sde must be true or false"),
    ("sac", "normalize", True, "'normalize' is not a setting"),
])
def test_bad_settings_are_named(algo, key, value, words):
    assert words in settings_problem(algo, {key: value})


@pytest.mark.parametrize("algo, settings", [
    ("sac", {"ent_coef": "auto_0.1", "train_freq": [1, "episode"], "gradient_steps": -1,
             "policy_kwargs": {"net_arch": {"pi": [64, 64], "qf": [400, 300]}, "n_critics": 2}}),
    ("ppo", {"clip_range_vf": None, "max_grad_norm": 5, "policy_kwargs": {"ortho_init": False}}),
    ("a2c", {"n_steps": 5, "use_rms_prop": False}),
])
def test_good_settings_pass(algo, settings):
    assert settings_problem(algo, settings) == ""
    assert settings_problem("ppo", {"normalize": True}, ("normalize",)) == ""


def test_file_error_names_file_and_table(tmp_path):
    path = tmp_path / "h.toml"
    path.write_text("[cartpole.sac]\nbuffer_size = 0\n")
    with pytest.raises(HyperparamsError, match=r"h.toml \[cartpole.sac\]: buffer_size"):
        load_hyperparams("cartpole", ["sac"], str(path))
    assert set(RULES) >= {"buffer_size", "batch_size", "gradient_steps", "learning_rate"}


def test_cli_refuses_before_any_run(tmp_path, capsys):
    pytest.importorskip("stable_baselines3")
    path = tmp_path / "h.toml"
    path.write_text("[cartpole.ppo]\nbatch_size = 0\n")
    err = usage_error(capsys, "sb3", "--env", "cartpole", "--algos", "ppo", "--runs", 1, "--budget", 10,
                      "--hyperparams", path, "--out", tmp_path / "o", "--quiet")
    assert "batch_size must be a whole number" in err
    assert not (tmp_path / "o" / "sb3_cartpole_runs.csv").exists()
