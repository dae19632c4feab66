"""The Markdown tables of docs/results_tasks.md and docs/results_discrete.md, from the committed ``kac-bench aggregate`` folders.

    python benchmarks/task_suite_report.py benchmarks/results/aggregate_tasks \\
        benchmarks/results/aggregate_tasks_10k

    python benchmarks/task_suite_report.py --tune benchmarks/results/tune_reacher_kac ...

    python benchmarks/task_suite_report.py --wide benchmarks/results/aggregate_discrete

Prints, for the first folder (each algorithm at its own budget): one table
per task, the aggregate and the criteria; for the second (every algorithm
at 10k env steps): the aggregate. ``--wide``: one table, an algorithm a row, its
mean final return on each task (runs) and its IQM. Every number is read from the CSVs; the
script computes nothing but formatting.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pandas as pd

ORDER = ["kac", "kac-fp", "fast-ahc", "ac", "frozen", "random", "ppo", "sac", "a2c", "dqn"]
SB3 = ("ppo", "sac", "a2c", "dqn", "td3", "ddpg")


def _algo_key(series: pd.Series) -> pd.Series:
    return series.map(lambda a: ORDER.index(a) if a in ORDER else len(ORDER))


def number(x, digits: int = 1) -> str:
    return "-" if pd.isna(x) else f"{x:,.{digits}f}"


def task_tables(folder: Path) -> str:
    tasks = pd.read_csv(folder / "aggregate_tasks.csv")
    out = []
    for env, group in tasks.groupby("env", sort=True):
        group = group.sort_values("algo", key=_algo_key)
        out.append(f"**{env}** (random {number(group['random'].iloc[0])}, best {number(group['best'].iloc[0])})\n")
        out.append("| algo | runs | env steps | final return, mean | normalised, mean | normalised, IQM | train s / run | folder |")
        out.append("|---|---|---|---|---|---|---|---|")
        for row in group.itertuples():
            out.append(f"| {row.algo} | {row.runs} | {int(row.budget):,} | {number(row.score_mean)} | "
                       f"{number(row.norm_mean, 2)} | {number(row.norm_iqm, 2)} | {number(row.train_s_mean)} | "
                       f"`{Path(str(row.folder)).name}` |")
        out.append("")
    return "\n".join(out)


def aggregate_table(folder: Path) -> str:
    scores = pd.read_csv(folder / "aggregate_scores.csv").sort_values("iqm", ascending=False)
    out = ["| algo | IQM of normalised scores [95% CI] | mean | runs | tasks |", "|---|---|---|---|---|"]
    for row in scores.itertuples():
        out.append(f"| {row.algo} | {row.iqm:.2f} [{row.iqm_ci_low:.2f}, {row.iqm_ci_high:.2f}] | {row.mean:.2f} | "
                   f"{row.runs} | {row.tasks} |")
    return "\n".join(out)


def wide_table(folder: Path) -> str:
    """One row per algorithm: its mean final return on each task (runs), then the IQM over tasks [95% CI]."""
    tasks = pd.read_csv(folder / "aggregate_tasks.csv")
    scores = pd.read_csv(folder / "aggregate_scores.csv").set_index("algo")
    envs = sorted(tasks["env"].unique())
    out = ["| algo | " + " | ".join(envs) + " | IQM, normalised [95% CI] |", "|---|" + "---|" * (len(envs) + 1)]
    for algo in scores.sort_values("iqm", ascending=False).index:
        cells = []
        for env in envs:
            row = tasks[(tasks["env"] == env) & (tasks["algo"] == algo) & (tasks["runs"] > 0)]
            cells.append("-" if row.empty else f"{number(row['score_mean'].iloc[0])} ({row['runs'].iloc[0]})")
        s = scores.loc[algo]
        out.append(f"| {algo} | " + " | ".join(cells) +
                   f" | {s['iqm']:.2f} [{s['iqm_ci_low']:.2f}, {s['iqm_ci_high']:.2f}], {int(s['tasks'])} tasks |")
    return "\n".join(out)


def criteria_table(folder: Path) -> str:
    crit = pd.read_csv(folder / "aggregate_criteria.csv")
    head = ["task", "KAC norm.", "best of ours", "its norm.", "KAC within 0.1", "best of ours' return",
            "PPO return", "ours >= PPO"]
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for row in crit.itertuples():
        cells = [row.env, number(row.kac_norm_mean, 2), row.best_ours, number(row.best_ours_norm_mean, 2),
                 str(row.kac_within_10pct), number(row.best_ours_score_mean), number(row.ppo_score_mean),
                 str(row.ours_ge_ppo)]
        out.append("| " + " | ".join(cells) + " |")
    return "\n".join(out)


def wall_clock_table(folder: Path) -> str:
    """Per task and SB3 algorithm: train seconds, and how fast the best of ours reaches its final score."""
    crit = pd.read_csv(folder / "aggregate_criteria.csv")
    tasks = pd.read_csv(folder / "aggregate_tasks.csv")
    out = ["| task | SB3 algo | its score | its train s / run | best of ours | its train s / run | "
           "ours' runs reaching the SB3 score | ours' train s to it (median) | SB3 s / ours s to it |",
           "|---|---|---|---|---|---|---|---|---|"]
    for row in crit.itertuples():
        by_algo = tasks[(tasks["env"] == row.env) & (tasks["runs"] > 0)].set_index("algo")
        for sb3 in SB3:
            if sb3 not in by_algo.index:
                continue
            reached = getattr(row, f"{sb3}_reached", "-")
            out.append(f"| {row.env} | {sb3} | {number(by_algo.loc[sb3, 'score_mean'])} | "
                       f"{number(by_algo.loc[sb3, 'train_s_mean'])} | {row.best_ours} | "
                       f"{number(by_algo.loc[row.best_ours, 'train_s_mean'])} | {reached} | "
                       f"{number(getattr(row, f'{sb3}_reach_s', float('nan')), 2)} | "
                       f"{number(getattr(row, f'{sb3}_reach_ratio', float('nan')), 0)} |")
    return "\n".join(out)


def tune_table(folder: Path) -> str:
    """The trials of a ``kac-bench tune`` study (``tune_trials.csv``), the best value in bold."""
    trials = pd.read_csv(folder / "tune_trials.csv")
    params = [c for c in ("gamma", "alpha", "k1", "lam", "beta") if c in trials.columns]
    best = trials["value"].idxmax()
    out = ["| trial | state | value | " + " | ".join(params) + " |", "|---|---|---|" + "---|" * len(params)]
    for i, row in trials.iterrows():
        value = f"**{row['value']:.1f}**" if i == best else f"{row['value']:.1f}"
        out.append(f"| {row['trial']} | {row['state']} | {value} | " +
                   " | ".join(f"{row[c]:.4g}" for c in params) + " |")
    return "\n".join(out)


def main(argv: list[str]) -> int:
    if not argv:
        print(__doc__, file=sys.stderr)
        return 2
    if argv[0] == "--wide":
        print(wide_table(Path(argv[1])))
        return 0
    if argv[0] == "--tune":
        for folder in argv[1:]:
            print(f"{folder}:\n\n{tune_table(Path(folder))}\n")
        return 0
    final = Path(argv[0])
    print(task_tables(final))
    print(aggregate_table(final), "\n")
    print(criteria_table(final), "\n")
    print(wall_clock_table(final), "\n")
    for folder in argv[1:]:
        print(f"{folder}:\n")
        print(aggregate_table(Path(folder)), "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
