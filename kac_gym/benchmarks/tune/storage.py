"""The checks of a folder's ``study.db`` before Optuna opens it: this folder's study, or a one-line error.

Optuna's RDB storage trusts its file: an emptied ``study.db`` (or one of
another schema or study) silently starts the study again from trial 0, a
corrupt one raises SQLAlchemy, ``UnicodeDecodeError`` or ``IndexError``
tracebacks, and two folders sharing one file (a symbolic link: the folder
lock does not cover it) run the budget twice. :func:`check_study_file`
refuses, before Optuna sees it, a ``study.db`` that

- is a symbolic link or has more than one hard link (another folder may
  write it), or is not a regular file (a directory, a device, a FIFO);
- is not an SQLite database (its 16-byte header), fails SQLite's
  ``quick_check`` (truncated, flipped bytes), or is locked by another
  connection (a write lock is tried with no wait, then released);
- holds tables that are not Optuna's, or a study other than ``tune``;
- holds fewer finished trials than ``tune_trials.csv`` lists (the folder's
  trials are lost: an emptied or replaced file);
- holds a trial that this command can not have written: a value or an
  intermediate value that is missing, not finite or beyond +-1e15, a
  parameter outside its distribution (a category index out of range, a
  float outside [low, high]).

A missing or empty ``study.db`` of a folder whose ``tune_trials.csv`` lists
no trial is a new study. :class:`StudyFileRefused` names the file and what
is wrong.
"""

from __future__ import annotations

import contextlib
import csv
import io
import json
import math
import os
import sqlite3
import stat
from pathlib import Path

from kac_gym.benchmarks.bounded_read import FileRefused, read_text
from kac_gym.benchmarks.option_checks import UsageError

__all__ = ["StudyFileRefused", "check_folder_study", "check_study_file", "recorded_trials",
           "storage_errors"]

SQLITE_HEADER = b"SQLite format 3\x00"
#: the tables of Optuna's RDB storage this command reads
OPTUNA_TABLES = frozenset({"studies", "trials", "trial_values", "trial_params",
                           "trial_intermediate_values", "trial_user_attributes", "version_info"})
#: largest |value| of a trial value or an intermediate value (an evaluation return; ``--target``'s range)
MAX_VALUE = 1e15
#: largest tune_trials.csv read (a study's trial log: one short line per trial)
TRIALS_CSV_CAP = 64 * 2**20
#: the user attribute of a counted failed trial (``tune.run.FAILED_ATTR``; a test keeps them equal)
FAILED_ATTR = "failed"
#: how many bad trials an error names
SHOWN = 3


class StudyFileRefused(ValueError):
    """``study.db`` is not this folder's Optuna study (the message says why)."""


def check_folder_study(out: Path, storage_file: str, study_name: str) -> None:
    """:func:`check_study_file` of the folder's database, as a ``UsageError`` (before anything is written)."""
    try:
        check_study_file(Path(out) / storage_file, study_name, recorded_trials(out))
    except StudyFileRefused as exc:
        raise UsageError(str(exc)) from None


@contextlib.contextmanager
def storage_errors(path: Path):
    """Turn an error of Optuna's storage (SQLAlchemy's, or a malformed row's) into a ``UsageError``."""
    import sqlalchemy.exc

    try:
        yield
    except (sqlalchemy.exc.SQLAlchemyError, UnicodeDecodeError) as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise UsageError(f"{path} can not be used as the study's database ({first}); restore it "
                         f"or choose another --out") from None


def recorded_trials(out: Path) -> int:
    """The number of trials ``tune_trials.csv`` of the folder lists (0 if it does not exist)."""
    path = Path(out) / "tune_trials.csv"
    if not os.path.lexists(path):
        return 0
    try:
        text = read_text(path, TRIALS_CSV_CAP, "the trial log")
    except (FileRefused, UnicodeDecodeError) as exc:
        raise StudyFileRefused(f"{path} can not be read ({exc}); choose another --out") from None
    try:  # rows, not lines: a failed trial's message may hold a line break
        rows = [row for row in csv.reader(io.StringIO(text)) if row]
    except csv.Error as exc:
        raise StudyFileRefused(f"{path} is not a CSV ({exc}); choose another --out") from None
    return max(0, len(rows) - 1)


def check_study_file(path: Path, study_name: str, recorded: int) -> None:
    """Raise :class:`StudyFileRefused` unless ``path`` may be opened as the folder's study (module docstring)."""
    path = Path(path)
    if path.is_symlink():
        raise StudyFileRefused(
            f"{path} is a symbolic link (to {os.readlink(path)!r}); a study's database belongs to "
            f"one output folder (two folders would share its trial budget): copy the file instead")
    if not os.path.lexists(path):
        if recorded:
            raise _lost(path, 0, recorded)
        return
    st = os.lstat(path)
    if not stat.S_ISREG(st.st_mode):
        raise StudyFileRefused(f"{path} is not a regular file; remove it or choose another --out")
    if st.st_nlink > 1:
        raise StudyFileRefused(f"{path} has {st.st_nlink} hard links; a study's database belongs to "
                               f"one output folder: copy the file instead")
    if st.st_size == 0:
        if recorded:
            raise _lost(path, 0, recorded)
        return
    with open(path, "rb") as f:
        if f.read(len(SQLITE_HEADER)) != SQLITE_HEADER:
            raise StudyFileRefused(f"{path} is not an SQLite database; choose another --out")
    try:
        problems, counted = _inspect(path, study_name)
    except sqlite3.OperationalError as exc:
        if "locked" in str(exc) or "busy" in str(exc):
            raise StudyFileRefused(f"{path} is locked by another program ({exc}); wait for it to "
                                   f"finish or choose another --out") from None
        raise StudyFileRefused(f"{path} can not be read as a study ({exc}); choose another --out") from None
    except (sqlite3.DatabaseError, UnicodeDecodeError, ValueError, OverflowError) as exc:
        raise StudyFileRefused(f"{path} is corrupt ({exc}); restore it or choose another --out") from None
    if problems:
        raise StudyFileRefused(f"{path}: {problems}; restore it or choose another --out")
    if counted < recorded:
        raise _lost(path, counted, recorded)


def _lost(path: Path, counted: int, recorded: int) -> StudyFileRefused:
    return StudyFileRefused(
        f"{path} holds {counted} finished trial(s) but tune_trials.csv lists {recorded}: the study's "
        f"trials are lost (an emptied or replaced study.db); restore it or choose another --out")


def _inspect(path: Path, study_name: str) -> tuple[str, int]:
    """(what is wrong with the database, or ''; its number of finished trials of ``study_name``)."""
    con = sqlite3.connect(f"file:{path}?mode=rw", uri=True, timeout=0, isolation_level=None)
    try:
        con.execute("BEGIN IMMEDIATE")  # fails at once if another connection holds a lock
        try:
            return _inspect_open(con, study_name)
        finally:
            con.execute("ROLLBACK")
    finally:
        con.close()


def _inspect_open(con: sqlite3.Connection, study_name: str) -> tuple[str, int]:
    check = con.execute("PRAGMA quick_check").fetchall()
    if check != [("ok",)]:
        raise sqlite3.DatabaseError(f"quick_check: {str(check[0][0])[:200]}")
    tables = {row[0] for row in con.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
    if not tables:
        return "", 0  # an empty database: Optuna creates its tables
    if not OPTUNA_TABLES <= tables:
        return (f"holds the tables {sorted(tables)[:6]}, not an Optuna study's "
                f"(it lacks {sorted(OPTUNA_TABLES - tables)})"), 0
    studies = {name: sid for sid, name in con.execute("SELECT study_id, study_name FROM studies")}
    if not studies:
        return "", 0
    if study_name not in studies:
        return f"holds the study {sorted(map(str, studies))[:3]}, not {study_name!r}", 0
    sid = studies[study_name]
    counted = {number: tid for tid, number, state in con.execute(
        "SELECT trial_id, number, state FROM trials WHERE study_id = ?", (sid,))
        if state in ("COMPLETE", "PRUNED") or (state == "FAIL" and _failed_attr(con, tid))}
    bad = []
    for number, tid in sorted(counted.items()):
        problem = _trial_problem(con, tid)
        if problem:
            bad.append(f"trial {number} {problem}")
    if bad:
        more = f" (and {len(bad) - SHOWN} more)" if len(bad) > SHOWN else ""
        return f"{'; '.join(bad[:SHOWN])}{more}, which kac-bench tune never writes", len(counted)
    return "", len(counted)


def _failed_attr(con: sqlite3.Connection, tid: int) -> bool:
    return con.execute("SELECT 1 FROM trial_user_attributes WHERE trial_id = ? AND key = ?",
                       (tid, FAILED_ATTR)).fetchone() is not None


def _value_problem(value, kind: str) -> str:
    if kind != "FINITE":
        return f"of type {kind}"
    if not isinstance(value, (int, float)):
        return "NULL" if value is None else repr(value)
    if not math.isfinite(value) or abs(value) > MAX_VALUE:
        return repr(value)
    return ""


def _trial_problem(con: sqlite3.Connection, tid: int) -> str:
    """What is wrong with one finished trial's rows, or ''."""
    for value, kind in con.execute("SELECT value, value_type FROM trial_values WHERE trial_id = ?", (tid,)):
        problem = _value_problem(value, kind)
        if problem:
            return f"has the value {problem}"
    for step, value, kind in con.execute("SELECT step, intermediate_value, intermediate_value_type "
                                         "FROM trial_intermediate_values WHERE trial_id = ?", (tid,)):
        problem = _value_problem(value, kind)
        if problem:
            return f"has the intermediate value {problem} at step {step}"
    for name, value, dist in con.execute("SELECT param_name, param_value, distribution_json "
                                         "FROM trial_params WHERE trial_id = ?", (tid,)):
        problem = _param_problem(value, dist)
        if problem:
            return f"has {name} = {value!r}: {problem}"
    return ""


def _param_problem(value, distribution_json: str) -> str:
    """Why a stored parameter is outside its distribution, or ''."""
    if not isinstance(value, (int, float)) or not math.isfinite(value):
        return "not a finite number"
    dist = json.loads(distribution_json)
    name, attrs = dist.get("name"), dist.get("attributes", {})
    if name == "CategoricalDistribution":
        choices = attrs.get("choices", [])
        if not (float(value).is_integer() and 0 <= value < len(choices)):
            return f"not an index of the {len(choices)} choices"
        return ""
    if name in ("FloatDistribution", "IntDistribution"):
        low, high = attrs.get("low"), attrs.get("high")
        if not (isinstance(low, (int, float)) and isinstance(high, (int, float)) and low <= value <= high):
            return f"outside [{low}, {high}]"
        return ""
    return f"an unknown distribution {name!r}"
