"""Many envs stepped at once: SB3's ``VecEnv`` and Gymnasium's ``VectorEnv`` behind one interface.

:class:`VecEnvs` wraps the vector env an agent is given and turns a step of
all n envs into n transitions ``(s', r, terminal, done, info)``, whatever
the library's auto-reset convention:

- **SB3** (``DummyVecEnv``, ``SubprocVecEnv``, and ``VecEnvWrapper`` s such
  as ``VecMonitor`` / ``VecNormalize`` over them): a done env is reset in
  the same step; s' is ``infos[i]["terminal_observation"]`` and the
  returned observation is the reset one; ``infos[i]["TimeLimit.truncated"]``
  tells a truncation from a terminal. Seeded with ``venv.seed(seed)`` before
  the first reset (env i gets ``seed + i``). Rewards are read as float32,
  the dtype of ``DummyVecEnv``'s buffer (``SubprocVecEnv`` passes the envs'
  float64 on), so every SB3 VecEnv class gives the same run.
- **Gymnasium 1.x** vector envs (``SyncVectorEnv``, ``AsyncVectorEnv``,
  ``gymnasium.make_vec``): ``autoreset_mode`` ``SAME_STEP`` (s' is
  ``infos["final_obs"][i]``, as SB3) and ``NEXT_STEP`` (the default: s' is
  the returned observation; the env's next step is its reset, which makes
  no transition: its action is ignored and it is not counted as an env
  step); ``DISABLED`` is refused. Seeded with ``reset(seed=seed)`` (env i
  gets ``seed + i``).

A ``DummyVecEnv`` of one env never comes here: it is unwrapped to its env
(:func:`~kac_gym.agents.api.env_checks.unwrap_vec_env`), as before.
"""

from __future__ import annotations

import numpy as np

from kac_gym.agents.api.env_checks import is_vec_env

__all__ = ["VecEnvs", "is_vector_env"]


def is_vector_env(env) -> bool:
    """Whether ``env`` is an SB3 ``VecEnv`` or a Gymnasium ``VectorEnv``."""
    import gymnasium as gym

    return is_vec_env(env) or isinstance(env, gym.vector.VectorEnv)


class _NoLocalEnv:
    """The stand-in ``unwrapped`` of envs in other processes: no class, no spaces to look up."""


class VecEnvs:
    """n envs stepped together (module docstring); ``observation_space`` / ``action_space`` are one env's."""

    def __init__(self, venv) -> None:
        import gymnasium as gym

        self.venv = venv
        self.sb3 = is_vec_env(venv)
        self.num_envs = int(venv.num_envs)
        if self.sb3:
            self.observation_space, self.action_space = venv.observation_space, venv.action_space
            self.next_step_reset = False
        else:
            from gymnasium.vector import AutoresetMode

            self.observation_space, self.action_space = venv.single_observation_space, venv.single_action_space
            mode = AutoresetMode(venv.metadata.get("autoreset_mode", AutoresetMode.NEXT_STEP))
            if mode == AutoresetMode.DISABLED:
                raise ValueError("a Gymnasium vector env with autoreset_mode DISABLED is not supported: the agents "
                                 "need the env to reset itself; use AutoresetMode.NEXT_STEP (the default) or SAME_STEP")
            self.next_step_reset = mode == AutoresetMode.NEXT_STEP
        #: envs whose next step is their reset (Gymnasium's NEXT_STEP mode)
        self.resetting = np.zeros(self.num_envs, dtype=bool)
        self._local = self._local_env(gym)
        self._remote = None  # the first env's copy, if it lives in another process (unwrapped)

    def _local_env(self, gym):
        """One of the envs, if it lives in this process (its preset, its warm-up), else None."""
        venv = self.venv
        while hasattr(venv, "venv") and not hasattr(venv, "envs"):  # SB3's VecEnvWrappers
            venv = venv.venv
        envs = getattr(venv, "envs", None)
        return envs[0] if envs else None

    @property
    def spec(self):
        """The envs' ``EnvSpec`` (their hyperparameter entry is looked up by its id), or None."""
        if self._local is not None:
            return getattr(self._local, "spec", None)
        if self.sb3:
            try:
                return self.venv.get_attr("spec", [0])[0]
            except Exception:  # an env without a spec
                return None
        spec = getattr(self.venv, "spec", None)
        return spec

    @property
    def unwrapped(self):
        """The first env unwrapped (its preset is looked up by its class): the env itself if it is in this
        process, else a copy sent by its process (``get_attr``), else (not picklable) a stand-in."""
        if self._local is not None:
            return self._local.unwrapped
        if self._remote is None:
            try:
                self._remote = (self.venv.get_attr("unwrapped", [0]) if self.sb3 else
                                self.venv.get_attr("unwrapped"))[0]
            except Exception:  # an env that can not be pickled, or a vector env without sub-envs
                self._remote = _NoLocalEnv()
        return self._remote

    def warmup_env(self):
        """The env ``obs_range="warmup"`` steps: the first one, if it is in this process, else ``ValueError``."""
        if self._local is None:
            raise ValueError(f"obs_range='warmup' steps one env in this process, and the envs of a "
                             f"{type(self.venv).__name__} live in other processes; pass obs_low / obs_high "
                             f"(or build the agent on one env and set_env the vector env)")
        return self._local

    def reset(self, seed: int | None) -> np.ndarray:
        """Reset every env (env i seeded with ``seed + i`` if ``seed`` is not None); the observations."""
        self.resetting[:] = False
        if self.sb3:
            if seed is not None:
                self.venv.seed(seed)
            return self.venv.reset()
        return self.venv.reset(seed=seed)[0]

    def step(self, actions: np.ndarray):
        """Step every env; returns ``(obs, next_obs, rewards, terminated, done, infos, moved)``.

        Per env i: ``next_obs[i]`` is s' of its transition, ``obs[i]`` the
        state it acts in next (the reset observation after a done);
        ``moved[i]`` False for a Gymnasium NEXT_STEP reset (no transition:
        the other entries are to be ignored). ``infos`` is a list of dicts.
        """
        n = self.num_envs
        if self.sb3:
            obs, rewards, dones, infos = self.venv.step(actions)
            # DummyVecEnv keeps rewards in a float32 buffer, SubprocVecEnv passes the envs' float64
            # on: both are read as float32, so that the two give the same run on any task
            rewards = np.asarray(rewards, dtype=np.float32)
            dones = np.asarray(dones, dtype=bool)
            truncated = np.array([bool(info.get("TimeLimit.truncated", False)) for info in infos])
            next_obs = [infos[i]["terminal_observation"] if dones[i] else obs[i] for i in range(n)]
            return obs, next_obs, rewards, dones & ~truncated, dones, list(infos), np.ones(n, dtype=bool)
        obs, rewards, terminated, truncated, info = self.venv.step(actions)
        terminated = np.asarray(terminated, dtype=bool)
        dones = terminated | np.asarray(truncated, dtype=bool)
        infos = [_env_info(info, i) for i in range(n)]
        moved = ~self.resetting
        if self.next_step_reset:
            next_obs = list(obs)
            self.resetting = dones & moved
        else:
            final = info.get("final_obs")
            next_obs = [final[i] if dones[i] else obs[i] for i in range(n)]
        for i in range(n):
            if dones[i] and moved[i]:
                infos[i]["terminal_observation"] = next_obs[i]
        return obs, next_obs, rewards, terminated, dones, infos, moved


def _env_info(info: dict, i: int) -> dict:
    """Env i's entries of a Gymnasium vector env's info dict (``"_key"`` masks applied, nested dicts split)."""
    out = {}
    for key, value in info.items():
        if key.startswith("_") or (f"_{key}" in info and not info[f"_{key}"][i]):
            continue
        out[key] = _env_info(value, i) if isinstance(value, dict) else value[i]
    return out
