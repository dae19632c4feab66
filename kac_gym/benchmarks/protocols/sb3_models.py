"""The SB3 side of the comparisons: algorithm names, hyperparameters, model builder.

Hyperparameters are read from ``kac_gym/benchmarks/sb3_hyperparams.toml``
(shipped inside the package, so pip installs have it too), rl-zoo style: one
table per env and algorithm (``[cartpole.sac]``); the file says where each
setting comes from. TOML (read with the standard library's ``tomllib``) so no
extra dependency is needed. torch and SB3 are imported only when a model is
built (in the worker that runs it), with one torch thread.
"""

import tomllib
from pathlib import Path

import numpy as np

from kac_gym.benchmarks.protocols.sb3_settings import settings_problem

SB3_ALGOS = ("sac", "td3", "ddpg", "ppo", "a2c", "dqn")
OFF_POLICY_ALGOS = ("sac", "td3", "ddpg")   # ~100x slower per step than PPO / A2C here
FILE_NAME = "sb3_hyperparams.toml"
NOISE_TYPES = ("normal", "ornstein-uhlenbeck")


class HyperparamsError(ValueError):
    """The hyperparameter file is missing or lacks an entry."""


def default_path() -> Path:
    """The committed file, shipped inside the package (so pip installs have it too)."""
    return Path(__file__).resolve().parents[1] / FILE_NAME


def load_hyperparams(env: str, algos: list[str], path: str | None = None) -> dict:
    """``{algo: kwargs}`` for ``env``; raises ``HyperparamsError`` naming what is missing."""
    from kac_gym.benchmarks.bounded_read import CAPS, FileRefused, read_text

    file = Path(path) if path else default_path()
    try:
        table = tomllib.loads(read_text(file, CAPS["settings"], "the SB3 hyperparameter file"))
    except FileRefused as exc:
        raise HyperparamsError(str(exc)) from None
    except UnicodeDecodeError as exc:
        raise HyperparamsError(f"{file} is not UTF-8 text: {exc}") from exc
    except OSError as exc:
        raise HyperparamsError(f"cannot read the SB3 hyperparameter file {file} ({exc}); "
                               "pass --hyperparams PATH") from exc
    except tomllib.TOMLDecodeError as exc:
        raise HyperparamsError(f"{file} is not valid TOML: {exc}") from exc
    section = table.get(env, {})
    missing = [a for a in algos if a not in section]
    if missing:
        raise HyperparamsError(f"{file} has no [{env}.{missing[0]}] table "
                               f"(missing: {', '.join(missing)})")
    result = {a: dict(section[a]) for a in algos}
    for algo, kwargs in result.items():
        noise = kwargs.get("noise_type")
        if noise is not None and noise not in NOISE_TYPES:
            raise HyperparamsError(f"{file} [{env}.{algo}]: noise_type must be one of "
                                   f"{NOISE_TYPES}, not {noise!r}")
        own = () if env in ("cartpole", "acrobot") else ("normalize",)  # kac-bench gym's VecNormalize
        problem = settings_problem(algo, kwargs, own)  # keys and ranges, before SB3 sees them
        if problem:
            raise HyperparamsError(f"{file} [{env}.{algo}]: {problem}")
    return result


def build_sb3_model(algo: str, env, seed: int, hyperparams: dict):
    """The SB3 model of ``algo`` with the file's hyperparameters (one torch thread)."""
    import torch

    torch.set_num_threads(1)
    import stable_baselines3 as sb3
    from stable_baselines3.common.noise import NormalActionNoise, OrnsteinUhlenbeckActionNoise

    kwargs = dict(hyperparams)
    policy = kwargs.pop("policy", "MlpPolicy")
    noise_type = kwargs.pop("noise_type", None)
    noise_std = kwargs.pop("noise_std", 0.1)
    if noise_type is not None:
        n = env.action_space.shape[0]
        noise_class = {"normal": NormalActionNoise,
                       "ornstein-uhlenbeck": OrnsteinUhlenbeckActionNoise}[noise_type]
        kwargs["action_noise"] = noise_class(mean=np.zeros(n), sigma=noise_std * np.ones(n))
    model_class = {"sac": sb3.SAC, "td3": sb3.TD3, "ddpg": sb3.DDPG, "ppo": sb3.PPO,
                   "a2c": sb3.A2C, "dqn": sb3.DQN}[algo]
    return model_class(policy, env, seed=seed, device="cpu", verbose=0, **kwargs)
