"""One trial of ``kac-bench tune``: the agent with the trial's hyperparameters on every selection seed.

The trial trains one agent per selection seed, in lock step: every
``eval_every`` env steps, each agent learns the next chunk
(``learn(eval_every, reset_num_timesteps=False)``, as ``kac-bench gym``
does) and its deterministic policy is evaluated on ``eval_episodes``
episodes; the mean over seeds of those mean returns is reported to the
pruner at that step (``report(value, env_steps)``, which raises Optuna's
``TrialPruned`` when the median pruner stops the trial). The trial's value
is that mean at the last evaluation, the final evaluation return of
``kac-bench gym`` averaged over the selection seeds.

Seeds (never those of a ``kac-bench gym`` confirmation, whose run seeds are
uint32 draws and whose evaluation seeds are 2**32 + 1000 b + i):

- selection seed i: ``SELECTION_SEED_BASE + 1000 * seed + i`` (>= 2**40);
- evaluation episode i: ``TUNE_EVAL_SEED_BASE + 1000 * seed + i`` (>= 2**41).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

SELECTION_SEED_BASE = 2**40
TUNE_EVAL_SEED_BASE = 2**41
#: at most this many selection seeds and evaluation episodes (the seeds above stay disjoint)
MAX_SEEDS_PER_STUDY = 1000


def selection_seeds(seed: int, n: int) -> list[int]:
    """The agents' seeds of every trial: never a ``kac-bench gym`` run seed (module docstring)."""
    return [SELECTION_SEED_BASE + 1000 * int(seed) + i for i in range(n)]


def tune_eval_seeds(seed: int, n: int) -> list[int]:
    """Reset seeds of the evaluation episodes: never a ``kac-bench gym`` evaluation seed."""
    return [TUNE_EVAL_SEED_BASE + 1000 * int(seed) + i for i in range(n)]


@dataclass(frozen=True)
class TrialSetup:
    """What every trial of a study shares."""

    env: str
    algo: str
    budget: int
    eval_every: int
    eval_episodes: int
    seeds: list[int]
    eval_seeds: list[int]
    fixed: dict = field(default_factory=dict)  # --agent-arg and the study's observation ranges
    env_args: dict = field(default_factory=dict)


class TrialFailed(Exception):
    """The agent refused the trial's hyperparameters or diverged (the trial is recorded as failed)."""


def run_trial(setup: TrialSetup, params: dict, report) -> float:
    """The trial's value (module docstring); ``report(value, env_steps)`` after every evaluation."""
    import gymnasium as gym

    import kac_gym  # noqa: F401  registers the env ids
    from kac_gym.agents import make_agent
    from kac_gym.benchmarks.protocols.gym import evaluate

    kwargs = {**setup.fixed, **params}
    try:
        agents = [make_agent(setup.algo, gym.make(setup.env, **setup.env_args), seed=s, **kwargs)
                  for s in setup.seeds]
    except ValueError as exc:
        raise TrialFailed(f"the agent refused {params}: {exc}") from exc
    eval_env = gym.make(setup.env, **setup.env_args)
    done, value = 0, math.nan
    while done < setup.budget:
        chunk = min(setup.eval_every, setup.budget - done)
        returns = []
        for agent in agents:
            try:
                with np.errstate(all="ignore"):
                    agent.learn(chunk, reset_num_timesteps=(done == 0))
                    mean, _ = evaluate(lambda obs, a=agent: a.predict(obs, deterministic=True)[0],
                                       eval_env, setup.eval_seeds)
            except (ValueError, FloatingPointError) as exc:
                raise TrialFailed(f"a run stopped at {done + chunk} env steps: {exc}") from exc
            returns.append(mean)
        done += chunk
        value = float(np.mean(returns))
        if not math.isfinite(value):
            raise TrialFailed(f"non-finite evaluation return at {done} env steps")
        report(value, done)
    return value
