"""Acrobot protocol of Table III (the paper's section IV.B; ``docs/results.md``): ``kac-bench acrobot``.

Per seed, one agent learns over ``trials`` consecutive trials of at most
``max_steps`` steps, each from rest; per trial: reached the goal, steps.
Summary: min / max / mean / median steps over successful trials, success rate
over all trials of all seeds, printed beside the paper's Table III (1000
trials of at most 300 steps).

The task ``run_acrobot`` is imported by workers: pandas only in the summary.
"""

import time

import numpy as np

from kac_gym.benchmarks.execution import (Job, RunResult, TableRun, Trajectory, make_env, recorded_trajectory,
                                          saved_model, step_seconds)
from kac_gym.benchmarks.store import OutputSpec

DEFAULT_ALGOS = "kac,fast-ahc,ac,frozen,random"

RUN_COLUMNS = ["algo", "run", "seed", "trials", "successes", "env_steps", "wall_s"]
TRIAL_COLUMNS = ["algo", "seed", "trial", "success", "steps"]
STATE_COLUMNS = ("theta1", "theta2", "dtheta1", "dtheta2")

ACROBOT_OUTPUT = OutputSpec(prefix="acrobot", run_columns=RUN_COLUMNS,
                            trial_columns=TRIAL_COLUMNS, trial_key="seed",
                            state_columns=STATE_COLUMNS)


def run_acrobot(job: Job, params: dict) -> RunResult:
    """One seed of Table III: ``trials`` trials, learning throughout."""
    from kac_gym.agents import make_agent

    start = time.perf_counter()
    env = make_env("acrobot", params["max_steps"], job.env_kwargs)
    agent = make_agent(job.algo, env, seed=job.seed, **job.agent_kwargs)
    res = agent.learn_trials(max_trials=params["trials"], max_steps=params["max_steps"],
                             stop_on_success=False, record_trajectory=True,
                             reset_options=job.reset or None)
    wall_s = time.perf_counter() - start - res.compile_s  # without compilation
    steps = np.asarray(res.trial_steps, dtype=np.int64)
    success = np.asarray(res.trial_success, dtype=bool)
    row = {"trials": len(steps), "successes": int(success.sum()),
           "env_steps": int(res.env_steps), "wall_s": round(wall_s, 6)}
    trials_data = {"trial": np.arange(1, len(steps) + 1), "success": success, "steps": steps}
    return RunResult(job=job, row=row, trials=trials_data, compile_s=res.compile_s,
                     trajectory=_trajectory(res, success, step_seconds("acrobot", env)),
                     model=saved_model(agent, params))


def _trajectory(res, success: np.ndarray, dt: float) -> Trajectory | None:
    """The recorded trajectory: the last successful trial (or the last trial)."""
    hits = np.flatnonzero(success)
    trial = int(hits[-1]) + 1 if len(hits) else len(success)
    return recorded_trajectory(res, trial, bool(len(hits)), dt)


# ----------------------------------------------------------------------------- the command

def add_arguments(p) -> None:
    """The options of ``kac-bench acrobot``."""
    p.add_argument("--trials", type=int, default=1000, help="trials per seed (default: 1000)")
    p.add_argument("--max-steps", type=int, default=300, help="steps per trial (default: 300)")
    p.add_argument("--seeds", type=int, default=10, help="seeds (agents) per algorithm (default: 10)")


def counts(args) -> dict:
    """Options that must be >= 1."""
    return {"trials": args.trials, "max_steps": args.max_steps, "seeds": args.seeds}


def env_factory(args, env_args: dict):
    """The env of every seed."""
    return lambda: make_env("acrobot", args.max_steps, env_args)


def plan(args, request) -> TableRun:
    """Table III with the checked input."""
    protocol = {"command": "acrobot", "runs": args.seeds, "trials": args.trials,
                "max_steps": args.max_steps, "seed": args.seed, "algos": request.algos,
                "agent_args": request.agent_args, "env_args": request.env_args}
    return TableRun(
        command="acrobot", spec=ACROBOT_OUTPUT, task=run_acrobot,
        params={"trials": args.trials, "max_steps": args.max_steps},
        warmup_params={"trials": 1},
        protocol=protocol, algos=request.algos, runs=args.seeds,
        summarize=summarize_acrobot,
        format_table=lambda summary: format_steps_table(summary, PAPER_TABLE_III),
        title=f"Acrobot (Table III): {args.seeds} seeds x {args.trials} trials of at most "
              f"{args.max_steps} steps; steps over successful trials",
        plot=plot_folder)


def plot_folder(out) -> list:
    """Steps per success, the learning curve and the trajectories of an acrobot folder."""
    from kac_gym.benchmarks.plots import plot_tables

    return plot_tables(out, "acrobot")


# ----------------------------------------------------------------------------- the table

# algo: (min, max, mean, success rate) of the paper's Table III
PAPER_TABLE_III = {
    "kac": (56, 290, 157, 0.999),
    "fast-ahc": (62, 298, 171, 0.996),
    "ac": (80, 299, 171, 0.997),
}
SUMMARY_COLUMNS = [
    "algo", "seeds", "trials", "successes", "success_rate", "min_steps", "max_steps",
    "mean_steps", "median_steps", "env_steps", "wall_s",
]


def summarize_acrobot(runs, trials, algos: list[str]):
    """One row per algorithm of the acrobot trials (Table III style)."""
    import pandas as pd

    rows = []
    for algo in algos:
        r = runs[runs["algo"] == algo]
        t = trials[trials["algo"] == algo]
        ok = t.loc[t["success"].astype(bool), "steps"].to_numpy(dtype=np.float64)
        have = ok.size > 0
        rows.append(dict(
            algo=algo, seeds=len(r), trials=len(t), successes=int(ok.size),
            success_rate=ok.size / len(t) if len(t) else np.nan,
            min_steps=int(ok.min()) if have else np.nan, max_steps=int(ok.max()) if have else np.nan,
            mean_steps=float(ok.mean()) if have else np.nan,
            median_steps=float(np.median(ok)) if have else np.nan,
            env_steps=int(r["env_steps"].sum()), wall_s=round(float(r["wall_s"].sum()), 6)))
    return pd.DataFrame(rows, columns=SUMMARY_COLUMNS)


def format_steps_table(summary, paper: dict | None) -> str:
    """Acrobot style table (steps per successful trial) with the paper's numbers."""
    import pandas as pd

    from kac_gym.benchmarks.statistics import number_text as _num
    from kac_gym.benchmarks.statistics import paper_cells
    from kac_gym.benchmarks.text_table import fit_table

    rows = []
    for s in summary.to_dict("records"):
        rows.append({
            "algo": s["algo"],
            "success": f"{s['successes']}/{s['trials']} ({_num(100 * s['success_rate'], 1)}%)",
            "min/max/mean steps": f"{_num(s['min_steps'])}/{_num(s['max_steps'])}/"
                                  f"{_num(s['mean_steps'], 1)}",
            "median": _num(s["median_steps"], 1),
            "seeds": s["seeds"],
            **paper_cells(s["algo"], paper),
        })
    return fit_table(pd.DataFrame(rows))
