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


# ----------------------------------------------------------------------------- load()'s array checks (issue 19)

def _bad_covariances(agent):
    params = agent.get_parameters()
    P = params["P"].copy()
    asym = P.copy()
    asym[0, 1] += 1.0
    not_pd = P.copy()
    not_pd[0, 0] = -1.0
    return {"symmetric": asym, "positive definite": not_pd}


@pytest.mark.parametrize("cls", AGENTS)
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_set_parameters_refuses_non_finite_arrays(cls, bad):
    agent = cls("KACCartPole-v0", seed=0)
    before = agent.get_parameters()
    for name in before:
        params = agent.get_parameters()
        params[name].reshape(-1)[0] = bad
        with pytest.raises(ValueError, match=f"parameter '{name}' holds NaN or infinite"):
            agent.set_parameters(params)
        with pytest.raises(ValueError, match="NaN or infinite"):
            agent.set_parameters({name: params[name]}, exact_match=False)
    for name, array in agent.get_parameters().items():
        np.testing.assert_array_equal(array, before[name])


def test_set_parameters_refuses_what_load_refuses_in_a_covariance():
    agent = KACAgent("KACCartPole-v0", seed=0)
    for problem, P in _bad_covariances(agent).items():
        with pytest.raises(ValueError, match=f"'P' is not {problem}"):
            agent.set_parameters({"P": P}, exact_match=False)
    diagonal = KACAgent("KACCartPole-v0", seed=0, covariance="diagonal")
    p_diag = diagonal.get_parameters()["p_diag"]
    p_diag[3] = -1e-3
    with pytest.raises(ValueError, match="'p_diag' holds a negative variance"):
        diagonal.set_parameters({"p_diag": p_diag}, exact_match=False)
    # Fast-AHC's RLS-TD P is not symmetric in general: an asymmetric one is accepted
    fast = FastAHCAgent("KACCartPole-v0", seed=0).learn(300)
    fast.set_parameters(fast.get_parameters())


def test_set_parameters_then_save_then_load_round_trips(tmp_path):
    trained = KACAgent("KACCartPole-v0", seed=0).learn(500)
    fresh = KACAgent("KACCartPole-v0", seed=1)
    fresh.set_parameters(trained.get_parameters())
    loaded = KACAgent.load(fresh.save(tmp_path / "m"))
    np.testing.assert_array_equal(loaded.P, trained.P)
