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


ROOT = Path(__file__).resolve().parents[1]


def test_every_package_data_pattern_matches_a_file():
    for package, patterns in PYPROJECT["tool"]["setuptools"]["package-data"].items():
        base = ROOT / package.replace(".", "/")
        for pattern in patterns:
            assert list(base.glob(pattern)), f"package-data {package}: {pattern} matches no file"


def test_declared_files_exist():
    project = PYPROJECT["project"]
    assert (ROOT / project["readme"]).is_file()
    for name in project["license-files"]:
        assert (ROOT / name).is_file(), name
    for path in PYPROJECT["tool"]["pytest"]["ini_options"]["testpaths"]:
        assert (ROOT / path).exists(), f"testpaths: {path} does not exist"


def test_mit_license():
    assert PYPROJECT["project"]["license"] == "MIT"
    text = (ROOT / "LICENSE").read_text()
    assert text.startswith("MIT License") and "WITHOUT WARRANTY OF ANY KIND" in text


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
