"""The env's entry in an agent's hyperparameter file, found by names: no agent class is imported here.

The caller (:mod:`kac_gym.agents.api.preset_lookup`) passes the agent's class
names, its MRO first to last, and the keyword arguments it accepts. The file
is that of the first of the names in :data:`~kac_gym.hyperparams.files.AGENT_FILES`
(so ``FrozenAgent`` reads ``kac.toml``); the entry is that of the env's spec
id, read through wrappers (a Gymnasium wrapper's ``spec`` is its env's); an
env without a spec (built from its class) has no entry. The committed files
hold no entry for the paper's two envs, so Tables II and III keep the paper
presets bit for bit (a test checks it).
"""

from __future__ import annotations

import json
from collections.abc import Collection, Sequence

from kac_gym.hyperparams.files import AGENT_FILES, META_KEYS, HyperparamFileError, env_entry, file_path


def env_id_of(env) -> str | None:
    """The Gymnasium id of ``env`` (through wrappers), or None."""
    if env is None:
        return None
    spec = getattr(env, "spec", None)
    if spec is None:
        spec = getattr(getattr(env, "unwrapped", None), "spec", None)
    env_id = getattr(spec, "id", None)
    return env_id if isinstance(env_id, str) else None


def agent_file(class_names: Sequence[str]) -> str | None:
    """The file of an agent whose MRO is ``class_names``: that of the first name in :data:`AGENT_FILES`."""
    return next((AGENT_FILES[name] for name in class_names if name in AGENT_FILES), None)


def checked_entry(env, class_names: Sequence[str], allowed: Collection[str]) -> dict | None:
    """The entry (meta keys removed) of ``env`` in the file of ``class_names``, or None.

    A key outside ``allowed`` (the keyword arguments an entry may set) is a
    :class:`HyperparamFileError` naming the file, the entry and
    ``class_names[0]`` (the agent's class).
    """
    name = agent_file(class_names)
    env_id = env_id_of(env)
    if name is None or env_id is None:
        return None
    entry = env_entry(name, env_id)
    if entry is None:
        return None
    params = {k: v for k, v in entry.items() if k not in META_KEYS}
    unknown = sorted(set(params) - set(allowed))
    if unknown:
        raise HyperparamFileError(f"{file_path(name)} [{json.dumps(env_id)}]: unknown "
                                  f"{class_names[0]} argument(s) {unknown}")
    return params
