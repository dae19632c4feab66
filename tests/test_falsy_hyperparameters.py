"""Wrong-typed falsy hyperparameters are refused, not replaced by the default (issue 30, case 5)."""

import io

import pytest

import kac_gym  # noqa: F401
from kac_gym.agents import ACAgent, BaseAgent, CorruptModelError, FrozenAgent, KACAgent
from model_files import build_zip, edit_data, saved_members

ENV = "KACCartPole-v0"


@pytest.mark.parametrize("cls, key, value", [
    (ACAgent, "objective", {}), (ACAgent, "objective", ""), (ACAgent, "objective", 0),
    (KACAgent, "covariance", 0), (KACAgent, "covariance", ""), (KACAgent, "covariance", []),
    (KACAgent, "process_noise", []), (KACAgent, "process_noise", ""),
    (KACAgent, "lam", {}), (KACAgent, "lam", False),
])
def test_constructor_refuses_falsy_wrong_types(cls, key, value):
    with pytest.raises(ValueError, match=key):
        cls(ENV, **{key: value})


def test_missing_options_still_take_the_defaults():
    assert ACAgent(ENV).hyperparameters["objective"] == "td"
    h = KACAgent(ENV).hyperparameters
    assert (h["covariance"], h["lam"], h["process_noise"]) == ("full", 0.0, 0.0)


@pytest.mark.parametrize("algo, key, value", [
    ("ac", "objective", {}), ("ac", "objective", ""), ("kac", "covariance", 0),
    ("kac", "process_noise", []), ("kac", "lam", ""), ("frozen", "lam", []),
    ("frozen", "process_noise", False), ("frozen", "beta", False),
])
def test_model_file_refuses_falsy_wrong_types(algo, key, value):
    members = edit_data(saved_members(algo, steps=10),
                        lambda d: d["hyperparameters"].update({key: value}))
    with pytest.raises(CorruptModelError, match=key):
        BaseAgent.load(io.BytesIO(build_zip(members)))


def test_model_file_without_an_option_takes_its_default():
    members = edit_data(saved_members("kac", steps=10),
                        lambda d: d["hyperparameters"].pop("process_noise"))
    assert BaseAgent.load(io.BytesIO(build_zip(members))).hyperparameters["process_noise"] == 0.0
    assert isinstance(FrozenAgent(ENV), FrozenAgent)
