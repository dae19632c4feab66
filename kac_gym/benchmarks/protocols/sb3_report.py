"""The SB3 comparison's summary: its measures per algorithm, with 95% confidence intervals.

Success rate within the budget: the Wilson score interval. Every other
measure is aggregated over runs with the interquartile mean (IQM, the mean
of the middle 50%: ``scipy.stats.trim_mean(x, 0.25)``) and a percentile
bootstrap CI from ``scipy.stats.bootstrap`` (10,000 resamples, fixed seed),
as rliable (Agarwal et al., NeurIPS 2021) recommends. rliable's *stratified*
bootstrap resamples runs within each task; every row here is one task, so
it is the plain bootstrap over that task's runs.

Measures of the first success (env steps, episodes, wall-clock and CPU
seconds) are over the runs that succeeded (the others have none; their
number is the success rate). Acrobot goal fractions count complete episodes
only (an episode cut by the budget is dropped), over the whole budget and
over the episodes that end in its last 10%.

``kac-bench sb3`` writes the summary when every run is done; ``kac-bench plot
DIR`` writes it again from whatever runs are finished
(:func:`report_directory`), so a comparison stopped part-way (Ctrl-C, a kill,
a deadline) still gets its table, with the number of finished runs of each
algorithm in the ``runs`` column. (Wilson, IQM and the bootstrap are in
:mod:`kac_gym.benchmarks.statistics`.)
"""

from pathlib import Path

import numpy as np
import pandas as pd

from kac_gym.benchmarks.statistics import iqm, iqm_ci, wilson_interval
from kac_gym.benchmarks.text_table import compact, fit_table, is_missing, wrap
from kac_gym.atomic_write import write_frame_atomic
from kac_gym.benchmarks.store import ResultsStore, load_config

LAST_FRACTION = 0.1          # "the last 10% of the budget"

RUN_MEASURES = {             # summary name: column of the runs CSV (successful runs only?)
    "success_env_steps": ("success_env_steps", True),
    "success_episodes": ("success_trial", True),
    "success_wall_s": ("success_wall_s", True),
    "success_cpu_s": ("success_cpu_s", True),
    "steps_per_s": ("steps_per_s", False),
}
ACROBOT_MEASURES = ("goal_fraction", "goal_fraction_last10")


def goal_fractions(trials: pd.DataFrame, budget: int, episode_steps: int) -> pd.DataFrame:
    """Per acrobot run: the fraction of complete episodes that reached the goal.

    Columns ``algo, run, goal_fraction, goal_fraction_last10``; an episode is
    complete if it reached the goal or lasted ``episode_steps``; "last 10%"
    means the episodes that end after ``(1 - 0.1) * budget`` env steps.
    """
    rows = []
    for (algo, run), t in trials.groupby(["algo", "run"], sort=False):
        t = t.sort_values("trial")
        success = t["success"].astype(bool).to_numpy()
        steps = t["steps"].to_numpy()
        complete = success | (steps >= episode_steps)
        late = np.cumsum(steps) > (1 - LAST_FRACTION) * budget
        rows.append(dict(algo=algo, run=run,
                         goal_fraction=_fraction(success, complete),
                         goal_fraction_last10=_fraction(success, complete & late)))
    return pd.DataFrame(rows, columns=["algo", "run", *ACROBOT_MEASURES])


def _fraction(success: np.ndarray, keep: np.ndarray) -> float:
    """Share of kept episodes that succeeded (NaN if none kept)."""
    return float(success[keep].mean()) if keep.any() else np.nan


def summarize_comparison(runs: pd.DataFrame, trials: pd.DataFrame, algos: list[str], *,
                         env: str, budget: int, episode_steps: int) -> pd.DataFrame:
    """One row per algorithm: runs, success rate (Wilson CI), IQM [CI] of every measure."""
    if env == "acrobot":
        runs = runs.merge(goal_fractions(trials, budget, episode_steps), on=["algo", "run"],
                          how="left")
    measures = dict(RUN_MEASURES)
    if env == "acrobot":
        measures.update({m: (m, False) for m in ACROBOT_MEASURES})
    rows = []
    for algo in algos:
        r = runs[runs["algo"] == algo]
        ok = r["success"].astype(bool)
        k, n = int(ok.sum()), len(r)
        low, high = wilson_interval(k, n)
        row = dict(algo=algo, runs=n, successes=k, success_rate=k / n if n else np.nan,
                   success_ci_low=low, success_ci_high=high)
        for name, (column, successful_only) in measures.items():
            x = r.loc[ok if successful_only else slice(None), column].dropna().to_numpy(float)
            low, high = iqm_ci(x)
            row.update({f"{name}_iqm": iqm(x), f"{name}_ci_low": low, f"{name}_ci_high": high})
        row.update(env_steps=int(r["env_steps"].sum()), wall_s=float(r["wall_s"].sum()),
                   cpu_s=float(r["cpu_s"].sum()))
        rows.append(row)
    return pd.DataFrame(rows)


def format_comparison(summary: pd.DataFrame, env: str) -> str:
    """The summary as a text table: success k/n [Wilson CI], IQM [CI] per measure."""
    measures = [m for m in RUN_MEASURES if m != "success_episodes"]
    if env == "acrobot":
        measures += list(ACROBOT_MEASURES)
    table = pd.DataFrame({"algo": summary["algo"]})
    table["success [95% CI]"] = [
        f"{s}/{n} [{lo:.2f}, {hi:.2f}]" if n else "-"
        for s, n, lo, hi in zip(summary["successes"], summary["runs"],
                                summary["success_ci_low"], summary["success_ci_high"])]
    table["episodes"] = [_cell(summary.loc[i], "success_episodes") for i in summary.index]
    for m in measures:
        table[m] = [_cell(summary.loc[i], m) for i in summary.index]
    return fit_table(table)


def _cell(row: pd.Series, measure: str) -> str:
    """``IQM [low, high]`` with 3 significant digits, k / M suffixes ("-" if no value)."""
    value = row[f"{measure}_iqm"]
    if is_missing(value):
        return "-"
    low, high = row[f"{measure}_ci_low"], row[f"{measure}_ci_high"]
    if is_missing(low):
        return compact(value)
    return f"{compact(value)} [{compact(low)}, {compact(high)}]"


def comparison_protocol(out: Path, env: str) -> dict | None:
    """The recorded protocol of ``sb3_<env>`` in ``out/config.json`` (None if absent)."""
    entry = load_config(out)["commands"].get(f"sb3_{env}")
    return entry["protocol"] if entry else None


def summarize_protocol(runs: pd.DataFrame, trials: pd.DataFrame, protocol: dict) -> pd.DataFrame:
    """The comparison's summary (one row per algorithm of the protocol)."""
    return summarize_comparison(runs, trials, protocol["algos"], env=protocol["env"],
                                budget=protocol["budget"],
                                episode_steps=protocol["episode_steps"])


def title(protocol: dict) -> str:
    """The heading printed above the table."""
    stop = (f"until the first {protocol['episode_steps']}-step episode or the budget"
            if protocol["env"] == "cartpole"
            else "episodes from rest for the whole budget")
    return (f"{protocol['env']}: budget {protocol['budget']} env steps per run, {stop}; "
            "success k/n [Wilson 95% CI]; other cells IQM [bootstrap 95% CI] over runs "
            "(first-success measures over successful runs)")


def report_directory(out: Path, envs, sb3_output) -> list[Path]:
    """Sort the CSVs of every SB3 comparison in ``out``; write and print its summary.

    ``envs``: the comparisons to look for; ``sb3_output(env)``: their files.
    """
    out = Path(out)
    written = []
    for env in envs:
        protocol = comparison_protocol(out, env) if (out / "config.json").exists() else None
        spec = sb3_output(env)
        if protocol is None or not (out / f"{spec.prefix}_runs.csv").exists():
            continue
        store = ResultsStore(out, spec)
        store.open()
        runs, trials = store.finalize(protocol["algos"])
        if runs.empty:
            continue
        summary = summarize_protocol(runs, trials, protocol)
        path = store.path("summary")
        write_frame_atomic(path, summary, if_changed=True)
        print(f"\n{wrap(title(protocol))}\n{format_comparison(summary, env)}\n")
        written.append(path)
    return written
