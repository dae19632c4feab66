"""Per-env hyperparameter files (kac_gym/hyperparams): format, lookup through wrappers, precedence."""

import importlib.util
import tomllib

import gymnasium as gym
import numpy as np
import pytest

import kac_gym  # noqa: F401
from kac_gym.agents import ACAgent, FastAHCAgent, FrozenAgent, KACAgent, KACFixedPointAgent
from kac_gym.agents.presets import preset_for
from kac_gym.agents.api import preset_lookup
from kac_gym.agents.api.preset_lookup import env_preset
from kac_gym.hyperparams import AGENT_FILES, HyperparamFileError, env_id_of, format_entry, load_file
from kac_gym.hyperparams import files, lookup
from kac_gym.hyperparams.files import file_path

AGENTS = {"KACAgent": KACAgent, "KACFixedPointAgent": KACFixedPointAgent, "FastAHCAgent": FastAHCAgent,
          "ACAgent": ACAgent}
HAS_MUJOCO = importlib.util.find_spec("mujoco") is not None


def _entries():
    for cls_name, name in AGENT_FILES.items():
        for env_id, entry in load_file(file_path(name)).items():
            yield AGENTS[cls_name], env_id, entry


def test_committed_files_load_and_hold_only_known_keys():
    assert set(AGENT_FILES.values()) == {"kac.toml", "kac_fp.toml", "fast_ahc.toml", "ac.toml"}
    found = list(_entries())
    assert found, "the committed files hold entries"
    for cls, env_id, entry in found:
        assert entry["status"] in files.STATUSES and entry["source"]
        assert set(entry) - set(files.META_KEYS) <= preset_lookup.allowed_keys(cls), (cls, env_id)


def test_no_entry_for_the_papers_envs():
    """Tables II and III keep the paper presets bit for bit."""
    for env_id in ("KACCartPole-v0", "KACAcrobot-v0"):
        env = gym.make(env_id)
        for cls in (KACAgent, KACFixedPointAgent, FastAHCAgent, ACAgent, FrozenAgent):
            assert preset_lookup.entry_for(env, cls) is None
            preset = preset_for(env)
            per_agent = preset_lookup.per_agent_part(preset.pop("per_agent", {}), cls)
            assert env_preset(env, cls) == {**preset, **per_agent}


@pytest.mark.parametrize("cls,env_id", [(c, e) for c, e, _ in _entries()])
def test_every_entry_builds_its_agent(cls, env_id):
    if env_id.endswith("-v5") and not HAS_MUJOCO:
        pytest.skip("needs the mujoco extra")
    agent = cls(env_id, seed=0)
    entry = preset_lookup.entry_for(gym.make(env_id), cls)
    for key, value in entry.items():
        assert agent.hyperparameters[key] == (value if isinstance(value, str) else pytest.approx(value)), key


def test_entry_applies_through_wrappers_and_kwargs_override_it():
    assert KACAgent("Pendulum-v1").hyperparameters["gamma"] == 0.95   # the entry
    wrapped = gym.wrappers.ClipReward(gym.wrappers.TimeLimit(gym.make("Pendulum-v1"), 50), -5, 5)
    assert env_id_of(wrapped) == "Pendulum-v1"
    assert KACAgent(wrapped).hyperparameters["gamma"] == 0.95
    assert KACAgent("Pendulum-v1", gamma=0.9).hyperparameters["gamma"] == 0.9
    assert ACAgent("Pendulum-v1").hyperparameters["gamma"] == 0.99   # no AC entry: the generic preset
    assert FrozenAgent("Pendulum-v1").hyperparameters["gamma"] == 0.95  # KAC's file
    # an env built from its class has no spec, so no entry
    from gymnasium.envs.classic_control.pendulum import PendulumEnv
    assert env_id_of(PendulumEnv()) is None
    assert KACAgent(PendulumEnv()).hyperparameters["gamma"] == 0.99


def test_entry_overrides_the_generic_per_agent_values(monkeypatch):
    monkeypatch.setattr(lookup, "env_entry", lambda name, env_id: {"status": "tuned", "source": "t", "lam": 0.5})
    assert KACAgent("Pendulum-v1").hyperparameters["lam"] == 0.5   # over per_agent's 0.9
    assert KACAgent("Pendulum-v1", lam=0.3).hyperparameters["lam"] == 0.3


def test_unknown_key_in_an_entry_is_refused(monkeypatch):
    monkeypatch.setattr(lookup, "env_entry", lambda name, env_id: {"status": "tuned", "source": "t",
                                                                   "critic_lr": 0.1})
    with pytest.raises(HyperparamFileError, match=r"kac.toml.*unknown KACAgent argument.*critic_lr"):
        KACAgent("Pendulum-v1")
    ACAgent("Pendulum-v1")  # AC has critic_lr


def test_per_agent_part_and_file_follow_the_mro():
    """A subclass takes the first part / file of its MRO: KACFixedPointAgent KAC's per-agent part, FrozenAgent KAC's file."""
    table = {"KACAgent": {"lam": 0.9}, "ACAgent": {"lam": 0.5}}
    assert preset_lookup.per_agent_part(table, KACFixedPointAgent) == {"lam": 0.9}
    assert preset_lookup.per_agent_part({**table, "KACFixedPointAgent": {"lam": 0.1}}, KACFixedPointAgent) == {"lam": 0.1}
    assert preset_lookup.per_agent_part(table, FastAHCAgent) == {}
    assert lookup.agent_file(preset_lookup.class_names(FrozenAgent)) == "kac.toml"
    assert lookup.agent_file(preset_lookup.class_names(KACFixedPointAgent)) == "kac_fp.toml"
    assert lookup.agent_file(("object",)) is None


def test_allowed_keys_are_the_agents_hyperparameters():
    keys = preset_lookup.allowed_keys(KACAgent)
    assert {"alpha", "gamma", "obs_low", "n_tilings", "beta", "lam", "objective", "clip_aware"} <= keys
    assert not keys & {"self", "env", "seed", "verbose", "tensorboard_log", "obs_range", "own", "kwargs"}
    assert "critic_lr" in preset_lookup.allowed_keys(ACAgent) and "critic_lr" not in keys
    assert preset_lookup.allowed_keys(FrozenAgent) == keys


def test_hyperparams_lookup_takes_names_not_classes(monkeypatch):
    """kac_gym.hyperparams knows no agent class: the entry is found by class names and checked against given keys."""
    monkeypatch.setattr(lookup, "env_entry", lambda name, env_id: {"status": "tuned", "source": "t", "gamma": 0.9})
    env = gym.make("Pendulum-v1")
    assert lookup.checked_entry(env, ("MyAgent", "KACAgent"), {"gamma"}) == {"gamma": 0.9}
    with pytest.raises(HyperparamFileError, match=r"unknown MyAgent argument.*gamma"):
        lookup.checked_entry(env, ("MyAgent", "KACAgent"), {"alpha"})
    assert lookup.checked_entry(env, ("MyAgent",), {"gamma"}) is None   # no file for these names


@pytest.mark.parametrize("text,match", [
    ('["E-v0"]\nsource = "x"\n', "status"),
    ('["E-v0"]\nstatus = "best"\nsource = "x"\n', "status"),
    ('["E-v0"]\nstatus = "tuned"\n', "source"),
    ('["E-v0"]\nstatus = "tuned"\nsource = "x"\nobs_low = ["a"]\n', "obs_low"),
    ('["E-v0"]\nstatus = "tuned"\nsource = "x"\ngamma = nan\n', "gamma"),
    ('["E-v0"\n', "cannot read"),
    ('"E-v0" = 3\n', "table"),
])
def test_malformed_files_are_refused(tmp_path, text, match):
    path = tmp_path / "bad.toml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(HyperparamFileError, match=match):
        load_file(path)


def test_format_entry_round_trips():
    entry = {"status": "tuned", "source": 'kac-bench tune --agent-arg objective="residual"', "gamma": 0.95,
             "n_tilings": 8, "clip_aware": True, "hashing": "hash", "obs_low": [-1.0, -2.5], "alpha": 1e-3}
    text = format_entry("Pendulum-v1", entry, comment="a study\nof two lines")
    assert text.startswith("# a study\n# of two lines\n[\"Pendulum-v1\"]\nstatus = ")
    assert tomllib.loads(text) == {"Pendulum-v1": entry}


def test_format_entry_writes_the_committed_best_toml_files_byte_for_byte():
    """Why the writer is not tomli-w (files.py): it keeps the committed layout (quoted env ids, one-line
    arrays, the comment), so a tune rerun leaves the committed best.toml files as they are."""
    from pathlib import Path

    found = sorted((Path(__file__).resolve().parents[1] / "benchmarks" / "results").glob("tune_*/best.toml"))
    if not found:
        pytest.skip("no committed tune folders in this checkout")
    for path in found:
        text = path.read_text(encoding="utf-8")
        (env_id, entry), = tomllib.loads(text).items()
        comment = "\n".join(line[2:] for line in text.splitlines() if line.startswith("# "))
        assert format_entry(env_id, entry, comment=comment) == text, path


def test_file_paths_are_package_data():
    for name in AGENT_FILES.values():
        assert file_path(name).is_file()
        assert file_path(name).parent.name == "hyperparams"
    np.testing.assert_equal(files.ALGO_FILES, {"kac": "kac.toml", "kac-fp": "kac_fp.toml", "fast-ahc": "fast_ahc.toml",
                                              "ac": "ac.toml"})


def test_every_tuned_kac_entry_states_the_objective_it_was_tuned_with():
    """The generic preset's objective changed (residual -> fixed point): an entry tuned for KAC must say
    which critic it was tuned for, or its agent would silently run the other one."""
    for env_id, entry in load_file(file_path("kac.toml")).items():
        if entry.get("status") == "tuned":
            assert entry.get("objective") in ("residual", "fixed_point"), env_id
    assert KACAgent("CartPole-v1").hyperparameters["objective"] == "residual"
    assert KACAgent("Pendulum-v1").hyperparameters["objective"] == "residual"
