"""The Stable-Baselines3-style API shared by ``KACAgent``, ``FastAHCAgent`` and ``ACAgent``.

All three agents are the same linear actor-critic over two CMACs (paper
section III): the actor (eq. 10-13) and the features are shared, only the
critic update differs (``critic_kind``). This module holds everything else:
hyperparameter resolution and validation, ``learn`` (the Gymnasium path, with
SB3 callbacks), ``learn_trials`` (the fused compiled loop of the built-in
envs), ``predict``, ``save`` / ``load``, seeding.
"""

from __future__ import annotations

import importlib.util
import math
import numbers
import sys
import time
import warnings
from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass

import gymnasium as gym
import numpy as np

from kac_gym.agents.agent_step import (
    FP_SUM_SIGMA,
    FP_SUM_STEPS,
    FP_SUM_TD_ERROR,
    FP_SUM_VALUE,
    act_packed,
    cmacs_share_tiles,
    learn_step_kernel,
    policy_packed,
    policy_step,
)
from kac_gym.agents.cmac import CMAC, cmac_address_constant
from kac_gym.agents.env_checks import check_spaces_match, is_vec_env, unwrap_vec_env
from kac_gym.agents.fused_loop import ENV_ACROBOT, ENV_CARTPOLE, loop_buffers, run_trials_kernel
from kac_gym.agents.generic_preset import ADAPTATION_DEFAULTS, validate_adaptations
from kac_gym.agents.generic_step import (act_generic_packed, learn_step_generic,
                                         policy_generic_packed)
from kac_gym.agents.logger import Logger, check_tensorboard_log, configure_sb3_logger
from kac_gym.agents.params_doc import document_common_params
from kac_gym.agents.presets import preset_for
from kac_gym.agents.limits import (MAX_CELLS, MAX_OBS_DIM, MAX_PARTITIONS, MAX_STEPS, MAX_TILINGS,
                                  MAX_TIMESTEPS, MAX_TRIALS, check_int)
from kac_gym.agents.observation_checks import checked_observation, checked_reward
from kac_gym.agents.parameter_checks import parameter_problems, unknown_hyperparameters
from kac_gym.agents.serialization import open_agent_zip, write_agent_zip
from kac_gym.jit import ensure_compiled

SIGMA_READINGS = ("std", "variance")
#: learn() dumps the log every log_interval episodes, and every this many x log_interval steps
LOG_STEPS_PER_INTERVAL = 1000
#: caps of the CMAC sizes (kac_gym.agents.limits), checked before anything is allocated
_SIZE_CAPS = {"n_tilings": MAX_TILINGS, "n_partitions": MAX_PARTITIONS,
              "actor_cells": MAX_CELLS, "critic_cells": MAX_CELLS}


@dataclass(frozen=True)
class TrialsResult:
    """What :meth:`BaseAgent.learn_trials` measured.

    Attributes:
        trial_steps: steps of each trial run, int64[k].
        trial_success: whether each trial succeeded, bool[k] (cart-pole:
            lasted ``max_steps``; acrobot: reached the goal).
        env_steps: total env steps of the call.
        trajectory: observations of the last successful trial (of the last
            trial if none succeeded), float64[T + 1, obs_dim], or None.
        actions: the env actions of that trial, float64[T], or None.
        wall_s: wall-clock seconds of the compiled loop (compilation excluded).
        compile_s: seconds spent compiling the loop, or loading it from
            numba's disk cache, before it ran (0.0 once it ran in this process).
        diverged: the weights became inf / NaN (a RuntimeWarning was issued).
    """

    trial_steps: np.ndarray
    trial_success: np.ndarray
    env_steps: int
    trajectory: np.ndarray | None
    actions: np.ndarray | None
    wall_s: float
    diverged: bool = False
    compile_s: float = 0.0

    @property
    def first_success(self) -> int | None:
        """1-based index of the first successful trial, or None."""
        hits = np.flatnonzero(self.trial_success)
        return int(hits[0]) + 1 if hits.size else None


# ----------------------------------------------------------------------------- validation

def _check_int(name: str, value, minimum: int = 1, maximum: int | None = None) -> int:
    return check_int(name, value, minimum, maximum)


def _check_float(name: str, value, low: float, high: float, low_open: bool, high_open: bool = False) -> float:
    try:
        finite = not isinstance(value, bool) and isinstance(value, numbers.Real) and math.isfinite(value)
    except OverflowError:  # an int too large for a float
        finite = False
    if not finite:
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    value = float(value)
    bad_low = value <= low if low_open else value < low
    bad_high = value >= high if high_open else value > high
    if bad_low or bad_high:
        lo, hi = "(" if low_open else "[", ")" if high_open else "]"
        raise ValueError(f"{name} must be in {lo}{low}, {high}{hi}, got {value!r}")
    return value


def _check_timesteps(name: str, value) -> int:
    """A step count >= 0: an integer, or an integral float as SB3 users write it (``1e5``)."""
    if isinstance(value, numbers.Real) and not isinstance(value, (bool, numbers.Integral)):
        if not (math.isfinite(value) and float(value).is_integer()):
            raise ValueError(f"{name} must be a whole number of steps, got {value!r}")
        value = int(value)
    return _check_int(name, value, minimum=0, maximum=MAX_TIMESTEPS)


def _check_choice(name: str, value, choices) -> str:
    if value not in choices:
        raise ValueError(f"{name} must be one of {list(choices)}, got {value!r}")
    return value


def _check_box(name: str, space) -> gym.spaces.Box:
    if not isinstance(space, gym.spaces.Box):
        raise ValueError(f"{name} must be a gymnasium.spaces.Box, got {type(space).__name__}")
    if len(space.shape) != 1:
        raise ValueError(f"{name} must be 1-D, got shape {space.shape}")
    return space


# ----------------------------------------------------------------------------- the agent

@document_common_params
class BaseAgent:
    """Linear actor-critic over CMAC features with an SB3-style API (abstract).

    The arguments common to the three agents, in signature order:

    {env_param}
    {common_params}

    Beyond the paper (keyword arguments; off in the paper presets, on in the
    generic preset of :mod:`kac_gym.agents.generic_preset`; ``learn()`` only):
    ``step_size_per_tiling`` (divide alpha and critic_lr by C),
    ``td_scale_rate`` (rate of the running TD-error scale of eq. (13), 0 =
    off) and ``clip_aware`` (clipping-aware exploration and actor update).
    """

    #: critic kind constant of :mod:`kac_gym.agents.agent_step`; set by subclasses
    critic_kind: int = -1
    #: names of the subclass' own hyperparameters, in signature order
    _own_hyperparameters: tuple[str, ...] = ()
    #: episodes in ep_info_buffer, the window of rollout/ep_rew_mean and rollout/ep_len_mean (SB3's default)
    stats_window_size: int = 100

    def __init__(self, env, *, n_tilings: int | None = None, n_partitions: int | None = None,
                 actor_cells: int | None = None, critic_cells: int | None = None,
                 hashing: str | None = None, tilings: str | None = None,
                 obs_low=None, obs_high=None, alpha: float | None = None,
                 k1: float | None = None, k2: float | None = None, gamma: float | None = None,
                 sigma_reading: str | None = None, action_scale: float | None = None,
                 seed: int | None = None, verbose: int = 0, tensorboard_log: str | None = None,
                 **own) -> None:
        unknown = sorted(set(own) - set(self._own_hyperparameters) - set(ADAPTATION_DEFAULTS))
        if unknown:
            raise TypeError(f"{type(self).__name__}() got unexpected keyword argument(s) {unknown}")
        env_given = env
        env = self._make_env(env)
        common = dict(n_tilings=n_tilings, n_partitions=n_partitions, actor_cells=actor_cells,
                      critic_cells=critic_cells, hashing=hashing, tilings=tilings,
                      obs_low=obs_low, obs_high=obs_high, alpha=alpha, k1=k1, k2=k2, gamma=gamma,
                      sigma_reading=sigma_reading, action_scale=action_scale)
        preset = preset_for(env)
        per_agent = preset.pop("per_agent", {}).get(type(self).__name__, {})  # generic preset only
        preset = {"hashing": "paper", "tilings": "uniform", **ADAPTATION_DEFAULTS, **preset, **per_agent}
        given = {k: v for k, v in {**common, **own}.items() if v is not None}
        merged = {**preset, **self._own_defaults(preset), **given}
        hyper = {k: merged.get(k) for k in dict.fromkeys((*common, *own, *ADAPTATION_DEFAULTS))}
        self._setup(env.observation_space, env.action_space, hyper, seed, verbose)
        self.tensorboard_log = check_tensorboard_log(tensorboard_log)
        self._attach_env(env, env_given)

    # -- construction ---------------------------------------------------------------------

    @staticmethod
    def _make_env(env):
        """The Gymnasium env to learn on: made from an id, or unwrapped from a one-env SB3 VecEnv."""
        if isinstance(env, str):
            return gym.make(env)
        env = unwrap_vec_env(env)
        if env is None or not hasattr(env, "step") or not hasattr(env, "reset"):
            raise ValueError(f"env must be a gymnasium.Env, an env id string or an SB3 VecEnv of one env, "
                             f"got {env!r}")
        return env

    def _own_defaults(self, preset: dict) -> dict:
        """Defaults of the subclass' own hyperparameters (may depend on the preset)."""
        return {}

    def _validate_own(self, hyper: dict) -> None:
        """Validate the subclass' own hyperparameters in place."""

    def _setup(self, observation_space, action_space, hyper: dict, seed, verbose) -> None:
        obs_space = _check_box("observation_space", observation_space)
        act_space = _check_box("action_space", action_space)
        if act_space.shape != (1,):
            raise ValueError(f"action_space must have shape (1,) (one continuous action), got {act_space.shape}")
        if not (np.all(np.isfinite(act_space.low)) and np.all(np.isfinite(act_space.high))):
            raise ValueError("action_space must be bounded (finite low and high)")
        n = _check_int("observation dimensions", obs_space.shape[0], maximum=MAX_OBS_DIM)
        h = dict(hyper)
        for key, cap in _SIZE_CAPS.items():
            h[key] = _check_int(key, h[key], maximum=cap)
        h["hashing"] = _check_choice("hashing", h["hashing"], ("paper", "mixed_radix", "hash", "none"))
        h["tilings"] = _check_choice("tilings", h["tilings"], ("uniform", "asymmetric"))
        h["alpha"] = _check_float("alpha", h["alpha"], 0.0, math.inf, low_open=False)
        h["k1"] = _check_float("k1", h["k1"], 0.0, math.inf, low_open=True)
        h["k2"] = _check_float("k2", h["k2"], -math.inf, math.inf, low_open=True)
        h["gamma"] = _check_float("gamma", h["gamma"], 0.0, 1.0, low_open=True)
        h["sigma_reading"] = _check_choice("sigma_reading", h["sigma_reading"], SIGMA_READINGS)
        h["action_scale"] = _check_float("action_scale", h["action_scale"], 0.0, math.inf, low_open=True)
        h["obs_low"], h["obs_high"] = self._resolve_ranges(obs_space, h.get("obs_low"), h.get("obs_high"), n)
        self._validate_own(h)
        validate_adaptations(h)
        self.hyperparameters = h
        self.observation_space = obs_space
        self.action_space = act_space
        self.verbose = int(verbose)
        N_a = None if h["hashing"] == "none" else h["actor_cells"]
        N_c = None if h["hashing"] == "none" else h["critic_cells"]
        self.actor_cmac = CMAC(h["obs_low"], h["obs_high"], M=h["n_partitions"], C=h["n_tilings"],
                               N=N_a, hashing=h["hashing"], tilings=h["tilings"])
        self.critic_cmac = CMAC(h["obs_low"], h["obs_high"], M=h["n_partitions"], C=h["n_tilings"],
                                N=N_c, hashing=h["hashing"], tilings=h["tilings"])
        self._init_parameters()
        self._idx_a = np.empty(h["n_tilings"], dtype=np.int64)
        self._idx_c = np.empty(h["n_tilings"], dtype=np.int64)
        self._act_center = ((act_space.high.astype(np.float64) + act_space.low) / 2.0)[0]
        self._act_half = ((act_space.high.astype(np.float64) - act_space.low) / 2.0)[0]
        self.seed = seed
        self.set_random_seed(seed)
        self.num_timesteps = 0
        self._episode_num = 0
        self._last_obs = None
        self.logger = Logger(verbose=self.verbose)
        self._custom_logger = False  # set_logger was called
        self.tensorboard_log = None
        self.ep_info_buffer = deque(maxlen=self.stats_window_size)  # {"r", "l", "t"} of the last episodes
        self._learn_start = time.perf_counter()  # of the last learn() call (time/fps, time/time_elapsed)
        self._num_timesteps_at_start = 0
        self.env = None
        self._vec_view = None  # the SB3 VecEnv the env came in, if any (see get_env)

    @staticmethod
    def _resolve_ranges(obs_space, low, high, n):
        if low is None:
            low = obs_space.low
        if high is None:
            high = obs_space.high
        low = np.asarray(low, dtype=np.float64)
        high = np.asarray(high, dtype=np.float64)
        for name, arr in (("obs_low", low), ("obs_high", high)):
            if arr.shape != (n,):
                raise ValueError(f"{name} must have one value per observation dimension ({n}), got shape {arr.shape}")
            # Gymnasium spaces often write "unbounded" as +-float32 max
            if not np.all(np.isfinite(arr)) or np.any(np.abs(arr) >= np.finfo(np.float32).max):
                raise ValueError(
                    f"{name} is not finite ({arr.tolist()}): the observation space is unbounded, so pass "
                    f"explicit CMAC input ranges obs_low=[...] and obs_high=[...] ({n} values each)")
        if not np.all(low < high):
            raise ValueError(f"obs_low must be < obs_high elementwise, got {low.tolist()} and {high.tolist()}")
        return [float(x) for x in low], [float(x) for x in high]

    def _init_parameters(self) -> None:
        """Zero actor and critic weights (Table I); critic state set by subclasses."""
        self.w = np.zeros(self.actor_cmac.num_cells)  # actor weights
        self.v = np.zeros(self.critic_cmac.num_cells)  # critic weights
        self.P = np.zeros((1, 1))  # covariance (full-P critics)
        self.z = np.zeros(1)  # trace (RLS-TD, TD) or diagonal of P
        self._work = np.zeros(2 * self.critic_cmac.num_cells)
        self.trace = np.zeros(1)  # KAC(lambda)'s trace of dphi (generic step)
        self.stats = np.zeros(2)  # running TD-error scale (generic step)

    def set_random_seed(self, seed: int | None) -> None:
        """Seed the agent's Generator; the env's next reset gets a derived seed.

        The agent's noise and the env's resets use two independent streams
        spawned from ``SeedSequence(seed)``.
        """
        self.rng, self._env_seed = seeded_streams(seed)

    # -- SB3 surface ----------------------------------------------------------------------

    def get_env(self):
        """The training env as SB3 sees it: a one-env ``VecEnv`` holding ``self.env``.

        The ``DummyVecEnv`` the env came in (``KACAgent(venv)``,
        ``set_env(venv)``), else, when stable-baselines3 is installed, a
        (cached) ``DummyVecEnv`` wrapping the same env object: SB3's
        callbacks read ``training_env.num_envs`` and compare its type with
        their eval env's. Without SB3 it returns the Gymnasium env itself.
        Learning always steps ``self.env`` directly.
        """
        if self.env is None:
            return None
        if importlib.util.find_spec("stable_baselines3") is None:
            return self.env
        if getattr(self, "_vec_view", None) is None or self._vec_view.envs[0] is not self.env:
            from stable_baselines3.common.vec_env import DummyVecEnv

            env = self.env
            self._vec_view = DummyVecEnv([lambda: env])
        return self._vec_view

    def set_env(self, env) -> None:
        """Replace the training env (a Gymnasium env, an env id or an SB3 VecEnv of one env).

        Its observation and action spaces must equal the agent's (shape,
        dtype, bounds), as SB3's ``check_for_correct_spaces`` requires;
        otherwise ``ValueError``.
        """
        env_given = env
        env = self._make_env(env)
        check_spaces_match(env, self.observation_space, self.action_space)
        self._attach_env(env, env_given)
        self._last_obs = None

    def _attach_env(self, env, env_given) -> None:
        """Learn on ``env``; a VecEnv ``env_given`` is what :meth:`get_env` returns from now on."""
        self.env = env
        self._vec_view = env_given if is_vec_env(env_given) else None

    def get_vec_normalize_env(self):
        """SB3 compatibility: no VecNormalize is used."""
        return None

    def _require_env(self):
        if self.env is None:
            raise ValueError("this agent has no env: pass one to load(path, env=...) or call set_env(env)")
        return self.env

    # -- acting ---------------------------------------------------------------------------

    def _cmac_args(self):
        a, c = self.actor_cmac, self.critic_cmac
        return (a.low, a.high, a.offsets, a.M, a.N, a.mode, c.low, c.high, c.offsets, c.M, c.N, c.mode)

    def _policy(self, obs64: np.ndarray, noise: float):
        h = self.hyperparameters
        return policy_step(obs64, self.w, self.v, *self._cmac_args(), self._idx_a, self._idx_c,
                           h["k1"], h["k2"], h["sigma_reading"] == "variance", noise)

    def _env_action(self, a_noisy: float) -> np.ndarray:
        """a' -> the env's action: clip(action_scale a', -1, 1) mapped affinely onto the Box."""
        u = min(1.0, max(-1.0, a_noisy * self.hyperparameters["action_scale"]))
        return np.array([self._act_center + u * self._act_half], dtype=np.float32)

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = False):
        """SB3's ``predict``: the action(s) for one observation or a batch.

        Returns ``(action, state)``: an action of shape (1,) for an
        observation of the observation space's shape, (n, 1) for a batch of
        shape (n, obs_dim); float32, within the action space. Deterministic
        actions are the actor's mean (eq. 10); otherwise eq. (11)'s noise is
        added, drawn from the agent's Generator.
        """
        obs = np.asarray(observation)
        if obs.dtype.kind not in "fiu":  # complex, bool, object, str: not silently cast
            raise ValueError(f"observation must hold real numbers, got dtype {obs.dtype}")
        obs = obs.astype(np.float64, copy=False)
        shape = self.observation_space.shape
        if obs.shape == shape:
            batch = obs[None, :]
        elif obs.ndim == 2 and obs.shape[1:] == shape:
            batch = obs
        else:
            raise ValueError(
                f"Error: Unexpected observation shape {obs.shape} for Box environment, "
                f"please use {shape} or (n_env, {', '.join(map(str, shape))}) for the observation shape.")
        if not np.all(np.isfinite(batch)):
            raise ValueError(f"observation must be finite, got {observation!r}")
        actions = np.empty((batch.shape[0], 1), dtype=np.float32)
        for i, row in enumerate(np.ascontiguousarray(batch)):
            noise = 0.0 if deterministic else self.rng.standard_normal()
            a_mean, a_noisy, _ = self._policy(row, noise)
            actions[i] = self._env_action(a_mean if deterministic else a_noisy)
        return (actions if obs.ndim == 2 else actions[0]), state

    def value(self, observation) -> float:
        """The critic's V(s) = phi(s)' v (eq. 5) of one observation."""
        idx = self.critic_cmac.active_cells(observation)
        return float(self.v[idx].sum())

    # -- learning: Gymnasium path ---------------------------------------------------------

    def _reset_env(self, options: dict | None = None):
        env = self._require_env()
        if self._env_seed is not None:
            obs, _ = env.reset(seed=self._env_seed, options=options)
            self._env_seed = None
        else:
            obs, _ = env.reset(options=options)
        self._start_trial()
        return obs

    def _start_trial(self) -> None:
        if self.critic_kind in (2, 3, 6):  # RLS-TD, TD and residual TD reset their trace per trial
            self.z[:] = 0.0
        self.trace[:] = 0.0  # KAC(lambda)'s trace likewise

    def learn(self, total_timesteps: int, callback=None, log_interval: int | None = 4,
              tb_log_name: str = "run", reset_num_timesteps: bool = True, progress_bar: bool = False):
        """Learn online for ``total_timesteps`` env steps (Algorithm 1); returns self.

        Logs as SB3's off-policy algorithms do (see :meth:`dump_logs`), to
        ``self.logger``: printed if ``verbose >= 1``, to TensorBoard with
        ``tensorboard_log``, or to a logger given to :meth:`set_logger`.

        Args:
            total_timesteps: env steps to run, an integer (or an integral
                float such as ``1e5``).
            callback: an SB3 ``BaseCallback``, a list of them, a callable
                ``f(locals, globals) -> bool``, or None. Returning False stops.
            log_interval: dump the log every ``log_interval`` episodes, and
                inside long episodes every ``log_interval`` x 1000 steps
                since the last dump; None or 0: never.
            tb_log_name: the TensorBoard run name (with ``tensorboard_log``).
            reset_num_timesteps: start counting from 0 (else continue).
            progress_bar: show a tqdm progress bar.
        """
        total_timesteps = _check_timesteps("total_timesteps", total_timesteps)
        log_interval = 0 if log_interval is None else _check_int("log_interval", log_interval, minimum=0)
        env = self._require_env()
        if reset_num_timesteps:
            self.num_timesteps = 0
            self._episode_num = 0
            self._last_obs = None
            self.ep_info_buffer = deque(maxlen=self.stats_window_size)
        if self.tensorboard_log is not None and not self._custom_logger:
            self.logger = configure_sb3_logger(self.verbose, self.tensorboard_log, tb_log_name,
                                               reset_num_timesteps)
        target = self.num_timesteps + total_timesteps if not reset_num_timesteps else total_timesteps
        self._num_timesteps_at_start = self.num_timesteps
        self._learn_start = time.perf_counter()
        dump_steps = LOG_STEPS_PER_INTERVAL * log_interval
        next_dump = self.num_timesteps + dump_steps if log_interval else sys.maxsize  # an int: a cheap test
        cb = _wrap_callback(callback)
        bar = _progress_bar(total_timesteps) if progress_bar else None
        if cb is not None:
            cb.init_callback(self)
            cb.on_training_start(locals(), globals())
            cb.on_rollout_start()
        packed = self._packed_args()
        gen = self._generic_args()  # None: the paper's step
        learn_step = learn_step_kernel(self.critic_kind) if gen is None else None
        cached = False  # the cells of obs are already in packed[0] (obs is the last s')
        obs = self._reset_env() if self._last_obs is None else self._last_obs
        ep_reward, ep_len = getattr(self, "_ep_reward", 0.0), getattr(self, "_ep_len", 0)
        obs_shape = self.observation_space.shape  # checked at every step (observation_checks)
        sums = packed[5]  # learn_step_packed adds delta, sigma, V(s) and 1 to its FP_SUM_* slots
        start = time.perf_counter()
        try:
            while self.num_timesteps < target:
                # the cells of a cached obs come from the last step's (checked) new_obs
                obs64 = None if cached else checked_observation(obs, obs_shape)
                if gen is not None:
                    if cached:
                        a_mean, a_noisy, sigma = act_generic_packed(self.w, self.v, packed[0], packed[5], gen,
                                                                    self.rng.standard_normal())
                    else:
                        a_mean, a_noisy, sigma = policy_generic_packed(obs64, self.w, self.v, *packed, gen,
                                                                       self.rng.standard_normal())
                elif cached:
                    a_mean, a_noisy, sigma = act_packed(self.w, self.v, packed[0], packed[5], self.rng.standard_normal())
                else:
                    a_mean, a_noisy, sigma = policy_packed(obs64, self.w, self.v, *packed, self.rng.standard_normal())
                action = self._env_action(a_noisy)
                new_obs, reward, terminated, truncated, info = env.step(action)
                self.num_timesteps += 1
                reward, terminated = checked_reward(reward, self.num_timesteps), bool(terminated)
                if gen is not None:
                    learn_step_generic(checked_observation(new_obs, obs_shape), reward, terminated, self.v,
                                       self.P, self.z, self.trace, self._work, self.w, *packed, gen, self.stats,
                                       a_mean, a_noisy, sigma)
                else:
                    learn_step(checked_observation(new_obs, obs_shape), reward, terminated, self.v, self.P,
                               self.z, self._work, self.w, *packed, a_mean, a_noisy, sigma)
                cached = True  # cleared below when obs becomes a reset observation
                ep_reward += reward
                ep_len += 1
                done = terminated or bool(truncated)
                if bar is not None:
                    bar.update(1)
                dump = self.num_timesteps >= next_dump
                if done:
                    info = dict(info)
                    info["terminal_observation"] = new_obs
                    info.setdefault("episode", {"r": ep_reward, "l": ep_len,
                                                "t": round(time.perf_counter() - start, 6)})
                    self.ep_info_buffer.append(info["episode"])
                    self._episode_num += 1
                    dump = dump or bool(log_interval and self._episode_num % log_interval == 0)
                    ep_reward, ep_len = 0.0, 0
                if dump:
                    self.dump_logs({"td_error": sums[FP_SUM_TD_ERROR], "sigma": sums[FP_SUM_SIGMA],
                                    "value": sums[FP_SUM_VALUE]}, int(sums[FP_SUM_STEPS]))
                    sums[FP_SUM_TD_ERROR:] = 0.0
                    next_dump = self.num_timesteps + dump_steps
                if cb is not None:
                    cb.update_locals({"new_obs": np.asarray(new_obs)[None], "rewards": np.array([reward]),
                                      "dones": np.array([done]), "infos": [info],
                                      "actions": action[None], "self": self})
                    if not cb.on_step():
                        obs = self._reset_env() if done else new_obs
                        break
                obs = self._reset_env() if done else new_obs
                cached = cached and not done
        finally:
            if bar is not None:
                bar.close()
        self._last_obs = obs
        self._warn_if_diverged()
        self._ep_reward, self._ep_len = ep_reward, ep_len
        if cb is not None:
            cb.on_rollout_end()
            cb.on_training_end()
        return self

    def dump_logs(self, train_sums: dict[str, float] | None = None, n_steps: int = 0) -> None:
        """Record the log keys of SB3's off-policy algorithms, then ``logger.dump(num_timesteps)``.

        ``rollout/ep_rew_mean`` and ``rollout/ep_len_mean`` are means over
        ``ep_info_buffer``, the last ``stats_window_size`` (100) episodes of
        this ``learn`` call and the ones it continues; ``time/episodes``,
        ``time/fps`` (steps per second of this call), ``time/time_elapsed``
        (whole seconds) and ``time/total_timesteps``. ``train/<name>`` is
        ``train_sums[name] / n_steps``, the mean over the steps since the
        last dump (``learn`` passes the TD error delta, the exploration
        width sigma of eq. 12 and the critic's V(s)).
        """
        elapsed = max(time.perf_counter() - self._learn_start, sys.float_info.epsilon)
        self.logger.record("time/episodes", self._episode_num, exclude="tensorboard")
        if self.ep_info_buffer:
            self.logger.record("rollout/ep_rew_mean", float(np.mean([e["r"] for e in self.ep_info_buffer])))
            self.logger.record("rollout/ep_len_mean", float(np.mean([e["l"] for e in self.ep_info_buffer])))
        self.logger.record("time/fps", int((self.num_timesteps - self._num_timesteps_at_start) / elapsed))
        self.logger.record("time/time_elapsed", int(elapsed), exclude="tensorboard")
        self.logger.record("time/total_timesteps", self.num_timesteps, exclude="tensorboard")
        if train_sums and n_steps:
            for name, total in train_sums.items():
                self.logger.record(f"train/{name}", float(total) / n_steps)
        self.logger.dump(step=self.num_timesteps)

    def set_logger(self, logger) -> None:
        """Log to ``logger`` (e.g. SB3's ``stable_baselines3.common.logger.configure(...)``) from now on.

        As in SB3, a logger set here replaces the ``verbose`` printing and
        ``tensorboard_log``. It needs ``record(key, value, exclude=None)`` and
        ``dump(step)``.
        """
        if not (callable(getattr(logger, "record", None)) and callable(getattr(logger, "dump", None))):
            raise ValueError(f"logger must have record() and dump() methods (an SB3 Logger), got {logger!r}")
        self.logger = logger
        self._custom_logger = True

    def _shared_cmac_args(self):
        """(low, high, offsets, M, N_a, N_c) of the actor's and critic's CMACs, which share their tiles.

        Built from the same inputs, ranges, M, C, offsets and address mode (only
        N differs), so one kernel computes both cell lists (fused loop, learn()).
        """
        a, c = self.actor_cmac, self.critic_cmac
        assert a.C == c.C and cmacs_share_tiles(a.low, a.high, a.offsets, a.M, a.mode,
                                                c.low, c.high, c.offsets, c.M, c.mode)
        return (c.low, c.high, c.offsets, c.M, a.N, c.N)

    def _packed_args(self):
        """(cells, low, high, offsets, iparams, fparams) of the packed learn() kernels.

        The actor's and the critic's CMACs are built from the same inputs,
        ranges, M, C, offsets and address mode (only N differs), so they
        share their tiles and one kernel computes both cell lists.
        """
        a, c = self.actor_cmac, self.critic_cmac
        assert a.C == c.C and cmacs_share_tiles(a.low, a.high, a.offsets, a.M, a.mode,
                                                c.low, c.high, c.offsets, c.M, c.mode)
        h = self.hyperparameters
        lam, critic_lr, alpha = self._critic_scalars()
        n = c.n
        iparams = np.array([self.critic_kind, c.M, a.N, c.N, c.mode,
                            cmac_address_constant(c.M, n, a.N, c.mode),
                            cmac_address_constant(c.M, n, c.N, c.mode)], dtype=np.int64)
        fparams = np.array([h["gamma"], lam, critic_lr, alpha, h["k1"], h["k2"],
                            1.0 if h["sigma_reading"] == "variance" else 0.0, 0.0, 0.0, 0.0, 0.0])
        cells = np.zeros((4, c.C), dtype=np.int64)
        return (cells, c.low, c.high, c.offsets, iparams, fparams)

    def _warn_if_diverged(self) -> bool:
        """Warn (RuntimeWarning) and return True if the weights are no longer finite."""
        if np.isfinite(self.v).all() and np.isfinite(self.w).all():
            return False
        warnings.warn(f"{type(self).__name__}: the weights diverged to inf / NaN "
                      f"(hyperparameters {self.hyperparameters}); a smaller step size may help",
                      RuntimeWarning, stacklevel=3)
        return True

    def _critic_scalars(self) -> tuple[float, float, float]:
        """(lambda, critic step size, actor alpha) passed to the kernels.

        With ``step_size_per_tiling`` both step sizes are divided by C.
        """
        h = self.hyperparameters
        per = float(h["n_tilings"]) if h.get("step_size_per_tiling") else 1.0
        return float(h.get("lam", 0.0)), float(h.get("critic_lr", 0.0)) / per, h["alpha"] / per

    def _generic_args(self):
        """gparams of :mod:`kac_gym.agents.generic_step`, or None for the paper's step."""
        from kac_gym.agents.generic_preset import generic_params

        return generic_params(self)

    # -- learning: fused compiled loop ----------------------------------------------------

    def learn_trials(self, max_trials: int, max_steps: int | None = None, stop_on_success: bool = True,
                     record_trajectory: bool = True, total_timesteps: int | None = None,
                     reset_options: dict | None = None) -> TrialsResult:
        """Run the paper's trial protocol in the fused compiled loop (built-in envs only).

        Each trial starts from the env's reset distribution and ends at a
        terminal or after ``max_steps`` steps; weights and P persist across
        trials, traces reset. Bypasses the env's Gymnasium wrappers (it
        steps the env's dynamics kernel directly), and does the same
        arithmetic as :meth:`learn` on the same env.

        Args:
            max_trials: at most this many trials.
            max_steps: steps per trial (default: the env's registered
                ``max_episode_steps``: 12000 cart-pole, 300 acrobot).
            stop_on_success: stop after the first successful trial.
            record_trajectory: return the observations and actions of the
                last successful trial (else of the last trial).
            total_timesteps: stop once this many env steps are done.
            reset_options: ``{"low": l, "high": h}`` as for ``env.reset(options=...)``:
                every trial starts from uniform(l, h) per variable (default:
                the env's own start distribution).
        """
        from kac_gym.envs import KACAcrobotEnv, KACCartPoleEnv

        env = self._require_env()
        base = env.unwrapped
        if isinstance(base, KACCartPoleEnv):
            env_kind, success_on_goal, default_steps = ENV_CARTPOLE, False, 12000
        elif isinstance(base, KACAcrobotEnv):
            env_kind, success_on_goal, default_steps = ENV_ACROBOT, True, 300
        else:
            raise ValueError(
                f"learn_trials runs the compiled loop of KACCartPole-v0 / KACAcrobot-v0 only, "
                f"not {base!r}; use learn(total_timesteps) for other envs")
        if self._generic_args() is not None:
            raise ValueError("learn_trials runs the paper's algorithm; the generic-preset options "
                             "(step_size_per_tiling, td_scale_rate, clip_aware, KAC lam > 0, "
                             "AC objective='residual') need learn()")
        max_trials = _check_int("max_trials", max_trials, maximum=MAX_TRIALS)
        if max_steps is None:
            spec = getattr(env, "spec", None)
            max_steps = spec.max_episode_steps if spec is not None and spec.max_episode_steps else default_steps
        max_steps = _check_int("max_steps", max_steps, maximum=MAX_STEPS)
        total = 0 if total_timesteps is None else _check_int("total_timesteps", total_timesteps,
                                                             maximum=MAX_TIMESTEPS)
        reset_low, reset_high, draw, cast32 = _reset_distribution(env_kind, base, reset_options)
        self._reset_env(reset_options)  # seeds the env on the first call, draws the first initial state
        h = self.hyperparameters
        lam, critic_lr, alpha = self._critic_scalars()
        trial_steps = np.zeros(max_trials, dtype=np.int64)
        trial_success = np.zeros(max_trials, dtype=np.bool_)
        n_obs = self.observation_space.shape[0]
        traj = np.zeros((max_steps + 1, n_obs))
        traj_actions = np.zeros(max_steps)
        traj_buf = np.zeros((max_steps + 1, n_obs))
        act_buf = np.zeros(max_steps)
        state = np.array(base.state, dtype=np.float64)
        P_work, work, *scratch = loop_buffers(self.critic_kind, self.P, self._work.shape[0], n_obs,
                                              self.actor_cmac.C, self.critic_cmac.C)
        # scalars as the exact Python types of every call (bool / int / float), so one
        # compiled specialization per loop serves every call
        args = (base.params, state, base.np_random, reset_low, reset_high, bool(draw), bool(cast32), True,
                self.v, P_work, self.z, work, self.w, *self._shared_cmac_args(),
                float(h["gamma"]), float(lam), float(critic_lr), float(alpha), float(h["k1"]), float(h["k2"]),
                h["sigma_reading"] == "variance", float(h["action_scale"]), self.rng, int(max_trials),
                int(max_steps), bool(stop_on_success), success_on_goal, int(total),
                trial_steps, trial_success, traj, traj_actions, traj_buf, act_buf, *scratch)
        loop = run_trials_kernel(env_kind, self.critic_kind, self.critic_cmac.mode)
        compile_s = ensure_compiled(loop, args)
        start = time.perf_counter()
        n_trials, env_steps, traj_len, _ = loop(*args)
        wall = time.perf_counter() - start
        self.P[...] = P_work[:, : self.P.shape[1]]
        base.state = state
        self.num_timesteps += int(env_steps)
        self._episode_num += int(n_trials)
        self._last_obs = None
        diverged = self._warn_if_diverged()
        return TrialsResult(
            trial_steps=trial_steps[:n_trials].copy(), trial_success=trial_success[:n_trials].copy(),
            env_steps=int(env_steps), diverged=diverged,
            trajectory=traj[: traj_len + 1].copy() if record_trajectory else None,
            actions=traj_actions[:traj_len].copy() if record_trajectory else None, wall_s=wall,
            compile_s=compile_s)

    # -- persistence ----------------------------------------------------------------------

    def _arrays(self) -> dict[str, np.ndarray]:
        return {"w": self.w, "v": self.v, "P": self.P, "z": self.z, "trace": self.trace, "stats": self.stats}

    def get_parameters(self) -> dict[str, np.ndarray]:
        """Copies of the learned parameters, SB3's ``get_parameters`` as a flat dict of arrays.

        ``"w"``: actor weights; ``"v"``: critic weights; ``"P"``: the
        critic's covariance (KAC ``covariance="full"``, Fast-AHC; else a
        1 x 1 placeholder); ``"z"``: the eligibility trace (Fast-AHC, AC) or
        diag(P) (KAC ``covariance="diagonal"``; else a placeholder);
        ``"trace"``: KAC(lambda)'s trace; ``"stats"``: the running TD-error
        scale of the generic preset (both placeholders otherwise).
        """
        return {name: array.copy() for name, array in self._arrays().items()}

    def set_parameters(self, load_path_or_dict, exact_match: bool = True, device: str = "auto") -> None:
        """Set the parameters from a dict like :meth:`get_parameters`'s, or from a file saved by :meth:`save`.

        Every array must have the shape of the agent's (its CMACs' sizes)
        and real values; they are copied. With ``exact_match`` every
        parameter must be given, otherwise a subset may be. Unknown names,
        missing names, wrong shapes and the arrays ``load()`` refuses (NaN
        or inf, a full P that is not symmetric positive definite, a negative
        diagonal variance; :mod:`kac_gym.agents.parameter_checks`) raise
        ``ValueError`` before anything is changed. ``device`` is accepted for SB3 compatibility (no torch).
        """
        if isinstance(load_path_or_dict, Mapping):
            params = dict(load_path_or_dict)
        else:  # a saved model: loaded (and checked) as load() does
            params = BaseAgent.load(load_path_or_dict).get_parameters()
        current = self._arrays()
        unknown = sorted(set(params) - set(current))
        if unknown:
            raise ValueError(f"unknown parameter(s) {unknown}; {type(self).__name__} has {sorted(current)}")
        missing = sorted(set(current) - set(params))
        if exact_match and missing:
            raise ValueError(f"missing parameter(s) {missing} (pass exact_match=False to set a subset)")
        checked = {}
        for name, value in params.items():
            array = np.asarray(value)
            if array.dtype.kind not in "fiu":
                raise ValueError(f"parameter {name!r} must hold real numbers, got dtype {array.dtype}")
            if array.shape != current[name].shape:
                raise ValueError(f"parameter {name!r} has shape {array.shape}, expected {current[name].shape}")
            checked[name] = array
        after = {**current, **{name: np.asarray(a, dtype=current[name].dtype) for name, a in checked.items()}}
        for name, problem in parameter_problems(self.critic_kind, after):
            raise ValueError(f"parameter {name!r} {problem}; nothing was changed (load() refuses it too)")
        for name, array in checked.items():
            current[name][...] = array

    def save(self, path):
        """Save to a zip of JSON + ``.npy`` (no pickle); returns the path (or the file object).

        ``path`` is a path (written atomically; a path without a suffix gets
        ``.zip``) or a binary file object such as ``io.BytesIO`` (written at
        its position and left open).
        """
        from kac_gym import __version__

        data = {
            "class": type(self).__name__,
            "package_version": __version__,
            "hyperparameters": self.hyperparameters,
            "observation_space": _space_to_json(self.observation_space),
            "action_space": _space_to_json(self.action_space),
            "num_timesteps": int(self.num_timesteps),
            "episode_num": int(self._episode_num),
            "seed": self.seed,
            "rng_state": self.rng.bit_generator.state,
        }
        return write_agent_zip(path, data, self._arrays())

    @classmethod
    def load(cls, path, env=None, verbose: int | None = None):
        """Load an agent saved by :meth:`save`; ``env`` (optional) is attached for further learning.

        ``path`` is a path or a binary file object. A file that is not a
        valid agent file raises :class:`~kac_gym.agents.serialization.CorruptModelError`
        (a ``ValueError``) naming the member at fault; see
        :mod:`kac_gym.agents.serialization` for the checks and caps.
        """
        with open_agent_zip(path) as model:
            agent = _agent_from_data(cls, model)
            for key, current in agent._arrays().items():
                if key in ("trace", "stats") and key not in model.array_names:
                    continue  # files saved before the generic preset: zeros
                model.read_into(key, current)
            for name, problem in parameter_problems(agent.critic_kind, agent._arrays()):
                raise model.error(f"arrays/{name}.npy", problem)
        if env is not None:
            agent.set_env(env)
        return agent

    def __repr__(self) -> str:
        h = ", ".join(f"{k}={v!r}" for k, v in self.hyperparameters.items() if k not in ("obs_low", "obs_high"))
        return f"{type(self).__name__}({h})"


#: class name -> class, filled by the subclasses (for load)
_AGENT_CLASSES: dict[str, type] = {}


def register_agent_class(cls):
    """Class decorator: make ``cls`` loadable by name."""
    _AGENT_CLASSES[cls.__name__] = cls
    return cls


def _agent_from_data(cls, model):
    """The agent described by a model file's data.json (arrays still to be read), or CorruptModelError.

    Every hyperparameter goes through the constructor's validation (and its
    caps) before anything is allocated.
    """
    data = model.data
    name = data.get("class")
    target = _AGENT_CLASSES.get(name) if isinstance(name, str) else None
    if target is None or (cls is not BaseAgent and not issubclass(target, cls)):
        raise model.error("data.json", f"holds a {name!r}, not a {cls.__name__}")
    try:
        obs_space = _space_from_json(data["observation_space"])
        act_space = _space_from_json(data["action_space"])
        if not isinstance(data["hyperparameters"], dict):
            raise TypeError("hyperparameters must be an object")
        unknown = unknown_hyperparameters(target, data["hyperparameters"])
        if unknown:
            raise ValueError(f"unknown hyperparameter(s) {unknown} for {target.__name__}")
        agent = target.__new__(target)
        agent._setup(obs_space, act_space, data["hyperparameters"], None, 0)
        agent.rng.bit_generator.state = data["rng_state"]
        seed = data.get("seed")
        agent.seed = None if seed is None else check_int("seed", seed, minimum=0)
        agent.num_timesteps = check_int("num_timesteps", data["num_timesteps"], 0, MAX_TIMESTEPS)
        agent._episode_num = check_int("episode_num", data.get("episode_num", 0), 0, MAX_TIMESTEPS)
    except (KeyError, TypeError, AttributeError, ValueError, OverflowError, IndexError,
            RecursionError) as exc:
        raise model.error("data.json", f"has a missing or malformed field: {exc!r}") from None
    return agent


def seeded_streams(seed: int | None) -> tuple[np.random.Generator, int | None]:
    """The agent's Generator and the env's first reset seed, two streams spawned from ``SeedSequence(seed)``.

    ``seed=None``: an unseeded Generator and no reset seed.
    """
    if seed is None:
        return np.random.default_rng(), None
    seed = _check_int("seed", seed, minimum=0)
    agent_ss, env_ss = np.random.SeedSequence(seed).spawn(2)
    return np.random.default_rng(agent_ss), int(env_ss.generate_state(1, dtype=np.uint32)[0])


def _reset_distribution(env_kind: int, base, options: dict | None):
    """How the env's ``reset(options=options)`` draws a trial's initial state.

    Returns ``(low, high, draw, cast_float32)`` for the fused loop's reset,
    mirroring the envs' own ``reset``: cart-pole draws ``uniform(low, high)``
    per variable from ``np_random`` (default bounds -0.05, 0.05, as
    Gymnasium's CartPole); the acrobot starts at rest, plus uniform(low,
    high) noise when options give bounds. The test of the fused loop against
    ``learn()`` guards that the two agree.
    """
    from kac_gym.envs.validation import reset_bounds

    n = base.observation_space.shape[0]
    if env_kind == ENV_CARTPOLE:
        low, high = reset_bounds(options, -0.05, 0.05)
        return np.full(n, float(low)), np.full(n, float(high)), True, False
    if options is not None and ("low" in options or "high" in options):
        low, high = reset_bounds(options, 0.0, 0.0)
        return np.full(n, float(low)), np.full(n, float(high)), True, False
    return np.zeros(n), np.zeros(n), False, False


def _space_to_json(space: gym.spaces.Box) -> dict:
    return {"low": space.low.tolist(), "high": space.high.tolist(),
            "shape": list(space.shape), "dtype": str(space.dtype)}


def _space_from_json(data: dict) -> gym.spaces.Box:
    """A 1-D float Box from its JSON form (any other dtype or shape is refused)."""
    if data["dtype"] not in ("float32", "float64"):
        raise ValueError(f"space dtype must be float32 or float64, got {data['dtype']!r}")
    shape = data["shape"]
    if not (isinstance(shape, list) and len(shape) == 1):
        raise ValueError(f"space shape must be [n], got {shape!r}")
    check_int("space size", shape[0], maximum=MAX_OBS_DIM)
    dtype = np.dtype(data["dtype"])
    low = np.asarray(data["low"], dtype=dtype).reshape(shape)
    high = np.asarray(data["high"], dtype=dtype).reshape(shape)
    if np.isnan(low).any() or np.isnan(high).any() or not np.all(low <= high):
        raise ValueError("space bounds must satisfy low <= high")
    return gym.spaces.Box(low, high, dtype=dtype)


def _progress_bar(total: int):
    from tqdm.auto import tqdm

    return tqdm(total=total, unit="step", dynamic_ncols=True)


class _FunctionCallback:
    """Adapter for a plain callable ``f(locals, globals) -> bool`` (SB3's ConvertCallback)."""

    def __init__(self, fn) -> None:
        self.fn = fn
        self.locals: dict = {}

    def init_callback(self, model) -> None:
        self.model = model

    def on_training_start(self, locals_, globals_) -> None:
        self.globals = globals_

    def on_rollout_start(self) -> None: ...

    def update_locals(self, locals_) -> None:
        self.locals = locals_

    def on_step(self) -> bool:
        result = self.fn(self.locals, self.globals)
        return True if result is None else bool(result)

    def on_rollout_end(self) -> None: ...

    def on_training_end(self) -> None: ...


def _wrap_callback(callback):
    if callback is None:
        return None
    if isinstance(callback, (list, tuple)):
        from stable_baselines3.common.callbacks import CallbackList

        return CallbackList(list(callback))
    if hasattr(callback, "init_callback") and hasattr(callback, "on_step"):
        return callback
    if callable(callback):
        return _FunctionCallback(callback)
    raise ValueError(f"callback must be an SB3 BaseCallback, a list of them or a callable, got {callback!r}")
