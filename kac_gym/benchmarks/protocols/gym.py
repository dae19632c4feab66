"""``kac-bench gym``: any Gymnasium env with a Box or a Discrete action, evaluation-return protocol.

Same machinery as the other table commands: ``config.json`` protocol check,
run-major jobs with ``run_seed`` seeds, the results store (``gym_runs.csv``
one row per run, ``gym_trials.csv`` one row per evaluation point), a summary
with 95% CIs and the learning-curve plot (:mod:`.gym_report`). Algorithms may
be added to a folder by later invocations (SB3's and ours are run apart).


A run trains one algorithm for ``budget`` env steps on ``gymnasium.make(env_id)``
and, every ``eval_every`` env steps, evaluates the deterministic policy on
``eval_episodes`` episodes of a separate env reset with held-out seeds (the
same seeds for every algorithm, run and evaluation point, never a training
seed). The mean of those episode returns is one point of the learning curve.

- kac_gym agents: ``learn(eval_every, reset_num_timesteps=False)`` between
  evaluations (the episode in progress continues), then ``predict(...,
  deterministic=True)`` (the actor's mean, eq. 10; no noise is drawn, so the
  evaluation does not change the training stream);
- the no-learning controls (``--algos frozen,random``): ``frozen`` is KAC
  with alpha = beta = 0 (it runs ``learn()`` and learns nothing; its
  deterministic action is the actor's mean 0, the middle of the action
  box; on a Discrete action the greedy action of equal preferences, the
  first one); ``random`` is not trained and acts uniformly at random in the
  evaluations too (its own seeded stream);
- a Discrete action takes the agents' softmax actor (and SB3's DQN, PPO,
  A2C; SAC / TD3 / DDPG are refused there, DQN on a Box);
- SB3: one ``learn(budget)`` with a callback that evaluates every
  ``eval_every`` steps; ``normalize = true`` in the hyperparameter file wraps
  the training env in ``VecNormalize`` (the zoo setting), and the evaluation
  then feeds the policy the training env's normalized observations.

``train_wall_s`` counts training only (the evaluations are timed apart), so
"wall-clock to reach the target" is training time. A run *reaches* the
target at its first evaluation point whose mean return is >= ``target``.
Imported by workers: no pandas, torch / SB3 only inside SB3 runs.
"""

import time

import numpy as np

from kac_gym.benchmarks.option_checks import UsageError, float_option
from kac_gym.benchmarks.execution import Job, RunResult, TableRun
from kac_gym.benchmarks.store import OutputSpec

DEFAULT_ALGOS = "kac,fast-ahc,ac,sac,ppo"

GYM_PREFIX = "gym"
RUN_COLUMNS = ["algo", "run", "seed", "success", "trials", "env_steps", "final_return",
               "best_return", "steps_to_target", "train_wall_to_target_s", "train_wall_s",
               "wall_s", "steps_per_s"]
EVAL_COLUMNS = ["algo", "run", "eval", "env_steps", "return_mean", "return_std", "train_wall_s"]
GYM_OUTPUT = OutputSpec(prefix=GYM_PREFIX, run_columns=RUN_COLUMNS, trial_columns=EVAL_COLUMNS,
                        trial_key="run")

#: most evaluation points of one run (--budget / --eval-every)
MAX_EVALUATIONS = 10_000
#: the targets of issue 13 (``--target`` default); other envs have none
DEFAULT_TARGETS = {"Pendulum-v1": -250.0, "MountainCarContinuous-v0": 90.0}
#: base of the evaluation episodes' reset seeds (run seeds are ``run_seed`` uint32 draws)
EVAL_SEED_BASE = 2**32


def default_target(env_id: str) -> float | None:
    """``--target``'s default: :data:`DEFAULT_TARGETS`, else the env spec's ``reward_threshold``."""
    if env_id in DEFAULT_TARGETS:
        return DEFAULT_TARGETS[env_id]
    import gymnasium as gym

    try:
        threshold = gym.spec(env_id).reward_threshold
    except gym.error.Error:
        return None
    return None if threshold is None else float(threshold)


def eval_seeds(base_seed: int, episodes: int) -> list[int]:
    """Reset seeds of the evaluation episodes: above every uint32 training seed."""
    return [EVAL_SEED_BASE + 1000 * int(base_seed) + i for i in range(episodes)]


def evaluate(policy, env, seeds: list[int]) -> tuple[float, float]:
    """Mean and std of the returns of ``policy(obs) -> action`` on episodes reset with ``seeds``."""
    returns = []
    for seed in seeds:
        obs, _ = env.reset(seed=seed)
        total, done = 0.0, False
        while not done:
            obs, reward, terminated, truncated, _ = env.step(policy(obs))
            total += float(reward)
            done = terminated or truncated
        returns.append(total)
    return float(np.mean(returns)), float(np.std(returns))


class EvalLog:
    """The learning curve of one run, and the target crossing."""

    def __init__(self, target):
        self.target = target
        self.points: list[tuple[int, float, float, float]] = []

    def add(self, env_steps: int, mean: float, std: float, train_wall: float) -> None:
        self.points.append((int(env_steps), mean, std, train_wall))

    def result(self, job: Job, env_steps: int, train_wall: float, wall: float) -> RunResult:
        steps = np.array([p[0] for p in self.points], dtype=np.int64)
        means = np.array([p[1] for p in self.points])
        hit = np.flatnonzero(means >= self.target) if self.target is not None else np.array([], int)
        first = int(hit[0]) if hit.size else None
        row = {"success": first is not None, "trials": len(self.points), "env_steps": int(env_steps),
               "final_return": round(float(means[-1]), 6) if means.size else float("nan"),
               "best_return": round(float(means.max()), 6) if means.size else float("nan"),
               "steps_to_target": int(steps[first]) if first is not None else "",
               "train_wall_to_target_s": round(self.points[first][3], 6) if first is not None else "",
               "train_wall_s": round(train_wall, 6), "wall_s": round(wall, 6),
               "steps_per_s": round(env_steps / train_wall, 3) if train_wall > 0 else ""}  # a control: no value
        data = {"eval": np.arange(1, len(self.points) + 1), "env_steps": steps,
                "return_mean": np.round(means, 6),
                "return_std": np.round(np.array([p[2] for p in self.points]), 6),
                "train_wall_s": np.round(np.array([p[3] for p in self.points]), 6)}
        return RunResult(job=job, row=row, trials=data)


def run_gym(job: Job, params: dict) -> RunResult:
    """One run of one algorithm (SB3 or kac_gym) on the evaluation-return protocol."""
    import gymnasium as gym

    import kac_gym  # noqa: F401  registers the env ids

    if job.algo in params["hyperparams"]:
        import stable_baselines3  # noqa: F401  (import time is not run time)
    start = time.perf_counter()
    env = gym.make(params["env"], **job.env_kwargs)
    eval_env = gym.make(params["env"], **job.env_kwargs)
    seeds = eval_seeds(params["seed"], params["eval_episodes"])
    log = EvalLog(params["target"])
    if job.algo in params["hyperparams"]:
        env_steps, train_wall = _learn_sb3(job, env, eval_env, seeds, params, log)
    else:
        env_steps, train_wall = _learn_kac(job, env, eval_env, seeds, params, log)
    return log.result(job, env_steps, train_wall, time.perf_counter() - start)


def _learn_kac(job: Job, env, eval_env, seeds, params, log: EvalLog):
    """A kac_gym agent: learn() in chunks of ``eval_every`` steps, evaluating between."""
    from kac_gym.agents import make_agent

    agent = make_agent(job.algo, env, seed=job.seed, **job.agent_kwargs)
    budget, every = params["budget"], params["eval_every"]
    train_wall, done = 0.0, 0

    def policy(obs):
        return agent.predict(obs, deterministic=True)[0]

    while done < budget:
        chunk = min(every, budget - done)
        if hasattr(agent, "learn"):  # the random control has nothing to learn (train s 0, steps/s empty)
            t0 = time.perf_counter()
            agent.learn(chunk, reset_num_timesteps=(done == 0))
            train_wall += time.perf_counter() - t0
        done += chunk
        log.add(done, *evaluate(policy, eval_env, seeds), train_wall)
    return done, train_wall


def _learn_sb3(job: Job, env, eval_env, seeds, params, log: EvalLog):
    """An SB3 algorithm: one learn(budget) with an evaluating callback."""
    from stable_baselines3.common.callbacks import BaseCallback

    from kac_gym.benchmarks.protocols.sb3_models import build_sb3_model

    hyper = dict(params["hyperparams"][job.algo])
    normalize = bool(hyper.pop("normalize", False))
    train_env = env
    if normalize:
        from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

        train_env = VecNormalize(DummyVecEnv([lambda: env]), gamma=hyper.get("gamma", 0.99))
    model = build_sb3_model(job.algo, train_env, job.seed, hyper)
    every = params["eval_every"]

    def policy(obs):
        if normalize:
            obs = train_env.normalize_obs(obs)
        return model.predict(obs, deterministic=True)[0]

    class EvalCallback(BaseCallback):
        """Evaluate every ``every`` env steps; time the evaluations apart."""

        def __init__(self):
            super().__init__()
            self.eval_wall = 0.0
            self.t0 = time.perf_counter()

        def _on_step(self) -> bool:
            n = self.num_timesteps
            if n % every == 0 and n <= params["budget"]:
                t = time.perf_counter()
                train_so_far = t - self.t0 - self.eval_wall
                mean, std = evaluate(policy, eval_env, seeds)
                self.eval_wall += time.perf_counter() - t
                log.add(n, mean, std, train_so_far)
            return True

    callback = EvalCallback()
    model.learn(total_timesteps=params["budget"], callback=callback)
    train_wall = time.perf_counter() - callback.t0 - callback.eval_wall
    return int(model.num_timesteps), train_wall


# ----------------------------------------------------------------------------- the command

def add_arguments(p) -> None:
    """The options of ``kac-bench gym``."""
    p.add_argument("--env", required=True, help="Gymnasium env id, e.g. Pendulum-v1")
    p.add_argument("--runs", type=int, default=10, help="runs per algorithm (default: 10)")
    p.add_argument("--budget", type=int, default=100_000, help="env steps per run (default: 100000)")
    p.add_argument("--eval-every", type=int, default=None,
                   help="env steps between evaluations (default: budget / 20)")
    p.add_argument("--eval-episodes", type=int, default=10,
                   help="deterministic evaluation episodes, held-out seeds (default: 10)")
    p.add_argument("--target", type=float_option("target"), default=None,
                   help="evaluation return that counts as reached (default: -250 on "
                        "Pendulum-v1, 90 on MountainCarContinuous-v0, else the env spec's "
                        "reward_threshold, e.g. 950 on InvertedPendulum-v5)")
    p.add_argument("--hyperparams", default=None,
                   help="SB3 hyperparameter file (default: the committed kac_gym/benchmarks/sb3_hyperparams.toml)")


def _eval_every(args) -> int:
    return args.eval_every if args.eval_every is not None else max(1, args.budget // 20)


def counts(args) -> dict:
    """Options that must be >= 1."""
    return {"runs": args.runs, "budget": args.budget, "eval_every": _eval_every(args),
            "eval_episodes": args.eval_episodes}


def known_algos() -> list[str]:
    """SB3's algorithms, the kac_gym agents and the no-learning controls."""
    from kac_gym.agents import ALGOS, CONTROLS
    from kac_gym.benchmarks.protocols.sb3_models import SB3_ALGOS

    return [*SB3_ALGOS, *ALGOS, *CONTROLS]


def hyperparams_env(args) -> str:
    """The section of the SB3 hyperparameter file: the env id."""
    return args.env


def env_factory(args, env_args: dict):
    """The env of every run, after checking that it exists and has Box spaces."""
    import gymnasium as gym

    from kac_gym.agents import ALGOS, CONTROLS

    algos = [a.strip().lower() for a in args.algos.split(",") if a.strip()]
    ours = [a for a in algos if a in {*ALGOS, *CONTROLS}]
    _check_env(args.env, env_args, ours, algos)
    return lambda: gym.make(args.env, **env_args)


#: SB3 algorithms of Box actions only, and of Discrete actions only
BOX_ONLY_SB3, DISCRETE_ONLY_SB3 = ("sac", "td3", "ddpg"), ("dqn",)


def _check_env(env_id: str, env_args: dict, ours: list[str] | None = None, algos: list[str] | None = None):
    """The env exists and has a Box observation and a Box or Discrete action; a vector action for ``ours``.

    ``ours``: the kac_gym agents and controls asked for; their actor takes a
    Box action of shape (D,) (one weight row per dimension) or a Discrete one
    (the softmax actor), so a matrix action is refused for them. ``algos``:
    every algorithm asked for, checked against the action space (SAC, TD3
    and DDPG need a Box, DQN a Discrete).
    """
    import gymnasium as gym

    import kac_gym  # noqa: F401
    from kac_gym.benchmarks.env_args import check_env_args

    try:
        check_env_args(env_id, env_args)
    except ValueError as exc:
        raise UsageError(f"bad --env-arg: {exc}") from exc
    try:
        env = gym.make(env_id, **env_args)
    except (gym.error.Error, TypeError, ValueError) as exc:
        raise UsageError(f"--env {env_id!r}: {exc}") from exc
    try:
        discrete = isinstance(env.action_space, gym.spaces.Discrete)
        if not (discrete or isinstance(env.action_space, gym.spaces.Box)):
            raise UsageError(f"--env {env_id!r} has a {type(env.action_space).__name__} action "
                             "space; kac-bench gym needs a Box or a Discrete action")
        wrong = [a for a in algos or [] if a in (BOX_ONLY_SB3 if discrete else DISCRETE_ONLY_SB3)]
        if wrong:
            raise UsageError(f"--env {env_id!r} has a {type(env.action_space).__name__} action space, which "
                             f"{', '.join(wrong)} can not take (SAC, TD3 and DDPG need a Box action, DQN a "
                             f"Discrete one)")
        if not isinstance(env.observation_space, gym.spaces.Box):
            raise UsageError(f"--env {env_id!r} has a {type(env.observation_space).__name__} "
                             "observation space; kac-bench gym needs a Box observation")
        if ours and not discrete and len(env.action_space.shape) != 1:
            raise UsageError(f"--env {env_id!r}: action_space must have shape (D,), got "
                             f"{env.action_space.shape}: the kac_gym agents ({', '.join(ours)}) take a vector "
                             f"action; run SB3 algorithms only on this env (e.g. --algos sac,ppo)")
    finally:
        env.close()


def plan(args, request) -> TableRun:
    """The evaluation-return runs of ``--env`` with the checked input."""
    from kac_gym.benchmarks.protocols.gym_report import format_gym_table, gym_title, summarize_gym

    every = _eval_every(args)
    if args.budget // every > MAX_EVALUATIONS:  # each evaluation is a row held in memory
        raise UsageError(f"--budget / --eval-every = {args.budget // every} evaluations per run, more "
                         f"than the cap of {MAX_EVALUATIONS}; use a larger --eval-every")
    target = args.target if args.target is not None else default_target(args.env)
    # SB3 hyperparameters are recorded per algorithm so that adding algorithms
    # to a folder (an allowed extension) keeps the stored ones comparable
    protocol = {"command": "gym", "env": args.env, "runs": args.runs, "budget": args.budget,
                "eval_every": every, "eval_episodes": args.eval_episodes, "target": target,
                "seed": args.seed, "algos": request.algos, "agent_args": request.agent_args,
                "env_args": request.env_args}
    protocol.update({f"hyperparams_{a}": request.hyperparams[a] for a in request.sb3_algos})
    protocol.update(env_entries(args.env, request.env_args, request.our_algos))
    out = request.out
    merged = _extensible(out, protocol)
    return TableRun(
        command="gym", spec=GYM_OUTPUT, task=run_gym,
        params={"env": args.env, "budget": args.budget, "eval_every": every,
                "eval_episodes": args.eval_episodes, "target": target, "seed": args.seed,
                "hyperparams": request.hyperparams},
        protocol=merged, algos=request.algos, runs=args.runs,
        summarize=lambda runs, trials, algos: summarize_gym(runs, algos),
        format_table=lambda summary: format_gym_table(summary, target),
        title=lambda summary: gym_title(args.env, summary, args.budget, args.eval_episodes, every),
        warm_algos=[], file_algos=canonical_order(merged["algos"]),
        resume_protocol=_extensible(out, protocol, for_check=True),
        plot=plot_folder, with_sb3=bool(request.sb3_algos))


def env_entries(env_id: str, env_args: dict, algos: list[str]) -> dict:
    """``{"env_entry_<algo>": entry}`` of our algorithms that have an entry for the env.

    The entries of ``kac_gym/hyperparams/<algo>.toml`` decide the results as
    the SB3 hyperparameters do, so they are part of the protocol: resuming a
    folder after an entry changed is refused. Algorithms without an entry
    add no key (folders made before the files existed resume as before).
    """
    import gymnasium as gym

    from kac_gym.agents import ALGOS, CONTROLS
    from kac_gym.agents.api.preset_lookup import entry_for

    env = gym.make(env_id, **env_args)
    try:
        classes = {a: ALGOS.get(a) or CONTROLS.get(a) for a in algos}
        found = {a: entry_for(env, cls) for a, cls in classes.items() if hasattr(cls, "_own_hyperparameters")}
    finally:
        env.close()
    return {f"env_entry_{a}": entry for a, entry in found.items() if entry is not None}


def plot_folder(out) -> list:
    """The learning curve of a gym folder (:mod:`.gym_report`; pandas stays out of workers)."""
    from kac_gym.benchmarks.protocols import gym_report

    return gym_report.plot_folder(out)


def canonical_order(algos: list[str]) -> list[str]:
    """Row order of the files: ours, then SB3's, whatever order the runs were added in."""
    from kac_gym.agents import ALGOS
    from kac_gym.benchmarks.protocols.sb3_models import SB3_ALGOS

    from kac_gym.agents import CONTROLS

    known = [*ALGOS, *CONTROLS, *SB3_ALGOS]
    return sorted(algos, key=lambda a: (known.index(a) if a in known else len(known), a))


def _algo_of(key: str) -> str:
    """The algorithm of a per-algorithm protocol key (``hyperparams_sac`` -> ``sac``)."""
    return key.split("_", 1)[1] if key.startswith("hyperparams_") else key[len("env_entry_"):]


def _extensible(out, protocol: dict, for_check: bool = False) -> dict:
    """Keep SB3 hyperparameters and file entries of algorithms already in the folder but not asked now.

    (Per algorithm: ``hyperparams_<algo>``, ``env_entry_<algo>``. An algorithm
    already in the folder is compared as usual, so its entry changing, or
    appearing where its runs had none, refuses the resume.)

    Adding or leaving out algorithms must not look like a protocol change:
    the entries of algorithms already in the folder are compared as usual, and
    with ``for_check`` those of algorithms new to the folder are left out of
    the comparison (they are recorded).
    """
    from kac_gym.benchmarks.store import load_config

    try:
        entry = load_config(out)["commands"].get("gym")
    except ValueError:
        return protocol
    if entry is None:
        return protocol
    stored = entry["protocol"]
    stored_algos = stored.get("algos") or []
    per_algo = ("hyperparams_", "env_entry_")
    merged = dict(protocol)
    if for_check:  # an algorithm new to the folder: its entries are recorded, not compared
        merged = {k: v for k, v in merged.items()
                  if not k.startswith(per_algo) or k in stored or _algo_of(k) in stored_algos}
    for key, value in stored.items():
        if key.startswith(per_algo) and key not in merged:
            merged[key] = value
    if isinstance(stored.get("runs"), int):
        merged["runs"] = max(stored["runs"], protocol["runs"])  # fewer runs of some algorithms: fine
    merged["algos"] = [*stored_algos, *[a for a in protocol["algos"] if a not in stored_algos]]
    return merged
