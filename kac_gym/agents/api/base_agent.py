"""The Stable-Baselines3-style API shared by ``KACAgent``, ``FastAHCAgent`` and ``ACAgent``.

All three agents are the same linear actor-critic over two CMACs (paper
section III): the actor (eq. 10-13) and the features are shared, only the
critic update differs (``critic_kind``). This module holds the class:
hyperparameter resolution, ``learn`` (the Gymnasium path, with SB3
callbacks), ``learn_trials`` (the fused compiled loop,
:mod:`kac_gym.agents.api.trials`), ``predict``, ``save`` / ``load``
(:mod:`kac_gym.agents.api.persistence`), seeding. The checks are in
:mod:`kac_gym.agents.api.hyperparameter_checks`, :mod:`~kac_gym.agents.api.env_checks`
and :mod:`~kac_gym.agents.api.observation_checks`, the callbacks in
:mod:`kac_gym.agents.api.callbacks`.

Longer than the package's ~400-line guide because it is one class: SB3's
surface (constructor, env handling, predict, learn with its logging,
learn_trials, get / set_parameters, save / load) is the methods of one
object; the bodies that are not about that object live in the modules above.
"""

from __future__ import annotations

import importlib.util
import math
import sys
import time
import warnings
from collections import deque

import gymnasium as gym
import numpy as np

from kac_gym.agents.loops.step import (
    FP_SUM_SIGMA,
    FP_SUM_STEPS,
    FP_SUM_TD_ERROR,
    FP_SUM_VALUE,
    act_packed,
    cmacs_share_tiles,
    learn_step_kernel,
    pack_params,
    policy_packed,
    policy_step,
)
from kac_gym.agents.loops.vector_step import policy_vector_step, vector_step_functions
from kac_gym.agents.loops.discrete_step import discrete_step_functions, policy_discrete_step
from kac_gym.agents.api.callbacks import progress_bar as make_progress_bar, wrap_callback
from kac_gym.agents.kernels.cmac import CMAC
from kac_gym.agents.critic_kind import CriticKind
from kac_gym.agents.api.env_checks import (check_action_space, check_box, check_spaces_match, is_vec_env,
                                           unwrap_vec_env)
from kac_gym.agents.api.vec_envs import VecEnvs, is_vector_env
from kac_gym.agents.api.vec_learn import learn_vec_envs
from kac_gym.agents.api.generic_preset import ADAPTATION_DEFAULTS, DISCRETE_DEFAULTS, validate_adaptations
from kac_gym.agents.limits import (MAX_ACTION_DIM, MAX_CELLS, MAX_OBS_DIM, MAX_PARTITIONS, MAX_TILINGS,
                                   check_actor_rows, check_int, check_timesteps)
from kac_gym.agents.api.logger import Logger, check_tensorboard_log, configure_sb3_logger
from kac_gym.agents.api.params_doc import document_common_params
from kac_gym.agents.api.persistence import load_agent, register_agent_class, save_agent, set_agent_parameters
from kac_gym.agents.api.preset_lookup import env_preset
from kac_gym.hyperparams.obs_ranges import observation_ranges
from kac_gym.agents.api.policy import CMACPolicy
from kac_gym.agents.api.sb3_signature import accept_policy_argument, check_load_options
from kac_gym.agents.kernels.traces import trace_support
from kac_gym.agents.api.trials import TrialsResult, run_learn_trials
from kac_gym.agents.api.hyperparameter_checks import check_choice, check_float, resolve_ranges
from kac_gym.agents.api.observation_checks import checked_observation, checked_reward

__all__ = ["BaseAgent", "TrialsResult", "register_agent_class", "seeded_streams"]

SIGMA_READINGS = ("std", "variance")
#: learn() dumps the log every log_interval episodes, and every this many x log_interval steps
LOG_STEPS_PER_INTERVAL = 1000
#: caps of the CMAC sizes (kac_gym.agents.limits), checked before anything is allocated
_SIZE_CAPS = {"n_tilings": MAX_TILINGS, "n_partitions": MAX_PARTITIONS,
              "actor_cells": MAX_CELLS, "critic_cells": MAX_CELLS}


# ----------------------------------------------------------------------------- the agent

@document_common_params
class BaseAgent:
    """Linear actor-critic over CMAC features with an SB3-style API (abstract).

    The arguments common to the three agents, in signature order:

    {env_param}
    {common_params}

    Beyond the paper (keyword arguments; off in the paper presets, on in the
    generic preset of :mod:`kac_gym.agents.api.generic_preset`; ``learn()`` and
    ``learn_trials`` alike):
    ``step_size_per_tiling`` (divide alpha and critic_lr by C),
    ``td_scale_rate`` (rate of the running TD-error scale of eq. (13), 0 =
    off) and ``clip_aware`` (clipping-aware exploration and actor update).
    """

    #: the critic update (a :class:`~kac_gym.agents.critic_kind.CriticKind`); set by subclasses
    critic_kind: CriticKind
    #: names of the subclass' own hyperparameters, in signature order
    _own_hyperparameters: tuple[str, ...] = ()
    #: episodes in ep_info_buffer, the window of rollout/ep_rew_mean and rollout/ep_len_mean (SB3's default)
    stats_window_size: int = 100

    def __init_subclass__(cls, **kwargs) -> None:
        super().__init_subclass__(**kwargs)
        accept_policy_argument(cls)  # SB3's Agent("CMACPolicy", env) (kac_gym.agents.api.sb3_signature)

    def __init__(self, env, *, n_tilings: int | None = None, n_partitions: int | None = None,
                 actor_cells: int | None = None, critic_cells: int | None = None,
                 hashing: str | None = None, tilings: str | None = None,
                 obs_low=None, obs_high=None, obs_range: str | None = None, alpha: float | None = None,
                 k1: float | None = None, k2: float | None = None, gamma: float | None = None,
                 sigma_reading: str | None = None, action_scale: float | None = None,
                 seed: int | None = None, verbose: int = 0, tensorboard_log: str | None = None,
                 preset: str = "default", **own) -> None:
        unknown = sorted(set(own) - set(self._own_hyperparameters) - set(ADAPTATION_DEFAULTS)
                         - set(DISCRETE_DEFAULTS))
        if unknown:
            raise TypeError(f"{type(self).__name__}() got unexpected keyword argument(s) {unknown}")
        env_given = env
        env = self._make_env(env)
        common = dict(n_tilings=n_tilings, n_partitions=n_partitions, actor_cells=actor_cells,
                      critic_cells=critic_cells, hashing=hashing, tilings=tilings,
                      obs_low=obs_low, obs_high=obs_high, alpha=alpha, k1=k1, k2=k2, gamma=gamma,
                      sigma_reading=sigma_reading, action_scale=action_scale)
        # the paper / generic preset (or preset="paper"), then the env's entry of kac_gym/hyperparams/<algo>.toml
        preset = {"hashing": "paper", "tilings": "uniform", **ADAPTATION_DEFAULTS,
                  **env_preset(env, type(self), preset)}
        given = {k: v for k, v in {**common, **own}.items() if v is not None}
        merged = {**preset, **self._own_defaults(preset), **given,  # then the CMAC ranges' rules
                  **observation_ranges(env, preset, given, obs_range, seed, type(self).__name__)}
        hyper = {k: merged.get(k) for k in dict.fromkeys((*common, *own, *ADAPTATION_DEFAULTS,
                                                           *DISCRETE_DEFAULTS))}
        self._setup(env.observation_space, env.action_space, hyper, seed, verbose)
        self.tensorboard_log = check_tensorboard_log(tensorboard_log)
        self._attach_env(env, env_given)

    # -- construction ---------------------------------------------------------------------

    @staticmethod
    def _make_env(env):
        """The env to learn on: made from an id, unwrapped from a one-env ``DummyVecEnv``, or a vector env's
        :class:`~kac_gym.agents.api.vec_envs.VecEnvs` (SB3's VecEnvs, Gymnasium's vector envs)."""
        if isinstance(env, str):
            return gym.make(env)
        env = unwrap_vec_env(env)
        if is_vector_env(env):
            return VecEnvs(env)
        if env is None or not hasattr(env, "step") or not hasattr(env, "reset"):
            raise ValueError(f"env must be a gymnasium.Env, an env id string, an SB3 VecEnv or a Gymnasium "
                             f"vector env, got {env!r}")
        return env

    def _own_defaults(self, preset: dict) -> dict:
        """Defaults of the subclass' own hyperparameters (may depend on the preset)."""
        return {}

    def _validate_own(self, hyper: dict) -> None:
        """Validate the subclass' own hyperparameters in place."""

    def _setup(self, observation_space, action_space, hyper: dict, seed, verbose, before_allocation=None) -> None:
        """Validate ``hyper`` and the spaces, build the CMACs, then allocate the parameters.

        ``before_allocation(self)`` (``load``'s check of the file's array sizes)
        runs once everything is validated and before the weights are allocated.
        """
        obs_space = check_box("observation_space", observation_space)
        act_space = check_action_space(action_space)
        #: whether the action space is Discrete(n): the softmax actor (kac_gym.agents.loops.discrete_step)
        self.discrete = isinstance(act_space, gym.spaces.Discrete)
        if not self.discrete:
            check_int("action dimensions", act_space.shape[0], maximum=MAX_ACTION_DIM)
            if not (np.all(np.isfinite(act_space.low)) and np.all(np.isfinite(act_space.high))):
                raise ValueError("action_space must be bounded (finite low and high)")
        n = check_int("observation dimensions", obs_space.shape[0], maximum=MAX_OBS_DIM)
        h = dict(hyper)
        for key, cap in _SIZE_CAPS.items():
            h[key] = check_int(key, h[key], maximum=cap)
        h["hashing"] = check_choice("hashing", h["hashing"], ("paper", "mixed_radix", "hash", "none"))
        h["tilings"] = check_choice("tilings", h["tilings"], ("uniform", "asymmetric"))
        h["alpha"] = check_float("alpha", h["alpha"], 0.0, math.inf, low_open=False)
        h["k1"] = check_float("k1", h["k1"], 0.0, math.inf, low_open=True)
        h["k2"] = check_float("k2", h["k2"], -math.inf, math.inf, low_open=True)
        h["gamma"] = check_float("gamma", h["gamma"], 0.0, 1.0, low_open=True)
        h["sigma_reading"] = check_choice("sigma_reading", h["sigma_reading"], SIGMA_READINGS)
        h["action_scale"] = check_float("action_scale", h["action_scale"], 0.0, math.inf, low_open=True)
        h["obs_low"], h["obs_high"] = resolve_ranges(obs_space, h.get("obs_low"), h.get("obs_high"), n)
        self._validate_discrete(h)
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
        #: D, the action dimensions: D = 1 keeps the scalar actor (w of shape (N_a,)), D > 1 one row per dimension;
        #: 1 for Discrete(n) (an action is one integer; the actor has n rows, ``n_actions``)
        self.action_dim = 1 if self.discrete else int(act_space.shape[0])
        #: n of Discrete(n), and its first action ``start`` (None for a Box)
        self.n_actions = int(act_space.n) if self.discrete else None
        self.action_start = int(act_space.start) if self.discrete else None
        self._check_sizes()
        if before_allocation is not None:
            before_allocation(self)
        self._init_parameters()
        self._idx_a = np.empty(h["n_tilings"], dtype=np.int64)
        self._idx_c = np.empty(h["n_tilings"], dtype=np.int64)
        if self.discrete:
            self._probs = np.empty(self.n_actions)  # predict's buffers: pi(.|s), the preferences
            self._prefs = np.empty(self.n_actions)
        else:
            self._act_center = (act_space.high.astype(np.float64) + act_space.low) / 2.0
            self._act_half = (act_space.high.astype(np.float64) - act_space.low) / 2.0
            if self.action_dim == 1:  # scalars: the one-dimensional path's float arithmetic
                self._act_center, self._act_half = self._act_center[0], self._act_half[0]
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
        self._vec_state = None  # the state learn() keeps on n envs (kac_gym.agents.api.vec_learn)

    def _validate_discrete(self, h: dict) -> None:
        """The softmax actor's options (``DISCRETE_DEFAULTS``, in place): checked for Discrete, refused for a Box."""
        for key, default in DISCRETE_DEFAULTS.items():
            value = h.pop(key, None)
            if not self.discrete:
                if value is not None:
                    raise ValueError(f"{key} is the softmax actor's temperature, for Discrete action spaces; "
                                     f"this agent's action space is a Box")
                continue
            h[key] = check_float(key, default if value is None else value, 0.0, math.inf, low_open=True)

    def _actor_shape(self) -> tuple[int, ...]:
        """The shape of ``w``: (N_a,) for one action dimension, (D, N_a) for D, (n, N_a) for Discrete(n)."""
        N_a = self.actor_cmac.num_cells
        if self.discrete:
            return (self.n_actions, N_a)
        return (N_a,) if self.action_dim == 1 else (self.action_dim, N_a)

    def _check_sizes(self) -> None:
        """The caps of the arrays :meth:`_init_parameters` will allocate (``ValueError``); subclasses add theirs."""
        if self.discrete:
            check_actor_rows(self.n_actions, self.actor_cmac.num_cells, "Discrete actions")
        else:
            check_actor_rows(self.action_dim, self.actor_cmac.num_cells)

    def _init_parameters(self) -> None:
        """Zero actor and critic weights (Table I); critic state set by subclasses."""
        # actor weights: (N_a,) for one action dimension, (D, N_a) for D (kac_gym.agents.loops.vector_step),
        # (n, N_a) for Discrete(n) (kac_gym.agents.loops.discrete_step)
        self.w = np.zeros(self._actor_shape())
        self.v = np.zeros(self.critic_cmac.num_cells)  # critic weights
        self.P = np.zeros((1, 1))  # covariance / inverse correlation (CriticKind.full_covariance)
        self.p_diag = np.zeros(1)  # diag(P) (CriticKind.diagonal_covariance)
        self.trace = np.zeros(1)  # eligibility trace (CriticKind.has_trace)
        self.stats = np.zeros(2)  # running TD-error scale of the actor (td_scale_rate > 0)
        self._support = np.zeros(2, dtype=np.int64)  # the trace's nonzero entries (_critic_arrays)
        self._work = np.zeros(2 * self.critic_cmac.num_cells)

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
        if isinstance(self.env, VecEnvs):
            return self.env.venv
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
        self._vec_state = None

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

    def _policy(self, obs64: np.ndarray, noise):
        """``(a, a', sigma)`` in state ``obs64``; a, a' floats (one action dimension) or arrays of length D."""
        h = self.hyperparameters
        bound = 1.0 / h["action_scale"]
        args = (obs64, self.w, self.v, *self._cmac_args(), self._idx_a, self._idx_c,
                h["k1"], h["k2"], h["sigma_reading"] == "variance", h["clip_aware"], -bound, bound, noise)
        if self.action_dim == 1:
            return policy_step(*args)
        out = np.empty((2, self.action_dim))
        sigma = policy_vector_step(*args, out)
        return out[0], out[1], sigma

    def _env_action(self, a_noisy: float) -> np.ndarray:
        """a' -> the env's action: clip(action_scale a', -1, 1) mapped affinely onto the Box."""
        u = min(1.0, max(-1.0, a_noisy * self.hyperparameters["action_scale"]))
        return np.array([self._act_center + u * self._act_half], dtype=np.float32)

    def _env_action_vector(self, a_noisy: np.ndarray) -> np.ndarray:
        """:meth:`_env_action` per dimension (D > 1); a NaN gives the low bound, as ``min`` / ``max`` there."""
        u = a_noisy * self.hyperparameters["action_scale"]
        u = np.where(u > -1.0, u, -1.0)
        u = np.where(u < 1.0, u, 1.0)
        return (self._act_center + u * self._act_half).astype(np.float32)

    def _env_action_discrete(self, action: int) -> np.int64:
        """The softmax actor's action index b -> the env's action ``start + b`` of Discrete(n, start)."""
        return np.int64(self.action_start + action)

    def _noise_size(self):
        """The size argument of the Generator's draws of eq. (11)'s noise: None (a float) or D."""
        return None if self.action_dim == 1 else self.action_dim

    def _step_functions(self):
        """``(act, policy, learn_step, env_action, draw, size)`` of :meth:`learn`'s loop for the action space.

        One action dimension: the step body of :mod:`kac_gym.agents.loops.step`; D:
        :mod:`kac_gym.agents.loops.vector_step`; Discrete(n): :mod:`kac_gym.agents.loops.discrete_step`,
        whose draw is one uniform ``rng.random()`` per step (the softmax sample) where the Gaussian
        actors draw ``rng.standard_normal(size)``.
        """
        if self.discrete:
            act, policy, learn_step = discrete_step_functions(self.critic_kind, self.n_actions,
                                                              self.hyperparameters["tau"])
            return act, policy, learn_step, self._env_action_discrete, self.rng.random, None
        size = self._noise_size()
        if size is None:
            return (act_packed, policy_packed, learn_step_kernel(self.critic_kind), self._env_action,
                    self.rng.standard_normal, None)
        act, policy, learn_step = vector_step_functions(self.critic_kind, size)
        return act, policy, learn_step, self._env_action_vector, self.rng.standard_normal, size

    def _predict_discrete(self, batch: np.ndarray, deterministic: bool) -> np.ndarray:
        """int64 actions ``start + b`` for each row of ``batch``: the greedy b, or a sample of pi(.|s) (one uniform each)."""
        a = self.actor_cmac
        actions = np.empty(batch.shape[0], dtype=np.int64)
        for i, row in enumerate(batch):
            u = 0.0 if deterministic else self.rng.random()
            sampled, greedy, _ = policy_discrete_step(row, self.w, a.low, a.high, a.offsets, a.M, a.N, a.mode,
                                                      self._idx_a, self.hyperparameters["tau"], u, self._prefs,
                                                      self._probs)
            actions[i] = self.action_start + (greedy if deterministic else sampled)
        return actions

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = False):
        """SB3's ``predict``: the action(s) for one observation or a batch.

        Returns ``(action, state)``: an action of the action space's shape
        (D,) for an observation of the observation space's shape, (n, D) for
        a batch of shape (n, obs_dim); float32, within the action space. Deterministic
        actions are the actor's mean (eq. 10); otherwise eq. (11)'s noise is
        added, drawn from the agent's Generator. On ``Discrete(n, start)``:
        int64 actions of shape () for one observation, (n,) for a batch;
        deterministic is the greedy action (the largest preference, the
        lowest index on ties), otherwise a sample of pi(.|s) (one uniform
        draw of the agent's Generator per observation).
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
        if self.discrete:
            actions = self._predict_discrete(np.ascontiguousarray(batch), deterministic)
            return (actions if obs.ndim == 2 else actions.reshape(())), state
        actions = np.empty((batch.shape[0], self.action_dim), dtype=np.float32)
        size = self._noise_size()
        env_action = self._env_action if size is None else self._env_action_vector
        for i, row in enumerate(np.ascontiguousarray(batch)):
            noise = (0.0 if size is None else np.zeros(size)) if deterministic else self.rng.standard_normal(size)
            a_mean, a_noisy, _ = self._policy(row, noise)
            actions[i] = env_action(a_mean if deterministic else a_noisy)
        return (actions if obs.ndim == 2 else actions[0]), state

    @property
    def policy(self) -> CMACPolicy:
        """SB3's ``model.policy``: ``predict``, ``set_training_mode`` and a readable ``repr``.

        A view of this agent (:mod:`kac_gym.agents.api.policy`), not a torch module.
        """
        if getattr(self, "_policy_view", None) is None:
            self._policy_view = CMACPolicy(self)
        return self._policy_view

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
        if CriticKind(self.critic_kind).has_trace:  # the eligibility trace restarts with every trial
            self.trace[:] = 0.0
            self._support[:] = 0

    def learn(self, total_timesteps: int, callback=None, log_interval: int | None = 4,
              tb_log_name: str = "run", reset_num_timesteps: bool = True, progress_bar: bool = False):
        """Learn online for ``total_timesteps`` env steps (Algorithm 1); returns self.

        Logs as SB3's off-policy algorithms do (see :meth:`dump_logs`), to
        ``self.logger``: printed if ``verbose >= 1``, to TensorBoard with
        ``tensorboard_log``, or to a logger given to :meth:`set_logger`.

        On a vector env (SB3's ``VecEnv`` of several envs, a ``SubprocVecEnv``,
        a Gymnasium vector env) every step steps all n envs and applies their
        transitions in the order env 0, 1, ..., n-1, each with its own
        eligibility trace (:mod:`kac_gym.agents.api.vec_learn`);
        ``total_timesteps`` counts the env steps of all envs, as in SB3.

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
        total_timesteps = check_timesteps("total_timesteps", total_timesteps)
        log_interval = 0 if log_interval is None else check_int("log_interval", log_interval, minimum=0)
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
        cb = wrap_callback(callback)
        bar = make_progress_bar(total_timesteps) if progress_bar else None
        if cb is not None:
            cb.init_callback(self)
            cb.on_training_start(locals(), globals())
            cb.on_rollout_start()
        if isinstance(env, VecEnvs):  # n envs at once, in a fixed order (kac_gym.agents.api.vec_learn)
            learn_vec_envs(self, target, cb, bar, log_interval, dump_steps, next_dump)
            self._warn_if_diverged()
            if cb is not None:
                cb.on_rollout_end()
                cb.on_training_end()
            return self
        packed = self._packed_args()
        obs_shape = self.observation_space.shape  # checked at every step (observation_checks)
        # the step body of one action, of D or of Discrete(n) (_step_functions)
        act, policy, learn_step, env_action, draw, size = self._step_functions()
        spread = "entropy" if self.discrete else "sigma"  # the sigma slot's log name: the policy's entropy
        P, p_diag, trace, support = self._critic_arrays()
        cached = False  # the cells of obs are already in packed[0] (obs is the last s')
        obs = self._reset_env() if self._last_obs is None else self._last_obs
        ep_reward, ep_len = getattr(self, "_ep_reward", 0.0), getattr(self, "_ep_len", 0)
        sums = packed[5]  # learn_step_packed adds delta, sigma, V(s) and 1 to its FP_SUM_* slots
        start = time.perf_counter()
        try:
            while self.num_timesteps < target:
                # the cells of a cached obs come from the last step's (checked) new_obs
                if cached:
                    a_mean, a_noisy, sigma = act(self.w, self.v, packed[0], packed[5], draw(size))
                else:
                    a_mean, a_noisy, sigma = policy(checked_observation(obs, obs_shape), self.w, self.v, *packed,
                                                    draw(size))
                action = env_action(a_noisy)
                new_obs, reward, terminated, truncated, info = env.step(action)
                self.num_timesteps += 1
                reward, terminated = checked_reward(reward, self.num_timesteps), bool(terminated)
                learn_step(checked_observation(new_obs, obs_shape), reward, terminated, self.v, P, p_diag, trace, support,
                           self.stats, self._work, self.w, *packed, a_mean, a_noisy, sigma)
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
                    self.dump_logs({"td_error": sums[FP_SUM_TD_ERROR], spread: sums[FP_SUM_SIGMA],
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
        iparams, fparams = self._pack_params()
        cells = np.zeros((4, c.C), dtype=np.int64)
        return (cells, c.low, c.high, c.offsets, iparams, fparams)

    def _pack_params(self) -> tuple[np.ndarray, np.ndarray]:
        """``(iparams, fparams)`` of :func:`~kac_gym.agents.loops.step.pack_params` for this agent."""
        a, c = self.actor_cmac, self.critic_cmac
        h = self.hyperparameters
        lam, critic_lr, alpha = self._critic_scalars()
        return pack_params(self.critic_kind, c.M, a.N, c.N, c.mode, c.n, gamma=h["gamma"], lam=lam,
                           critic_lr=critic_lr, alpha=alpha, k1=h["k1"], k2=h["k2"],
                           sigma_is_variance=h["sigma_reading"] == "variance",
                           q=float(h.get("process_noise", 0.0)), td_rate=h["td_scale_rate"],
                           clip_aware=h["clip_aware"], action_scale=h["action_scale"])

    def _critic_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(P, p_diag, trace, support)`` of the step body (1-element placeholders where unused).

        ``support`` is the bit set of the trace's nonzero entries (``traces.trace_support``),
        rebuilt from the trace here: the trace may have been set or loaded since.
        """
        self._support = trace_support(self.trace)
        return self.P, self.p_diag, self.trace, self._support

    @property
    def z(self) -> np.ndarray:
        """The array earlier versions called ``z``: ``p_diag`` (diagonal KAC) or ``trace`` (the others)."""
        return self.p_diag if CriticKind(self.critic_kind).diagonal_covariance else self.trace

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
        if isinstance(self.env, VecEnvs):
            raise ValueError(f"learn_trials runs one built-in env in the fused loop, not a "
                             f"{type(self.env.venv).__name__} of {self.env.num_envs} envs; pass the env itself "
                             f"(set_env), or use learn(total_timesteps) on the vector env")
        return run_learn_trials(self, max_trials, max_steps, stop_on_success, record_trajectory,
                                total_timesteps, reset_options)

    # -- persistence ----------------------------------------------------------------------

    def _arrays(self) -> dict[str, np.ndarray]:
        return {"w": self.w, "v": self.v, "P": self.P, "p_diag": self.p_diag, "trace": self.trace,
                "stats": self.stats}

    def get_parameters(self) -> dict[str, np.ndarray]:
        """Copies of the learned parameters, SB3's ``get_parameters`` as a flat dict of arrays.

        ``"w"``: actor weights (shape ``(N_a,)``, or ``(D, N_a)`` for a
        D-dimensional action); ``"v"``: critic weights; ``"P"``: the
        critic's covariance (KAC ``covariance="full"``, Fast-AHC; else a
        1 x 1 placeholder); ``"p_diag"``: diag(P) (KAC ``covariance="diagonal"``;
        else a placeholder); ``"trace"``: the eligibility trace (Fast-AHC,
        AC, KAC(lambda); else a placeholder); ``"stats"``: the running
        TD-error scale of ``td_scale_rate`` (mean of delta^2, steps).
        """
        return {name: array.copy() for name, array in self._arrays().items()}

    def set_parameters(self, load_path_or_dict, exact_match: bool = True, device: str = "auto") -> None:
        """Set the parameters from a dict like :meth:`get_parameters`'s, or from a file saved by :meth:`save`.

        Every array must have the shape of the agent's (its CMACs' sizes)
        and real values; they are copied. With ``exact_match`` every
        parameter must be given, otherwise a subset may be. Unknown names,
        missing names and wrong shapes raise ``ValueError`` before anything
        is changed. ``device`` is accepted for SB3 compatibility (no torch).
        """
        set_agent_parameters(self, load_path_or_dict, exact_match)

    def save(self, path):
        """Save to a zip of JSON + ``.npy`` (no pickle); returns the path (or the file object).

        ``path`` is a path (written atomically; a path without a suffix gets
        ``.zip``) or a binary file object such as ``io.BytesIO`` (written at
        its position and left open).
        """
        return save_agent(self, path)

    @classmethod
    def load(cls, path, env=None, verbose: int | None = None, *, device="auto", custom_objects=None,
             print_system_info: bool = False, force_reset: bool = True):
        """Load an agent saved by :meth:`save`; ``env`` (optional) is attached for further learning.

        ``device``, ``custom_objects``, ``print_system_info`` and
        ``force_reset`` are SB3's, accepted and ignored (no torch; no pickled
        objects): :func:`kac_gym.agents.api.sb3_signature.check_load_options`.

        ``path`` is a path or a binary file object. A file that is not a
        valid agent file raises :class:`~kac_gym.agents.api.serialization.CorruptModelError`
        (a ``ValueError``) naming the member at fault; see
        :mod:`kac_gym.agents.api.serialization` for the checks and caps.
        """
        check_load_options(device, custom_objects, print_system_info, force_reset)
        return load_agent(cls, path, env)

    def __repr__(self) -> str:
        h = ", ".join(f"{k}={v!r}" for k, v in self.hyperparameters.items() if k not in ("obs_low", "obs_high"))
        return f"{type(self).__name__}({h})"


def seeded_streams(seed: int | None) -> tuple[np.random.Generator, int | None]:
    """The agent's Generator and the env's first reset seed, two streams spawned from ``SeedSequence(seed)``.

    ``seed=None``: an unseeded Generator and no reset seed.
    """
    if seed is None:
        return np.random.default_rng(), None
    seed = check_int("seed", seed, minimum=0)
    agent_ss, env_ss = np.random.SeedSequence(seed).spawn(2)
    return np.random.default_rng(agent_ss), int(env_ss.generate_state(1, dtype=np.uint32)[0])
