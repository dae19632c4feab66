"""Bad input fails before any work, with exit code 2 and a message."""

import pytest
from bench_helpers import TINY_CARTPOLE, run_cli, usage_error


def test_unknown_algo(tmp_path, capsys):
    err = usage_error(capsys, *TINY_CARTPOLE, "--algos", "kac,dqn", "--out", tmp_path)
    assert "unknown algorithm(s) dqn" in err and "Traceback" not in err
    assert not (tmp_path / "cartpole_runs.csv").exists()


def test_runs_must_be_positive(tmp_path, capsys):
    assert "--runs must be >= 1" in usage_error(capsys, *TINY_CARTPOLE, "--runs", 0, "--out", tmp_path)


def test_unwritable_out(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    err = usage_error(capsys, *TINY_CARTPOLE, "--out", blocker / "sub")
    assert "cannot write to --out" in err


def test_bad_agent_arg(tmp_path, capsys):
    err = usage_error(capsys, *TINY_CARTPOLE, "--agent-arg", "gamma=2",
                 "--out", tmp_path)
    assert "bad --agent-arg" in err
    assert not (tmp_path / "cartpole_runs.csv").exists()


def test_agent_arg_syntax(tmp_path, capsys):
    assert "KEY=VALUE" in usage_error(capsys, *TINY_CARTPOLE, "--agent-arg", "novalue",
                                 "--out", tmp_path)


def test_config_mismatch_is_refused(tmp_path, capsys):
    run_cli(*TINY_CARTPOLE, "--algos", "kac", "--workers", 1, "--out", tmp_path)
    before = (tmp_path / "cartpole_runs.csv").read_text()
    err = usage_error(capsys, *TINY_CARTPOLE, "--algos", "kac", "--max-trials", 31,
                 "--out", tmp_path)
    assert "different configuration" in err and "max_trials" in err
    err = usage_error(capsys, *TINY_CARTPOLE, "--algos", "kac", "--runs", 2, "--out", tmp_path)
    assert "runs" in err
    assert (tmp_path / "cartpole_runs.csv").read_text() == before


def test_sb3_missing_hyperparams_file(tmp_path, capsys):
    err = usage_error(capsys, "sb3", "--algos", "sac", "--runs", 1, "--budget", 10,
                 "--hyperparams", tmp_path / "none.toml", "--out", tmp_path, "--quiet")
    assert "hyperparameter file" in err


def test_sb3_requires_sb3(tmp_path, capsys, monkeypatch):
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name == "stable_baselines3" else real(name, *a))
    err = usage_error(capsys, "sb3", "--algos", "ppo", "--runs", 1, "--budget", 10,
                 "--out", tmp_path, "--quiet")
    assert 'pip install "kac-gym[sb3]"' in err


def test_throughput_repeat_must_be_positive(tmp_path, capsys):
    err = usage_error(capsys, "throughput", "--algos", "kac", "--repeat", 0, "--out", tmp_path)
    assert "--repeat must be >= 1" in err
    assert not (tmp_path / "throughput.csv").exists()


def test_throughput_numpy_steps_must_not_be_negative(tmp_path, capsys):
    assert "--numpy-steps must be >= 0" in usage_error(capsys, "throughput", "--numpy-steps", -1, "--out", tmp_path)


@pytest.mark.parametrize("argv,expected", [
    (["gym", "--env", "Pendulum-v1", "--algos", "kac", "--env-arg", "g=notjson"],
     "g='notjson': Pendulum-v1 takes a number for g (default 10.0); 'notjson' is not JSON"),
    (["tune", "--env", "Pendulum-v1", "--algo", "kac", "--trials", "1", "--env-arg", "g=notjson"],
     "g='notjson': Pendulum-v1 takes a number for g"),
    ([*TINY_CARTPOLE, "--env-arg", "theta_threshold_deg=five"],
     "theta_threshold_deg='five': KACCartPole-v0 takes a number for theta_threshold_deg"),
    (["acrobot", "--seeds", "1", "--trials", "2", "--env-arg", "max_torque=true"],
     "max_torque=True: KACAcrobot-v0 takes a number for max_torque (default 1.0)"),
])
def test_env_arg_of_the_wrong_type(tmp_path, capsys, argv, expected):
    """--env-arg g=notjson was kept as text and failed at the first step with "unsupported operand
    type(s) for /: 'str' and 'float'" (issue 29): refused with the key and the type it takes."""
    err = usage_error(capsys, *argv, "--out", tmp_path, "--quiet")
    assert f"bad --env-arg: {expected}" in err, err
    assert not any(tmp_path.glob("*.csv"))


def test_env_arg_types_leave_unknown_parameters_to_the_env():
    from kac_gym.benchmarks.env_args import check_env_args

    check_env_args("Pendulum-v1", {"g": 9.81, "render_mode": "rgb_array", "max_episode_steps": 10})
    check_env_args("InvertedPendulum-v5", {"default_camera_config": {"distance": 3}, "anything": "x"})
    check_env_args("NoSuchEnv-v0", {"g": "x"})  # gym.make names the unknown id
