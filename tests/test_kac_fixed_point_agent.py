"""KACAgent(objective="fixed_point") and KACFixedPointAgent (kac-fp): kinds, defaults, files, parameters."""

import io
import json
import zipfile

import numpy as np
import pytest

import kac_gym  # noqa: F401
from kac_gym.agents import ALGOS, KACAgent, KACFixedPointAgent
from kac_gym.agents.critic_kind import CriticKind


@pytest.mark.parametrize("kwargs, kind", [
    ({}, CriticKind.FIXED_POINT_KALMAN),
    ({"lam": 0.9}, CriticKind.FIXED_POINT_KALMAN),
    ({"covariance": "diagonal"}, CriticKind.DIAGONAL_FIXED_POINT_KALMAN),
    ({"covariance": "diagonal", "lam": 0.9}, CriticKind.DIAGONAL_FIXED_POINT_KALMAN),
])
def test_the_objective_selects_the_fixed_point_kinds(kwargs, kind):
    agent = KACAgent("KACCartPole-v0", objective="fixed_point", seed=0, **kwargs)
    assert agent.critic_kind == kind
    assert agent.trace.shape == agent.v.shape  # the trace of phi(s) (also at lambda = 0)
    assert KACFixedPointAgent("KACCartPole-v0", seed=0, **kwargs).critic_kind == kind


def test_defaults_keep_the_papers_kac_and_kac_fp_its_objective():
    assert KACAgent("KACCartPole-v0").hyperparameters["objective"] == "residual"
    assert KACAgent("KACCartPole-v0").critic_kind == CriticKind.KALMAN
    assert ALGOS["kac-fp"] is KACFixedPointAgent
    fp = KACFixedPointAgent("KACAcrobot-v0")
    assert fp.hyperparameters["objective"] == "fixed_point"
    # the acrobot preset of KAC (KACAgent's per-agent part: 32 tilings, lambda 0.9, diagonal P)
    kac = KACAgent("KACAcrobot-v0")
    for key in ("n_tilings", "lam", "beta", "covariance", "critic_cells"):
        assert fp.hyperparameters[key] == kac.hyperparameters[key], key
    assert KACFixedPointAgent("KACCartPole-v0", objective="residual").critic_kind == CriticKind.KALMAN


@pytest.mark.parametrize("bad", ["td", "fixed-point", "", 0, {}, ["fixed_point"]])
def test_a_bad_objective_is_refused(bad):
    with pytest.raises(ValueError, match="objective must be one of"):
        KACAgent("KACCartPole-v0", objective=bad)


@pytest.mark.parametrize("kwargs", [{}, {"covariance": "diagonal", "lam": 0.9, "process_noise": 1e-5}])
def test_save_load_continues_learning_identically(kwargs, tmp_path):
    agent = KACFixedPointAgent("KACAcrobot-v0", preset="paper", seed=3, **kwargs).learn(700)
    assert agent.trace.any() or kwargs == {}
    path = agent.save(tmp_path / "fp")
    loaded = KACAgent.load(path, env="KACAcrobot-v0")
    assert type(loaded) is KACFixedPointAgent and loaded.hyperparameters == agent.hyperparameters
    for name, array in agent.get_parameters().items():
        np.testing.assert_array_equal(array, loaded.get_parameters()[name], err_msg=name)
    agent.set_env("KACAcrobot-v0")  # both start a new trial (the acrobot starts from rest)
    agent.learn(500, reset_num_timesteps=False)
    loaded.learn(500, reset_num_timesteps=False)
    for name, array in agent.get_parameters().items():
        np.testing.assert_array_equal(array, loaded.get_parameters()[name], err_msg=name)


def test_get_set_parameters_round_trip_and_a_non_positive_definite_P_is_refused():
    source = KACFixedPointAgent("KACCartPole-v0", seed=1).learn(2000)
    target = KACFixedPointAgent("KACCartPole-v0", seed=2)
    target.set_parameters(source.get_parameters())
    for name, array in source.get_parameters().items():
        np.testing.assert_array_equal(array, target.get_parameters()[name], err_msg=name)
    bad = source.get_parameters()
    bad["P"][0, 0] = -1.0
    with pytest.raises(ValueError, match="'P'"):
        target.set_parameters(bad)
    np.testing.assert_array_equal(target.P, source.P)  # nothing was changed


def test_a_model_file_without_an_objective_loads_as_the_papers_kac():
    buffer = io.BytesIO()
    KACAgent("KACCartPole-v0", seed=0).learn(500).save(buffer)
    old = io.BytesIO()
    with zipfile.ZipFile(io.BytesIO(buffer.getvalue())) as src, zipfile.ZipFile(old, "w") as dst:
        for item in src.infolist():
            data = src.read(item.filename)
            if item.filename == "data.json":
                meta = json.loads(data)
                del meta["hyperparameters"]["objective"]
                data = json.dumps(meta).encode()
            dst.writestr(item, data)
    old.seek(0)
    loaded = KACAgent.load(old)
    assert loaded.hyperparameters["objective"] == "residual" and loaded.critic_kind == CriticKind.KALMAN
