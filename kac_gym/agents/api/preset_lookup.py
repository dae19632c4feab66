"""An agent class's preset on an env: the paper / generic preset, its per-agent part, then the env's file entry.

Precedence, lowest first: the preset of :func:`kac_gym.agents.api.presets.preset_for`
(the paper's on ``KACCartPole-v0`` / ``KACAcrobot-v0``, the generic preset
elsewhere), its ``per_agent`` part for the agent's class
(:func:`per_agent_part`), then the entry of the env's spec id in the agent's
hyperparameter file, then (in the agent) the keyword arguments.

This module is the agents' side of :mod:`kac_gym.hyperparams.lookup`: it
turns an agent class into what that package takes (the class names of its
MRO and the keyword arguments an entry may set), so that ``hyperparams``
imports no agent class and imports run one way (agents -> hyperparams).
"""

from __future__ import annotations

import inspect

from kac_gym.agents.api.generic_preset import ADAPTATION_DEFAULTS, DISCRETE_DEFAULTS
from kac_gym.agents.api.presets import preset_for
from kac_gym.hyperparams.lookup import checked_entry

#: agent keyword arguments that are not hyperparameters (an entry may not set them)
NOT_IN_ENTRIES = ("self", "env", "seed", "verbose", "tensorboard_log", "obs_range", "own")


def class_names(agent_cls) -> tuple[str, ...]:
    """The names of the classes of ``agent_cls``'s MRO, the class itself first."""
    return tuple(cls.__name__ for cls in agent_cls.__mro__)


def allowed_keys(agent_cls) -> set[str]:
    """The keyword arguments of ``agent_cls`` that an entry may set.

    The named parameters of every ``__init__`` of its MRO (``BaseAgent``'s
    common ones and the subclass' own), its ``_own_hyperparameters`` and the
    generic preset's options, less :data:`NOT_IN_ENTRIES`.
    """
    named = (inspect.Parameter.POSITIONAL_OR_KEYWORD, inspect.Parameter.KEYWORD_ONLY)
    keys: set[str] = set()
    for cls in agent_cls.__mro__:
        init = cls.__dict__.get("__init__")
        if init is not None and cls is not object:
            keys |= {p.name for p in inspect.signature(init).parameters.values() if p.kind in named}
    keys |= set(getattr(agent_cls, "_own_hyperparameters", ())) | set(ADAPTATION_DEFAULTS) | set(DISCRETE_DEFAULTS)
    return keys - set(NOT_IN_ENTRIES)


def per_agent_part(per_agent: dict, agent_cls) -> dict:
    """The part of a preset's ``per_agent`` table for ``agent_cls``: that of the first class of its MRO there.

    ``KACFixedPointAgent`` takes ``KACAgent``'s part (the same features and
    trace), unless the table names it.
    """
    for name in class_names(agent_cls):
        if name in per_agent:
            return dict(per_agent[name])
    return {}


def entry_for(env, agent_cls) -> dict | None:
    """The checked entry (meta keys removed) of ``env`` in ``agent_cls``'s hyperparameter file, or None."""
    return checked_entry(env, class_names(agent_cls), allowed_keys(agent_cls))


def env_preset(env, agent_cls, name: str = "default") -> dict:
    """The flat preset ``name`` of ``agent_cls`` on ``env`` (module docstring), before keyword arguments.

    ``name="paper"`` (the paper's two envs) takes no file entry: it is the paper's values.
    """
    preset = preset_for(env, name)
    per_agent = per_agent_part(preset.pop("per_agent", {}), agent_cls)
    entry = {} if name == "paper" else (entry_for(env, agent_cls) or {})
    return {**preset, **per_agent, **entry}
