"""``--env-arg`` values against the types of the env constructor's parameters.

``--env-arg KEY=VALUE`` parses VALUE as JSON and keeps it as text when it is
not JSON (``render_mode=rgb_array``). A text where the env takes a number
(``--env-arg g=notjson`` on Pendulum-v1) would only fail at the first step,
with Python's ``unsupported operand type(s)``; :func:`check_env_args` refuses
it before any env is built, naming the key and the type the parameter takes.

The type comes from the parameter's annotation (``float``, ``int``,
``bool``, ``str``, ``None`` and unions of them), else from its default
(a number or a bool). Parameters with other annotations (``dict[...]``, a
class), without either, or not in the signature (the env's ``**kwargs``,
``gymnasium.make``'s own ``max_episode_steps``) are left to the env.
"""

from __future__ import annotations

import inspect
import json
import numbers

__all__ = ["check_env_args"]

_KINDS = {"float": "number", "int": "number", "bool": "bool", "str": "text", "None": "null"}
_NAMES = {"number": "a number", "bool": "true or false", "text": "a text", "null": "null"}


def _value_kind(value) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "bool"
    if isinstance(value, numbers.Real):
        return "number"
    if isinstance(value, str):
        return "text"
    return "other"  # a JSON list or object


def _parameter_kinds(parameter: inspect.Parameter) -> set[str] | None:
    """The JSON kinds the parameter takes, or None if they are not known."""
    annotation = parameter.annotation
    if annotation is not inspect.Parameter.empty:
        text = annotation if isinstance(annotation, str) else inspect.formatannotation(annotation)
        tokens = [t.strip() for t in text.replace("Optional[", "None | ").rstrip("]").split("|")]
        if not tokens or any(t not in _KINDS for t in tokens):
            return None
        return {_KINDS[t] for t in tokens}
    default = parameter.default
    if isinstance(default, bool):
        return {"bool"}
    if isinstance(default, numbers.Real):
        return {"number"}
    return None


def _constructor(env_id: str):
    """The env's registered creator (a class or a function), or None if there is none."""
    import gymnasium as gym
    from gymnasium.envs.registration import load_env_creator

    try:
        spec = gym.spec(env_id)
        entry = spec.entry_point
        return load_env_creator(entry) if isinstance(entry, str) else entry
    except Exception:  # noqa: BLE001  an unknown id or a broken entry point: gym.make reports it
        return None


def check_env_args(env_id: str, env_args: dict) -> None:
    """Raise ``ValueError`` naming the key and the type it takes if a value has the wrong type."""
    if not env_args:
        return
    creator = _constructor(env_id)
    try:
        parameters = inspect.signature(creator).parameters if creator is not None else {}
    except (TypeError, ValueError):  # no signature (a builtin)
        return
    for key, value in env_args.items():
        parameter = parameters.get(key)
        kinds = _parameter_kinds(parameter) if parameter is not None else None
        if kinds is None or _value_kind(value) in kinds:
            continue
        expected = " or ".join(_NAMES[k] for k in sorted(kinds))
        default = parameter.default
        shown = "" if default is inspect.Parameter.empty else f" (default {default!r})"
        read = f"; {value!r} is not JSON, so it was read as text" if isinstance(value, str) else ""
        example = (f"e.g. {key}={json.dumps(default)}" if _value_kind(default) in kinds - {"text"}
                   else '9.81, true, null, "text"')
        raise ValueError(f"{key}={value!r}: {env_id} takes {expected} for {key}{shown}{read}; "
                         f"--env-arg values are JSON ({example})")
