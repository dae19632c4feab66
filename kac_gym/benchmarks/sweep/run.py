"""``kac-bench sweep``: one protocol (Table II or III) over a grid of settings.

Layout of ``--out DIR``:

- ``config.json``: the sweep (protocol, budgets, algos, seed, every point's
  settings), versions, git commit; resuming with other settings is refused,
  except for *more* ``runs`` or *more* points (existing ones unchanged);
- ``cells/<algo>-<hash>/``: one *cell* = one algorithm with one set of
  effective settings, holding the protocol's usual files
  (``cartpole_runs.csv``, ``cartpole_trials.csv``, trajectory; or the
  ``acrobot_*`` ones) and ``cell.json`` (its settings). Points that share a
  cell (e.g. AC when only ``kac.beta`` is swept) share its runs: it runs once;
- ``sweep_points.csv``: point index, name, settings, the cell of each algorithm;
- ``sweep_summary.csv``: one row per point and algorithm, settings as columns;
- ``sweep_*.png`` / ``.svg``: success rate and mean trials (steps) per point.

Every cell uses the same run seeds (``run_seed(seed, run)``), so the points
are compared on common random numbers, and results do not depend on
``--workers``, the backend or interruption (all jobs go through
``run_jobs`` and the resumable ``ResultsStore``).
"""

from __future__ import annotations

import json
import logging
from dataclasses import dataclass
from pathlib import Path

from kac_gym.atomic_write import write_frame_atomic, write_json_atomic
from kac_gym.benchmarks.option_checks import UsageError
from kac_gym.benchmarks.execution import Job, RunResult
from kac_gym.benchmarks.store import CsvHeaderMismatch, CsvRowsInvalid, ResultsStore, log_written
from kac_gym.benchmarks.sweep.config import Cell, SweepConfig

log = logging.getLogger("kac_bench")

#: the normal quantile of the sweeps' 95% Wilson intervals, as rounded in the committed sweeps
SWEEP_Z = 1.959964

#: full-covariance critics (an N x N P, O(N^2) per step) are refused above this
from kac_gym.agents.limits import MAX_FULL_COVARIANCE_CELLS  # noqa: E402


@dataclass(frozen=True)
class SweepJob(Job):
    """A run of one cell; ``key`` includes the cell, so ``run_jobs`` can resume it."""

    cell: str = ""

    @property
    def key(self) -> tuple[str, str, int]:
        return (self.cell, self.algo, self.run)


# ----------------------------------------------------------------------------- the task

def _protocol_module(protocol: str):
    if protocol == "cartpole":
        from kac_gym.benchmarks.protocols import cartpole as module

        return module, module.run_cartpole, module.CARTPOLE_OUTPUT
    from kac_gym.benchmarks.protocols import acrobot as module

    return module, module.run_acrobot, module.ACROBOT_OUTPUT


def output_spec(protocol: str):
    """The OutputSpec of the protocol's files."""
    return _protocol_module(protocol)[2]


def run_sweep_job(job: SweepJob, params: dict) -> RunResult:
    """One run of a cell: the protocol's own task (it passes ``job.reset`` to ``learn_trials``)."""
    _, task, _ = _protocol_module(params["protocol"])
    return task(job, params)


# ----------------------------------------------------------------------------- stores

class SweepStore:
    """One ``ResultsStore`` per cell behind the interface ``run_jobs`` uses."""

    def __init__(self, out: Path, spec, cells: dict[str, Cell], runs: int, base_seed: int,
                 limits: dict | None = None):
        from kac_gym.benchmarks.execution import protocol_run

        self.stores = {key: ResultsStore(out / "cells" / key, spec,
                                         protocol_run([cell.algo], runs, base_seed), limits=limits)
                       for key, cell in cells.items()}

    def open(self) -> set[tuple[str, str, int]]:
        done = set()
        for key, store in self.stores.items():
            store.out_dir.mkdir(parents=True, exist_ok=True)
            try:
                done |= {(key, algo, run) for algo, run in store.open()}
            except (CsvHeaderMismatch, CsvRowsInvalid) as exc:
                raise UsageError(f"{exc} (a cell of this sweep's folder)") from exc
        return done

    def record(self, result: RunResult) -> None:
        self.stores[result.job.cell].record(result)


# ----------------------------------------------------------------------------- validation

def _full_covariance_cells(cell: Cell, env) -> int | None:
    """Critic cells of a full-P critic (None for a diagonal / step-size critic)."""
    from kac_gym.agents import ALGOS
    from kac_gym.agents.api.generic_preset import FULL_P_MAX_CELLS
    from kac_gym.agents.api.presets import preset_for
    from kac_gym.agents.api.preset_lookup import per_agent_part

    if cell.algo in ("ac", "random", "frozen"):  # a step-size critic, no critic, a diagonal P
        return None
    preset = preset_for(env, cell.agent_kwargs.get("preset", "default"))
    per_agent = per_agent_part(preset.pop("per_agent", {}), ALGOS[cell.algo])
    h = {"hashing": "paper", "covariance": "full", **preset, **per_agent, **cell.agent_kwargs}
    if h["hashing"] == "none":
        n = h["n_tilings"] * (h["n_partitions"] + 1) ** env.observation_space.shape[0]
    else:
        n = h["critic_cells"]
    if cell.algo in ("kac", "kac-fp") and (h["covariance"] == "diagonal" or
                               (h["covariance"] == "auto" and n > FULL_P_MAX_CELLS)):
        return None
    return n


def probe_cells(config: SweepConfig, cells: dict[str, Cell], where: dict[str, str]) -> None:
    """Build every cell's env and agent once (seed 0): bad values fail before any run."""
    from kac_gym.agents import make_agent
    from kac_gym.benchmarks.execution import make_env
    from kac_gym.benchmarks.sweep.config import check_bounds

    steps = config.params.get("success_steps", config.params.get("max_steps"))
    for key, cell in cells.items():
        context = f"{config.path} {where[key]} ({cell.algo})"
        if cell.reset:
            try:
                check_bounds(cell.reset)
            except ValueError as exc:
                raise UsageError(f"{context}: {exc}") from exc
        try:
            env = make_env(config.protocol, steps, cell.env_kwargs)
        except (TypeError, ValueError) as exc:
            raise UsageError(f"{context}: bad env setting: {exc}") from exc
        try:
            if cell.reset:  # the env's own range check of reset bounds (validation.reset_bounds)
                try:
                    env.reset(options=cell.reset)
                except ValueError as exc:
                    raise UsageError(f"{context}: bad reset setting: {exc}") from exc
            n_full = _full_covariance_cells(cell, env)
            if n_full is not None and n_full > MAX_FULL_COVARIANCE_CELLS:
                raise UsageError(
                    f"{context}: a full covariance over {n_full} critic cells costs O(N^2) = "
                    f"{n_full ** 2:.1e} operations per step; use kac.covariance = \"diagonal\", "
                    f"a hashed CMAC with fewer cells, or leave {cell.algo} out")
            make_agent(cell.algo, env, seed=0, **cell.agent_kwargs)
        except (TypeError, ValueError) as exc:
            raise UsageError(f"{context}: bad agent setting: {exc}") from exc
        finally:
            env.close()


def check_resumable(out: Path, record: dict) -> None:
    """Refuse a folder holding another sweep (more runs / more points are fine)."""
    from kac_gym.benchmarks.store import ConfigMismatch, compare_protocols, load_config

    try:
        entry = load_config(out)["commands"].get("sweep")
    except ConfigMismatch as exc:
        raise UsageError(str(exc)) from exc
    if entry is None:
        return
    stored = dict(entry["protocol"])
    old_points = stored.pop("points", [])
    wanted = {k: v for k, v in record.items() if k != "points"}
    if "pinned" not in stored:  # recorded before its file stated its pins: the runs are the same
        wanted.pop("pinned", None)
    problems = compare_protocols(stored, wanted)
    new_points = json.loads(json.dumps(record["points"]))
    missing = [p for p in old_points if p not in new_points]
    if missing:
        problems.append(f"points: {len(missing)} point(s) of the folder are not in the file "
                        f"(first: {json.dumps(missing[0])})")
    if problems:
        raise UsageError(
            f"{out} already holds a sweep of a different configuration:\n  "
            + "\n  ".join(problems)
            + "\nRerun with the same file to resume (more runs or extra points are allowed), "
              "or choose another --out.")


def check_commit(out: Path, stored: str | None, n_done: int, n_missing: int, allow: bool) -> None:
    """Refuse to add runs to a folder whose runs were recorded at another git commit.

    The missing runs would run with this commit's code, beside finished runs of
    another: a default changed in between would mix two configurations in one
    table. Resuming a complete folder (it only rewrites the summaries) and a
    folder without runs are always allowed; ``allow`` (``--allow-commit-change``)
    overrides. Nothing is refused when either commit is unknown (not a git checkout).
    """
    from kac_gym.benchmarks.store import git_commit

    if allow or n_done == 0 or n_missing == 0:
        return
    current = git_commit().get("commit")
    if stored and current and stored != current:
        raise UsageError(
            f"{out} holds {n_done} runs recorded at git commit {stored[:12]}; this is commit "
            f"{current[:12]}, and {n_missing} runs are missing: they would run with other code "
            "than the finished ones. Check out the recorded commit to resume, choose another "
            "--out, or pass --allow-commit-change.")


# ----------------------------------------------------------------------------- summary

def _setting_text(value) -> str | float | int | bool:
    """A setting as a CSV cell: scalars as they are, lists as JSON."""
    if value is None:
        return ""
    return json.dumps(value) if isinstance(value, (list, dict)) else value


def summary_columns(protocol: str, setting_keys: list[str]) -> list[str]:
    """Exact columns of ``sweep_summary.csv``."""
    if protocol == "cartpole":
        stats = ["runs", "successes", "success_rate", "success_ci_low", "success_ci_high",
                 "min_trials", "max_trials", "mean_trials", "median_trials", "mean_ci_low",
                 "mean_ci_high", "env_steps", "wall_s"]
    else:
        stats = ["seeds", "trials", "successes", "success_rate", "success_ci_low",
                 "success_ci_high", "final_success_rate", "min_steps", "max_steps",
                 "mean_steps", "median_steps", "mean_ci_low", "mean_ci_high", "env_steps",
                 "wall_s"]
    return ["point", "name", *setting_keys, "algo", "cell", *stats]


def summarize_cell(protocol: str, algo: str, runs, trials) -> dict:
    """The statistics of one cell (one algorithm), as a dict of summary columns."""
    import numpy as np

    from kac_gym.benchmarks.protocols.acrobot import summarize_acrobot
    from kac_gym.benchmarks.protocols.cartpole import summarize_runs
    from kac_gym.benchmarks.statistics import cluster_bootstrap_mean_ci, wilson_interval

    if protocol == "cartpole":
        row = summarize_runs(runs, [algo]).iloc[0].to_dict()
        row["success_ci_low"], row["success_ci_high"] = wilson_interval(
            row["successes"], row["runs"], z=SWEEP_Z)
        return row
    row = summarize_acrobot(runs, trials, [algo]).iloc[0].to_dict()
    row["success_ci_low"], row["success_ci_high"] = wilson_interval(
        row["successes"], row["trials"], z=SWEEP_Z)
    ok = trials[trials["success"].astype(bool)]
    # the trials of one seed are one agent's learning curve: resample seeds, not trials
    row["mean_ci_low"], row["mean_ci_high"] = cluster_bootstrap_mean_ci(
        ok["steps"].to_numpy(dtype=np.float64), ok["seed"].to_numpy())
    # success rate over the last 10% of each seed's trials: has it learned by the end?
    last = trials.groupby("seed", group_keys=False).apply(
        lambda t: t.nlargest(max(1, len(t) // 10), "trial"))
    row["final_success_rate"] = float(last["success"].astype(bool).mean()) if len(last) else np.nan
    return row


# ----------------------------------------------------------------------------- the command

def sweep_command(args) -> None:
    """``kac-bench sweep CONFIG``: check the file and the options, then run the sweep."""
    from kac_gym.benchmarks.option_checks import check_backend, check_seed, prepare_out_dir
    from kac_gym.benchmarks.sweep.config import load_sweep

    config = load_sweep(args.config)
    check_seed(args.seed)
    check_backend(args.backend, args.workers, args.address)
    out = prepare_out_dir(args.out, getattr(args, "cleanup", None))
    execute_sweep(config, args, out)


def _point_label(point, swept: list[str], points=()) -> str:
    """A short label of a point: its name and the swept settings that tell apart
    the points of that name (all swept settings if it has none)."""
    same = [p for p in points if p.name == point.name] if point.name else list(points)
    keys = [k for k in swept
            if len({json.dumps(p.settings.get(k), sort_keys=True) for p in same}) > 1]
    if not point.name:
        keys = swept
    text = ", ".join(f"{k.split('.', 1)[1]}={_setting_text(point.settings.get(k))}"
                     for k in keys)
    return ", ".join(t for t in (point.name, text) if t) or f"point {point.index}"


def execute_sweep(config: SweepConfig, args, out: Path):
    """Validate, run (or resume) every cell, write the summaries and plots."""
    import pandas as pd

    from kac_gym.benchmarks.execution import run_jobs, run_seed
    from kac_gym.benchmarks.store import file_stamps, load_config, record_config

    cells: dict[str, Cell] = {}
    where: dict[str, str] = {}
    point_cells = []
    for point in config.points:
        row = {}
        for algo in config.algos:
            cell = config.cell(point, algo)
            cells.setdefault(cell.key, cell)
            where.setdefault(cell.key, f"point #{point.index + 1} "
                                       f"({_point_label(point, config.swept, config.points)})")
            row[algo] = cell.key
        point_cells.append(row)
    record = config.protocol_record(args.seed)
    if config.description:  # recorded in config.json, so part of what a resume must match
        record = {**record, "description": config.description}
    check_resumable(out, record)
    probe_cells(config, cells, where)

    runtime = {"workers": args.workers, "backend": args.backend, "address": args.address,
               "file": config.path}
    before = file_stamps(out)
    entry = load_config(out)["commands"].get("sweep")  # the folder's sweep so far (None: new)
    resuming = entry is not None
    recorded = (entry or {}).get("git", {}).get("commit")  # its commit, for check_commit
    if not resuming:  # a new sweep: config.json before any result
        record_config(out, "sweep", record, runtime)
    spec = output_spec(config.protocol)
    store = SweepStore(out, spec, cells, config.runs, args.seed, limits=config.params)
    done = store.open()
    check_commit(out, recorded, len(done), len(cells) * config.runs - len(done),
                 getattr(args, "allow_commit_change", False))
    for key, cell in cells.items():
        (out / "cells" / key).mkdir(parents=True, exist_ok=True)
        write_json_atomic(out / "cells" / key / "cell.json",
                          {"algo": cell.algo, "agent_kwargs": cell.agent_kwargs,
                           "env_kwargs": cell.env_kwargs, "reset": cell.reset,
                           "pinned": sorted(cell.pinned),
                           "protocol": config.protocol, **config.params, "seed": args.seed},
                          if_changed=True)
    jobs = [SweepJob(algo=cell.algo, run=run, seed=run_seed(args.seed, run),
                     agent_kwargs=dict(cell.agent_kwargs), env_kwargs=dict(cell.env_kwargs),
                     cell=key, reset=dict(cell.reset))
            for key, cell in cells.items() for run in range(config.runs)]
    params = {"protocol": config.protocol, **{k: v for k, v in config.params.items()
                                              if k != "runs"}}
    log.info("sweep: %d points x %d algorithms = %d distinct cells x %d runs",
             len(config.points), len(config.algos), len(cells), config.runs)
    if any(job.key not in done for job in jobs):
        if resuming:  # this invocation adds runs: record it (a rerun that adds none writes nothing)
            record_config(out, "sweep", record, runtime)
        run_jobs(jobs, len(jobs), run_sweep_job, params,
                 done=done & {job.key for job in jobs}, record=store.record, workers=args.workers,
                 backend=args.backend, address=args.address, progress=not args.quiet, desc="sweep")
    else:
        log.info("sweep: all %d runs are in %s; nothing to run", len(jobs), out)

    stats = {}
    for key, cell in cells.items():
        runs, trials = store.stores[key].finalize([cell.algo])
        runs = runs[runs["run"] < config.runs]
        if config.protocol == "cartpole":
            trials = trials[trials["run"] < config.runs]
        else:
            trials = trials[trials["seed"].isin(set(runs["seed"]))]
        stats[key] = summarize_cell(config.protocol, cell.algo, runs, trials)
    setting_keys = list(dict.fromkeys(k for p in config.points for k in p.settings))
    rows, point_rows = [], []
    for point, by_algo in zip(config.points, point_cells):
        settings = {k: _setting_text(point.settings.get(k)) for k in setting_keys}
        point_rows.append({"point": point.index, "name": point.name, **settings,
                           **{f"cell_{a}": c for a, c in by_algo.items()}})
        for algo, key in by_algo.items():
            rows.append({**stats[key], "point": point.index, "name": point.name, **settings,
                         "algo": algo, "cell": key})
    columns = summary_columns(config.protocol, setting_keys)
    summary = pd.DataFrame(rows, columns=columns)
    write_frame_atomic(out / "sweep_points.csv", pd.DataFrame(point_rows), if_changed=True)
    write_frame_atomic(out / "sweep_summary.csv", summary, if_changed=True)
    print(format_sweep(summary, config))
    written = [out / "sweep_points.csv", out / "sweep_summary.csv", out / "config.json"]
    if not args.no_plots:
        written += plot_sweep_quietly(out)
    log_written(out, written, before)
    log.info("and %d cell folders %s/cells/<algo>-<hash>/ (cell.json, %s_runs.csv, %s_trials.csv, "
             "trajectory CSVs)", len(cells), out, spec.prefix, spec.prefix)
    return summary


def format_sweep(summary, config: SweepConfig) -> str:
    """A readable table: one line per point and algorithm."""
    import pandas as pd

    from kac_gym.benchmarks.statistics import number_text as _num
    from kac_gym.benchmarks.text_table import fit_table, wrap

    labels = {p.index: _point_label(p, config.swept, config.points) for p in config.points}
    unit = "trials" if config.protocol == "cartpole" else "steps"
    n_col = "runs" if config.protocol == "cartpole" else "trials"
    lines = []
    for s in summary.to_dict("records"):
        lines.append({
            "point": labels[s["point"]], "algo": s["algo"],
            "success": f"{s['successes']}/{s[n_col]} ({_num(100 * s['success_rate'], 1)}%)",
            f"min/max/mean {unit}": f"{_num(s[f'min_{unit}'])}/{_num(s[f'max_{unit}'])}/"
                                    f"{_num(s[f'mean_{unit}'], 1)}",
            "95% CI of mean": f"[{_num(s['mean_ci_low'], 1)}, {_num(s['mean_ci_high'], 1)}]",
        })
    title = (f"Sweep {config.path} ({config.protocol}, {config.runs} "
             f"{'runs' if config.protocol == 'cartpole' else 'seeds'} per cell)")
    return f"\n{wrap(title)}\n{fit_table(pd.DataFrame(lines))}\n"


def plot_sweep_quietly(out: Path) -> list[Path]:
    """Sweep plots and their files; if matplotlib is missing, warn and go on."""
    import warnings

    from kac_gym.benchmarks.plots import MatplotlibMissing
    from kac_gym.benchmarks.sweep.plots import plot_sweep

    try:
        return plot_sweep(out)
    except MatplotlibMissing as exc:
        warnings.warn(f"{exc}; skipping plots", stacklevel=2)
        return []
