"""The results store: everything ``kac-bench`` keeps in an output folder, and resume.

A folder ``--out DIR`` holds, for a protocol with file prefix ``p``:

- ``.kac-bench.lock``: the folder's exclusive lock, held by one ``kac-bench``
  for its whole run (:func:`locked_out_dir`);
- ``config.json``: what produced the results (:func:`record_config`);
- ``p_runs.csv``: one row per finished run, appended (fsync) as runs finish;
  this file is the authority on which runs are done;
- ``p_trials.csv``: per-trial rows, appended *before* the run's row, so a crash
  in between leaves trial rows of an unfinished run, which are dropped on resume;
- ``p_trajectory_<algo>.csv`` (table commands: with ``--trajectories`` only):
  one trajectory per algorithm, that of the successful run with the lowest
  run index (the lowest run index if none succeeded) among the runs run with
  the flag, so the choice does not depend on completion order;
- ``p_summary.csv``, written by the command when the runs are done;
- ``models/p_<algo>_run<k>.zip`` (``--save-model``): the trained agent of
  each run this invocation runs (written atomically before its run row;
  ``kac-bench play`` evaluates and renders one).

Every whole-file write goes through :mod:`kac_gym.atomic_write` (a reader or
a crash never sees half a file); the CSV logs are append-only with fsync
(:class:`CsvLog`). Nothing here imports pandas at module level: workers never
import this module's heavy parts.

Sections: the folder lock; ``config.json``; the CSV logs; the store of one
protocol (:class:`ResultsStore`).
"""

from __future__ import annotations

import contextlib
import csv
import datetime as _dt
import io
import json
import logging
import os
import subprocess
import warnings
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import TYPE_CHECKING

import filelock
import numpy as np

from kac_gym.atomic_write import (write_bytes_atomic, write_frame_atomic, write_json_atomic,
                                  write_text_atomic)
from kac_gym.benchmarks.bounded_read import CAPS, FileRefused, read_text
from kac_gym.benchmarks.csv_checks import CsvRowsInvalid, check_agreement, check_rows  # noqa: F401 (re-exported)

if TYPE_CHECKING:  # for annotations only: the store never calls into execution
    from kac_gym.benchmarks.execution import RunResult

log = logging.getLogger("kac_bench")


# ----------------------------------------------------------------------------- the folder lock
#
# Two processes writing one ``--out`` would interleave rows of different
# protocols (config.json saying one, the CSVs holding the other's rows). The
# lock is ``DIR/.kac-bench.lock``, taken with :mod:`filelock` (``flock`` on
# POSIX): the kernel releases it when the process ends, however it ends
# (SIGKILL included), so a stale lock file never blocks a later run. A
# second process finds the lock held and stops at once.

class FolderLocked(RuntimeError):
    """Another process holds the folder's lock."""


LOCK_NAME = ".kac-bench.lock"


@contextlib.contextmanager
def locked_out_dir(out: Path):
    """Hold the exclusive lock of ``out`` (an existing folder) while the block runs."""
    lock = filelock.FileLock(Path(out) / LOCK_NAME, timeout=0, thread_local=False)
    try:
        lock.acquire()
    except filelock.Timeout:
        raise FolderLocked(f"another kac-bench is writing to --out {str(out)!r} (it holds "
                         f"{LOCK_NAME}); wait for it to finish or choose another --out") from None
    try:
        yield out
    finally:
        lock.release()


def file_stamps(out: Path) -> dict[Path, tuple[int, int]]:
    """(modification time in ns, size) of every file in the folder ``out`` and below."""
    stamps = {}
    for path in Path(out).rglob("*"):
        with contextlib.suppress(OSError):
            st = path.stat()
            if path.is_file():
                stamps[path] = (st.st_mtime_ns, st.st_size)
    return stamps


def log_written(out: Path, paths, before: dict | None = None) -> None:
    """Log one line naming every file of ``paths`` that exists, relative to the folder ``out``.

    With ``before`` (:func:`file_stamps` of the folder at the start), only
    the files written since are named, and the unchanged ones counted.
    """
    out = Path(out)
    existing = [Path(p) for p in dict.fromkeys(paths) if Path(p).exists()]
    unchanged = []
    if before is not None:
        now = {p: (p.stat().st_mtime_ns, p.stat().st_size) for p in existing}
        unchanged = [p for p in existing if before.get(p) == now[p]]
        existing = [p for p in existing if before.get(p) != now[p]]
    names = [str(p.relative_to(out)) if p.is_relative_to(out) else str(p) for p in existing]
    tail = f" ({len(unchanged)} unchanged)" if unchanged else ""
    if not names:
        log.info("wrote no files in %s%s", out, tail)
        return
    log.info("wrote %d file%s in %s%s: %s", len(names), "" if len(names) == 1 else "s",
             out, tail, ", ".join(names))


# ----------------------------------------------------------------------------- config.json
#
# One entry per command (``cartpole``, ``acrobot``, ``sb3_cartpole``, ...) so a
# folder can hold several tables. Each entry records the protocol (the options
# that decide the results), the runtime options (workers, backend: they do not
# change results), package versions and the git commit, plus one line per
# invocation (with, after the runs, ``numba_compile``: the kernels' compile
# time, which no run's ``wall_s`` includes). Resuming into a folder made with a
# different protocol is refused; the only accepted differences are
# *extensions*: more runs (``--runs`` larger) and more algorithms (``--algos``
# a superset), which add rows without touching existing ones.

CONFIG_FORMAT = 1
EXTENSIBLE_KEYS = ("runs", "algos")
BASE_PACKAGES = ("numpy", "numba", "gymnasium", "pandas", "tqdm")
SB3_PACKAGES = ("torch", "stable-baselines3")


class ModelNotSaved(OSError):
    """A run's trained agent (``--save-model``) could not be written (a full disk, a folder in its place)."""


class ConfigMismatch(ValueError):
    """The output folder holds results of a different configuration."""


def _version(distribution: str) -> str | None:
    """Installed version of a distribution, or None."""
    try:
        return metadata.version(distribution)
    except metadata.PackageNotFoundError:
        return None


def package_versions(with_sb3: bool = False) -> dict:
    """Versions of the packages that decide the results (no heavy imports)."""
    import platform

    import kac_gym

    versions = {"python": platform.python_version(),
                "kac-gym": _version("kac-gym") or kac_gym.__version__}
    names = BASE_PACKAGES + (SB3_PACKAGES if with_sb3 else ())
    versions.update({name: _version(name) for name in names})
    return versions


def git_commit() -> dict:
    """Commit of the kac_gym checkout and whether it has local changes (or None)."""
    root = Path(__file__).resolve().parents[2]
    try:
        head = subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"], check=True,
                              capture_output=True, text=True, timeout=10).stdout.strip()
        status = subprocess.run(["git", "-C", str(root), "status", "--porcelain", "--", "kac_gym"],
                                check=True, capture_output=True, text=True, timeout=10).stdout
    except (OSError, subprocess.SubprocessError):
        return {"commit": None, "dirty": None}
    return {"commit": head, "dirty": bool(status.strip())}


def _normalized(value):
    """JSON round trip, so tuples and lists (and int keys) compare equal."""
    return json.loads(json.dumps(value))


def compare_protocols(stored: dict, wanted: dict) -> list[str]:
    """Differences that forbid resuming, as readable lines ([] if compatible)."""
    stored, wanted = _normalized(stored), _normalized(wanted)
    problems = []
    for key in sorted(set(stored) | set(wanted)):
        old, new = stored.get(key), wanted.get(key)
        if key == "runs" and isinstance(old, int) and isinstance(new, int) and new >= old:
            continue
        if key == "algos" and old is not None and new is not None and set(old) <= set(new):
            continue
        if old != new:
            problems.append(f"{key}: {json.dumps(old)} in the folder, {json.dumps(new)} now")
    return problems


#: files and folders that are results: a folder holding one needs its config.json
RESULT_PATTERNS = ("*_runs.csv", "*_trials.csv", "*_summary.csv", "*_trajectory_*.csv", "cells",
                   "models")
#: the folder of ``--save-model``'s files, ``models/<prefix>_<algo>_run<k>.zip``
MODELS_DIR = "models"


def load_config(out_dir: Path) -> dict:
    """The folder's config.json, or an empty one for a folder without results.

    Raises ``ConfigMismatch`` for a config.json that is not this kac-bench's
    (not UTF-8 JSON, not an object of the expected layout) and for a folder
    that holds results but no config.json (their protocol is unknown, so
    resuming could mix protocols).
    """
    out_dir = Path(out_dir)
    path = out_dir / "config.json"
    if not path.exists():
        found = sorted(p.name for pattern in RESULT_PATTERNS for p in out_dir.glob(pattern))
        if found:
            raise ConfigMismatch(
                f"{out_dir} holds results ({', '.join(found[:3])}{', ...' if len(found) > 3 else ''}) "
                f"but no config.json, so their configuration is unknown; choose another --out "
                f"(or restore config.json)")
        return {"format": CONFIG_FORMAT, "commands": {}}
    try:
        config = json.loads(read_text(path, CAPS["config"], "config.json"))
    except FileRefused as exc:
        raise ConfigMismatch(f"{exc}; use another --out") from None
    except (ValueError, RecursionError) as exc:  # JSONDecodeError, UnicodeDecodeError
        raise ConfigMismatch(f"{path} is not valid UTF-8 JSON ({exc}); use another --out") from exc
    valid = (isinstance(config, dict) and config.get("format") == CONFIG_FORMAT
             and isinstance(config.get("commands"), dict)
             and all(isinstance(e, dict) and isinstance(e.get("protocol"), dict)
                     for e in config["commands"].values()))
    if not valid:
        raise ConfigMismatch(f"{path} was not written by this kac-bench; use another --out")
    return config


def has_config_entry(out_dir: Path, command: str) -> bool:
    """Whether the folder's config.json already has an entry for ``command``."""
    return command in load_config(out_dir)["commands"]


def check_config(out_dir: Path, command: str, protocol: dict) -> None:
    """Raise ``ConfigMismatch`` if ``out_dir`` holds ``command`` results of another protocol."""
    entry = load_config(out_dir)["commands"].get(command)
    if entry is None:
        return
    problems = compare_protocols(entry["protocol"], protocol)
    if problems:
        raise ConfigMismatch(
            f"{out_dir} already holds '{command}' results of a different configuration:\n  "
            + "\n  ".join(problems)
            + "\nRerun with the same options to resume (more --runs or extra --algos are "
              "allowed), or choose another --out.")


def record_config(out_dir: Path, command: str, protocol: dict, runtime: dict,
                  with_sb3: bool = False) -> dict:
    """Write the entry of ``command`` to config.json (atomically); return it."""
    config = load_config(out_dir)
    now = _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")
    versions, git = package_versions(with_sb3), git_commit()
    old = config["commands"].get(command, {})
    if old and (old.get("versions") != versions or old.get("git") != git):
        warnings.warn(f"{out_dir}: resuming '{command}' with other package versions or "
                      "another git commit than the finished runs; see config.json", stacklevel=2)
    invocation = {"time": now, "runtime": runtime, "versions": versions, "git": git,
                  "runs": protocol.get("runs"), "algos": protocol.get("algos")}
    entry = {"protocol": _normalized(protocol), "runtime": runtime, "versions": versions,
             "git": git, "created": old.get("created", now), "updated": now,
             "invocations": [*old.get("invocations", []), invocation]}
    config["commands"][command] = entry
    write_json_atomic(Path(out_dir) / "config.json", config)
    return entry


def record_compile_times(out_dir: Path, command: str, kernels: dict) -> None:
    """Add the numba compile times of this invocation (``JobsRun.kernels``) to config.json.

    Stored under the new key ``numba_compile`` of the command's last
    invocation (compile time is not in any run's ``wall_s``).
    """
    if not kernels:
        return
    config = load_config(out_dir)
    entry = config["commands"].get(command)
    if not entry or not entry.get("invocations"):
        return
    entry["invocations"][-1]["numba_compile"] = _normalized(kernels)
    write_json_atomic(Path(out_dir) / "config.json", config)


# ----------------------------------------------------------------------------- CSV logs
#
# Append-only CSV logs that survive crashes and Ctrl-C. Each append is flushed
# and fsynced, so every finished run is on disk at once. On reopening, a
# half-written last line (a crash in the middle of a write) and malformed
# lines are dropped, and the file is rewritten to its valid part.

class CsvHeaderMismatch(ValueError):
    """The file exists but is not this log (not UTF-8, or not the expected column list)."""


class CsvLog:
    """An append-only CSV file with a fixed column list.

    Values are written with ``str`` (``repr`` for floats, so they round-trip);
    reading returns the rows as lists of strings.
    """

    def __init__(self, path: Path, columns: list[str]):
        self.path = Path(path)
        self.columns = list(columns)

    def load(self, keep=None) -> list[list[str]]:
        """Read the valid rows, drop broken ones, rewrite the file to match.

        ``keep(row) -> bool`` optionally filters the rows kept (for example the
        trial rows of runs whose run row was never written). Creates the file
        with its header if it does not exist.
        """
        if not self.path.exists():
            write_text_atomic(self.path, _format_rows([self.columns]))
            return []
        try:
            text = read_text(self.path, CAPS["csv"], "the results CSV")
        except FileRefused as exc:
            raise CsvHeaderMismatch(str(exc)) from None
        except UnicodeDecodeError as exc:
            raise CsvHeaderMismatch(f"{self.path} is not UTF-8 text ({exc})") from None
        rows, dropped = self._parse(text)
        if keep is not None:
            kept = [r for r in rows if keep(r)]
            dropped += len(rows) - len(kept)
            rows = kept
        if dropped:
            write_text_atomic(self.path, _format_rows([self.columns, *rows]))
        return rows

    def _parse(self, text: str) -> tuple[list[list[str]], int]:
        """Return (valid rows, number of dropped lines) of the file's text."""
        lines = text.splitlines(keepends=True)
        dropped = 0
        if lines and not lines[-1].endswith("\n"):
            lines.pop()  # half-written last line
            dropped += 1
        reader = csv.reader(lines)
        try:
            parsed = list(reader)
        except csv.Error as exc:  # a cell over csv.field_size_limit() (131,072 bytes), a NUL byte
            raise CsvRowsInvalid(f"{self.path}, line {reader.line_num}: {exc}; kac-bench writes no "
                                 f"such line: fix or delete it or choose another --out") from None
        if not parsed or parsed[0] != self.columns:
            raise CsvHeaderMismatch(
                f"{self.path} does not have the expected columns {self.columns}"
            )
        rows = [r for r in parsed[1:] if len(r) == len(self.columns)]
        dropped += len(parsed) - 1 - len(rows)
        if dropped:
            warnings.warn(f"{self.path}: dropped {dropped} incomplete line(s)", stacklevel=3)
        return rows, dropped

    def append(self, rows: list[list]) -> None:
        """Append rows (lists in column order); flush and fsync before returning."""
        if not rows:
            return
        with open(self.path, "a", newline="") as f:
            f.write(_format_rows(rows))
            f.flush()
            os.fsync(f.fileno())


def _format_value(value) -> str:
    """CSV text of one value: floats with ``repr``, bools as True/False."""
    if isinstance(value, float):
        return repr(value)
    return str(value)


def _format_rows(rows) -> str:
    """CSV text of the rows."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    for row in rows:
        writer.writerow([_format_value(v) for v in row])
    return buf.getvalue()


# ----------------------------------------------------------------------------- the store of one protocol
#
# On resume, every cell is checked against its column's type and range
# (:mod:`kac_gym.benchmarks.csv_checks`; a bad cell refuses the folder). Run
# rows that can not belong to the protocol (an algorithm or a run index outside it, a seed that is not the run's seed: another protocol's
# rows, a hand edit) and duplicated runs (two processes writing one folder)
# are dropped and reported, with their trial rows, before anything is counted.
# ``finalize`` sorts the rows (algorithm order as given, run index, trial) so
# the files are the same whatever the number of workers or the backend.

TRAJECTORY_META_COLUMNS = ["algo", "run", "trial", "success", "step", "time_s"]


@dataclass(frozen=True)
class OutputSpec:
    """File names and exact column lists of one protocol's outputs."""

    prefix: str                         # e.g. "cartpole"
    run_columns: list[str]              # starts with "algo", "run"
    trial_columns: list[str]            # starts with "algo", trial_key
    trial_key: str = "run"              # run column naming the run in trial rows
    state_columns: tuple[str, ...] = ()  # trajectory state names; () = no trajectory
    action_column: str = "action"

    @property
    def trajectory_columns(self) -> list[str]:
        """Exact column list of the trajectory CSV."""
        return [*TRAJECTORY_META_COLUMNS, *self.state_columns, self.action_column]


class ResultsStore:
    """Appends results of one protocol to its files and resumes from them."""

    def __init__(self, out_dir: Path, spec: OutputSpec,
                 valid_run: Callable[[str, int, str], bool] | None = None,
                 trajectories: bool = True, limits: dict | None = None):
        """``valid_run(algo, run, seed_text)`` says whether a stored run row belongs to the protocol.

        ``trajectories``: whether to write the trajectory CSVs (``kac-bench
        --trajectories``; they are the bulk of a folder: ~1.5 MB per
        algorithm on the cart-pole). ``limits``: the protocol's ``params``, whose
        caps the stored rows are cross-checked against on resume
        (:mod:`kac_gym.benchmarks.csv_checks`; None: not cross-checked).
        """
        self.limits = limits
        self.out_dir = Path(out_dir)
        self.spec = spec
        self.trajectories = trajectories
        self.valid_run = valid_run
        self.runs_log = CsvLog(self.path("runs"), spec.run_columns)
        self.trials_log = CsvLog(self.path("trials"), spec.trial_columns)
        self._runs: list[list[str]] = []
        self._trials: list[list[str]] = []
        self._best_trajectory: dict[str, tuple[bool, int]] = {}

    def path(self, kind: str) -> Path:
        """Path of ``<prefix>_<kind>.csv``."""
        return self.out_dir / f"{self.spec.prefix}_{kind}.csv"

    def model_path(self, algo: str, run: int) -> Path:
        """Path of the trained agent of run ``run`` of ``algo`` (``--save-model``)."""
        return self.out_dir / MODELS_DIR / f"{self.spec.prefix}_{algo}_run{run}.zip"

    def trajectory_path(self, algo: str) -> Path:
        """Path of the trajectory CSV of ``algo``."""
        return self.path(f"trajectory_{algo}")

    def open(self) -> set[tuple[str, int]]:
        """Load and repair the files; return the (algo, run) keys already done.

        Every cell of the kept rows is checked against its column's type and
        range (:mod:`kac_gym.benchmarks.csv_checks`): a bad cell raises
        :class:`CsvRowsInvalid` naming it, before anything is counted.
        """
        self._runs = self.runs_log.load()
        check_rows(self.runs_log.path, self.spec.run_columns, self._runs)  # types and ranges
        i_algo = self.spec.run_columns.index("algo")
        i_run = self.spec.run_columns.index("run")
        i_key = self.spec.run_columns.index(self.spec.trial_key)
        self._drop_foreign_runs(i_algo, i_run)
        done_keys = {(r[i_algo], r[i_key]) for r in self._runs}
        self._trials = self.trials_log.load(keep=lambda r: (r[0], r[1]) in done_keys)
        check_rows(self.trials_log.path, self.spec.trial_columns, self._trials)
        self._drop_incomplete_runs(i_algo, i_key)
        if self.limits is not None:  # columns that must agree, and the protocol's caps
            check_agreement(self.runs_log.path, self.spec.run_columns, self._runs,
                            self.spec.trial_columns, self._trials, self.spec.trial_key, self.limits)
        for algo in {r[i_algo] for r in self._runs}:
            self._best_trajectory[algo] = self._stored_trajectory_rank(algo)
        return {(r[i_algo], int(r[i_run])) for r in self._runs}

    def _drop_foreign_runs(self, i_algo: int, i_run: int) -> None:
        """Drop (and report) run rows outside the protocol and repeated runs; keep the first of each."""
        i_seed = self.spec.run_columns.index("seed")
        kept, seen, foreign, repeated = [], set(), 0, 0
        for row in self._runs:
            run = row[i_run]
            valid = run.isdigit() and (self.valid_run is None
                                       or self.valid_run(row[i_algo], int(run), row[i_seed]))
            if not valid:
                foreign += 1
            elif (row[i_algo], int(run)) in seen:
                repeated += 1
            else:
                seen.add((row[i_algo], int(run)))
                kept.append(row)
        if not (foreign or repeated):
            return
        warnings.warn(f"{self.runs_log.path}: dropped {foreign} run row(s) that are not part of "
                      f"this protocol (algorithm, run index or seed) and {repeated} duplicated "
                      f"run row(s); they are not counted", stacklevel=4)
        self._runs = kept
        write_text_atomic(self.runs_log.path, _format_rows([self.runs_log.columns, *kept]))

    def _drop_incomplete_runs(self, i_algo: int, i_key: int) -> None:
        """Forget finished runs whose trial rows are not all there (they run again).

        In every protocol the run row's ``trials`` equals its number of trial rows.
        """
        counts = Counter((r[0], r[1]) for r in self._trials)
        i_trials = self.spec.run_columns.index("trials")
        bad = {(r[i_algo], r[i_key]) for r in self._runs
               if not r[i_trials].isdigit() or counts[(r[i_algo], r[i_key])] != int(r[i_trials])}
        if not bad:
            return
        warnings.warn(f"{self.trials_log.path}: {len(bad)} finished run(s) lack trial rows; "
                      "running them again", stacklevel=3)
        self._runs = [r for r in self._runs if (r[i_algo], r[i_key]) not in bad]
        self._trials = [r for r in self._trials if (r[0], r[1]) not in bad]
        for log, rows in ((self.runs_log, self._runs), (self.trials_log, self._trials)):
            write_text_atomic(log.path, _format_rows([log.columns, *rows]))

    def _stored_trajectory_rank(self, algo: str) -> tuple[bool, int] | None:
        """(not success, run) of the stored trajectory of ``algo``, or None."""
        path = self.trajectory_path(algo)
        if not self.spec.state_columns or not path.exists():
            return None
        try:
            lines = read_text(path, CAPS["csv"], "the trajectory CSV").splitlines()
            first = dict(zip(lines[0].split(","), lines[1].split(",")))
            return (first["success"] != "True", int(first["run"]))
        except (IndexError, KeyError, ValueError, FileRefused):  # short or malformed: the next run replaces it
            return None

    def record(self, result: RunResult) -> None:
        """Write one finished run: trial rows, trajectory, then the run row."""
        job = result.job
        trial_rows = self._trial_rows(result)
        self.trials_log.append(trial_rows)
        self._trials.extend(trial_rows)
        if result.trajectory is not None and self.spec.state_columns and self.trajectories:
            self._maybe_write_trajectory(result)
        if result.model is not None:  # before the run row: a finished run has its model
            path = self.model_path(job.algo, job.run)
            try:
                path.parent.mkdir(exist_ok=True)
                write_bytes_atomic(path, result.model)
            except OSError as exc:
                raise ModelNotSaved(f"cannot save the trained agent {path} ({exc.strerror or exc}); "
                                    "the runs before it are saved: rerun the same command to "
                                    "resume") from None
        row = {"algo": job.algo, "run": job.run, "seed": job.seed, **result.row}
        run_row = [_format_value(row[c]) for c in self.spec.run_columns]
        self.runs_log.append([run_row])
        self._runs.append(run_row)

    def _trial_rows(self, result: RunResult) -> list[list[str]]:
        """Per-trial rows of a result, as strings in column order."""
        job = result.job
        key_value = {"run": job.run, "seed": job.seed}[self.spec.trial_key]
        columns = self.spec.trial_columns[2:]
        if not columns or not result.trials:
            return []
        arrays = [result.trials[c].tolist() for c in columns]
        prefix = [job.algo, str(key_value)]
        return [prefix + [_format_value(v) for v in values] for values in zip(*arrays)]

    def _maybe_write_trajectory(self, result: RunResult) -> None:
        """Keep the trajectory if it ranks before the stored one."""
        import pandas as pd

        algo, traj = result.job.algo, result.trajectory
        rank = (not traj.success, result.job.run)
        best = self._best_trajectory.get(algo)
        if best is not None and best <= rank:
            return
        steps = np.arange(len(traj.actions))
        frame = pd.DataFrame({
            "algo": algo, "run": result.job.run, "trial": traj.trial,
            "success": bool(traj.success), "step": steps, "time_s": steps * traj.dt,
        })
        for i, name in enumerate(self.spec.state_columns):
            frame[name] = traj.states[:, i]
        frame[self.spec.action_column] = traj.actions
        write_frame_atomic(self.trajectory_path(algo), frame)
        self._best_trajectory[algo] = rank

    def finalize(self, algos: list[str]):
        """Sort both files (algo order, run, trial); return them as DataFrames."""
        import pandas as pd

        order = {a: i for i, a in enumerate(algos)}
        i_algo = self.spec.run_columns.index("algo")
        i_run = self.spec.run_columns.index("run")
        i_key = self.spec.run_columns.index(self.spec.trial_key)
        run_of = {(r[i_algo], r[i_key]): int(r[i_run]) for r in self._runs}

        def run_rank(r):
            return (order.get(r[i_algo], len(order)), int(r[i_run]))

        def trial_rank(r):
            return (order.get(r[0], len(order)), run_of.get((r[0], r[1]), -1), int(r[2]))

        self._runs = _sorted_rewrite(self.runs_log, self._runs, run_rank)
        self._trials = _sorted_rewrite(self.trials_log, self._trials, trial_rank)
        return pd.read_csv(self.runs_log.path), pd.read_csv(self.trials_log.path)


def _sorted_rewrite(log: CsvLog, rows: list[list[str]], rank) -> list[list[str]]:
    """Sort rows by ``rank``; rewrite the log atomically if the order changed."""
    ordered = sorted(rows, key=rank)
    if ordered != rows:
        write_text_atomic(log.path, _format_rows([log.columns, *ordered]))
    return ordered
