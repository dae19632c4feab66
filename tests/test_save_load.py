"""save / load: round trips, no pickle, atomic writes, clear errors."""

import json
import zipfile

import numpy as np
import pytest

import kac_gym  # noqa: F401
from kac_gym.agents import ALGOS, ACAgent, BaseAgent, KACAgent, make_agent


@pytest.mark.parametrize("algo", sorted(ALGOS))
def test_round_trip_identical_predictions(algo, tmp_path):
    agent = make_agent(algo, "KACCartPole-v0", seed=0).learn(2000)
    path = agent.save(tmp_path / "agent")
    assert path.suffix == ".zip" and path.exists()
    loaded = type(agent).load(path)
    obs = np.random.default_rng(0).uniform(-0.1, 0.1, (20, 4))
    np.testing.assert_array_equal(agent.predict(obs, deterministic=True)[0],
                                  loaded.predict(obs, deterministic=True)[0])
    # the RNG state travels too: stochastic predictions agree
    np.testing.assert_array_equal(agent.predict(obs)[0], loaded.predict(obs)[0])
    for name in ("w", "v", "P", "p_diag", "trace"):
        np.testing.assert_array_equal(getattr(agent, name), getattr(loaded, name))
    assert loaded.num_timesteps == agent.num_timesteps == 2000
    assert loaded.hyperparameters == agent.hyperparameters


def test_loaded_agent_continues_learning_identically(tmp_path):
    original = KACAgent("KACCartPole-v0", seed=5).learn(1000)
    original.save(tmp_path / "a.zip")
    first = KACAgent.load(tmp_path / "a.zip", env="KACCartPole-v0")
    second = KACAgent.load(tmp_path / "a.zip", env="KACCartPole-v0")
    first.env.reset(seed=1)
    second.env.reset(seed=1)
    first.learn(1500)
    second.learn(1500)
    np.testing.assert_array_equal(first.w, second.w)
    np.testing.assert_array_equal(first.P, second.P)
    assert not np.array_equal(first.w, original.w)  # it did learn further


def test_file_contains_no_pickle(tmp_path):
    path = KACAgent("KACCartPole-v0", seed=0).save(tmp_path / "a.zip")
    with zipfile.ZipFile(path) as zf:
        names = zf.namelist()
        assert "data.json" in names
        assert all(n == "data.json" or (n.startswith("arrays/") and n.endswith(".npy")) for n in names)
        data = json.loads(zf.read("data.json"))
        assert data["class"] == "KACAgent" and data["format_version"] == 2
        for n in names:
            raw = zf.read(n)
            assert b"\x80\x04\x95" not in raw and b"cnumpy" not in raw  # pickle protocol 4 / numpy pickles


def test_base_agent_load_dispatches_on_class(tmp_path):
    path = ACAgent("KACCartPole-v0", seed=0).save(tmp_path / "ac.zip")
    assert type(BaseAgent.load(path)) is ACAgent
    with pytest.raises(ValueError, match="not a KACAgent"):
        KACAgent.load(path)


def test_truncated_file_raises_naming_it(tmp_path):
    path = KACAgent("KACCartPole-v0", seed=0).save(tmp_path / "a.zip")
    raw = path.read_bytes()
    path.write_bytes(raw[: len(raw) // 2])
    with pytest.raises(ValueError, match="a.zip"):
        KACAgent.load(path)


def test_corrupted_member_raises(tmp_path):
    path = KACAgent("KACCartPole-v0", seed=0).save(tmp_path / "a.zip")
    raw = bytearray(path.read_bytes())
    start = raw.find(b"arrays/P.npy")
    raw[start + 200] ^= 0xFF  # flip a byte inside a member's data
    path.write_bytes(bytes(raw))
    with pytest.raises(ValueError, match="a.zip"):
        KACAgent.load(path)


def test_foreign_and_wrong_version_files(tmp_path):
    foreign = tmp_path / "foreign.zip"
    with zipfile.ZipFile(foreign, "w") as zf:
        zf.writestr("hello.txt", "hi")
    with pytest.raises(ValueError, match="not a kac_gym agent file"):
        KACAgent.load(foreign)
    text = tmp_path / "text.zip"
    text.write_text("not a zip")
    with pytest.raises(ValueError, match="not a valid zip"):
        KACAgent.load(text)
    path = KACAgent("KACCartPole-v0", seed=0).save(tmp_path / "a.zip")
    with zipfile.ZipFile(path) as zf:
        members = {n: zf.read(n) for n in zf.namelist()}
    data = json.loads(members["data.json"])
    data["format_version"] = 99
    members["data.json"] = json.dumps(data).encode()
    with zipfile.ZipFile(path, "w") as zf:
        for n, raw in members.items():
            zf.writestr(n, raw)
    with pytest.raises(ValueError, match="format version 99"):
        KACAgent.load(path)
    with pytest.raises(FileNotFoundError, match="missing"):
        KACAgent.load(tmp_path / "missing.zip")


def test_atomic_write_keeps_old_file_on_failure(tmp_path, monkeypatch):
    agent = KACAgent("KACCartPole-v0", seed=0)
    path = agent.save(tmp_path / "a.zip")
    before = path.read_bytes()

    def boom(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(np, "save", boom)
    with pytest.raises(OSError, match="disk full"):
        agent.save(path)
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.zip"]  # no temp file left


def test_load_with_mismatched_env_raises(tmp_path):
    path = KACAgent("KACCartPole-v0", seed=0).save(tmp_path / "a.zip")
    with pytest.raises(ValueError, match="do not match"):
        KACAgent.load(path, env="Pendulum-v1")
