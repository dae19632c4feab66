"""Stable-Baselines3's call habits on the agents: a policy string first, ``load``'s torch options.

SB3 algorithms are built as ``SAC("MlpPolicy", env)``. The agents here have
one policy, a linear Gaussian actor and a linear critic over CMAC features,
named :data:`POLICY` (``"CMACPolicy"``). So every agent accepts:

- ``KACAgent(env)`` and ``KACAgent("KACCartPole-v0")`` (an env or an env id
  first: the agents' own form);
- ``KACAgent("CMACPolicy", env)`` and ``KACAgent(policy="CMACPolicy",
  env=env)`` (SB3's form; ``env`` may be an env id too).

Any other policy (``"MlpPolicy"``, a policy class, ...) raises ``ValueError``
with the right call in the message, as does a string first argument that is
not a registered env id but names a policy (ends with ``"Policy"``). A first
argument that is neither is left to the agent's env checks.

``load(path, device=..., custom_objects=...)`` (and SB3's
``print_system_info`` / ``force_reset``) are accepted and ignored
(:func:`check_load_options`): the agents are NumPy, with no torch device, and
their files are JSON + ``.npy`` (no pickled objects to replace).
"""

from __future__ import annotations

import functools
from collections.abc import Mapping

#: the name of the one policy of the agents (SB3's first argument)
POLICY = "CMACPolicy"

_NO_ENV = object()


def _right_call(cls_name: str) -> str:
    return f"{cls_name}({POLICY!r}, env) or {cls_name}(env)"


def _is_env_id(name: str) -> bool:
    """Whether ``gymnasium.make(name)`` would find the id (or import its module: ``"pkg:Id"``)."""
    from gymnasium.envs.registration import registry

    return name in registry or ":" in name


def _check_policy(cls_name: str, policy) -> None:
    if isinstance(policy, str) and policy == POLICY:
        return
    raise ValueError(f"{cls_name} has one policy, {POLICY!r} (a linear actor and critic over CMAC "
                     f"features), got {policy!r}; call {_right_call(cls_name)}")


def split_policy_and_env(cls_name: str, args: tuple, kwargs: dict) -> tuple[tuple, dict]:
    """The constructor's ``(args, kwargs)`` with SB3's policy argument checked and removed.

    Returns ``((env,), kwargs)`` (``env`` positional) or the input unchanged
    when no policy was given and ``env`` came as a keyword (or not at all).
    """
    kwargs = dict(kwargs)
    policy = kwargs.pop("policy", _NO_ENV)
    if policy is not _NO_ENV:  # policy=... as a keyword
        _check_policy(cls_name, policy)
        if args and "env" in kwargs:
            raise TypeError(f"{cls_name}() got multiple values for argument 'env'")
        if len(args) > 1:
            raise TypeError(f"{cls_name}() takes the env as its only positional argument besides "
                            f"policy; call {_right_call(cls_name)}")
        return args, kwargs
    if len(args) >= 2:  # SB3's (policy, env, ...)
        if len(args) > 2:
            raise TypeError(f"{cls_name}() takes at most two positional arguments, the policy and the "
                            f"env ({_right_call(cls_name)}); pass the others by keyword")
        _check_policy(cls_name, args[0])
        if "env" in kwargs:
            raise TypeError(f"{cls_name}() got multiple values for argument 'env'")
        return args[1:], kwargs
    if len(args) == 1 and isinstance(args[0], str):
        name = args[0]
        if name == POLICY:
            if "env" in kwargs:
                return (kwargs.pop("env"),), kwargs
            raise TypeError(f"{cls_name}({POLICY!r}) needs an env: call {_right_call(cls_name)}")
        if name.endswith("Policy") and not _is_env_id(name):
            _check_policy(cls_name, name)
    return args, kwargs


def accept_policy_argument(cls) -> None:
    """Wrap ``cls.__init__`` (if ``cls`` defines one) so that it takes SB3's ``(policy, env)`` form.

    Called by ``BaseAgent.__init_subclass__`` for every agent class; the
    wrapped ``__init__`` keeps its signature for ``inspect`` and ``help``.
    A subclass' wrapper passes ``(env,)`` on, which the next wrapper leaves as it is.
    """
    init = cls.__dict__.get("__init__")
    if init is None or getattr(init, "_accepts_policy", False):
        return

    @functools.wraps(init)
    def __init__(self, *args, **kwargs):
        args, kwargs = split_policy_and_env(type(self).__name__, args, kwargs)
        init(self, *args, **kwargs)

    __init__._accepts_policy = True
    cls.__init__ = __init__


def check_load_options(device="auto", custom_objects=None, print_system_info: bool = False,
                       force_reset: bool = True) -> None:
    """SB3's ``load`` options: accepted, and ignored (module docstring).

    ``custom_objects`` must be a mapping or None (``TypeError`` otherwise),
    as SB3 requires; its entries are not used.
    """
    del device, print_system_info, force_reset  # no torch device; nothing to print; set_env resets
    if custom_objects is not None and not isinstance(custom_objects, Mapping):
        raise TypeError(f"custom_objects must be a dict or None, got {type(custom_objects).__name__}")
