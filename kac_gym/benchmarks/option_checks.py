"""Checks of command-line input, done in the parent before any run starts.

Every failure raises :class:`UsageError` (exit code 2, an argparse-style
message that says what to do, no traceback). :func:`check_table` is all the
checking of a table command (``cartpole``, ``acrobot``, ``sb3``, ``gym``): the
protocol's counts, ``--algos``, ``--seed``, the backend, ``--agent-arg`` /
``--env-arg``, the SB3 extra and hyperparameter file, ``--out`` (writable,
then locked for the whole command), and one probe build of every agent.
"""

import argparse
import importlib.util
import ipaddress
import json
import math
import re
import socket
import tempfile
from dataclasses import dataclass
from pathlib import Path

from kac_gym.agents.limits import MAX_STEPS, MAX_TIMESTEPS, MAX_TRIALS


class UsageError(Exception):
    """Bad input found before any work; the message says what to do."""


#: largest accepted value of each integer option (the agents' own caps: kac_gym.agents.limits);
#: every integer option of every command is here (tests/test_cli_caps.py checks it), except
#: --seed (MAX_SEED)
OPTION_CAPS = {
    "runs": 10**6, "seeds": 10**6, "trials": MAX_TRIALS, "max_trials": MAX_TRIALS,
    "success_steps": MAX_STEPS, "max_steps": MAX_STEPS, "budget": MAX_TIMESTEPS,
    "workers": 1024, "compiled_steps": MAX_TIMESTEPS, "gym_steps": MAX_TIMESTEPS,
    "sb3_steps": MAX_TIMESTEPS, "numpy_steps": MAX_TIMESTEPS, "repeat": 1000,
    "eval_every": MAX_TIMESTEPS, "eval_episodes": 10_000, "off_policy_runs": 10**6,
    "steps": 100_000,  # energy: 0.2 s steps of one unforced trial (5.6 h simulated)
    "at_steps": MAX_TIMESTEPS, "resamples": 1_000_000,  # aggregate
    "startup_trials": MAX_TRIALS, "selection_seeds": 1000,  # tune (MAX_SEEDS_PER_STUDY)
    "episodes": 10_000, "max_episode_steps": MAX_STEPS,  # play
}
#: the closed range of each float option (finite; NaN and infinities are refused)
FLOAT_RANGES = {
    "target": (-1e15, 1e15),  # gym: an evaluation return
    "theta1": (-math.pi, math.pi),  # energy: a start angle, rad
}
#: --seed is in [0, MAX_SEED]
MAX_SEED = 2**63 - 1
#: seconds to wait for a Ray cluster given by --address to answer
RAY_CONNECT_TIMEOUT_S = 5.0


def parse_algos(text: str, known: list[str]) -> list[str]:
    """Comma-separated algorithm names, checked against ``known``, order kept."""
    algos = [a.strip().lower() for a in text.split(",") if a.strip()]
    if not algos:
        raise UsageError("--algos is empty; choose from " + ", ".join(known))
    unknown = [a for a in algos if a not in known]
    if unknown:
        raise UsageError(f"unknown algorithm(s) {', '.join(unknown)}; choose from "
                         + ", ".join(known))
    if len(set(algos)) != len(algos):
        raise UsageError("--algos lists an algorithm twice")
    return algos


def require_positive(**values: int) -> None:
    """Each named value must be >= 1 and at most its cap in ``OPTION_CAPS``."""
    for name, value in values.items():
        require_range(name, value, 1)


def require_range(name: str, value: int, low: int) -> None:
    """``low <= value <= OPTION_CAPS[name]`` (no cap if the name has none)."""
    option = f"--{name.replace('_', '-')}"
    if value is None or value < low:
        raise UsageError(f"{option} must be >= {low} (got {value})")
    cap = OPTION_CAPS.get(name)
    if cap is not None and value > cap:
        raise UsageError(f"{option} must be <= {cap} (got {value})")


def float_option(name: str):
    """An argparse ``type`` for the float option ``name``: finite and within ``FLOAT_RANGES[name]``.

    A bad value is argparse's usage error (exit 2), e.g. ``argument --target: must be a finite
    number in [-1e+15, 1e+15], got 'nan'``.
    """
    low, high = FLOAT_RANGES[name]

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            value = math.nan
        if not (math.isfinite(value) and low <= value <= high):
            raise argparse.ArgumentTypeError(f"must be a finite number in [{low:.6g}, {high:.6g}], "
                                             f"got {text!r}")
        return value

    parse.__name__ = f"{name} value"
    return parse


def check_seed(seed: int) -> None:
    """--seed is in [0, MAX_SEED] (SeedSequence needs a non-negative integer)."""
    if not 0 <= seed <= MAX_SEED:
        raise UsageError(f"--seed must be in [0, {MAX_SEED}] (got {seed})")


def parse_key_values(items: list[str] | None, option: str, algos: list[str] | None = None) -> dict:
    """``KEY=VALUE`` items (values JSON-parsed, else kept as text) into a dict.

    With ``algos``, a key may be prefixed ``ALGO:KEY`` to apply to one
    algorithm only; the result is then ``{"*": {...}, algo: {...}}``.
    """
    result: dict = {"*": {}} if algos is not None else {}
    for item in items or []:
        key, sep, raw = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise UsageError(f"{option} expects KEY=VALUE (got {item!r})")
        try:
            value = json.loads(raw)
        except (json.JSONDecodeError, RecursionError):
            value = raw
        except ValueError as exc:  # an integer of more than 4300 digits
            raise UsageError(f"{option} {key}: {exc}") from None
        if algos is None:
            result[key] = value
            continue
        algo, colon, name = key.rpartition(":")
        if colon and algo not in algos:
            raise UsageError(f"{option} {item!r} names algorithm {algo!r}, which is not in --algos")
        result.setdefault(algo or "*", {})[name] = value
    return result


def prepare_out_dir(path: str, cleanup=None) -> Path:
    """Create ``--out`` if needed, check that it is writable and lock it.

    ``cleanup`` (a ``contextlib.ExitStack``, the command's) holds the
    folder's exclusive lock (:func:`kac_gym.benchmarks.store.locked_out_dir`) until the
    command ends; a folder locked by another process is a ``UsageError``.
    """
    from kac_gym.benchmarks.store import FolderLocked, locked_out_dir

    if not str(path).strip():
        raise UsageError("--out is empty; give an output folder (an empty path would write into "
                         "the current directory)")
    out = Path(path)
    _create_writable(out, f"--out {path!r}")
    if cleanup is not None:
        try:
            cleanup.enter_context(locked_out_dir(out))
        except FolderLocked as exc:
            raise UsageError(str(exc)) from None
    return out


def require_module(module: str, extra: str, what: str) -> None:
    """Fail if ``module`` is not importable, naming the extra to install."""
    if importlib.util.find_spec(module) is None:
        raise UsageError(f"{what} needs {module}, which is not installed; "
                         f'run: pip install "kac-gym[{extra}]"')


def check_backend(backend: str, workers: int, address: str | None = None) -> None:
    """The backend is usable with this many workers; ``--address`` is valid and answers."""
    require_positive(workers=workers)
    if address is not None and backend != "ray":
        raise UsageError("--address needs --backend ray")
    if backend == "ray":
        require_module("ray", "ray", "--backend ray")
        if address is not None:
            check_ray_address(address)


_HOSTNAME = re.compile(r"^(?=.{1,253}$)[A-Za-z0-9]([A-Za-z0-9-]{0,62})(\.[A-Za-z0-9]([A-Za-z0-9-]{0,62}))*$")


def check_ray_address(address: str) -> None:
    """``--address`` is ``auto`` or ``[ray://]HOST:PORT`` and something listens there.

    HOST is an IP address or a host name, PORT in 1..65535; the TCP connect
    is tried with a timeout of ``RAY_CONNECT_TIMEOUT_S`` seconds, so a wrong
    address is a usage error, not a hang inside Ray.
    """
    if address == "auto":
        return
    rest = address[len("ray://"):] if address.startswith("ray://") else address
    host, colon, port_text = rest.rpartition(":")
    host = host[1:-1] if host.startswith("[") and host.endswith("]") else host
    valid_host = False
    if host:
        try:
            ipaddress.ip_address(host)
            valid_host = True
        except ValueError:
            valid_host = bool(_HOSTNAME.match(host))
    if not (colon and valid_host and port_text.isdigit() and 1 <= int(port_text) <= 65535):
        raise UsageError(f"--address must be 'auto' or [ray://]HOST:PORT with PORT in 1..65535 "
                         f"(got {address!r})")
    try:
        with socket.create_connection((host, int(port_text)), timeout=RAY_CONNECT_TIMEOUT_S):
            pass
    except OSError as exc:
        raise UsageError(f"--address {address!r}: no Ray cluster answers there "
                         f"({exc.strerror or exc}); start one with 'ray start --head' or "
                         f"leave --address out for a local one") from exc


def probe_env_step(env) -> None:
    """One step of a reset env at the middle of its action space: finite observation and reward.

    An env argument of the wrong type or value (``--env-arg g=nan``: the text
    ``"nan"``, or NaN from JSON ``NaN``) often shows only when the dynamics
    run, as a ``TypeError`` or a NaN observation, inside a worker. Raises
    ``ValueError`` for a non-finite observation or reward.
    """
    import numpy as np

    space = env.action_space
    if hasattr(space, "low") and hasattr(space, "high"):
        action = ((space.low.astype(np.float64) + space.high) / 2).astype(space.dtype)
    else:
        space.seed(0)
        action = space.sample()
    try:
        obs, reward, *_ = env.step(action)
    except TypeError as exc:  # e.g. a text constant in the dynamics
        raise ValueError(f"the env's first step failed: {exc}") from exc
    obs = np.asarray(obs)
    if obs.dtype.kind in "fiu" and not np.isfinite(obs).all():
        raise ValueError(f"the env's first step returned a non-finite observation {obs.tolist()}")
    if not np.isfinite(float(reward)):
        raise ValueError(f"the env's first step returned a non-finite reward {reward!r}")


def probe_agents(algos: list[str], env_factory, agent_args: dict) -> None:
    """Build each agent once (seed 0) so bad hyperparameters fail before any run."""
    from kac_gym.agents import make_agent
    from kac_gym.benchmarks.execution import kwargs_for

    for algo in algos:
        try:
            env = env_factory()
            env.reset(seed=0)  # the env's constants are validated at reset
            probe_env_step(env)
        except (TypeError, ValueError, OverflowError, ArithmeticError) as exc:
            raise UsageError(f"bad --env-arg: {exc}") from exc
        try:
            make_agent(algo, env, seed=0, **kwargs_for(algo, agent_args))
        except (TypeError, ValueError, OverflowError) as exc:
            raise UsageError(f"bad --agent-arg for {algo}: {exc}") from exc
        finally:
            env.close()


# ----------------------------------------------------------------------------- a table command

@dataclass
class Request:
    """The checked input of a table command, as its protocol's ``plan`` receives it."""

    algos: list[str]
    agent_args: dict            # {"*": {...}, algo: {...}} (parse_key_values)
    env_args: dict
    out: Path                   # created, writable and locked
    sb3_algos: list[str]        # the SB3 algorithms among algos (in algos order)
    hyperparams: dict           # {sb3 algo: kwargs} from the hyperparameter file

    @property
    def our_algos(self) -> list[str]:
        """The kac_gym agents and controls among ``algos``."""
        return [a for a in self.algos if a not in self.sb3_algos]


def check_table(args, protocol) -> Request:
    """Every check of a table command; ``protocol`` is its module (``kac_gym.benchmarks.protocols``).

    Uses the protocol's ``counts(args)`` (options that must be >= 1),
    ``env_factory(args, env_args)`` (the env the agents are probed on; it may
    raise ``UsageError`` itself) and, if it has them, ``known_algos()``
    (default: the kac_gym agents and the no-learning controls) and
    ``hyperparams_env(args)`` (the SB3 hyperparameter section; default:
    None, no SB3 algorithms).
    """
    require_positive(**protocol.counts(args))
    algos = parse_algos(args.algos, _known_algos(protocol))
    check_seed(args.seed)
    check_backend(args.backend, args.workers, args.address)
    agent_args = parse_key_values(args.agent_arg, "--agent-arg", algos)
    env_args = parse_key_values(args.env_arg, "--env-arg")
    out = prepare_out_dir(args.out, getattr(args, "cleanup", None))
    env_factory = protocol.env_factory(args, env_args)
    sb3_env = protocol.hyperparams_env(args) if hasattr(protocol, "hyperparams_env") else None
    sb3_algos, hyperparams = _sb3_setup(sb3_env, getattr(args, "hyperparams", None), algos,
                                        agent_args)
    request = Request(algos=algos, agent_args=agent_args, env_args=env_args, out=out,
                      sb3_algos=sb3_algos, hyperparams=hyperparams)
    probe_agents(request.our_algos, env_factory, agent_args)
    return request


def _known_algos(protocol) -> list[str]:
    """The algorithm names ``--algos`` may use with ``protocol``."""
    if hasattr(protocol, "known_algos"):
        return protocol.known_algos()
    from kac_gym.agents import ALGOS, CONTROLS

    return [*ALGOS, *CONTROLS]


def _sb3_setup(env: str | None, path: str | None, algos: list[str],
               agent_args: dict) -> tuple[list[str], dict]:
    """The SB3 algorithms among ``algos`` and their hyperparameters for ``env``.

    Checks that torch and SB3 are installed, reads the hyperparameter file
    (``--hyperparams`` or the committed TOML) and refuses ``--agent-arg`` for
    SB3 algorithms.
    """
    if env is None:
        return [], {}
    from kac_gym.benchmarks.protocols.sb3_models import (SB3_ALGOS, HyperparamsError,
                                                         load_hyperparams)

    sb3_algos = [a for a in algos if a in SB3_ALGOS]
    if not sb3_algos:
        return sb3_algos, {}
    require_module("torch", "sb3", "SB3 algorithms (" + ", ".join(sb3_algos) + ")")
    require_module("stable_baselines3", "sb3", "SB3 algorithms (" + ", ".join(sb3_algos) + ")")
    try:
        hyperparams = load_hyperparams(env, sb3_algos, path)
    except HyperparamsError as exc:
        raise UsageError(str(exc)) from exc
    bad = sorted(set(agent_args) - {"*"} & set(sb3_algos))
    if bad:
        raise UsageError(f"--agent-arg applies to kac_gym agents only, not {bad}; "
                         "edit the hyperparameter file instead")
    return sb3_algos, hyperparams


def require_writable_folder(path, option: str) -> Path:
    """``path`` (the folder of ``option``) created if needed and checked writable, else ``UsageError``.

    A file in its place, a path under a file and a folder that can not be written (``/proc``, no
    write permission) are refused by name before any work, with a test file that is removed.
    """
    if not str(path).strip():
        raise UsageError(f"{option} is empty; give a folder")
    folder = Path(path)
    if folder.exists() and not folder.is_dir():
        raise UsageError(f"{option} {path}: not a folder")
    _create_writable(folder, f"{option} {path}")
    return folder


def _create_writable(folder: Path, named: str) -> None:
    """Create ``folder`` if needed and write (and remove) a test file in it, else a ``UsageError`` naming it."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=folder, prefix=".write-test-"):
            pass
    except OSError as exc:
        raise UsageError(f"cannot write to {named} ({exc.strerror or exc}); choose a writable folder") from None
