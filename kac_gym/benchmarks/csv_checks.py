"""The checks of a resumed folder's run and trial CSVs: each cell alone, then the rows that must agree.

**Each cell.** The type and range of every column of kac-bench's run and trial CSVs.

A resumed folder's rows are counted as results (a ``success`` cell decides a
success rate, ``env_steps`` is summed), so each cell must be what kac-bench
writes, not a hand edit or another program's output:

==========  =================================================================
kind        accepted text
==========  =================================================================
``bool``    ``True`` or ``False`` (what ``str(bool)`` writes; not ``1``,
            ``true``, ``maybe``)
``count``   a whole number >= 0 in decimal digits (not ``-1``, ``3.7``,
            ``nan``, ``1e3``)
``real``    a finite decimal number (not ``nan``, ``inf``, ``1e999``)
``seconds`` a finite decimal number >= 0
``name``    a non-empty text without surrounding blanks
==========  =================================================================

A kind prefixed with ``?`` may also be empty (a value that does not exist
for the run, such as ``steps_to_target`` of a run that never reached the
target, or ``steps_per_s`` of a control that trains for 0 s); a
``?seconds`` cell may also be ``nan``, what older versions wrote for a
control's ``steps_per_s``. Columns not listed in :data:`COLUMN_KINDS` are
not checked.

:func:`check_rows` raises :class:`CsvRowsInvalid` naming the file, and for
the first few bad rows the line, the column, the text and what was expected:
resuming stops, nothing is counted or rewritten.

**The rows that agree.** A cell can be well formed and still wrong: a hand edit
can still leave well-formed but impossible rows (``success`` flipped to
``True`` on a run that used up its trials, ``env_steps`` of ``10**30``, a
trial longer than the step cap) that would be counted as results. Before
anything is counted, every finished run of the built-in table protocols
(:data:`PREFIXES`) is checked against its own trial rows and against the
protocol's limits (``limits``: the table's ``params``,
which hold the caps the runs were made with):

- every trial's ``steps`` is between 1 and the step cap (``success_steps``,
  ``max_steps`` or ``episode_steps``), and the run's ``env_steps`` is the
  sum of its trials' steps;
- ``env_steps`` is at most the step budget (``budget``, where there is one);
- cart-pole (``max_trials``): ``trials`` is at most ``max_trials``; a run
  that did not succeed used all of them; a run that succeeded ended with a
  trial of exactly ``success_steps`` steps;
- acrobot (``trials``): a run has exactly ``trials`` trials; ``successes`` is
  the number of its successful trial rows (an unsuccessful trial may end
  before ``max_steps``: a state that is no longer finite ends it);
- the ``success`` column of a run with per-trial ``success`` cells says
  whether one of them succeeded, and ``success_trial`` (where stored) names
  the first one, empty if none did; on the cart-pole a successful trial
  lasted exactly the step cap.

These are necessary conditions only: every folder kac-bench writes meets
them (the committed results are checked by a test).

:func:`check_agreement` raises
:class:`CsvRowsInvalid` naming the file, the
run row (its line among the data rows, its algorithm and run) and what
disagrees: resuming stops, nothing is counted or rewritten.
"""

from __future__ import annotations

import math
import re
from collections import defaultdict
from pathlib import Path

__all__ = ["COLUMN_KINDS", "PREFIXES", "CsvRowsInvalid", "cell_error", "check_agreement", "check_rows",
           "run_problems"]

#: column name -> kind (see the module docstring)
COLUMN_KINDS = {
    "algo": "name",
    "run": "count", "seed": "count", "trial": "count", "trials": "count", "successes": "count",
    "env_steps": "count", "steps": "count", "eval": "count",
    "success": "bool",
    "wall_s": "seconds", "train_wall_s": "seconds", "cpu_s": "seconds", "steps_per_s": "?seconds",
    "final_return": "real", "best_return": "real", "return_mean": "real", "return_std": "seconds",
    "steps_to_target": "?count", "train_wall_to_target_s": "?seconds",
    "success_trial": "?count", "success_env_steps": "?count",
    "success_wall_s": "?seconds", "success_cpu_s": "?seconds",
}

#: how many bad rows an error lists
SHOWN = 5

_DECIMAL = re.compile(r"-?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?")
_EXPECTED = {"bool": "True or False", "count": "a whole number >= 0", "real": "a finite number",
             "seconds": "a finite number >= 0", "name": "a non-empty name"}


class CsvRowsInvalid(ValueError):
    """Rows of a results CSV hold cells of the wrong type or range."""


def cell_error(kind: str, text: str) -> str | None:
    """What is wrong with ``text`` as a cell of ``kind``, or None if it is valid."""
    if kind.startswith("?"):
        if text == "" or (text == "nan" and kind == "?seconds"):  # nan: older folders' "no value"
            return None
        kind = kind[1:]
    expected = _EXPECTED[kind]
    if kind == "bool":
        ok = text in ("True", "False")
    elif kind == "count":
        ok = text.isascii() and text.isdigit()
    elif kind == "name":
        ok = bool(text) and text == text.strip()
    else:
        ok = _DECIMAL.fullmatch(text) is not None and math.isfinite(float(text))
        ok = ok and (kind == "real" or float(text) >= 0.0)
    return None if ok else f"expected {expected}"


def check_rows(path: Path, columns: list[str], rows: list[list[str]]) -> None:
    """Raise :class:`CsvRowsInvalid` if any cell of ``rows`` (data lines, in file order) is invalid."""
    kinds = [(i, name, COLUMN_KINDS[name]) for i, name in enumerate(columns) if name in COLUMN_KINDS]
    bad = []
    for number, row in enumerate(rows, start=1):
        for i, name, kind in kinds:
            problem = cell_error(kind, row[i])
            if problem is not None:
                bad.append(f"row {number}, {name}={row[i]!r}: {problem}")
    if bad:
        _refuse(path, bad, "invalid cell(s), so its rows can not be counted")


#: the file prefixes of the protocols whose columns mean what these checks assume (a protocol
#: added elsewhere may use ``env_steps`` or ``steps`` otherwise)
PREFIXES = ("cartpole", "acrobot", "sb3_cartpole", "sb3_acrobot")

#: the params keys that cap one trial's steps, in the order looked up
STEP_CAP_KEYS = ("success_steps", "max_steps", "episode_steps")


def _step_cap(limits: dict) -> int | None:
    """The largest number of steps of one trial, or None if the protocol has none."""
    for key in STEP_CAP_KEYS:
        if isinstance(limits.get(key), int):
            return limits[key]
    return None


def run_problems(run: dict[str, str], trials: list[dict[str, str]], limits: dict) -> list[str]:
    """What disagrees in one finished run (its row, its trial rows in trial order), as phrases."""
    problems = []
    cap = _step_cap(limits)
    steps = [int(t["steps"]) for t in trials if "steps" in t]
    if cap is not None:
        longest = max(steps, default=1)
        if longest > cap or min(steps, default=1) < 1:
            problems.append(f"a trial of {longest if longest > cap else min(steps)} steps "
                            f"(the cap is 1 to {cap})")
    if "env_steps" in run:
        env_steps = int(run["env_steps"])
        if len(steps) == len(trials) and trials and env_steps != sum(steps):
            problems.append(f"env_steps={env_steps} but its trials' steps add up to {sum(steps)}")
        budget = limits.get("budget")
        if isinstance(budget, int) and env_steps > budget:
            problems.append(f"env_steps={env_steps} is over the budget of {budget}")
    n = int(run["trials"]) if "trials" in run else len(trials)
    if isinstance(limits.get("max_trials"), int):  # the cart-pole table
        if n > limits["max_trials"]:
            problems.append(f"trials={n} is over max_trials={limits['max_trials']}")
        if run.get("success") == "False" and n != limits["max_trials"]:
            problems.append(f"success=False after trials={n}, but a run that never succeeds "
                            f"runs all max_trials={limits['max_trials']}")
        if run.get("success") == "True" and cap is not None and steps and steps[-1] != cap:
            problems.append(f"success=True but its last trial lasted {steps[-1]} steps, "
                            f"not success_steps={cap}")
    if isinstance(limits.get("trials"), int) and n != limits["trials"]:  # the acrobot table
        problems.append(f"trials={n} but every run has {limits['trials']} trials")
    hits = [i for i, t in enumerate(trials, start=1) if t.get("success") == "True"]
    if "successes" in run and int(run["successes"]) != len(hits):
        problems.append(f"successes={run['successes']} but {len(hits)} of its trial rows succeed")
    if "success" in run and trials and "success" in trials[0]:
        if (run["success"] == "True") != bool(hits):
            problems.append(f"success={run['success']} but {len(hits)} of its trial rows succeed")
        if "success_trial" in run and run["success_trial"] != (str(hits[0]) if hits else ""):
            problems.append(f"success_trial={run['success_trial']!r} but its first successful "
                            f"trial is {hits[0] if hits else 'none'}")
    if limits.get("env") == "cartpole" or "max_trials" in limits:
        short = [i for i, t in enumerate(trials, start=1)
                 if t.get("success") == "True" and cap is not None and int(t["steps"]) != cap]
        if short:
            problems.append(f"trial {short[0]} succeeds in fewer than {cap} steps")
    return problems


def check_agreement(path: Path, run_columns: list[str], runs: list[list[str]],
                    trial_columns: list[str], trials: list[list[str]], trial_key: str,
                    limits: dict) -> None:
    """Raise :class:`CsvRowsInvalid` if a run row of ``path`` disagrees with its trials or the limits.

    ``runs`` and ``trials`` are the rows already checked cell by cell, in file
    order; trial rows are matched to their run by (algorithm, ``trial_key``).
    """
    by_run = defaultdict(list)
    for row in trials:
        by_run[(row[0], row[1])].append(dict(zip(trial_columns, row)))
    order = "trial" if "trial" in trial_columns else None
    bad = []
    for number, row in enumerate(runs, start=1):
        run = dict(zip(run_columns, row))
        mine = by_run.get((run["algo"], run[trial_key]), [])
        if order:
            mine.sort(key=lambda t: int(t[order]))
        problems = run_problems(run, mine, limits)
        if problems:
            bad.append(f"row {number} ({run['algo']} run {run['run']}): {'; '.join(problems)}")
    if bad:
        _refuse(path, bad, "run row(s) that disagree with their trials or the protocol's limits, "
                           "so they can not be counted")


def _refuse(path, bad: list[str], what: str) -> None:
    """Raise :class:`CsvRowsInvalid`: ``path`` has ``len(bad)`` ``what``, the first ``SHOWN`` of ``bad`` named."""
    more = f" (and {len(bad) - SHOWN} more)" if len(bad) > SHOWN else ""
    raise CsvRowsInvalid(f"{path} has {len(bad)} {what}: {'; '.join(bad[:SHOWN])}{more}; fix or delete those "
                         f"rows (kac-bench runs them again) or choose another --out")
