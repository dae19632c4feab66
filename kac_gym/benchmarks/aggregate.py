"""Aggregate scores of several ``kac-bench gym`` folders over a task suite (pure functions).

A *task* is a folder's env id (``commands.gym.protocol.env`` of its
config.json). The steps, each one function, read top to bottom:

1. :func:`load_gym_folder` / :func:`combine_folders`: the runs of every
   folder, combined per (env, algo). When the same (env, algo) is in two
   folders, **the later folder given wins** (all its runs replace the
   earlier folder's), so a tuned agent's folder can be listed after a folder
   that holds every algorithm; each (env, algo) keeps the folder it came from.
2. :func:`run_scores`: one score per run, ``final_return`` (the last
   evaluation), or with ``at_steps = N`` the evaluation return at the last
   evaluation at or before env step N (``gym_trials.csv``), so that
   algorithms run at different budgets are compared at equal env steps; an
   algorithm whose folder's budget is below N is left out (and listed).
3. :func:`normalise`: per task, ``norm = (score - random) / (best - random)``
   with ``random`` the mean ``final_return`` of the ``random`` control (it
   does not learn, so its budget does not matter) and ``best`` the highest
   per-algorithm mean score on the task among the algorithms compared: the
   best algorithm's mean is 1.0, random's is 0.
4. :func:`algo_scores`: per algorithm, the IQM (interquartile mean: the mean
   of the middle 50% of values, 25% trimmed from each end) of the normalised
   scores of all its runs on all tasks, pooled (a task with more runs weighs
   more), with a stratified bootstrap 95% CI (:func:`stratified_bootstrap`),
   and the mean normalised score; :func:`task_table`: the same per task.
5. :func:`performance_profile`: per algorithm and threshold tau,
   ``P(tau) = (1 / T) sum_t (1 / n_t) sum_i [norm_ti > tau]`` (each task
   weighted equally), with the same stratified bootstrap band.
6. :func:`criteria_table`: the issue's criteria as data, per task.

Why not rliable
---------------

rliable (Agarwal et al., "Deep RL at the Edge of the Statistical Precipice",
NeurIPS 2021) computes exactly these statistics, but cannot be imported next
to this package's pandas. Checked in a throwaway venv
(``python3 -m venv /tmp/rl``; Python 3.11.7, pandas 3.1.2, numpy 2.4.6):

- ``pip install rliable==1.2.0 pandas==3.1.2`` resolves ``arch`` 7.2.0, and
  ``import rliable.library`` fails inside arch:
  ``TypeError: deprecate_kwarg() missing 1 required positional argument:
  'new_arg_name'`` (``arch/univariate/base.py``: ``@deprecate_kwarg("type",
  "plot_type")``; pandas 3 changed that private decorator). arch 7.0.0 fails
  the same way; rliable 1.2.0 requires ``arch>=5.3.1,<8.0``.
- arch 8.0.0 and 9.0.0 import with pandas 3.1.2, but are outside rliable's
  range (``pip install rliable==1.2.0 arch==8.0.0``: ``ResolutionImpossible``);
  forced in, ``rliable.library.get_interval_estimates`` then fails with
  ``TypeError: Only NumPy arrays and pandas DataFrames and Series are
  supported in keyword arguments. Input `random_state` has type <class
  'NoneType'>`` (arch 8's bootstrap API changed).

No simple working pin exists, so rliable is not a dependency, and the
stratified bootstrap is written here with NumPy (``scipy.stats.bootstrap``
resamples all values together: it has no strata).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import stats

RANDOM = "random"
#: this package's three agents (the criteria compare KAC with the best of them)
OURS = ("kac", "fast-ahc", "ac")
PPO = "ppo"
#: the SB3 algorithms kac-bench runs (their time ratios to the best of ours)
SB3_ALGOS = ("ppo", "sac", "td3", "ddpg", "a2c", "dqn")
RESAMPLES = 2000
SEED = 0
LEVEL = 0.95
#: "within 10%": kac_mean_norm >= best_ours_mean_norm - WITHIN
WITHIN = 0.1
#: thresholds of the performance profile
TAUS = np.round(np.linspace(0.0, 1.2, 25), 6)

RUNS_COLUMNS = ("algo", "run", "final_return")
TRIALS_COLUMNS = ("algo", "run", "env_steps", "return_mean")


class AggregateError(ValueError):
    """Input that cannot be aggregated; the message names the folder or task and what to do."""


@dataclass
class GymFolder:
    """One ``kac-bench gym`` output folder: its env, budget and CSVs."""

    path: Path
    env: str
    budget: int
    runs: pd.DataFrame
    trials: pd.DataFrame | None  # None: no gym_trials.csv (only final scores then)


# ----------------------------------------------------------------------------- 1. load

def _read_csv(path: Path, columns) -> pd.DataFrame:
    """A CSV with at least ``columns``, else ``AggregateError`` naming the file."""
    from kac_gym.benchmarks.bounded_read import CAPS, FileRefused, check_file

    try:
        check_file(path, CAPS["csv"], "the CSV")  # a FIFO or /dev/zero is refused before pandas reads it
        frame = pd.read_csv(path)
    except FileRefused as exc:
        raise AggregateError(str(exc)) from None
    except (ValueError, UnicodeDecodeError) as exc:  # ParserError, EmptyDataError
        reason = " ".join(str(exc).split())  # one line
        raise AggregateError(f"{path} is not a kac-bench CSV ({reason})") from exc
    missing = [c for c in columns if c not in frame.columns]
    if missing:
        raise AggregateError(f"{path} lacks the column(s) {', '.join(missing)}; "
                             f"give folders written by kac-bench gym")
    return frame


def load_gym_folder(path) -> GymFolder:
    """A gym folder's env (its task), budget, runs and trials; ``AggregateError`` if it is not one."""
    from kac_gym.benchmarks.store import ConfigMismatch, load_config

    path = Path(path)
    if not path.is_dir():
        raise AggregateError(f"{path} is not a folder")
    config_path = path / "config.json"
    commands = {}
    if config_path.exists():
        try:
            commands = load_config(path)["commands"]
        except ConfigMismatch as exc:
            raise AggregateError(str(exc)) from exc
    if "gym" not in commands:
        what = (f"its config.json holds {', '.join(sorted(commands)) or 'no command'}"
                if config_path.exists() else "it has no config.json")
        if not (path / "gym_runs.csv").exists():
            what += " and no gym_runs.csv"
        raise AggregateError(f"{path} is not a kac-bench gym folder ({what}); give folders "
                             f"written by kac-bench gym --out")
    if not (path / "gym_runs.csv").exists():
        raise AggregateError(f"{path} has no gym_runs.csv (no finished runs); give folders "
                             f"written by kac-bench gym --out")
    protocol = commands["gym"]["protocol"]
    env, budget = protocol.get("env"), protocol.get("budget")
    if not isinstance(env, str) or not isinstance(budget, int):
        raise AggregateError(f"{config_path}: commands.gym.protocol lacks env or budget")
    runs = _read_csv(path / "gym_runs.csv", RUNS_COLUMNS)
    trials_path = path / "gym_trials.csv"
    trials = _read_csv(trials_path, TRIALS_COLUMNS) if trials_path.exists() else None
    return GymFolder(path, env, budget, runs, trials)


def combine_folders(folders: list[GymFolder]) -> tuple[pd.DataFrame, pd.DataFrame, list[str]]:
    """The runs and trials of ``folders`` per (env, algo); the later folder wins a duplicate.

    Returns ``(runs, trials, notes)``: both frames gain the columns ``env``,
    ``folder`` and ``budget`` (the folder's); ``notes`` says which (env,
    algo) a later folder replaced.
    """
    source: dict[tuple[str, str], GymFolder] = {}
    notes = []
    for folder in folders:
        for algo in dict.fromkeys(folder.runs["algo"].astype(str)):
            old = source.get((folder.env, algo))
            if old is not None and old.path != folder.path:
                notes.append(f"{folder.env} {algo}: the runs of {folder.path} replace those of "
                             f"{old.path} (the later folder wins)")
            source[(folder.env, algo)] = folder
    runs, trials = [], []
    for (env, algo), folder in source.items():
        extra = {"env": env, "folder": str(folder.path), "budget": folder.budget}
        runs.append(folder.runs[folder.runs["algo"].astype(str) == algo].assign(**extra))
        if folder.trials is not None:
            trials.append(folder.trials[folder.trials["algo"].astype(str) == algo].assign(**extra))
    runs = pd.concat(runs, ignore_index=True)
    trials = (pd.concat(trials, ignore_index=True) if trials
              else pd.DataFrame(columns=[*TRIALS_COLUMNS, "env", "folder", "budget"]))
    runs["algo"] = runs["algo"].astype(str)
    trials["algo"] = trials["algo"].astype(str)
    return runs, trials, notes


# ----------------------------------------------------------------------------- 2. score per run

def run_scores(runs: pd.DataFrame, trials: pd.DataFrame,
               at_steps: int | None = None) -> tuple[pd.DataFrame, list[dict]]:
    """One score per run: columns ``env, algo, run, folder, budget, score``; and the exclusions.

    Without ``at_steps`` the score is ``final_return``. With ``at_steps = N``
    it is ``return_mean`` of the run's last evaluation with ``env_steps <= N``;
    an (env, algo) whose budget is below N is left out (one dict per
    exclusion in the list returned: env, algo, budget, folder, note).
    ``AggregateError`` if N is before a run's first evaluation, or leaves no
    algorithm on a task.
    """
    keys = ["env", "algo", "run", "folder", "budget"]
    if at_steps is None:
        return runs[keys].assign(score=runs["final_return"].astype(float), train_s=_train_s(runs)), []
    excluded = []
    kept = runs[runs["budget"] >= at_steps]
    for (env, algo), group in runs[runs["budget"] < at_steps].groupby(["env", "algo"], sort=False):
        budget = int(group["budget"].iloc[0])
        excluded.append({"env": env, "algo": algo, "budget": budget,
                         "folder": group["folder"].iloc[0],
                         "note": f"budget {budget} < --at-steps {at_steps}: left out"})
    for env in runs["env"].unique():
        if not (kept["env"] == env).any():
            raise AggregateError(f"--at-steps {at_steps}: no algorithm on {env} has a budget of "
                                 f"{at_steps} env steps (the largest is "
                                 f"{int(runs.loc[runs['env'] == env, 'budget'].max())})")
    before = trials[trials["env_steps"] <= at_steps]
    last = (before.assign(train_s=_train_s(before)).sort_values("env_steps")
            .groupby(["env", "algo", "run"], sort=False).tail(1)
            [["env", "algo", "run", "return_mean", "env_steps", "train_s"]])
    merged = kept[keys].merge(last, on=["env", "algo", "run"], how="left")
    missing = merged[merged["return_mean"].isna()]
    if len(missing):
        row = missing.iloc[0]
        first = trials.loc[(trials["env"] == row["env"]) & (trials["algo"] == row["algo"]),
                           "env_steps"]
        where = f"its first is at env step {int(first.min())}" if len(first) else "it has none"
        raise AggregateError(f"--at-steps {at_steps}: {row['env']} {row['algo']} run "
                             f"{row['run']} has no evaluation at or before env step {at_steps} "
                             f"({where}, in {row['folder']}/gym_trials.csv)")
    return merged[keys].assign(score=merged["return_mean"].astype(float), train_s=merged["train_s"]), excluded


def _train_s(frame: pd.DataFrame) -> pd.Series:
    """The training wall-clock seconds of each row (``train_wall_s``; NaN where a CSV has no such column)."""
    if "train_wall_s" not in frame.columns:
        return pd.Series(np.nan, index=frame.index)
    return pd.to_numeric(frame["train_wall_s"], errors="coerce")


# ----------------------------------------------------------------------------- 3. normalise

def task_bounds(runs: pd.DataFrame, scores: pd.DataFrame) -> pd.DataFrame:
    """Per task (index ``env``): ``random`` (mean final_return of the random control) and ``best``.

    ``best`` is the highest per-algorithm mean score among the algorithms in
    ``scores``. ``AggregateError`` naming the task if it has no random rows
    or if best equals random (nothing to normalise by).
    """
    rows = []
    for env in scores["env"].unique():
        random_rows = runs[(runs["env"] == env) & (runs["algo"] == RANDOM)]
        if random_rows.empty:
            raise AggregateError(f"task {env} has no '{RANDOM}' runs, so its scores cannot be "
                                 f"normalised; add a folder with: kac-bench gym --env {env} "
                                 f"--algos {RANDOM} ...")
        means = scores[scores["env"] == env].groupby("algo")["score"].mean()
        random, best = float(random_rows["final_return"].mean()), float(means.max())
        if not best > random:
            raise AggregateError(f"task {env}: the best mean score ({best:g}, {means.idxmax()}) is "
                                 f"not above the random control's ({random:g}); nothing to "
                                 f"normalise by")
        rows.append({"env": env, "random": random, "best": best, "best_algo": means.idxmax()})
    return pd.DataFrame(rows).set_index("env")


def normalise(scores: pd.DataFrame, bounds: pd.DataFrame) -> pd.DataFrame:
    """``scores`` with the column ``norm = (score - random) / (best - random)`` of its task."""
    random = scores["env"].map(bounds["random"])
    best = scores["env"].map(bounds["best"])
    # norm = (score - random) / (best - random)
    return scores.assign(norm=(scores["score"] - random) / (best - random))


# ----------------------------------------------------------------------------- 4. IQM, bootstrap

def iqm_rows(values: np.ndarray) -> np.ndarray:
    """IQM of each row of ``values`` (shape ``(R, n)``): ``scipy.stats.trim_mean(x, 0.25)``."""
    return stats.trim_mean(values, 0.25, axis=-1)


def stratified_bootstrap(strata: list[np.ndarray], statistic, resamples: int = RESAMPLES,
                         seed: int = SEED) -> np.ndarray:
    """``statistic`` of ``resamples`` stratified bootstrap resamples; shape ``(resamples, ...)``.

    Each resample draws, **within each stratum (task) independently**, as
    many values as the stratum holds, with replacement (rliable's
    ``StratifiedBootstrap``): ``x*_t = x_t[U{0..n_t-1}^{n_t}]``. A stratum of
    identical values thus adds no variance. ``statistic`` gets the list of
    resampled strata, arrays of shape ``(resamples, n_t)``, and returns one
    value (or a vector) per resample. NumPy's ``Generator`` seeded with
    ``seed``: the same seed gives the same resamples. Written here because
    ``scipy.stats.bootstrap`` has no strata (and rliable does not import
    with pandas 3, see the module docstring).
    """
    rng = np.random.default_rng(seed)
    drawn = []
    for x in strata:
        x = np.asarray(x, dtype=np.float64)
        drawn.append(x[rng.integers(0, x.size, size=(resamples, x.size))])
    return np.asarray(statistic(drawn))


def percentile_interval(samples: np.ndarray, level: float = LEVEL) -> tuple:
    """The ``(1 - level) / 2`` and ``(1 + level) / 2`` quantiles of ``samples`` along axis 0."""
    tail = (1.0 - level) / 2.0
    low, high = np.quantile(samples, [tail, 1.0 - tail], axis=0)
    return low, high


def pooled_iqm(strata: list[np.ndarray]) -> np.ndarray:
    """IQM of all values of all strata together, per resample (strata of shape ``(R, n_t)``)."""
    return iqm_rows(np.concatenate(strata, axis=-1))


def algo_scores(normed: pd.DataFrame, resamples: int = RESAMPLES, seed: int = SEED,
                level: float = LEVEL) -> pd.DataFrame:
    """Per algorithm: IQM of its normalised scores with the stratified bootstrap CI, mean, counts.

    Columns ``algo, iqm, iqm_ci_low, iqm_ci_high, mean, runs, tasks``; the
    strata are the tasks the algorithm ran on. Each algorithm's bootstrap
    starts from ``seed`` (its CI does not depend on the other algorithms).
    """
    rows = []
    for algo, group in normed.groupby("algo", sort=False):
        strata = [g["norm"].to_numpy(float) for _, g in group.groupby("env", sort=False)]
        low, high = percentile_interval(stratified_bootstrap(strata, pooled_iqm, resamples, seed),
                                        level)
        values = np.concatenate(strata)
        rows.append({"algo": algo, "iqm": float(iqm_rows(values)), "iqm_ci_low": float(low),
                     "iqm_ci_high": float(high), "mean": float(values.mean()),
                     "runs": int(values.size), "tasks": len(strata)})
    return pd.DataFrame(rows).sort_values("iqm", ascending=False, kind="stable",
                                          ignore_index=True)


def task_table(normed: pd.DataFrame, bounds: pd.DataFrame, excluded: list[dict]) -> pd.DataFrame:
    """Per task x algo: runs, raw mean score, normalised mean and IQM, source folder, budget.

    An algorithm left out by ``--at-steps`` has a row with ``runs = 0`` and the reason in ``note``.
    """
    rows = []
    for (env, algo), group in normed.groupby(["env", "algo"], sort=False):
        rows.append({"env": env, "algo": algo, "runs": len(group),
                     "score_mean": float(group["score"].mean()),
                     "norm_mean": float(group["norm"].mean()),
                     "norm_iqm": float(iqm_rows(group["norm"].to_numpy(float))),
                     "train_s_mean": float(group["train_s"].mean()),
                     "random": bounds.loc[env, "random"], "best": bounds.loc[env, "best"],
                     "budget": int(group["budget"].iloc[0]), "folder": group["folder"].iloc[0],
                     "note": ""})
    rows += [{"runs": 0, **row} for row in excluded]
    frame = pd.DataFrame(rows, columns=list(rows[0]))
    return frame.sort_values(["env", "algo"], kind="stable", ignore_index=True)


# ----------------------------------------------------------------------------- 5. profiles

def profile_statistic(taus: np.ndarray):
    """``P(tau) = mean over tasks of (fraction of the task's runs with norm > tau)``, per resample."""
    taus = np.asarray(taus, dtype=np.float64)

    def statistic(strata):
        # fraction of runs above tau, per stratum: shape (R, len(taus)); then the mean over tasks
        return np.mean([(x[..., None] > taus).mean(axis=-2) for x in strata], axis=0)

    return statistic


def performance_profile(normed: pd.DataFrame, taus=TAUS, resamples: int = RESAMPLES,
                        seed: int = SEED, level: float = LEVEL) -> pd.DataFrame:
    """Per algorithm and tau: the profile ``fraction`` and its stratified bootstrap band."""
    rows = []
    statistic = profile_statistic(taus)
    for algo, group in normed.groupby("algo", sort=False):
        strata = [g["norm"].to_numpy(float) for _, g in group.groupby("env", sort=False)]
        point = statistic([x[None, :] for x in strata])[0]
        low, high = percentile_interval(stratified_bootstrap(strata, statistic, resamples, seed),
                                        level)
        rows += [{"algo": algo, "tau": float(t), "fraction": float(p), "ci_low": float(lo),
                  "ci_high": float(hi)} for t, p, lo, hi in zip(taus, point, low, high)]
    return pd.DataFrame(rows)


# ----------------------------------------------------------------------------- 6. criteria

def criteria_table(tasks: pd.DataFrame, at_steps: int | None = None) -> pd.DataFrame:
    """Per task: is KAC within 10% of the best of ours, and is the best of ours >= PPO?

    ``kac_within_10pct``: ``kac_norm_mean >= best_ours_norm_mean - 0.1``
    (normalised means). ``ours_ge_ppo``: the best of ours' mean raw score
    >= PPO's; ``equal_steps`` says whether the two were compared at equal env
    steps (``--at-steps``, or equal budgets). ``<sb3>_time_ratio`` for each
    SB3 algorithm on the task (``ppo``, ``sac``, ...): its mean training
    seconds over the best of ours' (to the scores compared; > 1: ours
    trained faster). Empty (NaN) where an algorithm is missing.
    """
    rows = []
    for env, group in tasks[tasks["runs"] > 0].groupby("env", sort=False):
        by_algo = group.set_index("algo")
        ours = by_algo[by_algo.index.isin(OURS)]
        row = {"env": env, "kac_norm_mean": np.nan, "best_ours": "", "best_ours_norm_mean": np.nan,
               "kac_within_10pct": None, "best_ours_score_mean": np.nan, "ppo_score_mean": np.nan,
               "ours_ge_ppo": None, "equal_steps": None}
        if not ours.empty:
            best = ours["norm_mean"].idxmax()
            row.update(best_ours=best, best_ours_norm_mean=ours.loc[best, "norm_mean"],
                       best_ours_score_mean=ours.loc[best, "score_mean"])
            if "kac" in by_algo.index:
                row["kac_norm_mean"] = by_algo.loc["kac", "norm_mean"]
                row["kac_within_10pct"] = bool(
                    row["kac_norm_mean"] >= row["best_ours_norm_mean"] - WITHIN)
            for sb3 in by_algo.index[by_algo.index.isin(SB3_ALGOS)]:
                row[f"{sb3}_time_ratio"] = by_algo.loc[sb3, "train_s_mean"] / ours.loc[best, "train_s_mean"]
            if PPO in by_algo.index:
                row["ppo_score_mean"] = by_algo.loc[PPO, "score_mean"]
                row["ours_ge_ppo"] = bool(row["best_ours_score_mean"] >= row["ppo_score_mean"])
                row["equal_steps"] = bool(at_steps is not None or
                                          ours.loc[best, "budget"] == by_algo.loc[PPO, "budget"])
        rows.append(row)
    return pd.DataFrame(rows)


def add_reach_times(criteria: pd.DataFrame, tasks: pd.DataFrame, trials: pd.DataFrame) -> pd.DataFrame:
    """Per task and SB3 algorithm: how fast the best of ours reaches that algorithm's final score.

    ``<sb3>_reached``: the runs of the best of ours (``best_ours``) whose
    evaluation return reaches the SB3 algorithm's mean score on the task, as
    ``k/n``; ``<sb3>_reach_s``: the median training seconds (``train_wall_s``
    of ``gym_trials.csv``) at the first such evaluation, over those runs;
    ``<sb3>_reach_ratio``: the SB3 algorithm's mean training seconds over
    it (> 1: ours got to the SB3 algorithm's final score in less wall
    clock than the SB3 algorithm took). Empty where nothing reaches it.
    """
    if "train_wall_s" not in trials.columns or criteria.empty:
        return criteria
    criteria = criteria.copy()
    for i, row in criteria.iterrows():
        env, best = row["env"], row["best_ours"]
        if not best:
            continue
        by_algo = tasks[(tasks["env"] == env) & (tasks["runs"] > 0)].set_index("algo")
        mine = trials[(trials["env"] == env) & (trials["algo"] == best)]
        for sb3 in by_algo.index[by_algo.index.isin(SB3_ALGOS)]:
            target = by_algo.loc[sb3, "score_mean"]
            hits = (mine[mine["return_mean"] >= target].sort_values("env_steps")
                    .groupby("run", sort=False)["train_wall_s"].first())
            n = mine["run"].nunique()
            criteria.loc[i, f"{sb3}_reached"] = f"{len(hits)}/{n}"
            if len(hits):
                seconds = float(pd.to_numeric(hits, errors="coerce").median())
                criteria.loc[i, f"{sb3}_reach_s"] = seconds
                criteria.loc[i, f"{sb3}_reach_ratio"] = (by_algo.loc[sb3, "train_s_mean"] / seconds
                                                         if seconds > 0 else np.nan)
    return criteria


# ----------------------------------------------------------------------------- all of it

@dataclass
class Aggregate:
    """Everything ``kac-bench aggregate`` writes."""

    scores: pd.DataFrame     # per algo
    tasks: pd.DataFrame      # per task x algo
    criteria: pd.DataFrame   # per task
    profile: pd.DataFrame    # per algo x tau
    notes: list[str]         # replaced (env, algo) and exclusions


def aggregate(paths, at_steps: int | None = None, seed: int = SEED,
              resamples: int = RESAMPLES) -> Aggregate:
    """Load ``paths`` (gym folders, later wins), score, normalise and aggregate them."""
    if not paths:
        raise AggregateError("give at least one gym folder")
    runs, trials, notes = combine_folders([load_gym_folder(p) for p in paths])
    scores, excluded = run_scores(runs, trials, at_steps)
    bounds = task_bounds(runs, scores)
    normed = normalise(scores, bounds)
    tasks = task_table(normed, bounds, excluded)
    criteria = criteria_table(tasks, at_steps)
    return Aggregate(scores=algo_scores(normed, resamples, seed),
                     tasks=tasks, criteria=add_reach_times(criteria, tasks, trials),
                     profile=performance_profile(normed, TAUS, resamples, seed),
                     notes=[*notes, *(f"{e['env']} {e['algo']}: {e['note']}" for e in excluded)])


def protocol_record(paths, at_steps, seed, resamples) -> dict:
    """The config.json entry's protocol: what decides the numbers written."""
    return json.loads(json.dumps({
        "command": "aggregate", "folders": [str(Path(p)) for p in paths], "at_steps": at_steps,
        "seed": seed, "resamples": resamples, "level": LEVEL, "taus": TAUS.tolist(),
        "random": RANDOM, "ours": list(OURS), "within": WITHIN}))
