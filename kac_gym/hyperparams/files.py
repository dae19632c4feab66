"""The per-env hyperparameter files: format, reading (``tomllib``) and writing one entry.

One file per algorithm (:data:`AGENT_FILES`), in this folder, shipped as
package data. Each top-level table is one Gymnasium env id (quoted, as ids
hold ``-``); its keys are keyword arguments of the agent, plus two about the
entry itself (:data:`META_KEYS`), which the agent never sees::

    ["Pendulum-v1"]
    status = "tuned"        # "tuned": its values were chosen by a committed command
                            # (kac-bench tune or a committed ablation) on selection
                            # seeds; "ranges": observation ranges only, nothing tuned
    source = "kac-bench tune --env Pendulum-v1 --algo kac ..."   # the command(s)
    gamma = 0.95

A value is a bool, a number, a string or a list of numbers (``obs_low``,
``obs_high``). The agent checks the values as it checks keyword arguments
(:mod:`kac_gym.hyperparams.lookup` checks the keys); a file that is not
valid TOML, or an entry without ``status`` / ``source``, raises
:class:`HyperparamFileError` naming the file and the entry.

:func:`format_entry` writes TOML by hand (four value types, checked by a
``tomllib`` round trip) rather than with ``tomli-w``: it keeps the layout of
the committed files, which tomli-w does not write (quoted env ids, arrays
on one line like ``obs_low = [-0.4491, -0.4905]``, the comment lines above
the table), so the entry it prints pastes into ``kac.toml`` as the file
reads and a rerun of a committed ``kac-bench tune`` folder leaves its
``best.toml`` byte for byte (``tests/test_env_hyperparams.py``).
"""

from __future__ import annotations

import json
import math
import numbers
import tomllib
from functools import lru_cache
from pathlib import Path

#: agent class name -> its file (the first class of an agent's MRO that has one is used)
AGENT_FILES = {"KACAgent": "kac.toml", "KACFixedPointAgent": "kac_fp.toml", "FastAHCAgent": "fast_ahc.toml",
               "ACAgent": "ac.toml"}
#: benchmark algorithm name -> its file
ALGO_FILES = {"kac": "kac.toml", "kac-fp": "kac_fp.toml", "fast-ahc": "fast_ahc.toml", "ac": "ac.toml"}
#: keys about the entry, not passed to the agent
META_KEYS = ("status", "source")
STATUSES = ("tuned", "ranges")


class HyperparamFileError(ValueError):
    """A hyperparameter file is unreadable or holds a malformed entry."""


def file_path(name: str) -> Path:
    """The committed file ``name`` (e.g. ``"kac.toml"``) of this package."""
    return Path(__file__).resolve().parent / name


def load_file(path) -> dict[str, dict]:
    """``{env id: entry}`` of a hyperparameter file, checked (cached per path)."""
    return _load(str(Path(path).resolve()))


@lru_cache(maxsize=None)
def _load(path: str) -> dict[str, dict]:
    try:
        table = tomllib.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise HyperparamFileError(f"cannot read the hyperparameter file {path}: {exc}") from exc
    for env_id, entry in table.items():
        where = f"{path} [{json.dumps(env_id)}]"
        if not isinstance(entry, dict):
            raise HyperparamFileError(f"{where} must be a table of hyperparameters, got {entry!r}")
        if entry.get("status") not in STATUSES:
            raise HyperparamFileError(f"{where}: status must be one of {list(STATUSES)}, "
                                      f"got {entry.get('status')!r}")
        if not isinstance(entry.get("source"), str) or not entry["source"].strip():
            raise HyperparamFileError(f"{where}: source must name the command that produced the entry")
        for key, value in entry.items():
            if not _valid_value(value):
                raise HyperparamFileError(f"{where}: {key} must be a bool, number, string or list of "
                                          f"numbers, got {value!r}")
    return table


def _valid_value(value) -> bool:
    if isinstance(value, (bool, str)):
        return True
    if isinstance(value, numbers.Real):
        return math.isfinite(value)
    return (isinstance(value, list) and bool(value)
            and all(isinstance(v, numbers.Real) and not isinstance(v, bool) and math.isfinite(v)
                    for v in value))


def env_entry(file_name: str, env_id: str | None, path=None) -> dict | None:
    """The entry of ``env_id`` in the file ``file_name`` (or ``path``), a copy, or None."""
    if env_id is None:
        return None
    entry = load_file(path if path is not None else file_path(file_name)).get(env_id)
    return None if entry is None else {k: (list(v) if isinstance(v, list) else v) for k, v in entry.items()}


def format_entry(env_id: str, entry: dict, comment: str | None = None) -> str:
    """One entry as TOML text (``status`` and ``source`` first), readable by :func:`load_file`."""
    lines = [f"# {line}" for line in (comment or "").splitlines()]
    lines.append(f"[{json.dumps(env_id)}]")
    keys = [k for k in META_KEYS if k in entry] + sorted(k for k in entry if k not in META_KEYS)
    for key in keys:
        lines.append(f"{key} = {_toml_value(entry[key])}")
    return "\n".join(lines) + "\n"


def _toml_value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return json.dumps(value)  # a TOML basic string (JSON's escapes are TOML's)
    if isinstance(value, numbers.Integral):
        return str(int(value))
    if isinstance(value, numbers.Real):
        if not math.isfinite(value):
            raise ValueError(f"a hyperparameter must be finite, got {value!r}")
        return repr(float(value))
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise ValueError(f"cannot write {value!r} as a hyperparameter value")
