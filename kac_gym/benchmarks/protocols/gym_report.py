"""The report of ``kac-bench gym``: its summary, printed table and learning curve.

Summary (pandas, parent process only): one row per algorithm: how many runs
reached the target, the final and the best evaluation return (mean over runs
with a 95% percentile-bootstrap CI of that mean, fixed seed), the env steps
and the training wall-clock at which the runs that reached the target first
did (median over those runs), and the training cost.

Learning curve: evaluation return against env steps, median and
interquartile range over runs, one line per algorithm, from
``gym_trials.csv`` (the evaluation points); the target as a dashed line.
"""

from pathlib import Path

import numpy as np
import pandas as pd

from kac_gym.benchmarks.statistics import bootstrap_mean_ci

GYM_PREFIX = "gym"
GYM_SUMMARY_COLUMNS = [
    "algo", "runs", "successes", "success_rate", "final_return_mean", "final_ci_low",
    "final_ci_high", "best_return_mean", "best_ci_low", "best_ci_high",
    "median_steps_to_target", "median_train_wall_to_target_s", "train_wall_s_mean",
    "steps_per_s",
]


def _median(series: pd.Series) -> float:
    x = pd.to_numeric(series, errors="coerce").dropna().to_numpy(dtype=np.float64)
    return float(np.median(x)) if x.size else np.nan


def summarize_gym(runs: pd.DataFrame, algos: list[str]) -> pd.DataFrame:
    """One row per algorithm (in ``algos`` order) of a ``gym_runs.csv`` table."""
    rows = []
    for algo in algos:
        r = runs[runs["algo"] == algo]
        if not len(r):
            continue
        ok = r[r["success"].astype(bool)]
        final = r["final_return"].to_numpy(dtype=np.float64)
        best = r["best_return"].to_numpy(dtype=np.float64)
        f_lo, f_hi = bootstrap_mean_ci(final)
        b_lo, b_hi = bootstrap_mean_ci(best)
        train = float(r["train_wall_s"].sum())
        rows.append(dict(
            algo=algo, runs=len(r), successes=len(ok), success_rate=len(ok) / len(r),
            final_return_mean=float(final.mean()), final_ci_low=f_lo, final_ci_high=f_hi,
            best_return_mean=float(best.mean()), best_ci_low=b_lo, best_ci_high=b_hi,
            median_steps_to_target=_median(ok["steps_to_target"]),
            median_train_wall_to_target_s=_median(ok["train_wall_to_target_s"]),
            train_wall_s_mean=train / len(r),
            steps_per_s=float(r["env_steps"].sum()) / train if train > 0 else np.nan))
    return pd.DataFrame(rows, columns=GYM_SUMMARY_COLUMNS)


def format_gym_table(summary: pd.DataFrame, target) -> str:
    """A plain-text table of the summary (at most 100 columns; ``-`` where there is no value)."""
    from kac_gym.benchmarks.text_table import compact, fit_table, wrap

    def num(value, digits):
        return "-" if pd.isna(value) else f"{value:.{digits}f}"

    table = pd.DataFrame({
        "algo": summary["algo"],
        "reached": [f"{k}/{n}" for k, n in zip(summary["successes"], summary["runs"])],
        "final return [95% CI]": [
            f"{num(m, 1)} [{num(lo, 1)}, {num(hi, 1)}]" for m, lo, hi in
            zip(summary["final_return_mean"], summary["final_ci_low"], summary["final_ci_high"])],
        "best return": [num(v, 1) for v in summary["best_return_mean"]],
        "steps@target": [compact(v) for v in summary["median_steps_to_target"]],
        "train s@target": [num(v, 2) for v in summary["median_train_wall_to_target_s"]],
        "train s/run": [num(v, 1) for v in summary["train_wall_s_mean"]],
    })
    text = fit_table(table)
    if target is not None:
        text += "\n" + wrap(f"(target: mean evaluation return >= {target}; @target: medians over "
                            "the runs that reached it)")
    return text


def gym_title(env_id: str, summary: pd.DataFrame, budget: int, eval_episodes: int,
              every: int) -> str:
    """The heading of the gym table: the runs per algorithm (from the summary) and the budget."""
    counts = sorted({int(n) for n in summary["runs"]})
    runs = (f"{counts[0]} run{'s' if counts[0] != 1 else ''}" if len(counts) == 1
            else f"{'-'.join(str(n) for n in (counts[0], counts[-1]))} runs (per algorithm: "
                 "'reached')")
    return (f"{env_id}: {runs} x {budget} env steps, evaluation ({eval_episodes} deterministic "
            f"episodes, held-out seeds) every {every} steps")


def plot_folder(out) -> list[Path]:
    """The learning curve of a gym folder, titled from its config.json ([] if none)."""
    from kac_gym.benchmarks.store import load_config

    out = Path(out)
    if not (out / f"{GYM_PREFIX}_trials.csv").exists():
        return []
    protocol = load_config(out)["commands"].get("gym", {}).get("protocol", {})
    env_id = protocol.get("env", "gym")
    return plot_gym(out, title=f"{env_id}: evaluation return, median and IQR over runs",
                    target=protocol.get("target"))


def plot_gym(out: Path, title: str | None = None, target=None) -> list[Path]:
    """Write ``gym_learning_curve.{png,svg}``; return the files ([] without results)."""
    from kac_gym.benchmarks.plots import pyplot, read_results, save

    out = Path(out)
    evals = read_results(out / f"{GYM_PREFIX}_trials.csv")
    if evals is None:
        return []
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.2))
    for algo in dict.fromkeys(evals["algo"]):
        e = evals[evals["algo"] == algo]
        g = e.groupby("env_steps")["return_mean"]
        q = g.quantile([0.25, 0.5, 0.75]).unstack()
        n = e["run"].nunique()
        line, = ax.plot(q.index, q[0.5], label=f"{algo} ({n} runs)")
        ax.fill_between(q.index, q[0.25], q[0.75], alpha=0.2, color=line.get_color())
    if target is not None:
        ax.axhline(target, color="k", ls="--", lw=0.8, label=f"target {target:g}")
    ax.set_xlabel("env steps")
    ax.set_ylabel("evaluation return (mean of 10 episodes)")
    ax.set_title(title or "evaluation return: median and IQR over runs")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    files = save(fig, out, f"{GYM_PREFIX}_learning_curve")
    plt.close("all")
    return files
