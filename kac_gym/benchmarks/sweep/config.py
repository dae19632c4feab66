"""The TOML file of ``kac-bench sweep``: a protocol and a grid of settings.

Schema (every key is checked; an unknown one is an error that names it)::

    protocol = "cartpole"        # "cartpole" (Table II) or "acrobot" (Table III); required
    description = "..."          # optional, copied to config.json
    algos = ["kac", "fast-ahc", "ac"]   # optional, default: the paper's three, in table order
    runs = 100                   # cartpole: runs per cell; acrobot: seeds per cell
    max_trials = 2000            # cartpole only (default 2000)
    success_steps = 12000        # cartpole only (default 12000)
    trials = 1000                # acrobot only (default 1000)
    max_steps = 300              # acrobot only (default 300)

    [fixed]                      # settings of every point
    agent.hashing = "hash"

    [pinned]                     # defaults the sweep depends on, stated (see below)
    env.max_torque = 2.5

    [grid]                       # the cartesian product of these lists
    agent.actor_cells = [80, 1024]
    kac.beta = [0.04, 25.0]

    [[point]]                    # explicit points (each crossed with the grid)
    name = "+-0.7"               # optional label, the "point" column
    agent.obs_low = [-2.4, -0.7, -0.0873, -0.7]
    agent.obs_high = [2.4, 0.7, 0.0873, 0.7]

A *setting* is ``NAMESPACE.KEY``:

- ``agent.KEY``: an agent keyword argument of every algorithm in ``algos``
  (it must be accepted by all of them; the no-learning controls take the ones
  they accept and ignore the rest: ``random`` takes none, ``frozen`` all of
  KAC's but its step sizes, ``lam``, ``covariance`` and ``process_noise``);
- ``kac.KEY`` / ``fast-ahc.KEY`` / ``ac.KEY``: of that algorithm only;
- ``env.KEY``: an env constructor argument (``friction``, ``goal``, ...);
- ``reset.low`` / ``reset.high``: the bounds of the uniform start state
  (two numbers, for every state variable), applied to every trial
  (:func:`check_bounds`).

Points = grid product x explicit points (either may be absent, not both);
later values override earlier ones (pinned < fixed < grid < point).

``[pinned]`` holds the settings a sweep depends on without varying them, at
the values it ran with: the env's physics and the agents' preset. They apply
to every cell as ``[fixed]`` does, so a later change of a default can not
change what the file's command regenerates, but they are not part of a
cell's id (its hash), so a folder recorded before its file stated them still
resumes; ``cell.json`` lists them. ``tests/test_sweep_pins.py`` checks that
every committed sweep file pins what its protocol needs
(:data:`REQUIRED_PINS`).

Caps, checked before anything is parsed or expanded (a usage error each):
the file is at most ``MAX_SWEEP_FILE_BYTES`` (1 MiB), its arrays and inline
tables nest at most ``MAX_TOML_DEPTH`` (16) deep, and the number of points
(the product of the grid's list lengths times the number of ``[[point]]``
tables) is at most ``MAX_SWEEP_POINTS`` (10,000): three 1,000-value lists
(10^9 points) are refused at once instead of being expanded.
"""

from __future__ import annotations

import hashlib
import inspect
import itertools
import json
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from kac_gym.benchmarks.option_checks import UsageError
from kac_gym.benchmarks.execution import accepted_agent_keys

PROTOCOLS = {
    "cartpole": {"runs": 100, "max_trials": 2000, "success_steps": 12000},
    "acrobot": {"runs": 10, "trials": 1000, "max_steps": 300},
}
#: a sweep file without ``algos``: the paper's three agents, in table order
DEFAULT_ALGOS = ("kac", "fast-ahc", "ac")

TOP_KEYS = {"protocol", "description", "algos", "pinned", "fixed", "grid", "point"}
#: the settings every committed sweep file of a protocol states (in [pinned], [fixed], [grid]
#: or its points): the env's physical choices and the agents' preset
REQUIRED_PINS = {
    "cartpole": ("env.force_mag", "agent.preset", "agent.action_scale", "agent.sigma_reading"),
    "acrobot": ("env.integrator", "env.max_torque", "env.goal", "agent.preset",
                "agent.sigma_reading"),
}
RESET_KEYS = ("low", "high")
#: largest sweep file read
MAX_SWEEP_FILE_BYTES = 2**20
#: deepest nesting of arrays / inline tables in a sweep file (tomllib recurses per level)
MAX_TOML_DEPTH = 16
#: most points of a sweep (grid product x explicit points)
MAX_SWEEP_POINTS = 10_000


@dataclass(frozen=True)
class Point:
    """One grid point: its label and settings (flat ``NAMESPACE.KEY`` -> value)."""

    index: int
    name: str
    settings: dict


@dataclass(frozen=True)
class Cell:
    """One algorithm at one point, as it runs: the effective keyword arguments.

    Cells with equal ``agent_kwargs`` / ``env_kwargs`` / ``reset`` are run once
    and shared by the points that contain them.
    """

    algo: str
    agent_kwargs: dict
    env_kwargs: dict
    reset: dict
    pinned: frozenset = frozenset()   # "agent.NAME" / "env.NAME" of the settings from [pinned]

    @property
    def key(self) -> str:
        """Stable id of the cell: algorithm plus a hash of its settings ([pinned] ones excluded)."""
        agent = {k: v for k, v in self.agent_kwargs.items() if f"agent.{k}" not in self.pinned}
        env = {k: v for k, v in self.env_kwargs.items() if f"env.{k}" not in self.pinned}
        text = json.dumps({"agent": agent, "env": env, "reset": self.reset}, sort_keys=True)
        return f"{self.algo}-{hashlib.sha1(text.encode()).hexdigest()[:10]}"


@dataclass
class SweepConfig:
    """A validated sweep file."""

    path: str
    protocol: str
    description: str
    algos: list[str]
    params: dict                           # runs + the protocol's budget options
    points: list[Point]
    swept: list[str] = field(default_factory=list)   # settings that vary across points
    pinned: dict = field(default_factory=dict)       # [pinned]: NAMESPACE.KEY -> value

    @property
    def runs(self) -> int:
        return self.params["runs"]

    def cell(self, point: Point, algo: str) -> Cell:
        """The cell of ``algo`` at ``point``."""
        agent, env, reset = {}, {}, {}
        pinned = set()  # "agent.NAME" / "env.NAME" whose value comes from [pinned]
        for key, value in [*self.pinned.items(), *point.settings.items()]:
            space, _, name = key.partition(".")
            if space == "agent" or space == algo:
                agent[name] = value
                target = f"agent.{name}"
            elif space == "env":
                env[name] = value
                target = f"env.{name}"
            elif space == "reset":
                reset[name] = value
                continue
            else:
                continue
            if key in self.pinned and key not in point.settings:
                pinned.add(target)
            else:
                pinned.discard(target)
        if algo in _control_names():  # a control ignores the agent settings it does not take
            accepted = accepted_agent_keys(algo)
            agent = {k: v for k, v in agent.items() if k in accepted}
            pinned = {k for k in pinned if not k.startswith("agent.") or k[len("agent."):] in accepted}
        return Cell(algo, agent, env, reset, frozenset(pinned))

    def protocol_record(self, seed: int) -> dict:
        """What decides the results, for config.json (``points`` may only grow on resume)."""
        record = {"command": "sweep", "protocol": self.protocol, **self.params, "seed": seed,
                  "algos": self.algos,
                  "points": [{"name": p.name, "settings": p.settings} for p in self.points]}
        if self.pinned:
            record["pinned"] = dict(self.pinned)
        return record


def _flatten(table: dict, where: str) -> dict:
    """``{"agent": {"alpha": [..]}}`` -> ``{"agent.alpha": [..]}`` (one level of namespace)."""
    flat = {}
    for space, body in table.items():
        if not isinstance(body, dict):
            raise UsageError(f"{where}: {space!r} is not NAMESPACE.KEY; write e.g. "
                             f"agent.{space} = ..., kac.{space} = ... or env.{space} = ...")
        for name, value in body.items():
            if isinstance(value, dict):
                raise UsageError(f"{where}: {space}.{name} is a table; settings are "
                                 "NAMESPACE.KEY = value")
            flat[f"{space}.{name}"] = value
    return flat


def _control_names() -> set[str]:
    from kac_gym.agents import CONTROLS

    return set(CONTROLS)


def _accepted_env_keys(protocol: str) -> set[str]:
    from kac_gym.envs import KACAcrobotEnv, KACCartPoleEnv

    cls = KACCartPoleEnv if protocol == "cartpole" else KACAcrobotEnv
    return set(inspect.signature(cls.__init__).parameters) - {"self", "render_mode"}


def _check_setting(key: str, where: str, protocol: str, algos: list[str], all_algos) -> None:
    """``key`` names something that exists."""
    space, _, name = key.partition(".")
    if space == "agent":  # the controls take the agent settings they accept and ignore the rest
        refusing = [a for a in algos if name not in accepted_agent_keys(a)]
        if len(refusing) < len(algos):  # the controls ignore what they do not take
            refusing = [a for a in refusing if a not in _control_names()]
        if refusing:
            takers = [a for a in algos if a not in refusing]
            hint = (f"; it is an argument of {', '.join(takers)} only: write "
                    + " / ".join(f"{a}.{name}" for a in takers)) if takers else ""
            raise UsageError(f"{where}: unknown agent argument {key!r} for "
                             f"{', '.join(refusing)}{hint}")
    elif space in all_algos:
        if space not in algos:
            raise UsageError(f"{where}: {key!r} names algorithm {space!r}, which is not in algos")
        if name not in accepted_agent_keys(space):
            raise UsageError(f"{where}: unknown argument {name!r} of {space} in {key!r}; "
                             f"accepted: {', '.join(sorted(accepted_agent_keys(space)))}")
    elif space == "env":
        known = _accepted_env_keys(protocol)
        if name not in known:
            raise UsageError(f"{where}: unknown env argument {key!r} for the {protocol} env; "
                             f"accepted: {', '.join(sorted(known))}")
    elif space == "reset":
        if name not in RESET_KEYS:
            raise UsageError(f"{where}: unknown key {key!r}; use reset.low and reset.high")
    else:
        raise UsageError(f"{where}: unknown setting namespace {space!r} in {key!r}; use agent, "
                         f"env, reset or an algorithm ({', '.join(all_algos)})")


def _check_reset_value(key: str, value, where: str) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise UsageError(f"{where}: {key} must be a finite number (the same bound for every "
                         f"state variable, as the envs' reset options), got {value!r}")


def _int_option(raw: dict, key: str, default: int) -> int:
    from kac_gym.benchmarks.option_checks import OPTION_CAPS

    value = raw.get(key, default)
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise UsageError(f"{key} must be an integer >= 1 (got {value!r})")
    cap = OPTION_CAPS.get(key)
    if cap is not None and value > cap:
        raise UsageError(f"{key} must be <= {cap} (got {value!r})")
    return value


def _read_toml(path: str) -> dict:
    """The parsed sweep file, within the size and nesting caps (``UsageError`` otherwise)."""
    from kac_gym.benchmarks.bounded_read import FileRefused, read_bytes

    try:
        data = read_bytes(path, MAX_SWEEP_FILE_BYTES, "sweep file")
    except FileRefused as exc:
        raise UsageError(str(exc)) from None
    except OSError as exc:
        raise UsageError(f"cannot read sweep file {path!r} ({exc.strerror or exc})") from exc
    if len(data) > MAX_SWEEP_FILE_BYTES:
        raise UsageError(f"{path} is larger than the cap of {MAX_SWEEP_FILE_BYTES} bytes of a sweep file")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise UsageError(f"{path} is not UTF-8 text: {exc}") from exc
    depth = toml_nesting_depth(text)
    if depth > MAX_TOML_DEPTH:
        raise UsageError(f"{path} nests arrays or inline tables {depth} deep, more than the cap of "
                         f"{MAX_TOML_DEPTH}")
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise UsageError(f"{path} is not valid TOML: {exc}") from exc
    except RecursionError:  # not reached within MAX_TOML_DEPTH; kept as a last guard
        raise UsageError(f"{path} nests values too deeply") from None


def toml_nesting_depth(text: str) -> int:
    """Deepest nesting of ``[`` / ``{`` outside strings and comments in TOML ``text``.

    A linear scan that knows TOML's four string forms (basic ``"..."`` with
    backslash escapes, literal ``'...'``, and their triple-quoted multi-line
    forms) and ``#`` comments. Table headers count too (``[[point]]`` is 2).
    Unbalanced text is left to the parser to report.
    """
    depth = deepest = 0
    i, n = 0, len(text)
    while i < n:
        c = text[i]
        if c in "\"'":
            quote = text[i:i + 3] if text[i:i + 3] in ('"""', "'''") else c
            i += len(quote)
            while i < n and not text.startswith(quote, i):
                if quote[0] == '"' and text[i] == "\\":
                    i += 1  # skip the escaped character
                elif len(quote) == 1 and text[i] == "\n":
                    break  # an unterminated one-line string: the parser reports it
                i += 1
            i += len(quote)
            continue
        if c == "#":
            end = text.find("\n", i)
            i = n if end < 0 else end
            continue
        if c in "[{":
            depth += 1
            deepest = max(deepest, depth)
        elif c in "]}":
            depth = max(0, depth - 1)
        i += 1
    return deepest


def load_sweep(path: str) -> SweepConfig:
    """Read and validate a sweep file (structure only; values are probed later)."""
    from kac_gym.agents import ALGOS, CONTROLS

    raw = _read_toml(path)
    protocol = raw.get("protocol")
    if protocol not in PROTOCOLS:
        raise UsageError(f"{path}: unknown protocol {protocol!r}; choose from "
                         + ", ".join(PROTOCOLS))
    defaults = PROTOCOLS[protocol]
    unknown = sorted(set(raw) - TOP_KEYS - set(defaults))
    if unknown:
        allowed = sorted(TOP_KEYS | set(defaults))
        raise UsageError(f"{path}: unknown key(s) {', '.join(unknown)} for protocol {protocol!r}; "
                         f"allowed: {', '.join(allowed)}")
    params = {key: _int_option(raw, key, default) for key, default in defaults.items()}
    all_algos = list(ALGOS) + list(CONTROLS)
    algos = raw.get("algos", list(DEFAULT_ALGOS))
    if (not isinstance(algos, list) or not algos
            or not all(isinstance(a, str) for a in algos)):
        raise UsageError(f"{path}: algos must be a non-empty list of names from "
                         + ", ".join(all_algos))
    bad = [a for a in algos if a not in all_algos]
    if bad:
        raise UsageError(f"{path}: unknown algorithm(s) {', '.join(bad)}; choose from "
                         + ", ".join(all_algos))
    if len(set(algos)) != len(algos):
        raise UsageError(f"{path}: algos lists an algorithm twice")

    for table in ("pinned", "fixed", "grid"):
        if not isinstance(raw.get(table, {}), dict):
            raise UsageError(f"{path}: [{table}] must be a table")
    pinned = _flatten(raw.get("pinned", {}), f"{path} [pinned]")
    fixed = _flatten(raw.get("fixed", {}), f"{path} [fixed]")
    grid = _flatten(raw.get("grid", {}), f"{path} [grid]")
    explicit = raw.get("point", [])
    if not isinstance(explicit, list) or not all(isinstance(p, dict) for p in explicit):
        raise UsageError(f"{path}: point must be an array of tables ([[point]])")
    for key, values in grid.items():
        if not isinstance(values, list) or not values:
            raise UsageError(f"{path} [grid]: {key} must be a non-empty list of values "
                             f"(got {values!r})")
    if not grid and not explicit:
        raise UsageError(f"{path}: empty grid: give a [grid] table of lists or [[point]] tables")
    n_points = math.prod(len(values) for values in grid.values()) * max(1, len(explicit))
    if n_points > MAX_SWEEP_POINTS:
        sizes = " x ".join([*(str(len(v)) for v in grid.values()), *([str(len(explicit))] if explicit else [])])
        raise UsageError(f"{path}: {sizes} = {n_points} points, more than the cap of {MAX_SWEEP_POINTS}; "
                         f"split the sweep into several files")
    point_tables = []
    for i, table in enumerate(explicit or [{}]):
        where = f"{path} [[point]] #{i + 1}"
        name = table.get("name", "")
        if not isinstance(name, str):
            raise UsageError(f"{where}: name must be a string")
        point_tables.append((name, _flatten({k: v for k, v in table.items() if k != "name"},
                                            where), where))
    checks = [(k, v, f"{path} [pinned]") for k, v in pinned.items()]
    checks += [(k, v, f"{path} [fixed]") for k, v in fixed.items()]
    checks += [(k, v, f"{path} [grid]") for k, vs in grid.items() for v in vs]
    checks += [(k, v, where) for _, t, where in point_tables for k, v in t.items()]
    for key, value, where in checks:
        _check_setting(key, where, protocol, algos, all_algos)
        if key.startswith("reset."):
            _check_reset_value(key, value, where)

    points = []
    keys = list(grid)
    for combo in itertools.product(*(grid[k] for k in keys)):
        for name, table, _ in point_tables:
            settings = {**fixed, **dict(zip(keys, combo)), **table}
            points.append(Point(len(points), name, settings))
    seen = {}
    for p in points:
        text = json.dumps(p.settings, sort_keys=True)
        if text in seen:
            raise UsageError(f"{path}: points #{seen[text] + 1} and #{p.index + 1} have the "
                             f"same settings {text}")
        seen[text] = p.index
    all_keys = list(dict.fromkeys(k for p in points for k in p.settings))
    swept = [k for k in all_keys
             if len({json.dumps(p.settings.get(k), sort_keys=True) for p in points}) > 1]
    description = raw.get("description", "")
    if not isinstance(description, str):
        raise UsageError(f"{path}: description must be a string")
    return SweepConfig(path=str(path), protocol=protocol, description=description, algos=algos,
                       params=params, points=points, swept=swept, pinned=pinned)


# ----------------------------------------------------------------------------- start states
#
# The paper starts the cart-pole "randomly initialized between [0, 0.5]"
# (impossible literally: 0.5 rad is outside +-5 deg); the env default is
# Gymnasium's uniform(-0.05, 0.05) per variable. A sweep cell with
# ``reset.low`` / ``reset.high`` passes them to
# ``BaseAgent.learn_trials(reset_options={"low": l, "high": h})``, which
# starts every trial from uniform(l, h) per variable, as
# ``env.reset(options=...)`` does.

def check_bounds(reset: dict) -> None:
    """Both bounds given, low <= high (raises ValueError)."""
    if set(reset) != {"low", "high"}:
        raise ValueError("a start state needs both reset.low and reset.high")
    if not reset["low"] <= reset["high"]:
        raise ValueError(f"reset.low must be <= reset.high, got {reset['low']} and {reset['high']}")
