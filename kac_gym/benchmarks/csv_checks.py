"""The type and range of every column of kac-bench's run and trial CSVs, checked on resume.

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
"""

from __future__ import annotations

import math
import re
from pathlib import Path

__all__ = ["COLUMN_KINDS", "CsvRowsInvalid", "check_rows", "cell_error"]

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
        more = f" (and {len(bad) - SHOWN} more)" if len(bad) > SHOWN else ""
        raise CsvRowsInvalid(
            f"{path} has {len(bad)} invalid cell(s), so its rows can not be counted: "
            f"{'; '.join(bad[:SHOWN])}{more}; fix or delete those rows (kac-bench runs them again) "
            f"or choose another --out")
