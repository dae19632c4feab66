"""An agent's preset on an env: the paper / generic preset, then the env's entry of its hyperparameter file.

Precedence, lowest first: the preset of :func:`kac_gym.agents.presets.preset_for`
(the paper's on ``KACCartPole-v0`` / ``KACAcrobot-v0``, the generic preset
elsewhere, with its ``per_agent`` part for the agent's class), then the entry
of the env's spec id in the agent's file (:mod:`kac_gym.hyperparams.files`),
then (in the agent) the keyword arguments. The id is read through wrappers
(a Gymnasium wrapper's ``spec`` is its env's); an env without a spec (built
from its class) has no entry. The committed files hold no entry for the
paper's two envs, so Tables II and III keep the paper presets bit for bit
(a test checks it).
"""

from __future__ import annotations

import json

from kac_gym.hyperparams.files import AGENT_FILES, META_KEYS, HyperparamFileError, env_entry, file_path

#: BaseAgent keyword arguments that are not hyperparameters (an entry may not set them)
NOT_IN_ENTRIES = ("self", "env", "seed", "verbose", "tensorboard_log", "obs_range", "own")


def env_id_of(env) -> str | None:
    """The Gymnasium id of ``env`` (through wrappers), or None."""
    if env is None:
        return None
    spec = getattr(env, "spec", None)
    if spec is None:
        spec = getattr(getattr(env, "unwrapped", None), "spec", None)
    env_id = getattr(spec, "id", None)
    return env_id if isinstance(env_id, str) else None


def agent_file(agent_cls) -> str | None:
    """The file of ``agent_cls``: that of the first class of its MRO in :data:`AGENT_FILES`."""
    for cls in agent_cls.__mro__:
        if cls.__name__ in AGENT_FILES:
            return AGENT_FILES[cls.__name__]
    return None


def allowed_keys(agent_cls) -> set[str]:
    """The keyword arguments of ``agent_cls`` that an entry may set."""
    import inspect

    from kac_gym.agents.api.base_agent import BaseAgent
    from kac_gym.agents.api.generic_preset import ADAPTATION_DEFAULTS, DISCRETE_DEFAULTS

    common = set(inspect.signature(BaseAgent.__init__).parameters) - set(NOT_IN_ENTRIES)
    return common | set(agent_cls._own_hyperparameters) | set(ADAPTATION_DEFAULTS) | set(DISCRETE_DEFAULTS)


def entry_for(env, agent_cls) -> dict | None:
    """The checked entry (meta keys removed) of ``env`` for ``agent_cls``, or None."""
    name = agent_file(agent_cls)
    env_id = env_id_of(env)
    if name is None or env_id is None:
        return None
    entry = env_entry(name, env_id)
    if entry is None:
        return None
    params = {k: v for k, v in entry.items() if k not in META_KEYS}
    unknown = sorted(set(params) - allowed_keys(agent_cls))
    if unknown:
        raise HyperparamFileError(f"{file_path(name)} [{json.dumps(env_id)}]: unknown "
                                  f"{agent_cls.__name__} argument(s) {unknown}")
    return params


def per_agent_part(per_agent: dict, agent_cls) -> dict:
    """The part of a preset's ``per_agent`` table for ``agent_cls``: that of the first class of its MRO there.

    ``KACFixedPointAgent`` takes ``KACAgent``'s part (the same features and
    trace), unless the table names it.
    """
    for cls in agent_cls.__mro__:
        if cls.__name__ in per_agent:
            return dict(per_agent[cls.__name__])
    return {}


def env_preset(env, agent_cls, name: str = "default") -> dict:
    """The flat preset ``name`` of ``agent_cls`` on ``env`` (module docstring), before keyword arguments.

    ``name="paper"`` (the paper's two envs) takes no file entry: it is the paper's values.
    """
    from kac_gym.agents.api.presets import preset_for

    preset = preset_for(env, name)
    per_agent = per_agent_part(preset.pop("per_agent", {}), agent_cls)
    entry = {} if name == "paper" else (entry_for(env, agent_cls) or {})
    return {**preset, **per_agent, **entry}
