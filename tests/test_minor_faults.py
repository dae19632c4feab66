"""The minor items of issue 19 (item 7): each fixed, or its decision tested as documented."""

import io
import os
import stat
import warnings
import zipfile

import numpy as np
import pytest

import kac_gym  # noqa: F401
from kac_gym.agents import CorruptModelError, KACAgent
from model_files import build_zip, edit_data, npy_bytes, saved_members


@pytest.fixture(scope="module")
def members():
    return saved_members("kac", steps=100)


def test_load_refuses_unknown_hyperparameter_keys(members):
    raw = build_zip(edit_data(members, lambda d: d["hyperparameters"].update(evil=1)))
    with pytest.raises(CorruptModelError, match=r"unknown hyperparameter\(s\) \['evil'\]"):
        KACAgent.load(io.BytesIO(raw))


def test_load_fills_missing_optional_hyperparameters_with_the_defaults(members):
    """Decision: a file saved before an option existed loads with the option's default."""
    raw = build_zip(edit_data(members, lambda d: d["hyperparameters"].pop("td_scale_rate")))
    agent = KACAgent.load(io.BytesIO(raw))
    assert agent.hyperparameters["td_scale_rate"] == KACAgent("KACCartPole-v0").hyperparameters["td_scale_rate"]


def test_duplicate_zip_members_are_refused(members):
    buf = io.BytesIO()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # zipfile warns about the duplicate name
        with zipfile.ZipFile(buf, "w") as zf:
            for name, raw in members.items():
                zf.writestr(name, raw)
            zf.writestr("arrays/v.npy", npy_bytes(np.ones(np.load(io.BytesIO(members["arrays/v.npy"])).shape)))
    with pytest.raises(CorruptModelError, match=r"holds member\(s\) \['arrays/v.npy'\] more than once"):
        KACAgent.load(io.BytesIO(buf.getvalue()))


@pytest.mark.parametrize("obs", [np.zeros(4) + 1j, np.zeros(4, dtype=bool), np.array(["1"] * 4)])
def test_predict_refuses_non_real_observations(obs):
    agent = KACAgent("KACCartPole-v0", seed=0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no ComplexWarning either
        with pytest.raises(ValueError, match="observation must hold real numbers"):
            agent.predict(obs)


@pytest.mark.parametrize("env", [object(), None, 3])
def test_set_env_with_a_non_env_is_a_value_error(env):
    with pytest.raises(ValueError, match="env must be a gymnasium.Env"):
        KACAgent("KACCartPole-v0", seed=0).set_env(env)


def test_save_does_not_replace_a_read_only_file(tmp_path):
    path = tmp_path / "model.zip"
    path.write_bytes(b"keep")
    path.chmod(0o444)
    with pytest.raises(PermissionError, match="read-only"):
        KACAgent("KACCartPole-v0", seed=0).save(path)
    assert path.read_bytes() == b"keep"
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]


def test_save_drops_a_setuid_bit(tmp_path):
    path = tmp_path / "model.zip"
    KACAgent("KACCartPole-v0", seed=0).save(path)
    path.chmod(0o4755)
    KACAgent("KACCartPole-v0", seed=0).save(path)
    assert stat.S_IMODE(os.stat(path).st_mode) == 0o755
