"""``kac-bench sb3``: every algorithm on one protocol and step budget (SB3 baselines and ours).

An episode is a trial. Every run has the same budget of env steps:

- cart-pole: consecutive episodes until the first success (an episode that
  lasts ``episode_steps``, the TimeLimit, without failure) or the budget;
- acrobot: consecutive episodes of at most ``episode_steps`` steps from rest
  for the whole budget (the run does *not* stop at its first success); a
  success is an episode that reaches the goal.

Every episode's steps and success are recorded (the last one may be cut by
the budget: it is recorded as it stands, unsuccessful, so the steps of a
run's episodes add up to its ``env_steps``). The run row holds when the
first success came: env steps, episodes, wall-clock seconds and CPU seconds
(``time.process_time`` of the worker) since the run started.

SB3 algorithms are watched by a callback that reads ``dones`` / ``infos`` at
each step and stops training at the budget (PPO / A2C would otherwise finish
their last rollout) and, on the cart-pole, at the first success. The kac_gym
agents use ``learn_trials(total_timesteps=budget)``; on the acrobot it is
split at the first success (one call with ``stop_on_success=True``, then one
with ``stop_on_success=False`` for the rest of the budget), which gives the
same episodes as a single ``stop_on_success=False`` call (tested) and times
the first success. Timing starts after the one-off costs of a worker: the
torch / SB3 imports, and numba's compilation of the loop (a 10-step warm-up
per agent class and worker). torch and SB3 are imported inside the worker
only, with one torch thread.
"""

import time

import numpy as np

from kac_gym.benchmarks.execution import Job, RunResult, TableRun, make_env
from kac_gym.benchmarks.protocols.sb3_models import OFF_POLICY_ALGOS, SB3_ALGOS, build_sb3_model
from kac_gym.benchmarks.store import OutputSpec

DEFAULT_ALGOS = "sac,td3,ddpg,ppo,a2c,kac"

RUN_COLUMNS = ["algo", "run", "seed", "success", "trials", "env_steps", "wall_s", "cpu_s",
               "steps_per_s", "success_trial", "success_env_steps", "success_wall_s",
               "success_cpu_s"]
TRIAL_COLUMNS = ["algo", "run", "trial", "success", "steps"]


def sb3_output(env: str) -> OutputSpec:
    """Output files of ``kac-bench sb3 --env ENV`` (prefix ``sb3_ENV``)."""
    return OutputSpec(prefix=f"sb3_{env}", run_columns=RUN_COLUMNS,
                      trial_columns=TRIAL_COLUMNS, trial_key="run")


def stops_on_success(env: str) -> bool:
    """Whether a run of ``env`` ends at its first success (cart-pole) or spends the budget (acrobot)."""
    return env == "cartpole"


def schedule_jobs(jobs: list[Job], off_policy_runs: int) -> list[Job]:
    """Keep ``off_policy_runs`` runs of SAC / TD3 / DDPG and run the cheap algorithms first.

    The order only decides what is finished when a long comparison is
    stopped (every job depends on its own seed alone): all runs of PPO, A2C
    and the kac_gym agents first, then SAC / TD3 / DDPG run-major (run 0 of
    each, then run 1, ...), so a stopped comparison has the same number of
    runs of each slow algorithm, give or take one.
    """
    kept = [j for j in jobs if j.algo not in OFF_POLICY_ALGOS or j.run < off_policy_runs]
    return sorted(kept, key=lambda j: (j.algo in OFF_POLICY_ALGOS, j.run))


class _Clock:
    """Wall-clock and CPU seconds since the clock was made."""

    def __init__(self):
        self.wall0, self.cpu0 = time.perf_counter(), time.process_time()

    def read(self) -> tuple[float, float]:
        """(wall seconds, CPU seconds) elapsed."""
        return time.perf_counter() - self.wall0, time.process_time() - self.cpu0


def run_sb3(job: Job, params: dict) -> RunResult:
    """One run of one algorithm (SB3 or kac_gym) on the budget protocol."""
    if job.algo in SB3_ALGOS:
        import stable_baselines3  # noqa: F401  one-off import cost, not timed
    else:
        _warm_up(job.algo, params)
    clock = _Clock()
    env = make_env(params["env"], params["episode_steps"], job.env_kwargs)
    learn = _learn_sb3 if job.algo in SB3_ALGOS else _learn_kac
    lengths, successes, first = learn(job, env, params, clock)
    wall_s, cpu_s = clock.read()
    env.close()
    env_steps = int(np.sum(lengths))
    hits = np.flatnonzero(successes)
    row = {"success": bool(len(hits)), "trials": len(lengths), "env_steps": env_steps,
           "wall_s": round(wall_s, 6), "cpu_s": round(cpu_s, 6),
           "steps_per_s": round(env_steps / wall_s, 3) if wall_s > 0 else "",
           **_first_success(lengths, hits, first)}
    data = {"trial": np.arange(1, len(lengths) + 1), "success": np.asarray(successes, bool),
            "steps": np.asarray(lengths, np.int64)}
    return RunResult(job=job, row=row, trials=data)


def _first_success(lengths: list[int], hits: np.ndarray, first) -> dict:
    """The ``success_*`` columns: when the first success came ("" if none)."""
    if not len(hits):
        return {"success_trial": "", "success_env_steps": "", "success_wall_s": "",
                "success_cpu_s": ""}
    return {"success_trial": int(hits[0]) + 1,
            "success_env_steps": int(np.sum(lengths[: hits[0] + 1])),
            "success_wall_s": round(first[0], 6), "success_cpu_s": round(first[1], 6)}


_WARM: set[str] = set()


def _warm_up(algo: str, params: dict) -> None:
    """Compile the agent's loop once per worker (10 steps on a throwaway agent)."""
    if algo in _WARM:
        return
    from kac_gym.agents import make_agent

    env = make_env(params["env"], params["episode_steps"])
    make_agent(algo, env, seed=0).learn_trials(max_trials=1, max_steps=10,
                                               record_trajectory=False, total_timesteps=10)
    env.close()
    _WARM.add(algo)


def _learn_kac(job: Job, env, params: dict, clock: _Clock):
    """A kac_gym agent in the compiled loop; returns (lengths, successes, (wall, cpu) at success)."""
    from kac_gym.agents import make_agent

    agent = make_agent(job.algo, env, seed=job.seed, **job.agent_kwargs)
    budget, steps = params["budget"], params["episode_steps"]
    res = agent.learn_trials(max_trials=budget, max_steps=steps, stop_on_success=True,
                             record_trajectory=False, total_timesteps=budget)
    first = clock.read()
    lengths, successes = list(res.trial_steps), list(res.trial_success)
    left = budget - res.env_steps
    if not stops_on_success(params["env"]) and left > 0:
        rest = agent.learn_trials(max_trials=left, max_steps=steps, stop_on_success=False,
                                  record_trajectory=False, total_timesteps=left)
        lengths += list(rest.trial_steps)
        successes += list(rest.trial_success)
    return lengths, successes, first


def _learn_sb3(job: Job, env, params: dict, clock: _Clock):
    """An SB3 algorithm until the budget (cart-pole: or the first success)."""
    model = build_sb3_model(job.algo, env, job.seed, params["hyperparams"][job.algo])
    callback = trial_callback(params["env"], params["episode_steps"], params["budget"], clock)
    model.learn(total_timesteps=params["budget"], callback=callback)
    callback.close_partial_episode()
    return callback.lengths, callback.successes, callback.first_success


def trial_callback(env_name: str, episode_steps: int, budget: int, clock: _Clock | None = None):
    """A ``BaseCallback`` that records episodes, times the first success, enforces the budget."""
    from stable_baselines3.common.callbacks import BaseCallback

    stop_at_success = stops_on_success(env_name)
    clock = clock or _Clock()

    class TrialCallback(BaseCallback):
        """Episode lengths and successes of a single-env run; returns False to stop."""

        def __init__(self):
            super().__init__()
            self.lengths: list[int] = []
            self.successes: list[bool] = []
            self.first_success: tuple[float, float] | None = None
            self._steps = 0
            self._total = 0

        def _on_step(self) -> bool:
            self._steps += 1
            self._total += 1
            if self.locals["dones"][0]:
                info = self.locals["infos"][0]
                truncated = bool(info.get("TimeLimit.truncated", False))
                if env_name == "cartpole":
                    success = truncated and self._steps >= episode_steps
                else:
                    success = not truncated
                self.lengths.append(self._steps)
                self.successes.append(success)
                self._steps = 0
                if success and self.first_success is None:
                    self.first_success = clock.read()
                    if stop_at_success:
                        return False
            return self._total < budget

        def close_partial_episode(self) -> None:
            """Record an episode cut by the budget (unsuccessful)."""
            if self._steps:
                self.lengths.append(self._steps)
                self.successes.append(False)
                self._steps = 0

    return TrialCallback()


# ----------------------------------------------------------------------------- the command

def add_arguments(p) -> None:
    """The options of ``kac-bench sb3``."""
    p.add_argument("--env", choices=["cartpole", "acrobot"], default="cartpole",
                   help="task: KACCartPole-v0 (episodes end at a failure or after --success-steps) "
                        "or KACAcrobot-v0 (at the goal or after --max-steps) (default: cartpole)")
    p.add_argument("--runs", type=int, default=5, help="runs per algorithm (default: 5)")
    p.add_argument("--off-policy-runs", type=int, default=None,
                   help="runs of SAC, TD3 and DDPG, which run last (default: --runs)")
    p.add_argument("--budget", type=int, default=100_000,
                   help="env steps per run; cart-pole runs stop earlier at their first success, "
                        "acrobot runs spend it all (default: 100000)")
    p.add_argument("--success-steps", type=int, default=12000,
                   help="cart-pole: episode length that is a success (default: 12000)")
    p.add_argument("--max-steps", type=int, default=300,
                   help="acrobot: episode length limit (default: 300)")
    p.add_argument("--hyperparams", default=None,
                   help="SB3 hyperparameter file (default: the committed kac_gym/benchmarks/sb3_hyperparams.toml)")


def _off_policy_runs(args) -> int:
    return args.runs if args.off_policy_runs is None else args.off_policy_runs


def _episode_steps(args) -> int:
    return args.success_steps if args.env == "cartpole" else args.max_steps


def counts(args) -> dict:
    """Options that must be >= 1."""
    return {"runs": args.runs, "budget": args.budget, "success_steps": args.success_steps,
            "max_steps": args.max_steps, "off_policy_runs": _off_policy_runs(args)}


def known_algos() -> list[str]:
    """SB3's algorithms and the kac_gym agents."""
    from kac_gym.agents import ALGOS

    return [*SB3_ALGOS, *ALGOS]


def hyperparams_env(args) -> str:
    """The section of the SB3 hyperparameter file: the task."""
    return args.env


def env_factory(args, env_args: dict):
    """The env of every run."""
    return lambda: make_env(args.env, _episode_steps(args), env_args)


def plan(args, request) -> TableRun:
    """The comparison on ``--env`` with the checked input."""
    from kac_gym.benchmarks.protocols.sb3_report import format_comparison, summarize_protocol, title

    off_policy_runs = _off_policy_runs(args)
    command = f"sb3_{args.env}"
    protocol = {"command": command, "env": args.env, "runs": args.runs,
                "off_policy_runs": off_policy_runs, "budget": args.budget,
                "episode_steps": _episode_steps(args), "seed": args.seed,
                "algos": request.algos, "agent_args": request.agent_args,
                "env_args": request.env_args, "hyperparams": request.hyperparams}
    return TableRun(
        command=command, spec=sb3_output(args.env), task=run_sb3,
        params={"env": args.env, "budget": args.budget, "episode_steps": _episode_steps(args),
                "hyperparams": request.hyperparams},
        protocol=protocol, algos=request.algos, runs=args.runs,
        schedule=lambda jobs: schedule_jobs(jobs, off_policy_runs),
        summarize=lambda runs, trials, algos: summarize_protocol(runs, trials, protocol),
        format_table=lambda summary: format_comparison(summary, args.env),
        warm_algos=request.our_algos, warmup_params={"budget": 1},
        title=title(protocol), plot=lambda out: plot_folder(out, [args.env], summaries=False),
        with_sb3=bool(request.sb3_algos))


def plot_folder(out, envs=("cartpole", "acrobot"), summaries: bool = True) -> list:
    """The comparisons' plots of a folder; with ``summaries``, first rewrite (and print)
    each comparison's summary from its finished runs (``kac-bench plot DIR``)."""
    from kac_gym.benchmarks.protocols.sb3_plots import plot_comparison_folder
    from kac_gym.benchmarks.protocols.sb3_report import report_directory

    files = report_directory(out, envs, sb3_output) if summaries else []
    return files + plot_comparison_folder(out, envs)
