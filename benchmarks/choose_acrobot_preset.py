"""Apply REPLICATION.md's pre-registered preset rule for the book's acrobot to sweep summaries.

    python benchmarks/choose_acrobot_preset.py benchmarks/results/sweeps/acrobot_book_ingredients \
        benchmarks/results/sweeps/acrobot_book_build benchmarks/results/sweeps/acrobot_book_fastahc
    python benchmarks/choose_acrobot_preset.py --markdown FOLDER ...   # the tables of REPLICATION.md

Per agent: candidates are every point of the sweeps (a point where the frozen
or the random control reaches the goal in >= 10% of trials is degenerate and
excluded); the highest success rate wins, differences under 2 points are
ties, broken by the lowest mean steps per success, then by the fewest
changes from the reading T (the sweep files' order: T first).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pandas as pd

AGENTS = ["kac", "fast-ahc", "ac"]
CONTROLS = ["frozen", "random"]
TIE = 0.02
DEGENERATE = 0.10


def candidates(folder: Path) -> pd.DataFrame:
    """One row per point and algorithm of a sweep folder, with the controls' success at that point."""
    summary = pd.read_csv(folder / "sweep_summary.csv", keep_default_na=False, na_values=[""])
    rows = []
    for point, group in summary.groupby("point", sort=True):
        by_algo = group.set_index("algo")
        controls = {c: float(by_algo.loc[c, "success_rate"]) for c in CONTROLS if c in by_algo.index}
        for algo in AGENTS:
            if algo not in by_algo.index:
                continue
            r = by_algo.loc[algo]
            cell = json.loads((folder / "cells" / r["cell"] / "cell.json").read_text())
            rows.append({"sweep": folder.name, "point": int(point), "name": r["name"], "algo": algo,
                         "success": float(r["success_rate"]),
                         "success_ci": f"[{r['success_ci_low']:.3f}, {r['success_ci_high']:.3f}]",
                         "min": r["min_steps"], "max": r["max_steps"], "mean": float(r["mean_steps"]),
                         "mean_ci": f"[{r['mean_ci_low']:.1f}, {r['mean_ci_high']:.1f}]",
                         "frozen": controls.get("frozen", float("nan")),
                         "random": controls.get("random", float("nan")),
                         "agent_kwargs": cell["agent_kwargs"], "env_kwargs": cell["env_kwargs"]})
    return pd.DataFrame(rows)


def choose(table: pd.DataFrame, algo: str) -> pd.Series:
    """The pre-registered choice for one agent."""
    t = table[table["algo"] == algo].copy()
    t = t[~((t["frozen"] >= DEGENERATE) | (t["random"] >= DEGENERATE))]
    best = t["success"].max()
    ties = t[t["success"] >= best - TIE].copy()
    ties["mean_key"] = ties["mean"].fillna(float("inf"))
    order = {"acrobot_book_ingredients": 0, "acrobot_book_build": 1, "acrobot_book_fastahc": 2}
    ties["sweep_key"] = ties["sweep"].map(order).fillna(3)
    ties["t_key"] = (ties["name"] != "T").astype(int)
    return ties.sort_values(["mean_key", "t_key", "sweep_key", "point"]).iloc[0]


def markdown(table: pd.DataFrame) -> str:
    lines = ["| sweep | point | algo | success [95% CI] | min / max / mean steps [95% CI] | frozen | random |",
             "|---|---|---|---|---|---|---|"]
    for r in table.to_dict("records"):
        steps = (f"{r['min']:.0f} / {r['max']:.0f} / {r['mean']:.1f} {r['mean_ci']}"
                 if r["mean"] == r["mean"] else "-")
        lines.append(f"| {r['sweep'].removeprefix('acrobot_book_')} | {r['name']} | {r['algo']} | "
                     f"{100 * r['success']:.1f}% {r['success_ci']} | {steps} | "
                     f"{100 * r['frozen']:.1f}% | {100 * r['random']:.1f}% |")
    return "\n".join(lines)


def main(argv: list[str]) -> None:
    as_markdown = "--markdown" in argv
    folders = [Path(a) for a in argv if not a.startswith("--")]
    table = pd.concat([candidates(f) for f in folders], ignore_index=True)
    if as_markdown:
        print(markdown(table))
        return
    for algo in AGENTS:
        if (table["algo"] == algo).any():
            c = choose(table, algo)
            print(f"{algo}: {c['sweep']} point {c['point']} ({c['name']}): success {100 * c['success']:.1f}%, "
                  f"mean steps {c['mean']:.1f}\n  agent_kwargs {json.dumps(c['agent_kwargs'])}")


if __name__ == "__main__":
    main(sys.argv[1:])
