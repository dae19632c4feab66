"""The generic preset: the agents' settings on any env that is not one of the paper's two.

The paper's presets (:mod:`kac_gym.agents.api.presets`) are tuned to its tasks:
a printed 1-D CMAC address, 30 / 80 cells, alpha summed over the active
tilings and rewards of 0 / -1. Off those tasks they learn nothing (issue 13).
This preset was chosen by measurement on Pendulum-v1 and
MountainCarContinuous-v0 (``benchmarks/README.md``, "Beyond the paper"):

- a standard hashed tile coder in the manner of Sutton's tiles3: the
  ``"hash"`` address (a hash of the tiling and its tile coordinates mod N),
  asymmetric offsets (Sutton & Barto 2018, 9.5.4), 8 tilings, 4096 cells;
- step sizes per active tiling (``step_size_per_tiling``: alpha / C and
  critic_lr / C);
- a running TD-error scale for the actor (``td_scale_rate``), constant
  exploration (``k2 = 0``: sigma = k1 / 2, a standard deviation), and a
  clipping-aware actor update (``clip_aware``), see
  :mod:`kac_gym.agents.kernels.actor` and :mod:`kac_gym.agents.kernels.td_error`;
- critics with eligibility traces: AC's TD(lambda), Fast-AHC's
  RLS-TD(lambda), KAC(lambda) (:mod:`kac_gym.agents.kernels.kalman_lambda_critic`);
- KAC's critic on TD's fixed point (``objective="fixed_point"``,
  :mod:`kac_gym.agents.kernels.fixed_point_kalman_critic`), not the paper's
  Bellman residual: the pre-registered rule of
  ``benchmarks/experiments/fixed_point_study.md`` chose it (on the six-task
  suite, untuned, it beat the residual on every task by its paired CI;
  IQM 0.78 against 0.12). Per-env entries tuned for the residual say
  ``objective = "residual"``.

``ADAPTATION_DEFAULTS`` are the values of the paper (every adaptation off);
the paper presets never set them, so their results are unchanged.
"""

from __future__ import annotations

import numbers

import numpy as np

#: the options beyond the paper, and their paper values (off)
ADAPTATION_DEFAULTS: dict = {
    "step_size_per_tiling": False,  # alpha and critic_lr are divided by C
    "td_scale_rate": 0.0,           # rate of the running TD-error scale of eq. (13); 0: off
    "clip_aware": False,            # clipping-aware exploration and eq. (13)
}

#: the softmax actor's options (Discrete action spaces only, :mod:`kac_gym.agents.kernels.softmax_actor`),
#: and their defaults; an agent on a Box action space has none of them in its hyperparameters
DISCRETE_DEFAULTS: dict = {
    "tau": 1.0,  # the temperature of pi(b|s) ~ exp(h(s, b) / tau)
}

#: full covariance for KAC(lambda) up to this many critic cells ("auto"), diagonal above
FULL_P_MAX_CELLS = 1024

GENERIC_PRESET: dict = {
    "n_tilings": 8,
    "n_partitions": 8,
    "actor_cells": 4096,
    "critic_cells": 4096,
    "hashing": "hash",
    "tilings": "asymmetric",
    "alpha": 0.1,
    "k1": 1.0,   # with k2 = 0: a constant exploration std of 0.5 (a quarter of the action range)
    "k2": 0.0,
    "gamma": 0.99,
    "beta": 1.0,
    "sigma_reading": "std",
    "action_scale": 1.0,
    "step_size_per_tiling": True,
    "td_scale_rate": 1e-3,
    "clip_aware": True,
    "per_agent": {
        "ACAgent": {"critic_lr": 0.1, "lam": 0.9},
        "FastAHCAgent": {"lam": 0.9, "critic_cells": 512},  # its P is N x N: O(N^2) per step
        # objective: TD's fixed point, by the pre-registered rule of
        # benchmarks/experiments/fixed_point_study.md (better than the residual on 6 of 6 tasks)
        "KACAgent": {"lam": 0.9, "covariance": "auto", "process_noise": 0.0, "objective": "fixed_point"},
    },
}


def generic_preset() -> dict:
    """A deep-enough copy of :data:`GENERIC_PRESET`."""
    preset = dict(GENERIC_PRESET)
    preset["per_agent"] = {k: dict(v) for k, v in GENERIC_PRESET["per_agent"].items()}
    return preset


def validate_adaptations(h: dict) -> None:
    """Check (in place) the options of ``ADAPTATION_DEFAULTS``; missing ones take the paper's value."""
    for key, default in ADAPTATION_DEFAULTS.items():
        value = h.get(key)
        h[key] = default if value is None else value
    for key in ("step_size_per_tiling", "clip_aware"):
        if not isinstance(h[key], (bool, np.bool_)):
            raise ValueError(f"{key} must be True or False, got {h[key]!r}")
        h[key] = bool(h[key])
    rate = h["td_scale_rate"]
    if isinstance(rate, bool) or not isinstance(rate, numbers.Real) or not 0.0 <= rate <= 1.0:
        raise ValueError(f"td_scale_rate must be in [0, 1], got {rate!r}")
    h["td_scale_rate"] = float(rate)
