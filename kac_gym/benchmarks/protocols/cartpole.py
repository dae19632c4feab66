"""Cart-pole protocol of Table II (the paper's section IV.A; ``docs/results.md``): ``kac-bench cartpole``.

R independent runs, each a fresh agent seeded from (base seed, run index), at
most ``max_trials`` trials; a run succeeds at the first trial that lasts
``success_steps`` steps without failure. Per run: success, trials to success
(1-based index of the successful trial; trials run if none), env steps, wall
time. Summary (over successful runs): min / max / mean / median trials to
success and a bootstrap 95% CI of the mean, printed beside the paper's Table
II (Wang & Zhao, IJCNN 2014: 100 runs of at most 2000 trials).

The task ``run_cartpole`` is imported by workers: pandas only in the summary.
"""

import time

import numpy as np

from kac_gym.benchmarks.execution import (Job, RunResult, TableRun, make_env, recorded_trajectory, saved_model,
                                          step_seconds)
from kac_gym.benchmarks.store import OutputSpec

DEFAULT_ALGOS = "kac,fast-ahc,ac"

RUN_COLUMNS = ["algo", "run", "seed", "success", "trials", "env_steps", "wall_s"]
TRIAL_COLUMNS = ["algo", "run", "trial", "steps"]
STATE_COLUMNS = ("x", "x_dot", "theta", "theta_dot")

CARTPOLE_OUTPUT = OutputSpec(prefix="cartpole", run_columns=RUN_COLUMNS,
                             trial_columns=TRIAL_COLUMNS, trial_key="run",
                             state_columns=STATE_COLUMNS)


def run_cartpole(job: Job, params: dict) -> RunResult:
    """One Table II run: learn until the first ``success_steps``-step trial."""
    from kac_gym.agents import make_agent

    start = time.perf_counter()
    env = make_env("cartpole", params["success_steps"], job.env_kwargs)
    agent = make_agent(job.algo, env, seed=job.seed, **job.agent_kwargs)
    res = agent.learn_trials(max_trials=params["max_trials"], max_steps=params["success_steps"],
                             stop_on_success=True, record_trajectory=True,
                             reset_options=job.reset or None)
    wall_s = time.perf_counter() - start - res.compile_s  # without compilation
    steps = np.asarray(res.trial_steps, dtype=np.int64)
    success = res.first_success is not None
    trials = int(res.first_success) if success else len(steps)
    row = {"success": success, "trials": trials, "env_steps": int(res.env_steps),
           "wall_s": round(wall_s, 6)}
    trials_data = {"trial": np.arange(1, len(steps) + 1), "steps": steps}
    return RunResult(job=job, row=row, trials=trials_data, compile_s=res.compile_s,
                     trajectory=recorded_trajectory(res, trials, success, step_seconds("cartpole", env)),
                     model=saved_model(agent, params))


# ----------------------------------------------------------------------------- the command

def add_arguments(p) -> None:
    """The options of ``kac-bench cartpole``."""
    p.add_argument("--runs", type=int, default=100, help="independent runs (default: 100)")
    p.add_argument("--max-trials", type=int, default=2000, help="trials per run (default: 2000)")
    p.add_argument("--success-steps", type=int, default=12000,
                   help="steps without failure that make a trial a success (default: 12000)")


def counts(args) -> dict:
    """Options that must be >= 1."""
    return {"runs": args.runs, "max_trials": args.max_trials, "success_steps": args.success_steps}


def env_factory(args, env_args: dict):
    """The env of every run."""
    return lambda: make_env("cartpole", args.success_steps, env_args)


def plan(args, request) -> TableRun:
    """Table II with the checked input."""
    protocol = {"command": "cartpole", "runs": args.runs, "max_trials": args.max_trials,
                "success_steps": args.success_steps, "seed": args.seed, "algos": request.algos,
                "agent_args": request.agent_args, "env_args": request.env_args}
    return TableRun(
        command="cartpole", spec=CARTPOLE_OUTPUT, task=run_cartpole,
        params={"max_trials": args.max_trials, "success_steps": args.success_steps},
        warmup_params={"max_trials": 1},
        protocol=protocol, algos=request.algos, runs=args.runs,
        summarize=lambda runs, trials, algos: summarize_runs(runs, algos),
        format_table=lambda summary: format_trials_table(summary, PAPER_TABLE_II),
        title=f"Cart-pole (Table II): {args.runs} runs, at most {args.max_trials} trials, "
              f"success = {args.success_steps} steps; trials over successful runs",
        plot=plot_folder)


def plot_folder(out) -> list:
    """Trials to success, the learning curve and the trajectories of a cart-pole folder."""
    from kac_gym.benchmarks.plots import plot_tables

    return plot_tables(out, "cartpole")


# ----------------------------------------------------------------------------- the table

# algo: (min, max, mean, success rate) of the paper's Table II
PAPER_TABLE_II = {
    "kac": (11, 954, 192, 0.98),
    "fast-ahc": (12, 709, 217, 0.98),
    "ac": (10, 1957, 306, 0.97),
}
SUMMARY_COLUMNS = [
    "algo", "runs", "successes", "success_rate", "min_trials", "max_trials", "mean_trials",
    "median_trials", "mean_ci_low", "mean_ci_high", "env_steps", "wall_s",
]


def _trials_stats(successful_trials) -> dict:
    """min / max / mean / median and CI of trials to success."""
    from kac_gym.benchmarks.statistics import bootstrap_mean_ci

    t = successful_trials.to_numpy(dtype=np.float64)
    if t.size == 0:
        return dict(min_trials=np.nan, max_trials=np.nan, mean_trials=np.nan,
                    median_trials=np.nan, mean_ci_low=np.nan, mean_ci_high=np.nan)
    low, high = bootstrap_mean_ci(t)
    return dict(min_trials=int(t.min()), max_trials=int(t.max()), mean_trials=float(t.mean()),
                median_trials=float(np.median(t)), mean_ci_low=low, mean_ci_high=high)


def summarize_runs(runs, algos: list[str]):
    """One row per algorithm (in ``algos`` order) of a runs table (Table II style)."""
    import pandas as pd

    rows = []
    for algo in algos:
        r = runs[runs["algo"] == algo]
        ok = r[r["success"].astype(bool)]
        rows.append(dict(algo=algo, runs=len(r), successes=len(ok),
                         success_rate=len(ok) / len(r) if len(r) else np.nan,
                         **_trials_stats(ok["trials"]),
                         env_steps=int(r["env_steps"].sum()), wall_s=round(float(r["wall_s"].sum()), 6)))
    return pd.DataFrame(rows, columns=SUMMARY_COLUMNS)


def format_trials_table(summary, paper: dict | None) -> str:
    """Cart-pole style table (trials to success) with the paper's numbers."""
    import pandas as pd

    from kac_gym.benchmarks.statistics import number_text as _num
    from kac_gym.benchmarks.statistics import paper_cells
    from kac_gym.benchmarks.text_table import fit_table

    rows = []
    for s in summary.to_dict("records"):
        row = {
            "algo": s["algo"],
            "success": f"{s['successes']}/{s['runs']} ({_num(100 * s['success_rate'], 1)}%)",
            "min/max/mean trials": f"{_num(s['min_trials'])}/{_num(s['max_trials'])}/"
                                   f"{_num(s['mean_trials'], 1)}",
            "95% CI of mean": f"[{_num(s['mean_ci_low'], 1)}, {_num(s['mean_ci_high'], 1)}]",
            "median": _num(s["median_trials"], 1),
        }
        rows.append({**row, **paper_cells(s["algo"], paper)})
    return fit_table(pd.DataFrame(rows))
