"""The pre-registered preset studies: one subcommand per study, its rule read from preset_rules.toml.

    python benchmarks/choose_preset.py acrobot_reading benchmarks/results/sweeps/acrobot_integrator_torque \
        benchmarks/results/sweeps/acrobot_goal_sigma_torque
    python benchmarks/choose_preset.py acrobot_reading --markdown benchmarks/results/sweeps/acrobot_integrator_torque
    python benchmarks/choose_preset.py acrobot_reading --confirm benchmarks/results/acrobot
    python benchmarks/choose_preset.py acrobot_preset benchmarks/results/sweeps/acrobot_book_ingredients \
        benchmarks/results/sweeps/acrobot_book_build benchmarks/results/sweeps/acrobot_book_fastahc
    python benchmarks/choose_preset.py acrobot_preset --markdown FOLDER ...   # the tables of REPLICATION.md
    python benchmarks/choose_preset.py generic_preset ALGO ENV_ID BUDGET EVAL_EVERY SEEDS '{"key": value}'

``acrobot_reading`` (Table III's physics, REPLICATION.md): per reading (a point
of a sweep) the agents' success rates and mean steps, the controls' success
rates, whether the reading is degenerate (a no-learning control reaches the
goal in >= 10% of trials), the distance D to Table III, and the reading the
rule chooses, as committed and as amended; ``--confirm`` tests the paper's
claims on a ``kac-bench acrobot`` folder, paired by seed.

``acrobot_preset`` (the agents' acrobot presets, REPLICATION.md): per agent,
the non-degenerate point of the ``acrobot_book_*`` sweeps with the highest
success rate (small differences are ties), then the fewest mean steps, then
the reading T.

``generic_preset`` (docs/results.md, "How the preset was chosen"): trains
``make_agent(ALGO, ENV_ID, seed=s, **overrides)`` for the selection seeds
s = 0 .. SEEDS-1 with ``learn()``, prints the evaluation return every
EVAL_EVERY steps and appends one line per seed to ``preset_selection/selection.csv``;
the CSV's ``preset`` column is the last commit of the generic preset's file.

Every threshold, order and tie-break is in ``benchmarks/preset_rules.toml``,
one table per study; this file only applies them.
"""

from __future__ import annotations

import argparse
import json
import math
import tomllib
from pathlib import Path

import pandas as pd

HERE = Path(__file__).resolve().parent
RULES = HERE / "preset_rules.toml"
STUDY_KEYS = {
    "acrobot_reading": {"agents", "controls", "degenerate", "unbounded", "paper_mean_steps", "all_succeed",
                        "d_tie", "success_tie", "tie_order", "goal_first", "sigma_first", "integrators",
                        "confirm_steps", "confirm_success", "confidence", "bootstrap_seed"},
    "acrobot_preset": {"agents", "controls", "degenerate", "success_tie", "reading", "sweep_order"},
    "generic_preset": {"eval_episodes", "eval_seed_base", "out", "preset_file"},
}


def load_rule(study: str, path: Path = RULES) -> dict:
    """The study's table of ``preset_rules.toml``, with exactly the keys the study reads."""
    rule = tomllib.loads(path.read_text())[study]
    if set(rule) != STUDY_KEYS[study]:
        raise ValueError(f"{path.name} [{study}]: expected the keys {sorted(STUDY_KEYS[study])}, got {sorted(rule)}")
    return rule


def sweep_summary(folder: Path) -> pd.DataFrame:
    return pd.read_csv(folder / "sweep_summary.csv", keep_default_na=False, na_values=[""])


# --- acrobot_reading: the acrobot's physics for Table III ---------------------------------------------

def readings(folder: Path, rule: dict) -> pd.DataFrame:
    """One row per point of the sweep in ``folder``."""
    agents, controls = rule["agents"], rule["controls"]
    rows = []
    for point, group in sweep_summary(folder).groupby("point", sort=True):
        by_algo = group.set_index("algo")
        first = group.iloc[0]
        name = first["name"]
        sigma = str(name).removeprefix("sigma ") if isinstance(name, str) and name else "variance"
        row = {"sweep": folder.name, "point": point,
               "integrator": first.get("env.integrator", "rk4"),
               "max_torque": float(first.get("env.max_torque", 1.0)),
               "goal": first.get("env.goal", "theta1") or "theta1", "sigma": sigma}
        for algo in [*agents, *controls]:
            row[f"{algo}_success"] = float(by_algo.loc[algo, "success_rate"])
        for algo in agents:
            row[f"{algo}_mean_steps"] = float(by_algo.loc[algo, "mean_steps"])
        row["mean_success"] = sum(row[f"{a}_success"] for a in agents) / len(agents)
        # as committed, the random control did not count at "unbounded"; the amendment
        # (REPLICATION.md) counts it at every bound, as the issue defines a degenerate task
        bounded = row["max_torque"] < rule["unbounded"]
        row["degenerate_as_committed"] = any(
            row[f"{c}_success"] >= rule["degenerate"] and (c != "random" or bounded) for c in controls)
        row["degenerate"] = any(row[f"{c}_success"] >= rule["degenerate"] for c in controls)
        all_succeed = all(row[f"{a}_success"] >= rule["all_succeed"] for a in agents)
        row["D"] = sum(abs(math.log(row[f"{a}_mean_steps"] / rule["paper_mean_steps"][a])) for a in agents) \
            if all_succeed else math.nan
        rows.append(row)
    return pd.DataFrame(rows)


def choose_reading(table: pd.DataFrame, rule: dict, degenerate: str = "degenerate") -> pd.Series:
    """The pre-registered default: smallest D among non-degenerate readings, else highest success."""
    ok = table[~table[degenerate]].copy()
    ok["tie_goal"] = (ok["goal"] != rule["goal_first"]).astype(int)
    ok["tie_sigma"] = (ok["sigma"] != rule["sigma_first"]).astype(int)
    ok["tie_integrator"] = ok["integrator"].map({name: i for i, name in enumerate(rule["integrators"])})
    ties = [key if key == "max_torque" else f"tie_{key}" for key in rule["tie_order"]]
    with_d = ok[ok["D"].notna()]
    if len(with_d):
        best = with_d["D"].min()
        pool = with_d[with_d["D"] <= best + rule["d_tie"]]
    else:
        best = ok["mean_success"].max()
        pool = ok[ok["mean_success"] >= best - rule["success_tie"]]
    return pool.sort_values(ties).iloc[0]


def confirm(folder: Path, rule: dict) -> None:
    """The paper's claims on a ``kac-bench acrobot`` folder, paired by seed (scipy's BCa bootstrap).

    "KAC needs fewer steps": the CI of per-seed mean steps(other) - mean steps(KAC)
    lies above 0; the success-rate order KAC > AC > Fast-AHC likewise on per-seed rates.
    """
    import numpy as np
    from scipy.stats import bootstrap

    trials = pd.read_csv(folder / "acrobot_trials.csv")
    ok = trials[trials["success"]]
    steps = ok.groupby(["algo", "seed"])["steps"].mean().unstack("algo")
    rates = trials.groupby(["algo", "seed"])["success"].mean().unstack("algo")
    for label, frame, pairs in (("mean steps over successful trials", steps, rule["confirm_steps"]),
                                ("success rate", rates, rule["confirm_success"])):
        print(f"\n{label}, per seed ({len(frame)} seeds):")
        print(frame.describe().loc[["mean", "std", "min", "max"]].round(4).to_string())
        for a, b in pairs:
            both = frame[[a, b]].dropna()
            diff = (both[a] - both[b]).to_numpy()
            if len(diff) < 2 or np.all(diff == diff[0]):
                print(f"  {a} - {b}: {diff.mean() if len(diff) else float('nan'):.4f} (no spread: no CI)")
                continue
            ci = bootstrap((diff,), np.mean, confidence_level=rule["confidence"], method="BCa",
                           random_state=np.random.default_rng(rule["bootstrap_seed"])).confidence_interval
            verdict = "above 0" if ci.low > 0 else ("below 0" if ci.high < 0 else "contains 0")
            print(f"  {a} - {b}: mean {diff.mean():.4f}, {100 * rule['confidence']:g}% CI "
                  f"[{ci.low:.4f}, {ci.high:.4f}] ({verdict})")


def readings_markdown(table: pd.DataFrame, rule: dict) -> str:
    """The readings as a Markdown table: success % (mean steps) per row, the controls, the verdicts."""
    agents, controls = rule["agents"], rule["controls"]
    names = {"kac": "KAC", "fast-ahc": "Fast-AHC", "ac": "AC"}

    def cell(row, algo):
        rate, steps = row[f"{algo}_success"], row.get(f"{algo}_mean_steps", math.nan)
        return f"{100 * rate:.1f}%" + (f" ({steps:.0f})" if algo in agents and not math.isnan(steps) else "")
    columns = ["integrator", "bound (N m)", "goal", "sigma", *(names.get(a, a) for a in agents), *controls,
               "degenerate", "D"]
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    for _, r in table.iterrows():
        bound = "unbounded" if r["max_torque"] >= rule["unbounded"] else f"{r['max_torque']:g}"
        d = "-" if math.isnan(r["D"]) else f"{r['D']:.2f}"
        lines.append(f"| {r['integrator']} | {bound} | {r['goal']} | {r['sigma']} | "
                     + " | ".join(cell(r, a) for a in [*agents, *controls])
                     + f" | {'yes' if r['degenerate'] else 'no'} | {d} |")
    return "\n".join(lines)


def acrobot_reading(args: argparse.Namespace) -> None:
    rule = load_rule("acrobot_reading")
    if args.confirm:
        for folder in args.folders:
            confirm(folder, rule)
        return
    table = pd.concat([readings(f, rule) for f in args.folders], ignore_index=True)
    if args.markdown:
        print(readings_markdown(table, rule))
        return
    table = table.drop_duplicates(["integrator", "max_torque", "goal", "sigma"])
    pd.set_option("display.width", 250)
    pd.set_option("display.max_rows", 500)
    cols = ["integrator", "max_torque", "goal", "sigma",
            *(f"{a}_success" for a in [*rule["agents"], *rule["controls"]]),
            *(f"{a}_mean_steps" for a in rule["agents"]), "degenerate", "D"]
    print(table[cols].round(3).to_string(index=False))
    close = table[table["D"].notna()].sort_values("D")
    if len(close):
        print("\nclosest to Table III by D (any reading, degenerate ones included):")
        print(close[cols].head(5).round(3).to_string(index=False))
    print("\nchosen by the rule as committed (random control not counted at 'unbounded'):")
    print(choose_reading(table, rule, "degenerate_as_committed")[cols].to_string())
    print("\nchosen by the amended rule (random control counted at every bound): the default")
    print(choose_reading(table, rule)[cols].to_string())


# --- acrobot_preset: the agents' acrobot presets -------------------------------------------------------

def candidates(folder: Path, rule: dict) -> pd.DataFrame:
    """One row per point and agent of a sweep folder, with the controls' success at that point."""
    rows = []
    for point, group in sweep_summary(folder).groupby("point", sort=True):
        by_algo = group.set_index("algo")
        controls = {c: float(by_algo.loc[c, "success_rate"]) for c in rule["controls"] if c in by_algo.index}
        for algo in rule["agents"]:
            if algo not in by_algo.index:
                continue
            r = by_algo.loc[algo]
            cell = json.loads((folder / "cells" / r["cell"] / "cell.json").read_text())
            rows.append({"sweep": folder.name, "point": int(point), "name": r["name"], "algo": algo,
                         "success": float(r["success_rate"]),
                         "success_ci": f"[{r['success_ci_low']:.3f}, {r['success_ci_high']:.3f}]",
                         "min": r["min_steps"], "max": r["max_steps"], "mean": float(r["mean_steps"]),
                         "mean_ci": f"[{r['mean_ci_low']:.1f}, {r['mean_ci_high']:.1f}]",
                         **{c: controls.get(c, float("nan")) for c in rule["controls"]},
                         "agent_kwargs": cell["agent_kwargs"], "env_kwargs": cell["env_kwargs"]})
    return pd.DataFrame(rows)


def choose_agent_preset(table: pd.DataFrame, algo: str, rule: dict) -> pd.Series:
    """The pre-registered choice for one agent."""
    t = table[table["algo"] == algo].copy()
    degenerate = pd.Series(False, index=t.index)
    for control in rule["controls"]:
        degenerate |= t[control] >= rule["degenerate"]
    t = t[~degenerate]
    best = t["success"].max()
    ties = t[t["success"] >= best - rule["success_tie"]].copy()
    ties["mean_key"] = ties["mean"].fillna(float("inf"))
    order = {name: i for i, name in enumerate(rule["sweep_order"])}
    ties["sweep_key"] = ties["sweep"].map(order).fillna(len(order))
    ties["t_key"] = (ties["name"] != rule["reading"]).astype(int)
    return ties.sort_values(["mean_key", "t_key", "sweep_key", "point"]).iloc[0]


def candidates_markdown(table: pd.DataFrame, rule: dict) -> str:
    controls = rule["controls"]
    lines = ["| sweep | point | algo | success [95% CI] | min / max / mean steps [95% CI] | "
             + " | ".join(controls) + " |", "|" + "---|" * (5 + len(controls))]
    for r in table.to_dict("records"):
        steps = (f"{r['min']:.0f} / {r['max']:.0f} / {r['mean']:.1f} {r['mean_ci']}"
                 if r["mean"] == r["mean"] else "-")
        lines.append(f"| {r['sweep'].removeprefix('acrobot_book_')} | {r['name']} | {r['algo']} | "
                     f"{100 * r['success']:.1f}% {r['success_ci']} | {steps} | "
                     + " | ".join(f"{100 * r[c]:.1f}%" for c in controls) + " |")
    return "\n".join(lines)


def acrobot_preset(args: argparse.Namespace) -> None:
    rule = load_rule("acrobot_preset")
    table = pd.concat([candidates(f, rule) for f in args.folders], ignore_index=True)
    if args.markdown:
        print(candidates_markdown(table, rule))
        return
    for algo in rule["agents"]:
        if (table["algo"] == algo).any():
            c = choose_agent_preset(table, algo, rule)
            print(f"{algo}: {c['sweep']} point {c['point']} ({c['name']}): success {100 * c['success']:.1f}%, "
                  f"mean steps {c['mean']:.1f}\n  agent_kwargs {json.dumps(c['agent_kwargs'])}")


# --- generic_preset: selection runs of the generic preset ----------------------------------------------

def evaluate(agent, env_id: str, rule: dict) -> float:
    """The mean return of ``eval_episodes`` deterministic episodes, reset seeds eval_seed_base + i."""
    import gymnasium as gym
    import numpy as np

    env = gym.make(env_id)
    returns = []
    for i in range(rule["eval_episodes"]):
        obs, _ = env.reset(seed=rule["eval_seed_base"] + i)
        done, total = False, 0.0
        while not done:
            action, _ = agent.predict(obs, deterministic=True)
            obs, r, terminated, truncated, _ = env.step(action)
            total += r
            done = terminated or truncated
        returns.append(total)
    return float(np.mean(returns))


def selection_run(algo: str, env_id: str, seed: int, budget: int, every: int, overrides: dict,
                  rule: dict) -> tuple[list[float], float]:
    """One selection seed: the evaluation curve (one point per ``every`` steps) and the training seconds."""
    import time

    import gymnasium as gym

    import kac_gym  # noqa: F401  (registers the env ids)
    from kac_gym.agents import make_agent

    agent = make_agent(algo, gym.make(env_id), seed=seed, **overrides)
    curve, train = [], 0.0
    for k in range(budget // every):
        t = time.perf_counter()
        agent.learn(every, reset_num_timesteps=(k == 0))
        train += time.perf_counter() - t
        curve.append(round(evaluate(agent, env_id, rule), 1))
    return curve, train


def generic_preset(args: argparse.Namespace) -> None:
    import csv
    import subprocess

    rule = load_rule("generic_preset")
    out = args.out or HERE / rule["out"]
    commit = subprocess.run(["git", "log", "-1", "--format=%h", "--", rule["preset_file"]],
                            capture_output=True, text=True, cwd=HERE.parent).stdout.strip()
    new = not out.exists()
    with out.open("a", newline="") as f:
        writer = csv.writer(f)
        if new:
            writer.writerow(["algo", "env", "budget", "seed", "overrides", "preset", "final_return",
                             "best_return", "train_s", "curve"])
        for seed in range(args.seeds):
            curve, train = selection_run(args.algo, args.env_id, seed, args.budget, args.every, args.overrides, rule)
            print(args.algo, seed, f"{train:.1f}s", curve, flush=True)
            writer.writerow([args.algo, args.env_id, args.budget, seed, json.dumps(args.overrides, sort_keys=True),
                             commit, curve[-1], max(curve), round(train, 1), " ".join(map(str, curve))])
            f.flush()


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    studies = p.add_subparsers(dest="study", required=True)
    reading = studies.add_parser("acrobot_reading", help="Table III's reading of the acrobot, from sweeps")
    mode = reading.add_mutually_exclusive_group()
    mode.add_argument("--markdown", action="store_true", help="the readings as REPLICATION.md's table")
    mode.add_argument("--confirm", action="store_true", help="the paired tests on kac-bench acrobot folders")
    reading.add_argument("folders", nargs="+", type=Path)
    reading.set_defaults(run=acrobot_reading)
    preset = studies.add_parser("acrobot_preset", help="the agents' acrobot presets, from the acrobot_book_* sweeps")
    preset.add_argument("--markdown", action="store_true", help="the candidates as REPLICATION.md's table")
    preset.add_argument("folders", nargs="+", type=Path)
    preset.set_defaults(run=acrobot_preset)
    generic = studies.add_parser("generic_preset", help="selection runs of one setting of the generic preset")
    generic.add_argument("algo")
    generic.add_argument("env_id")
    generic.add_argument("budget", type=int)
    generic.add_argument("every", type=int, help="evaluate every EVERY env steps")
    generic.add_argument("seeds", type=int, help="selection seeds 0 .. SEEDS-1")
    generic.add_argument("overrides", nargs="?", type=json.loads, default={},
                         help="JSON object of keyword arguments on top of the preset")
    generic.add_argument("--out", type=Path, help="the CSV to append to (default: the rule's out)")
    generic.set_defaults(run=generic_preset)
    return p


def main(argv: list[str] | None = None) -> None:
    args = parser().parse_args(argv)
    args.run(args)


if __name__ == "__main__":
    main()
