"""get_parameters / set_parameters: SB3's parameter access, as a dict of arrays with strict shapes."""

import numpy as np
import pytest

import kac_gym  # noqa: F401
from kac_gym.agents import ACAgent, FastAHCAgent, KACAgent

AGENTS = [KACAgent, FastAHCAgent, ACAgent]
OBS = np.array([0.01, -0.02, 0.03, 0.1], dtype=np.float32)


@pytest.mark.parametrize("cls", AGENTS)
def test_round_trip(cls):
    trained = cls("KACCartPole-v0", seed=0).learn(2_000)
    params = trained.get_parameters()
    assert set(params) == {"w", "v", "P", "p_diag", "trace", "stats"}
    fresh = cls("KACCartPole-v0", seed=1)
    fresh.set_parameters(params)
    for name, array in fresh.get_parameters().items():
        np.testing.assert_array_equal(array, params[name])
    np.testing.assert_array_equal(fresh.predict(OBS, deterministic=True)[0],
                                  trained.predict(OBS, deterministic=True)[0])
    assert fresh.value(OBS) == trained.value(OBS)


@pytest.mark.parametrize("cls", AGENTS)
def test_parameters_are_copies(cls):
    agent = cls("KACCartPole-v0", seed=0)
    params = agent.get_parameters()
    params["w"][:] = 1.0
    assert not agent.w.any()
    agent.set_parameters(params)
    params["w"][:] = 2.0
    assert (agent.w == 1.0).all()


@pytest.mark.parametrize("cls", AGENTS)
def test_strict_shapes_and_names(cls):
    agent = cls("KACCartPole-v0", seed=0)
    params = agent.get_parameters()
    before = agent.get_parameters()
    bad = {**params, "w": np.zeros(params["w"].size + 1)}
    bad["v"] = np.ones_like(params["v"])  # valid, but nothing may change when another one is bad
    with pytest.raises(ValueError, match="'w' has shape"):
        agent.set_parameters(bad)
    with pytest.raises(ValueError, match="'w' has shape"):
        agent.set_parameters({**params, "w": params["w"][None]})
    with pytest.raises(ValueError, match="unknown parameter"):
        agent.set_parameters({**params, "theta": np.zeros(3)})
    with pytest.raises(ValueError, match="missing parameter"):
        agent.set_parameters({"v": params["v"]})
    with pytest.raises(ValueError, match="real numbers"):
        agent.set_parameters({**params, "v": params["v"].astype(complex)})
    for name, array in agent.get_parameters().items():
        np.testing.assert_array_equal(array, before[name])
    agent.set_parameters({"v": np.ones_like(params["v"])}, exact_match=False)
    assert (agent.v == 1.0).all() and not agent.w.any()


def test_set_parameters_from_a_saved_file(tmp_path):
    trained = KACAgent("KACCartPole-v0", seed=0).learn(1_000)
    path = trained.save(tmp_path / "kac")
    fresh = KACAgent("KACCartPole-v0", seed=1)
    fresh.set_parameters(path)
    np.testing.assert_array_equal(fresh.P, trained.P)
    np.testing.assert_array_equal(fresh.w, trained.w)
