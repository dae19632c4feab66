"""Per-env hyperparameters of the agents, rl-zoo's layout: one TOML file per algorithm, one entry per env id.

- ``kac.toml`` (``KACAgent``, and the ``frozen`` control built on it),
  ``fast_ahc.toml`` (``FastAHCAgent``), ``ac.toml`` (``ACAgent``): shipped as
  package data, read with the standard library's ``tomllib``
  (:mod:`kac_gym.hyperparams.files`);
- an agent looks up the entry of its env by the env's spec id, through
  wrappers (:mod:`kac_gym.hyperparams.lookup`, by the agent's class names and
  accepted keys: this package imports no agent class), on top of the paper
  preset or the generic preset, which stays the fallback
  (:mod:`kac_gym.agents.api.preset_lookup`); keyword arguments override both;
- observation (CMAC input) ranges: given, from the entry, from the space, or
  estimated by a seeded warm-up (``obs_range="warmup"``); a preset found
  through a wrapper that changes the observation space is re-ranged with a
  warning (:mod:`kac_gym.hyperparams.obs_ranges`).

``kac-bench tune`` (:mod:`kac_gym.benchmarks.tune`) writes entries in this format.
"""

from kac_gym.hyperparams.files import (AGENT_FILES, ALGO_FILES, HyperparamFileError, env_entry,
                                       format_entry, load_file)
from kac_gym.hyperparams.lookup import env_id_of
from kac_gym.hyperparams.obs_ranges import WARMUP_MARGIN, WARMUP_STEPS, observation_ranges, warmup_ranges

__all__ = ["AGENT_FILES", "ALGO_FILES", "HyperparamFileError", "WARMUP_MARGIN", "WARMUP_STEPS", "env_entry",
           "env_id_of", "format_entry", "load_file", "observation_ranges", "warmup_ranges"]
