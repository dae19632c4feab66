"""What the wheel ships and declares: py.typed, the tensorboard extra."""

import tomllib
from importlib import resources
from pathlib import Path

PYPROJECT = tomllib.loads((Path(__file__).resolve().parents[1] / "pyproject.toml").read_text())


def test_py_typed_shipped():
    assert resources.files("kac_gym").joinpath("py.typed").is_file()
    assert "py.typed" in PYPROJECT["tool"]["setuptools"]["package-data"]["kac_gym"]


def test_tensorboard_extra_in_all():
    extras = PYPROJECT["project"]["optional-dependencies"]
    assert any(req.startswith("tensorboard") for req in extras["tensorboard"])
    assert "tensorboard" in extras["all"][0].split("[")[1].rstrip("]").split(",")


def test_hyperparameter_files_shipped():
    assert "hyperparams/*.toml" in PYPROJECT["tool"]["setuptools"]["package-data"]["kac_gym"]
    for name in ("kac.toml", "fast_ahc.toml", "ac.toml"):
        assert resources.files("kac_gym").joinpath("hyperparams", name).is_file()


def test_tune_extra_in_all():
    extras = PYPROJECT["project"]["optional-dependencies"]
    assert any(req.startswith("optuna") for req in extras["tune"])
    assert "tune" in extras["all"][0].split("[")[1].rstrip("]").split(",")


def test_mujoco_and_box2d_extras_in_all():
    extras = PYPROJECT["project"]["optional-dependencies"]
    assert extras["mujoco"] == ["gymnasium[mujoco]>=1.0"] and extras["box2d"] == ["gymnasium[box2d]>=1.0"]
    assert {"mujoco", "box2d"} <= set(extras["all"][0].split("[")[1].rstrip("]").split(","))
