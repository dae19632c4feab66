"""Saving and loading agents: what data.json holds, which array is which, model files of older formats.

The file format itself (a zip of data.json and .npy members, no pickle, read
caps) is :mod:`kac_gym.agents.api.serialization`. Format 1 (before the critic
arrays were renamed) kept ``z``: diag(P) for the diagonal kinds, the
eligibility trace for the others; :func:`stored_name` maps it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import gymnasium as gym
import numpy as np

from kac_gym.agents.critic_kind import CriticKind
from kac_gym.agents.limits import MAX_OBS_DIM, MAX_TIMESTEPS, check_int
from kac_gym.agents.api.hyperparameter_checks import unknown_hyperparameters
from kac_gym.agents.api.parameter_checks import parameter_problems
from kac_gym.agents.api.serialization import CorruptModelError, open_agent_zip, write_agent_zip

__all__ = ["agent_from_data", "load_agent", "register_agent_class", "renamed_format1", "save_agent",
           "set_agent_parameters", "stored_name"]


def set_agent_parameters(agent, load_path_or_dict, exact_match: bool) -> None:
    """:meth:`BaseAgent.set_parameters <kac_gym.agents.api.base_agent.BaseAgent.set_parameters>`."""
    if isinstance(load_path_or_dict, Mapping):
        params = dict(load_path_or_dict)
        if "z" in params and "p_diag" not in params:  # a dict of an earlier version (format 1)
            params = renamed_format1(agent, params)
    else:  # a saved model: loaded (and checked) as load() does
        params = load_agent(None, load_path_or_dict).get_parameters()
    current = agent._arrays()
    unknown = sorted(set(params) - set(current))
    if unknown:
        raise ValueError(f"unknown parameter(s) {unknown}; {type(agent).__name__} has {sorted(current)}")
    missing = sorted(set(current) - set(params))
    if exact_match and missing:
        raise ValueError(f"missing parameter(s) {missing} (pass exact_match=False to set a subset)")
    checked = {}
    for name, value in params.items():
        array = np.asarray(value)
        if array.dtype.kind not in "fiu":
            raise ValueError(f"parameter {name!r} must hold real numbers, got dtype {array.dtype}")
        if array.shape != current[name].shape:
            raise ValueError(f"parameter {name!r} has shape {array.shape}, expected {current[name].shape}")
        checked[name] = array
    after = {**current, **{name: np.asarray(a, dtype=current[name].dtype) for name, a in checked.items()}}
    for name, problem in parameter_problems(agent.critic_kind, after):
        raise ValueError(f"parameter {name!r} {problem}; nothing was changed (load() refuses it too)")
    for name, array in checked.items():
        current[name][...] = array


def renamed_format1(agent, params: dict) -> dict:
    """A parameter dict of format 1 (``z``, see :func:`stored_name`) with today's names."""
    kind = CriticKind(agent.critic_kind)
    params = dict(params)
    z = params.pop("z")
    if kind.diagonal_covariance:
        params["p_diag"] = z
    else:
        params["p_diag"] = agent.p_diag.copy()  # the placeholder
        if kind.has_trace and kind != CriticKind.KALMAN_LAMBDA:
            params["trace"] = z
    return params


def save_agent(agent, path):
    """:meth:`BaseAgent.save <kac_gym.agents.api.base_agent.BaseAgent.save>`."""
    from kac_gym.version import __version__

    data = {
        "class": type(agent).__name__,
        "package_version": __version__,
        "hyperparameters": agent.hyperparameters,
        "observation_space": space_to_json(agent.observation_space),
        "action_space": space_to_json(agent.action_space),
        "num_timesteps": int(agent.num_timesteps),
        "episode_num": int(agent._episode_num),
        "seed": agent.seed,
        "rng_state": agent.rng.bit_generator.state,
    }
    return write_agent_zip(path, data, agent._arrays())


def load_agent(cls, path, env=None):
    """:meth:`BaseAgent.load <kac_gym.agents.api.base_agent.BaseAgent.load>`; ``cls`` None: any agent class."""
    with open_agent_zip(path) as model:
        agent = agent_from_data(cls, model)
        for key, current in agent._arrays().items():
            name = stored_name(model, agent, key)
            if name is not None:
                model.read_into(name, current)
        for name, problem in parameter_problems(agent.critic_kind, agent._arrays()):
            raise model.error(f"arrays/{stored_name(model, agent, name) or name}.npy", problem)
    if env is not None:
        agent.set_env(env)
    return agent


#: class name -> class, filled by the subclasses (for load)
_AGENT_CLASSES: dict[str, type] = {}


def register_agent_class(cls):
    """Class decorator: make ``cls`` loadable by name."""
    _AGENT_CLASSES[cls.__name__] = cls
    return cls


def stored_name(model, agent, key: str) -> str | None:
    """The member holding the agent's array ``key`` in a model file, or None (then it stays zero).

    Format 1 files (before the rename) hold ``z``: diag(P) for the diagonal
    kinds, the eligibility trace for RLS-TD / TD / residual TD (KAC(lambda)
    kept its trace in ``trace``); files from before the generic preset have
    no ``trace`` / ``stats``.
    """
    if model.data.get("format_version") != 1:
        return key
    kind = CriticKind(agent.critic_kind)
    if key == "p_diag":
        return "z" if kind.diagonal_covariance else None
    if key == "trace" and kind.has_trace and kind not in (CriticKind.KALMAN_LAMBDA,
                                                           CriticKind.DIAGONAL_KALMAN_LAMBDA):
        return "z"
    if key in ("trace", "stats") and key not in model.array_names:
        return None
    return key


def agent_from_data(cls, model):
    """The agent described by a model file's data.json (arrays still to be read), or CorruptModelError.

    Every hyperparameter goes through the constructor's validation (and its
    caps) before anything is allocated.
    """
    data = model.data
    name = data.get("class")
    target = _AGENT_CLASSES.get(name) if isinstance(name, str) else None
    if target is None or (cls is not None and not issubclass(target, cls)):
        raise model.error("data.json", f"holds a {name!r}, not a {getattr(cls, '__name__', 'kac_gym agent')}")
    try:
        obs_space = space_from_json(data["observation_space"])
        act_space = space_from_json(data["action_space"])
        if not isinstance(data["hyperparameters"], dict):
            raise TypeError("hyperparameters must be an object")
        unknown = unknown_hyperparameters(target, data["hyperparameters"])
        if unknown:
            raise ValueError(f"unknown hyperparameter(s) {unknown} for {target.__name__}")
        agent = target.__new__(target)
        agent._setup(obs_space, act_space, data["hyperparameters"], None, 0,
                     before_allocation=lambda a: check_declared_weights(model, a))
        agent.rng.bit_generator.state = data["rng_state"]
        seed = data.get("seed")
        agent.seed = None if seed is None else check_int("seed", seed, minimum=0)
        agent.num_timesteps = check_int("num_timesteps", data["num_timesteps"], 0, MAX_TIMESTEPS)
        agent._episode_num = check_int("episode_num", data.get("episode_num", 0), 0, MAX_TIMESTEPS)
    except CorruptModelError:  # an array the file lacks (check_declared_weights): already names its member
        raise
    except (KeyError, TypeError, AttributeError, ValueError, OverflowError, IndexError,
            RecursionError) as exc:
        raise model.error("data.json", f"has a missing or malformed field: {exc!r}") from None
    return agent


#: weight arrays of at least this many bytes are checked against the file's declared sizes before allocation
CHECKED_BYTES = 2**20


def check_declared_weights(model, agent) -> None:
    """Refuse a file whose ``w`` / ``v`` / ``P`` are smaller than the agent it declares, before that agent is allocated.

    Called by ``_setup`` once the hyperparameters passed their checks and
    caps and the CMACs are built, before the weights are allocated: the
    sizes the agent needs (``w``: D x N_a, ``v``: N_c, and for a full-P
    critic ``P``: N_c x N_c) against the sizes the zip directory declares,
    so a small file that declares a large agent costs nothing. Arrays below
    :data:`CHECKED_BYTES` are left to the header checks of ``read_into``
    (which name a wrong dtype or shape).
    """
    n_critic = agent.critic_cmac.num_cells
    needed = [("w", math.prod(agent._actor_shape())), ("v", n_critic)]
    if CriticKind(agent.critic_kind).full_covariance:
        needed.append(("P", n_critic * n_critic))
    for name, count in needed:
        if 8 * count < CHECKED_BYTES:
            continue
        size = model.declared_size(name)
        if size is None:
            raise model.error(f"arrays/{name}.npy", "is missing")
        if size < 8 * count:
            raise model.error(f"arrays/{name}.npy", f"declares {size} bytes, fewer than the {8 * count} "
                                                    f"of the {count} float64 weights its hyperparameters need")


def space_to_json(space) -> dict:
    """A Box's bounds, shape and dtype, or ``{"type": "Discrete", "n", "start"}``."""
    if isinstance(space, gym.spaces.Discrete):
        return {"type": "Discrete", "n": int(space.n), "start": int(space.start)}
    return {"low": space.low.tolist(), "high": space.high.tolist(),
            "shape": list(space.shape), "dtype": str(space.dtype)}


def space_from_json(data: dict):
    """A 1-D float Box (or a Discrete) from its JSON form (any other dtype or shape is refused)."""
    if "type" in data:
        if data["type"] != "Discrete":
            raise ValueError(f"space type must be 'Discrete' (or absent: a Box), got {data['type']!r}")
        from kac_gym.agents.limits import MAX_DISCRETE_ACTIONS, MIN_DISCRETE_ACTIONS

        n = check_int("Discrete n", data["n"], MIN_DISCRETE_ACTIONS, MAX_DISCRETE_ACTIONS)
        start = data["start"]
        if isinstance(start, bool) or not isinstance(start, int) or abs(start) > 2**62:
            raise ValueError(f"Discrete start must be an integer, got {start!r}")
        return gym.spaces.Discrete(n, start=start)
    if data["dtype"] not in ("float32", "float64"):
        raise ValueError(f"space dtype must be float32 or float64, got {data['dtype']!r}")
    shape = data["shape"]
    if not (isinstance(shape, list) and len(shape) == 1):
        raise ValueError(f"space shape must be [n], got {shape!r}")
    check_int("space size", shape[0], maximum=MAX_OBS_DIM)
    dtype = np.dtype(data["dtype"])
    low = np.asarray(data["low"], dtype=dtype).reshape(shape)
    high = np.asarray(data["high"], dtype=dtype).reshape(shape)
    if np.isnan(low).any() or np.isnan(high).any() or not np.all(low <= high):
        raise ValueError("space bounds must satisfy low <= high")
    return gym.spaces.Box(low, high, dtype=dtype)
