"""A protocol written only against the documented interface (kac_gym/benchmarks/protocols/__init__.py).

One run: a kac_gym agent learns ``--steps`` env steps of KACCartPole-v0 with
``learn()``; its row is the number of episodes. Used by
tests/test_benchmarks_layout.py to show that a new protocol is one module
plus one registration.
"""

import numpy as np

from kac_gym.benchmarks.execution import RunResult, TableRun, make_env
from kac_gym.benchmarks.store import OutputSpec

DEFAULT_ALGOS = "ac"
OUTPUT = OutputSpec(prefix="toy", run_columns=["algo", "run", "seed", "trials", "env_steps", "wall_s"],
                    trial_columns=["algo", "run", "trial", "steps"], trial_key="run")


def add_arguments(p) -> None:
    p.add_argument("--runs", type=int, default=2)
    p.add_argument("--steps", type=int, default=300)


def counts(args) -> dict:
    return {"runs": args.runs, "budget": args.steps}


def env_factory(args, env_args: dict):
    return lambda: make_env("cartpole", 12000, env_args)


def run_toy(job, params) -> RunResult:
    from kac_gym.agents import make_agent

    agent = make_agent(job.algo, make_env("cartpole", 12000, job.env_kwargs), seed=job.seed,
                       **job.agent_kwargs)
    agent.learn(params["steps"])
    lengths = np.asarray([e["l"] for e in agent.ep_info_buffer] or [0], dtype=np.int64)
    return RunResult(job=job, row={"trials": len(lengths), "env_steps": params["steps"], "wall_s": 0.0},
                     trials={"trial": np.arange(1, len(lengths) + 1), "steps": lengths})


def summarize(runs, trials, algos):
    import pandas as pd

    return pd.DataFrame({"algo": algos,
                         "episodes": [int(runs.loc[runs["algo"] == a, "trials"].sum()) for a in algos]})


def plan(args, request) -> TableRun:
    protocol = {"command": "toy", "runs": args.runs, "steps": args.steps, "seed": args.seed,
                "algos": request.algos, "agent_args": request.agent_args,
                "env_args": request.env_args}
    return TableRun(command="toy", spec=OUTPUT, task=run_toy, params={"steps": args.steps},
                    protocol=protocol, algos=request.algos, runs=args.runs, summarize=summarize,
                    format_table=lambda summary: summary.to_string(index=False), title="toy",
                    warm_algos=[])


#: folders ``kac-bench plot`` asked this protocol about
PLOT_CALLS: list = []


def plot_folder(out) -> list:
    PLOT_CALLS.append(out)
    return []
