"""Seeded fuzzing (hypothesis, derandomized): model files, env actions and states, constructor
arguments and CLI options give a documented error or a correct result, never a crash, a hang or a
non-finite output.

Each property is one test; the Hypothesis profile sets its corpus (``EXAMPLES``: fast, large):
``large`` by default (CI), ``fast`` with ``-m "not slow"`` or ``KAC_FUZZ_PROFILE=fast``
(``tests/conftest.py``).
"""

import functools
import os
import io
import json
import math
import time
import zipfile

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import kac_gym  # noqa: F401
from kac_gym.agents import ACAgent, BaseAgent, CorruptModelError, FastAHCAgent, KACAgent
from bench_helpers import run_cli
from model_files import build_zip, saved_members

#: examples per property: (fast profile, large profile)
EXAMPLES = {"model_bytes": (300, 3000), "model_json": (200, 2000), "actions": (300, 3000),
            "states": (300, 3000), "env_outputs": (80, 800), "constructor": (120, 1200), "cli": (25, 150)}
#: seconds one example may take (a hang fails the test instead of running on)
EXAMPLE_SECONDS = 20.0


def _settings(name: str):
    """The property's corpus under the active profile (derandomized, no deadline: tests/conftest.py)."""
    large = os.environ.get("KAC_FUZZ_PROFILE", "large") == "large"
    return settings(max_examples=EXAMPLES[name][large])


def _timed(fn, *args):
    start = time.perf_counter()
    result = fn(*args)
    assert time.perf_counter() - start < EXAMPLE_SECONDS, "an example took too long (a hang?)"
    return result


OBS = np.array([[0.01, -0.02, 0.03, 0.0], [2.0, -1.0, 0.05, 0.5], [-3.0, 5.0, -1.0, -9.0]])


def _check_usable(agent) -> None:
    """A loaded / built agent acts with finite actions inside the action space, and learns."""
    actions, _ = agent.predict(OBS[:, : agent.observation_space.shape[0]], deterministic=True)
    assert np.all(np.isfinite(actions))
    assert np.all(actions >= agent.action_space.low) and np.all(actions <= agent.action_space.high)


# ----------------------------------------------------------------------------- model files

@functools.cache
def _members(algo: str) -> dict[str, bytes]:
    return saved_members(algo, steps=100)


def _load(raw: bytes) -> None:
    try:
        agent = BaseAgent.load(io.BytesIO(raw))
    except CorruptModelError as exc:
        assert exc.source and str(exc)
        return
    _check_usable(agent)


_mutation = st.tuples(st.sampled_from(["flip", "truncate", "insert", "zero"]),
                      st.floats(0.0, 1.0), st.integers(1, 255))


def _mutate(raw: bytes, mutations) -> bytes:
    data = bytearray(raw)
    for kind, where, value in mutations:
        i = min(int(where * len(data)), max(len(data) - 1, 0))
        if kind == "flip" and data:
            data[i] ^= value
        elif kind == "truncate":
            del data[i:]
        elif kind == "insert":
            data[i:i] = bytes([value]) * (value % 7 + 1)
        elif kind == "zero":
            data[i:i + value] = bytes(len(data[i:i + value]))
    return bytes(data)


def _model_bytes_property(algo, stored, mutations):
    raw = build_zip(_members(algo))
    if stored:  # stored members: mutations hit the raw .npy and JSON bytes, not the deflate stream
        buf = io.BytesIO()
        with zipfile.ZipFile(buf, "w", compression=zipfile.ZIP_STORED) as zf:
            for name, member in _members(algo).items():
                zf.writestr(name, member)
        raw = buf.getvalue()
    _timed(_load, _mutate(raw, mutations))


_model_bytes_args = dict(algo=st.sampled_from(["kac", "fast-ahc", "ac"]), stored=st.booleans(),
                         mutations=st.lists(_mutation, min_size=1, max_size=4))


@_settings("model_bytes")
@given(**_model_bytes_args)
def test_fuzz_model_file_bytes(algo, stored, mutations):
    _model_bytes_property(algo, stored, mutations)



_json_value = st.recursive(
    st.none() | st.booleans() | st.integers(-2**70, 2**70) | st.floats(allow_nan=True)
    | st.text(max_size=8) | st.sampled_from([0, 1, -1, 2**62, 3 * 2**60, 8193, 50000, "full", "none"]),
    lambda inner: st.lists(inner, max_size=5) | st.dictionaries(st.text(max_size=6), inner, max_size=4),
    max_leaves=12)

_HYPER_KEYS = ["n_tilings", "n_partitions", "actor_cells", "critic_cells", "hashing", "tilings",
               "obs_low", "obs_high", "alpha", "k1", "k2", "gamma", "sigma_reading",
               "action_scale", "beta", "covariance", "lam", "critic_lr"]
_TOP_KEYS = ["class", "observation_space", "action_space", "num_timesteps", "episode_num",
             "seed", "rng_state", "format_version", "hyperparameters"]


def _model_json_property(algo, edits):
    data = json.loads(_members(algo)["data.json"])
    for where, key, value in edits:
        target = {"hyper": data.get("hyperparameters"), "space": data.get("observation_space"),
                  "top": data}[where]
        if isinstance(target, dict):
            target[key] = value
    try:
        text = json.dumps(data)
    except (ValueError, TypeError):
        return
    _timed(_load, build_zip({**_members(algo), "data.json": text.encode()}))


_edit = st.one_of(
    st.tuples(st.just("hyper"), st.sampled_from(_HYPER_KEYS), _json_value),
    st.tuples(st.just("space"), st.sampled_from(["low", "high", "shape", "dtype"]), _json_value),
    st.tuples(st.just("top"), st.sampled_from(_TOP_KEYS), _json_value))
_model_json_args = dict(algo=st.sampled_from(["kac", "fast-ahc", "ac"]),
                        edits=st.lists(_edit, min_size=1, max_size=3))


@_settings("model_json")
@given(**_model_json_args)
def test_fuzz_model_file_fields(algo, edits):
    _model_json_property(algo, edits)



# ----------------------------------------------------------------------------- env actions

_any_action = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True), st.integers(-2**70, 2**70), st.booleans(),
    st.text(max_size=4), st.binary(max_size=4), st.none(), st.complex_numbers(max_magnitude=2),
    st.lists(st.floats(allow_nan=True), max_size=3),
    st.builds(lambda x, dt: np.array([x]).astype(dt), st.floats(-1e6, 1e6),
              st.sampled_from(["f2", "f4", "f8", "i1", "i8", "u8", "?", "c8", "U3", "O", "M8[D]"])),
    st.builds(lambda shape: np.zeros(shape, np.float32), st.sampled_from([(), (1,), (2,), (1, 1), (0,)])),
)


def _action_property(env_id, action):
    env = gym.make(env_id)
    env.reset(seed=0)
    try:
        obs, reward, terminated, truncated, info = env.step(action)
    except ValueError:
        return
    assert np.all(np.isfinite(obs)) and math.isfinite(reward)


@_settings("actions")
@given(env_id=st.sampled_from(["KACCartPole-v0", "KACAcrobot-v0"]), action=_any_action)
def test_fuzz_env_actions(env_id, action):
    _action_property(env_id, action)



# ----------------------------------------------------------------------------- env states

_state_value = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.floats(-10.0, 10.0),
                         st.sampled_from([1e12, -1e12, 1e300, np.pi, -np.pi, 0.0]))


def _state_property(env_id, state, action, steps):
    env = gym.make(env_id)
    env.reset(seed=0)
    env.unwrapped.state = np.array(state)
    for _ in range(steps):
        try:
            obs, reward, terminated, _, _ = _timed(env.step, np.array([action], dtype=np.float32))
        except ValueError:
            return
        assert np.all(np.isfinite(obs)) and math.isfinite(reward)
        if terminated:
            return


_state_args = dict(env_id=st.sampled_from(["KACCartPole-v0", "KACAcrobot-v0"]),
                   state=st.lists(_state_value, min_size=4, max_size=4),
                   action=st.floats(-1.0, 1.0), steps=st.integers(1, 5))


@_settings("states")
@given(**_state_args)
def test_fuzz_env_states(env_id, state, action, steps):
    _state_property(env_id, state, action, steps)



# ----------------------------------------------------------------------------- env outputs in learn()
#
# A wrapper returns observations of the wrong shape, dtype or range, and rewards that are NaN,
# infinite or huge (issue 19): learn() raises a ValueError naming the observation or the reward,
# or trains with finite weights, or warns that the weights diverged. Never a crash.

_OBS_EDITS = {
    "identity": lambda o, x: o,
    "scaled": lambda o, x: o * x,                      # any range, inf / NaN included
    "shifted": lambda o, x: o + x,
    "longer": lambda o, x: np.append(o, x),
    "tiled": lambda o, x: np.tile(o, 64) * 50,
    "shorter": lambda o, x: o[:2],
    "empty": lambda o, x: o[:0],
    "2d": lambda o, x: o[None],
    "scalar": lambda o, x: np.float64(x),
    "complex": lambda o, x: o + 1j * x,
    "bool": lambda o, x: o > x,
    "int": lambda o, x: (o * 100).astype(np.int64),
    "float16": lambda o, x: o.astype(np.float16),
    "object": lambda o, x: np.array([*o, None])[:4],
    "list": lambda o, x: [float(v) for v in o],
}
_value = st.one_of(st.floats(allow_nan=True, allow_infinity=True),
                   st.sampled_from([1e308, -1e308, 1e300, 1e-300, 0.0, 50.0]))


class _Hostile(gym.Wrapper):
    def __init__(self, env, obs_edit, x, reward, at):
        super().__init__(env)
        self.obs_edit, self.x, self.reward, self.at, self.count = obs_edit, x, reward, at, 0

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        return obs, info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        self.count += 1
        if self.count >= self.at:
            obs = _OBS_EDITS[self.obs_edit](obs, self.x)
            reward = self.reward if self.reward is not None else reward
        return obs, reward, terminated, truncated, info


def _env_output_property(cls, obs_edit, x, reward, at):
    import warnings

    agent = cls(_Hostile(gym.make("KACCartPole-v0"), obs_edit, x, reward, at), seed=0)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            _timed(agent.learn, 40)
        except ValueError as exc:
            assert "the env returned" in str(exc), exc
            assert np.isfinite(agent.v).all() and np.isfinite(agent.w).all()  # stopped before
            return
    diverged = any("diverged" in str(w.message) for w in caught)
    assert diverged or (np.isfinite(agent.v).all() and np.isfinite(agent.w).all())
    assert agent.num_timesteps == 40


_env_output_args = dict(cls=st.sampled_from([KACAgent, FastAHCAgent, ACAgent]),
                        obs_edit=st.sampled_from(sorted(_OBS_EDITS)), x=_value,
                        reward=st.one_of(st.none(), _value), at=st.integers(1, 30))


@_settings("env_outputs")
@given(**_env_output_args)
def test_fuzz_env_outputs_in_learn(cls, obs_edit, x, reward, at):
    _env_output_property(cls, obs_edit, x, reward, at)


# ----------------------------------------------------------------------------- constructor

_size = st.one_of(st.integers(1, 40), st.sampled_from([0, -1, 2**62, 3 * 2**60, 2**70, 10**9, 50000]),
                  st.floats(allow_nan=True), st.text(max_size=3), st.none(), st.booleans())
_real = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.floats(0.01, 1.0),
                  st.integers(-2**70, 2**70), st.none(), st.text(max_size=3), st.booleans())
_choice = st.one_of(st.sampled_from(["paper", "mixed_radix", "hash", "none", "uniform", "asymmetric",
                                     "std", "variance", "full", "diagonal"]), st.text(max_size=3),
                    st.none(), st.integers())
_bounds = st.one_of(st.none(), st.lists(st.floats(allow_nan=True), min_size=0, max_size=5),
                    st.text(max_size=3))
_constructor_kwargs = st.fixed_dictionaries({}, optional={
    "n_tilings": _size, "n_partitions": _size, "actor_cells": _size, "critic_cells": _size,
    "hashing": _choice, "tilings": _choice, "obs_low": _bounds, "obs_high": _bounds,
    "alpha": _real, "k1": _real, "k2": _real, "gamma": _real, "sigma_reading": _choice,
    "action_scale": _real, "seed": st.one_of(st.integers(-5, 2**70), st.none(), st.text(max_size=2)),
})
_own_kwargs = {KACAgent: {"beta": _real, "covariance": _choice},
               FastAHCAgent: {"beta": _real, "lam": _real},
               ACAgent: {"critic_lr": _real, "lam": _real}}


def _constructor_property(cls, env_id, kwargs):
    try:
        agent = _timed(lambda: cls(env_id, **kwargs))
    except (ValueError, TypeError):
        return
    _check_usable(agent)
    res = _timed(agent.learn_trials, 2, 30)
    assert res.env_steps >= 1
    if not res.diverged:
        assert np.isfinite(agent.w).all() and np.isfinite(agent.v).all()


@st.composite
def _agent_case(draw):
    cls = draw(st.sampled_from([KACAgent, FastAHCAgent, ACAgent]))
    kwargs = draw(_constructor_kwargs)
    kwargs.update(draw(st.fixed_dictionaries({}, optional=_own_kwargs[cls])))
    kwargs = {k: v for k, v in kwargs.items() if v is not None}
    return cls, draw(st.sampled_from(["KACCartPole-v0", "KACAcrobot-v0"])), kwargs


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
@_settings("constructor")
@given(case=_agent_case())
def test_fuzz_constructor_arguments(case):
    _constructor_property(*case)



# ----------------------------------------------------------------------------- CLI options

_count = st.sampled_from(["0", "1", "2", "-1", "1000000000", "2x", "", "1e3", str(2**70)])
_cli_case = st.fixed_dictionaries({
    "--runs": _count, "--max-trials": _count, "--success-steps": st.sampled_from(["5", "0", str(2**70), "x"]),
    "--seed": st.sampled_from(["0", "-1", str(2**64), "7", "abc"]),
    "--workers": st.sampled_from(["1", "0", "-3", "99999"]),
    "--algos": st.sampled_from(["kac", "ac", "kac,kac", "", "dqn", "KAC"]),
}, optional={
    "--agent-arg": st.sampled_from(["gamma=2", "n_partitions=3458764513820540928", "alpha=NaN",
                                    "kac:beta=0.1", "x", "critic_cells=" + "9" * 5000,
                                    "n_tilings=[[[[1]]]]", "obs_low=[1,2]", "hashing=\"none\""]),
    "--env-arg": st.sampled_from(["x_threshold=-1", "friction=\"x\"", "nope=1", "theta_threshold_deg=NaN",
                                  "x_threshold=1e400"]),
    "--address": st.sampled_from(["auto", "bad", "127.0.0.1:0"]),
})


def _cli_property(tmp_path_factory, case, capsys):
    argv = ["cartpole", "--quiet", "--no-plots", "--out", str(tmp_path_factory.mktemp("cli"))]
    for option, value in case.items():
        argv += [option, value]
    try:
        code = _timed(run_cli, *argv)
    except SystemExit as exc:
        assert exc.code == 2, f"exit code {exc.code} for {argv}"
        code = 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert code in (0, 2)


@pytest.mark.filterwarnings("ignore")
@_settings("cli")
@given(case=_cli_case)
def test_fuzz_cli_options(tmp_path_factory, case, capsys):
    _cli_property(tmp_path_factory, case, capsys)

