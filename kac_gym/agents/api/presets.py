"""The paper's hyperparameters (Table I and section IV) as per-env presets.

``KACAgent(env)`` looks up the preset of the env it is given: the cart-pole
preset on ``KACCartPole-v0``, the acrobot preset on ``KACAcrobot-v0`` and the
generic preset of :mod:`kac_gym.agents.api.generic_preset` (with the observation
space's bounds as CMAC ranges) on any other env. Every value can be overridden by a keyword argument.

Where the paper is silent or ambiguous, the presets are the *documented best
reading* of ``benchmarks/REPLICATION.md``: the reading with the highest
cart-pole success rate over 100 runs, by the criterion written down there
before the sweeps ran (ties within 3 points go to the paper's literal
reading). That gives:

- the actor's output in physical units whatever the env's bound:
  ``action_scale = 1 / force_mag`` on the cart-pole (a force in newtons, the
  paper's units: 0.1 at the default 10 N) and ``1 / max_torque`` on the
  acrobot (a torque in N m), read from the env it is given;
- ``sigma_reading="variance"`` on the cart-pole: eq. (12)'s sigma is the
  noise's variance, as the paper's text calls it; ``"std"`` on the acrobot,
  as the acrobot study chose it;
- the cart-pole CMAC velocity ranges +-2 m/s and +-1 rad/s (the paper gives
  none; with the printed address mode they decide whether anything learns,
  see REPLICATION.md), the acrobot's from eq. (22);
- the printed address mode ``hashing="paper"`` (the only one that learns at
  the paper's N = 80 / 30), P0 = beta I with the printed beta;
- Fast-AHC's lambda = 0.6 and AC's critic step size 0.01 (not given).

On the acrobot the default (``preset="default"``) is the tile-coded reading
each agent chose by the pre-registered rule of ``benchmarks/REPLICATION.md``
("Acrobot on the book's physics"): the paper's agents reach the goal of the
book's acrobot in <= 0.1% of trials, these in 95-97%.
``preset="paper"`` gives the paper's values (``ACROBOT_PAPER_PRESET``).
"""

from __future__ import annotations

import math

#: Cart-pole, Table I and section IV.A.
CARTPOLE_PRESET: dict = {
    "n_tilings": 4,  # C
    "n_partitions": 7,  # M
    "actor_cells": 80,  # N of the actor network
    "critic_cells": 30,  # N of the critic network
    "alpha": 0.5,
    "k1": 0.4,
    "k2": 0.5,
    "gamma": 0.95,
    "beta": 0.04,
    "sigma_reading": "variance",  # eq. (12): "the variance of the noise"
    "action_scale": 0.1,  # the actor outputs newtons: env action = a' / force_mag (10 N)
    # CMAC input ranges [x, x_dot, theta, theta_dot]: x and theta are the
    # failure bounds (eq. 19); the velocity ranges are ours (see module doc).
    "obs_low": (-2.4, -2.0, -math.radians(5.0), -1.0),
    "obs_high": (2.4, 2.0, math.radians(5.0), 1.0),
}

#: Acrobot, section IV.B: "the same configuration ... except" these (``preset="paper"``).
ACROBOT_PAPER_PRESET: dict = {
    **CARTPOLE_PRESET,
    "actor_cells": 100,
    "critic_cells": 80,
    "alpha": 0.2,
    "gamma": 0.9,
    "beta": 0.01,
    # sigma as a standard deviation here (on the cart-pole the variance reading won)
    "sigma_reading": "std",
    "action_scale": 1.0,  # the actor outputs N m: env action = a' / max_torque (1 N m)
    # eq. (22)
    "obs_low": (-math.pi, -math.pi, -4.0 * math.pi, -9.0 * math.pi),
    "obs_high": (math.pi, math.pi, 4.0 * math.pi, 9.0 * math.pi),
}

#: The tile-coded reading T of the acrobot study (the generic preset's options on the acrobot)
ACROBOT_TILE_CODED: dict = {
    "hashing": "hash", "tilings": "asymmetric", "n_tilings": 8, "n_partitions": 8,
    "actor_cells": 4096, "critic_cells": 4096, "alpha": 0.1, "k1": 1.0, "k2": 0.0, "gamma": 0.99,
    "sigma_reading": "std", "step_size_per_tiling": True, "td_scale_rate": 1e-3, "clip_aware": True,
}

#: Acrobot, the default: per agent, the point of the study's sweeps that its rule chose
#: (selection seeds; REPLICATION.md, "Acrobot on the book's physics"), eq. (22)'s CMAC ranges
ACROBOT_PRESET: dict = {
    **ACROBOT_PAPER_PRESET,
    **ACROBOT_TILE_CODED,
    "per_agent": {
        # T with 32 tilings: KAC(lambda), diagonal P
        "KACAgent": {"n_tilings": 32, "lam": 0.9, "beta": 1.0, "covariance": "diagonal",
                     "process_noise": 0.0},
        "FrozenAgent": {"n_tilings": 32},  # KAC's initial policy
        # T without the clip-aware actor: TD(lambda)
        "ACAgent": {"clip_aware": False, "lam": 0.9, "critic_lr": 0.1},
        # T with a 256-cell critic (RLS-TD(lambda)'s N x N P: the largest its cells afforded)
        "FastAHCAgent": {"critic_cells": 256, "lam": 0.9, "beta": 1.0},
    },
}

#: Any other env: the generic preset, chosen by measurement off the paper's tasks
#: (:mod:`kac_gym.agents.api.generic_preset`).
from kac_gym.agents.api.generic_preset import GENERIC_PRESET, generic_preset  # noqa: E402


#: the names ``preset=`` takes: the documented best reading of the env, or the paper's values
PRESET_NAMES = ("default", "paper")


def preset_for(env, name: str = "default") -> dict:
    """Return a copy of the preset ``name`` that fits ``env`` (by its unwrapped class).

    ``"default"``: the documented best reading of the env (on the acrobot the
    tile-coded reading, on the cart-pole the paper's values, elsewhere the
    generic preset); ``"paper"``: Table I and section IV as printed, with our
    readings of what the paper leaves open (the paper's two envs only).

    On the paper's two envs ``action_scale`` is ``1 / force_mag`` or
    ``1 / max_torque`` of that env, so that the actor's output a' stays a
    force in N or a torque in N m whatever the bound (``1 / 10.0 == 0.1``
    exactly: the default cart-pole is unchanged).
    """
    from kac_gym.envs import KACAcrobotEnv, KACCartPoleEnv

    if name not in PRESET_NAMES:
        raise ValueError(f"preset must be one of {', '.join(map(repr, PRESET_NAMES))}, got {name!r}")
    base = env.unwrapped if env is not None else None
    if isinstance(base, KACCartPoleEnv):
        return {**CARTPOLE_PRESET, "action_scale": 1.0 / float(base.force_mag)}
    if isinstance(base, KACAcrobotEnv):
        chosen = ACROBOT_PAPER_PRESET if name == "paper" else ACROBOT_PRESET
        per_agent = {k: dict(v) for k, v in chosen.get("per_agent", {}).items()}
        return {**chosen, "per_agent": per_agent, "action_scale": 1.0 / float(base.max_torque)}
    if name == "paper":
        raise ValueError(f"preset='paper' exists for KACCartPole-v0 and KACAcrobot-v0 only, not {base!r}")
    return generic_preset()
