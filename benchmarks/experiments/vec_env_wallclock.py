"""Wall clock of ``learn()`` on a vector env: SB3's DummyVecEnv against SubprocVecEnv, interleaved.

    python benchmarks/experiments/vec_env_wallclock.py --env HalfCheetah-v5 --n-envs 2 4 --steps 20000 \
        --rounds 3 --out benchmarks/results/vec_env_wallclock/halfcheetah.csv

Each round trains a fresh ``ACAgent`` (seed 0, the CMAC ranges from the
warm-up on one env) for ``--steps`` env steps (over all envs, as SB3
counts them) on ``make_vec_env(ENV, n_envs=n, seed=0)`` with each VecEnv
class, in alternating order, and records the wall-clock seconds of
``learn`` (what SubprocVecEnv can save: the envs of a step run in their own
processes while the main process waits; the agent acts and learns in the
main process). The two classes must give the same weights bit for bit
(the agent's determinism across VecEnv classes); a mismatch stops the run.
Prints the best and the median paired ratio Dummy / Subproc per n (> 1:
SubprocVecEnv faster).
"""

from __future__ import annotations

import argparse
import csv
import time
from pathlib import Path

import numpy as np


def ranges(env_id: str) -> dict:
    """The CMAC ranges of a warm-up on one env (seed 0): a SubprocVecEnv's envs are in other processes."""
    import gymnasium as gym

    from kac_gym.hyperparams.obs_ranges import warmup_ranges

    low, high = warmup_ranges(gym.make(env_id), seed=0)  # what obs_range="warmup" computes
    return {"obs_low": low, "obs_high": high}


def run(env_id: str, n: int, vec_cls, steps: int, obs: dict):
    from stable_baselines3.common.env_util import make_vec_env

    from kac_gym import ACAgent

    venv = make_vec_env(env_id, n_envs=n, seed=0, vec_env_cls=vec_cls)
    try:
        agent = ACAgent(venv, seed=0, **obs)
        start = time.perf_counter()
        agent.learn(steps)
        return time.perf_counter() - start, agent.w.copy(), agent.v.copy()
    finally:
        venv.close()


def main() -> None:
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="HalfCheetah-v5")
    parser.add_argument("--n-envs", type=int, nargs="+", default=[2, 4])
    parser.add_argument("--steps", type=int, default=20_000)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()
    classes = {"dummy": DummyVecEnv, "subproc": SubprocVecEnv}
    rows, obs = [], ranges(args.env)
    for r in range(args.rounds):
        for n in args.n_envs:
            order = list(classes) if r % 2 == 0 else list(reversed(classes))
            results = {}
            for name in order:
                wall, w, v = run(args.env, n, classes[name], args.steps, obs)
                results[name] = (w, v)
                rows.append({"round": r, "env": args.env, "n_envs": n, "vec_env": name, "steps": args.steps,
                             "wall_s": wall})
                print(f"round {r} n_envs {n} {name}: {wall:.2f} s", flush=True)
            (wd, vd), (ws, vs) = results["dummy"], results["subproc"]
            if not (np.array_equal(wd, ws) and np.array_equal(vd, vs)):
                raise SystemExit(f"n_envs {n}: DummyVecEnv and SubprocVecEnv gave different weights")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    tmp = args.out.with_suffix(".tmp")
    with tmp.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    tmp.replace(args.out)
    for n in args.n_envs:
        by = {name: [row["wall_s"] for row in rows if row["n_envs"] == n and row["vec_env"] == name]
              for name in classes}
        paired = np.array(by["dummy"]) / np.array(by["subproc"])
        print(f"n_envs {n}: best dummy {min(by['dummy']):.2f} s, best subproc {min(by['subproc']):.2f} s, "
              f"ratio of bests {min(by['dummy']) / min(by['subproc']):.2f}, median paired {np.median(paired):.2f}")


if __name__ == "__main__":
    main()
