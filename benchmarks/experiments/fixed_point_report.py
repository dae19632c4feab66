"""The paired comparisons of the fixed-point KAC study (fixed_point_study.md), as Markdown tables.

    python benchmarks/experiments/fixed_point_report.py cartpole benchmarks/results/cartpole benchmarks/results/cartpole_fixed_point
    python benchmarks/experiments/fixed_point_report.py acrobot benchmarks/results/acrobot benchmarks/results/acrobot_fixed_point
    python benchmarks/experiments/fixed_point_report.py sweep benchmarks/results/sweeps/acrobot_fixed_point
    python benchmarks/experiments/fixed_point_report.py gym benchmarks/results/gym_*_untuned

Every row compares ``kac-fp`` with another algorithm on the same seeds
(runs of one seed pair up across folders: ``kac-bench`` derives a run's
seed from its index and the base seed only): the mean of the per-seed
differences (kac-fp minus the other) with a 95% BCa bootstrap CI (scipy,
seed 0), and whether the CI lies above 0, below 0 or contains it.

- ``cartpole``: per run, success (1 / 0) and, over runs where both succeed,
  log10(trials to the first success);
- ``acrobot`` / ``sweep``: per seed, the success rate over its 1000 trials
  and the mean steps over its successful trials (per point of a sweep);
- ``gym``: per seed, the final evaluation return, per task (the last
  folder holding an (env, algo) gives all of its runs, as in
  ``kac-bench aggregate``).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.stats import bootstrap

FP = "kac-fp"


def paired(diff: np.ndarray) -> tuple[float, float, float, str]:
    """Mean of ``diff`` with its 95% BCa CI and the CI's side of 0 (no CI for fewer than 2 or equal values)."""
    diff = np.asarray(diff, dtype=float)
    if len(diff) < 2 or np.all(diff == diff[0]):
        mean = float(diff.mean()) if len(diff) else float("nan")
        return mean, mean, mean, "no spread"
    ci = bootstrap((diff,), np.mean, confidence_level=0.95, method="BCa",
                   random_state=np.random.default_rng(0)).confidence_interval
    side = "above 0" if ci.low > 0 else ("below 0" if ci.high < 0 else "contains 0")
    return float(diff.mean()), float(ci.low), float(ci.high), side


def _row(label: str, other: str, measure: str, a: pd.Series, b: pd.Series, digits: int = 3) -> str | None:
    both = pd.concat([a, b], axis=1, keys=["fp", "other"]).dropna()
    if both.empty:  # e.g. steps per success beside a control that never succeeds
        return None
    mean, low, high, side = paired((both["fp"] - both["other"]).to_numpy())
    f = f"{{:.{digits}f}}"
    return (f"| {label} | {other} | {measure} | {len(both)} | {f.format(both['fp'].mean())} | "
            f"{f.format(both['other'].mean())} | {f.format(mean)} [{f.format(low)}, {f.format(high)}] | {side} |")


HEADER = ["| cell | vs | measure | pairs | kac-fp | other | kac-fp - other [95% CI] | CI |",
          "|---|---|---|---|---|---|---|---|"]


def cartpole(folders: list[str]) -> list[str]:
    runs = pd.concat([pd.read_csv(Path(f) / "cartpole_runs.csv") for f in folders]).drop_duplicates(["algo", "run"],
                                                                                                    keep="last")
    by = runs.set_index(["algo", "seed"])
    lines = list(HEADER)
    fp = by.loc[FP]
    for other in [a for a in runs["algo"].unique() if a != FP]:
        o = by.loc[other]
        lines.append(_row("Table II", other, "success", fp["success"].astype(float), o["success"].astype(float)))
        ok_fp = np.log10(fp["trials"].where(fp["success"]))
        ok_o = np.log10(o["trials"].where(o["success"]))
        lines.append(_row("Table II", other, "log10 trials", ok_fp, ok_o))
    return lines


def _per_seed(trials: pd.DataFrame) -> tuple[pd.DataFrame, pd.DataFrame]:
    rates = trials.groupby(["algo", "seed"])["success"].mean().unstack("algo")
    steps = trials[trials["success"]].groupby(["algo", "seed"])["steps"].mean().unstack("algo")
    return rates, steps


def _acrobot_rows(label: str, trials: pd.DataFrame) -> list[str]:
    rates, steps = _per_seed(trials)
    lines = []
    for other in [a for a in rates.columns if a != FP]:
        lines.append(_row(label, other, "success rate", rates[FP], rates[other]))
        if other in steps.columns and FP in steps.columns:
            lines.append(_row(label, other, "mean steps", steps[FP], steps[other], digits=1))
    return lines


def acrobot(folders: list[str]) -> list[str]:
    trials = pd.concat([pd.read_csv(Path(f) / "acrobot_trials.csv") for f in folders])
    trials = trials.drop_duplicates(["algo", "seed", "trial"], keep="last")
    return HEADER + _acrobot_rows("presets", trials)


def sweep(folders: list[str]) -> list[str]:
    lines = list(HEADER)
    for folder in map(Path, folders):
        points = pd.read_csv(folder / "sweep_points.csv")
        for _, point in points.iterrows():
            cells = [c for c in point.index if c.startswith("cell_")]
            trials = pd.concat([pd.read_csv(folder / "cells" / point[c] / "acrobot_trials.csv") for c in cells])
            lines += _acrobot_rows(str(point["name"]), trials)
    return lines


def gym(folders: list[str]) -> list[str]:
    from kac_gym.benchmarks.aggregate import combine_folders, load_gym_folder

    runs, _, _ = combine_folders([load_gym_folder(folder) for folder in folders])  # kac-bench aggregate's rule
    lines = list(HEADER)
    for env, group in runs.groupby("env", sort=False):
        by = group.set_index(["algo", "seed"])["final_return"].unstack("algo")
        if FP not in by.columns:
            continue
        for other in [a for a in ("kac", "ac", "fast-ahc", "frozen", "random") if a in by.columns]:
            lines.append(_row(env, other, "final return", by[FP], by[other], digits=1))
    return lines


COMMANDS = {"cartpole": cartpole, "acrobot": acrobot, "sweep": sweep, "gym": gym}


def main(argv: list[str]) -> None:
    if len(argv) < 2 or argv[0] not in COMMANDS:
        sys.exit(f"usage: fixed_point_report.py {{{','.join(COMMANDS)}}} FOLDER ...")
    print("\n".join(line for line in COMMANDS[argv[0]](argv[1:]) if line is not None))


if __name__ == "__main__":
    main(sys.argv[1:])
