"""``kac-bench tune``: the command (checks, folder, study, records).

A study tunes one agent (``--algo``) on one env (``--env``) for a stated
budget of ``--trials`` trials (Optuna, define-by-run over
:mod:`.space`), maximizing the trial value of :mod:`.objective` (the final
evaluation return, mean over ``--selection-seeds`` selection seeds):

- sampler: Optuna's TPE, seeded. Trial k (the k-th trial that finished,
  counting pruned and failed ones) is sampled by a ``TPESampler`` whose seed
  is drawn from ``SeedSequence([seed, k])``, with ``--startup-trials``
  random trials first; so trial k depends only on the seed and the trials
  before it, and a resumed study samples what an uninterrupted one would;
- pruner: ``MedianPruner``: after ``--startup-trials`` finished trials, a
  trial whose reported value at an evaluation is below the median of the
  earlier trials' values at that step stops there (never in the first
  quarter of the budget);
- trial 0 is the starting point: the agent's current values (its preset
  and file entry) of the searched hyperparameters (``baseline`` in
  config.json), so the best trial is never worse than it on the selection
  seeds;
- observation ranges: resolved once, by building the agent on the first
  selection seed (its preset / file entry, or ``--agent-arg
  obs_range='"warmup"'``), and fixed for every trial.

Folder ``--out``: ``study.db`` (the Optuna RDB storage, sqlite), written
under the folder's lock (:func:`kac_gym.benchmarks.store.locked_out_dir`);
``config.json`` (the protocol; resuming with another one is refused, a
larger ``--trials`` extends the study); ``tune_trials.csv`` (one row per
trial); ``best.json`` and ``best.toml`` (the best trial as an entry of
``kac_gym/hyperparams/<algo>.toml``, status "tuned"), rewritten after every
trial. A trial interrupted by a crash or Ctrl-C is marked failed and not
counted: rerunning the command runs it again.
"""

from __future__ import annotations

import csv
import io
import logging
import time
from pathlib import Path

import numpy as np

from kac_gym.benchmarks.option_checks import UsageError

log = logging.getLogger("kac_bench")

STUDY_NAME = "tune"
STORAGE_FILE = "study.db"
#: user attribute of a trial that failed in its objective (counted; an interrupted one is not)
FAILED_ATTR = "failed"


def add_arguments(p) -> None:
    """The options of ``kac-bench tune``."""
    p.add_argument("--env", required=True, help="Gymnasium env id, e.g. Pendulum-v1")
    p.add_argument("--algo", required=True, help="the kac_gym agent to tune: kac, kac-fp, fast-ahc or ac")
    p.add_argument("--trials", type=int, required=True, help="trial budget of the study (a larger "
                   "value later extends it)")
    p.add_argument("--budget", type=int, default=100_000, help="env steps per run (default: 100000)")
    p.add_argument("--eval-every", type=int, default=None,
                   help="env steps between evaluations, the pruner's steps (default: budget / 10)")
    p.add_argument("--eval-episodes", type=int, default=5,
                   help="deterministic evaluation episodes per evaluation (default: 5)")
    p.add_argument("--selection-seeds", type=int, default=2,
                   help="runs per trial, on selection seeds (never kac-bench gym's; default: 2)")
    p.add_argument("--startup-trials", type=int, default=5,
                   help="random trials before TPE, and trials before pruning starts (default: 5)")
    p.add_argument("--seed", type=int, default=0, help="the study's seed: sampler and selection seeds "
                   "(default: 0)")
    p.add_argument("--agent-arg", action="append", metavar="KEY=VALUE",
                   help="fixed agent keyword argument (JSON value), not searched; repeatable")
    p.add_argument("--env-arg", action="append", metavar="KEY=VALUE",
                   help="env constructor keyword argument (JSON value), repeatable")
    p.add_argument("--out", default="kac-bench-out", help="output folder (default: kac-bench-out)")
    p.add_argument("--quiet", action="store_true", help="log lines only")


def _eval_every(args) -> int:
    return args.eval_every if args.eval_every is not None else max(1, args.budget // 10)


def tune_command(args):
    """``kac-bench tune``: check, open or resume the study, run the remaining trials, write the records."""
    from kac_gym.benchmarks import option_checks, store
    from kac_gym.benchmarks.tune.objective import MAX_SEEDS_PER_STUDY, selection_seeds, tune_eval_seeds
    from kac_gym.benchmarks.tune.storage import check_folder_study

    option_checks.require_positive(trials=args.trials, budget=args.budget, eval_every=_eval_every(args),
                            eval_episodes=args.eval_episodes, selection_seeds=args.selection_seeds)
    option_checks.require_range("startup_trials", args.startup_trials, 0)
    for name in ("selection_seeds", "eval_episodes"):
        if getattr(args, name) > MAX_SEEDS_PER_STUDY:
            raise UsageError(f"--{name.replace('_', '-')} must be <= {MAX_SEEDS_PER_STUDY}")
    if not 0 <= args.seed <= 10**6:
        raise UsageError(f"--seed must be in [0, 1000000] for kac-bench tune (got {args.seed})")
    from kac_gym.agents import ALGOS

    if args.algo not in ALGOS:
        raise UsageError(f"--algo must be one of {', '.join(ALGOS)} (got {args.algo!r})")
    option_checks.require_module("optuna", "tune", "kac-bench tune")
    fixed = option_checks.parse_key_values(args.agent_arg, "--agent-arg")
    env_args = option_checks.parse_key_values(args.env_arg, "--env-arg")
    out = option_checks.prepare_out_dir(args.out, getattr(args, "cleanup", None))
    seeds = selection_seeds(args.seed, args.selection_seeds)
    fixed, current = _study_ranges(args.env, args.algo, fixed, env_args, seeds[0])
    from kac_gym.benchmarks.tune.objective import TrialSetup
    from kac_gym.benchmarks.tune.space import search_space

    space = search_space(args.algo, fixed, discrete="tau" in current)
    if not space:
        raise UsageError("--agent-arg fixes every searched hyperparameter; nothing to tune")
    setup = TrialSetup(env=args.env, algo=args.algo, budget=args.budget, eval_every=_eval_every(args),
                       eval_episodes=args.eval_episodes, seeds=seeds,
                       eval_seeds=tune_eval_seeds(args.seed, args.eval_episodes), fixed=fixed,
                       env_args=env_args)
    protocol = {"command": "tune", "env": args.env, "algo": args.algo, "budget": args.budget,
                "eval_every": setup.eval_every, "eval_episodes": args.eval_episodes,
                "selection_seeds": seeds, "eval_seeds": setup.eval_seeds, "seed": args.seed,
                "startup_trials": args.startup_trials, "fixed": fixed, "env_args": env_args,
                "space": space, "sampler": "TPESampler", "pruner": "MedianPruner",
                "baseline": baseline_point(space, current)}
    try:
        store.check_config(out, "tune", protocol)
    except store.ConfigMismatch as exc:
        raise UsageError(str(exc)) from exc
    check_folder_study(out, STORAGE_FILE, STUDY_NAME)  # this folder's study, or refused before any write
    before = store.file_stamps(out)
    new = not store.has_config_entry(out, "tune")
    if new:  # a new study: its config.json entry comes before the study
        store.record_config(out, "tune", protocol, {"trials": args.trials})
    study = _open_study(out, args)
    if len(counted_trials(study)) < args.trials:
        if not new:  # this invocation runs trials: record it (a rerun that runs none writes nothing)
            store.record_config(out, "tune", protocol, {"trials": args.trials})
        _run_trials(study, setup, space, args, protocol["baseline"])
    else:
        log.info("the study holds %d finished trials (budget %d): nothing to run",
                 len(counted_trials(study)), args.trials)
    best = write_records(out, study, setup, protocol, command_line(args))
    if best is not None:
        from kac_gym.benchmarks.text_table import wrap

        print(wrap(f"\n{args.env}, {args.algo}: best trial {best['trial']} of {best['finished']}, value "
                   f"{best['value']:.1f} (final evaluation return, mean over {len(seeds)} selection "
                   f"seeds): {_short(best['params'])}\nits entry for kac_gym/hyperparams/"
                   f"{args.algo.replace('-', '_')}.toml: {out / 'best.toml'}\n"))
    store.log_written(out, [out / "tune_trials.csv", out / "best.json", out / "best.toml",
                            out / STORAGE_FILE, out / "config.json"], before)
    return best


def _study_ranges(env_id: str, algo: str, fixed: dict, env_args: dict, seed: int) -> dict:
    """``fixed`` with the study's observation ranges: the agent's on the first selection seed."""
    import gymnasium as gym

    import kac_gym  # noqa: F401
    from kac_gym.agents import make_agent
    from kac_gym.benchmarks.protocols.gym import _check_env

    _check_env(env_id, env_args)
    try:
        agent = make_agent(algo, gym.make(env_id, **env_args), seed=seed, **fixed)
    except (TypeError, ValueError, OverflowError) as exc:
        raise UsageError(f"--env {env_id!r} / --agent-arg: {exc}") from exc
    h = agent.hyperparameters
    kept = {k: v for k, v in fixed.items() if k != "obs_range"}
    return {**kept, "obs_low": h["obs_low"], "obs_high": h["obs_high"]}, dict(h)


def baseline_point(space: dict, current: dict) -> dict | None:
    """The agent's current values (preset + file entry) of the searched hyperparameters, or None.

    Trial 0 of a study runs this point (Optuna's ``enqueue_trial``), so the
    best trial is never worse than the starting point on the selection seeds;
    None (no baseline trial) if a current value lies outside the space.
    """
    point = {}
    for name, (kind, *args) in space.items():
        value = current.get(name)
        inside = (value in args[0]) if kind == "categorical" else (
            isinstance(value, (int, float)) and args[0] <= value <= args[1])
        if not inside:
            return None
        point[name] = value
    return point


def _open_study(out: Path, args):
    """The study of the folder (created, or loaded to resume); interrupted trials marked failed."""
    import optuna

    from kac_gym.benchmarks.tune.storage import storage_errors

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    storage = f"sqlite:///{(out / STORAGE_FILE).resolve()}"
    pruner = optuna.pruners.MedianPruner(n_startup_trials=args.startup_trials,
                                         n_warmup_steps=max(0, args.budget // 4 - 1))
    with storage_errors(out / STORAGE_FILE):  # checked by check_folder_study; a last line of defence
        study = optuna.create_study(storage=storage, study_name=STUDY_NAME, direction="maximize",
                                    pruner=pruner, load_if_exists=True)
    stale = [t for t in study.get_trials(deepcopy=False) if t.state == optuna.trial.TrialState.RUNNING]
    for trial in stale:  # we hold the folder's lock: nobody else runs them
        study.tell(trial.number, state=optuna.trial.TrialState.FAIL)
    if stale:
        log.info("marked %d interrupted trial(s) failed; they are run again", len(stale))
    return study


def counted_trials(study) -> list:
    """The finished trials that count toward the budget (interrupted ones do not), in order."""
    import optuna

    states = optuna.trial.TrialState
    return [t for t in study.get_trials(deepcopy=False)
            if t.state in (states.COMPLETE, states.PRUNED)
            or (t.state == states.FAIL and FAILED_ATTR in t.user_attrs)]


def _sampler(seed: int, k: int, startup: int):
    import optuna

    trial_seed = int(np.random.SeedSequence([int(seed), int(k)]).generate_state(1)[0])
    return optuna.samplers.TPESampler(seed=trial_seed, n_startup_trials=startup)


def _run_trials(study, setup, space, args, baseline: dict | None) -> None:
    import optuna

    from kac_gym.benchmarks.tune.objective import TrialFailed, run_trial
    from kac_gym.benchmarks.tune.space import suggest

    done = len(counted_trials(study))
    waiting = study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.WAITING,))
    if done == 0 and not waiting and baseline is not None:
        study.enqueue_trial(baseline)  # trial 0: the starting point (again, if it was interrupted)
    log.info("%s trials %d..%d of %d (%s on %s, %d selection seeds x %d env steps)",
             "resuming," if done else "running", done + 1, args.trials, args.trials, setup.algo,
             setup.env, len(setup.seeds), setup.budget)
    for k in range(done, args.trials):
        study.sampler = _sampler(args.seed, k, args.startup_trials)
        trial = study.ask()
        start = time.perf_counter()
        params = suggest(trial, space)

        def report(value, step, trial=trial):
            trial.report(value, step)
            if trial.should_prune():
                raise optuna.TrialPruned()

        try:
            value = run_trial(setup, params, report)
        except optuna.TrialPruned:
            trial.set_user_attr("wall_s", round(time.perf_counter() - start, 3))
            study.tell(trial, state=optuna.trial.TrialState.PRUNED)
            outcome = "pruned"
        except TrialFailed as exc:
            trial.set_user_attr(FAILED_ATTR, str(exc)[:500])
            trial.set_user_attr("wall_s", round(time.perf_counter() - start, 3))
            study.tell(trial, state=optuna.trial.TrialState.FAIL)
            outcome = f"failed ({exc})"
        except BaseException:
            study.tell(trial, state=optuna.trial.TrialState.FAIL)  # interrupted: run again on resume
            raise
        else:
            trial.set_user_attr("wall_s", round(time.perf_counter() - start, 3))
            study.tell(trial, value)
            outcome = f"value {value:.2f}"
        write_records(Path(args.out), study, setup, None, None)
        log.info("trial %d (%d of %d): %s, %s", trial.number, k + 1, args.trials, _short(params), outcome)


def _short(params: dict) -> str:
    return ", ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in params.items())


def command_line(args) -> str:
    """The command that reproduces (or resumes) the study."""
    parts = ["kac-bench tune", f"--env {args.env}", f"--algo {args.algo}", f"--trials {args.trials}",
             f"--budget {args.budget}", f"--eval-every {_eval_every(args)}",
             f"--eval-episodes {args.eval_episodes}", f"--selection-seeds {args.selection_seeds}",
             f"--startup-trials {args.startup_trials}", f"--seed {args.seed}"]
    parts += [f"--agent-arg {a}" for a in args.agent_arg or []]
    parts += [f"--env-arg {a}" for a in args.env_arg or []]
    return " ".join([*parts, f"--out {args.out}"])


TRIAL_COLUMNS = ["trial", "state", "value", "last_env_steps", "wall_s", "failed"]


def write_records(out: Path, study, setup, protocol, command) -> dict | None:
    """``tune_trials.csv``, and, once a trial completed, ``best.json`` and ``best.toml``.

    ``protocol`` / ``command`` None: only the trials file (during the study).
    """
    from kac_gym.atomic_write import write_json_atomic, write_text_atomic
    from kac_gym.hyperparams.files import format_entry

    trials = counted_trials(study)
    names = sorted({name for t in trials for name in t.params})
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow([*TRIAL_COLUMNS, *names])
    for t in trials:
        last = max(t.intermediate_values) if t.intermediate_values else ""
        value = t.value if t.value is not None else (t.intermediate_values.get(last, "") if last != "" else "")
        writer.writerow([t.number, t.state.name.lower(), repr(float(value)) if value != "" else "", last,
                         t.user_attrs.get("wall_s", ""), t.user_attrs.get(FAILED_ATTR, ""),
                         *[repr(t.params[n]) if n in t.params else "" for n in names]])
    write_text_atomic(out / "tune_trials.csv", buffer.getvalue(), if_changed=True)
    complete = [t for t in trials if t.state.name == "COMPLETE"]
    if protocol is None or not complete:
        return None
    best = max(complete, key=lambda t: (t.value, -t.number))  # ties: the earlier trial
    entry = best_entry(setup, best.params, command)
    result = {"trial": best.number, "value": best.value, "params": best.params, "finished": len(trials),
              "entry": entry, "command": command}
    write_json_atomic(out / "best.json", result, if_changed=True)
    comment = (f"kac-bench tune: best of {len(trials)} trials (trial {best.number}), value {best.value:.2f} = "
               f"final evaluation return, mean over the selection seeds {setup.seeds}")
    write_text_atomic(out / "best.toml", format_entry(setup.env, entry, comment=comment), if_changed=True)
    return result


def best_entry(setup, params: dict, command: str) -> dict:
    """The entry for ``kac_gym/hyperparams/<algo>.toml``: the env's current entry, the fixed arguments
    and ranges, the best point (later ones win).

    Observation ranges are left out when they are the observation space's own bounds.
    """
    import gymnasium as gym

    import kac_gym  # noqa: F401
    from kac_gym.agents import ALGOS
    from kac_gym.agents.api.preset_lookup import entry_for

    env = gym.make(setup.env, **setup.env_args)
    current = entry_for(env, ALGOS[setup.algo]) or {}  # what the trials' agents read from the file
    entry = {"status": "tuned", "source": command, **current, **setup.fixed, **params}
    space = env.observation_space
    if (np.allclose(entry.get("obs_low", np.nan), space.low, rtol=0, atol=0)
            and np.allclose(entry.get("obs_high", np.nan), space.high, rtol=0, atol=0)):
        entry.pop("obs_low", None)
        entry.pop("obs_high", None)
    return entry
