"""Compiled-loop steps per CPU second of the fixed-point KAC against the paper's KAC, interleaved.

    python benchmarks/experiments/fixed_point_throughput.py --rounds 5 --out benchmarks/results/throughput_fixed_point/pairs.csv

Each round times, in alternating order, ``KACAgent`` and ``KACFixedPointAgent``
with the same covariance and features: on KACCartPole-v0 the paper's preset
(full P, 30 cells, 1,000,000 steps) and on KACAcrobot-v0 KAC's acrobot preset
(diagonal P, 32 tilings x 4096 hashed cells, lambda 0.9, 300,000 steps), each
in ``learn_trials`` after a warm-up, on a fresh agent. The clock is the
process's CPU time (``time.process_time``): on a shared, loaded machine the
wall clock also counts the time the process waits for a core. Prints and
writes one row per (round, row, algo) and the best and median paired ratios
kac-fp / kac.
"""

from __future__ import annotations

import argparse
import time

import pandas as pd

ROWS = {"cartpole": ("KACCartPole-v0", 1_000_000, 12000), "acrobot": ("KACAcrobot-v0", 300_000, 300)}


def steps_per_cpu_second(algo: str, env_id: str, steps: int, max_steps: int) -> float:
    from kac_gym.agents import make_agent

    def run(n):
        agent = make_agent(algo, env_id, seed=0)
        start = time.process_time()
        agent.learn_trials(max_trials=10**7, max_steps=max_steps, stop_on_success=False,
                           record_trajectory=False, total_timesteps=n)
        return time.process_time() - start

    run(2_000)  # warm-up: the numba cache load
    return steps / run(steps)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--out", required=True)
    args = parser.parse_args()
    import kac_gym  # noqa: F401

    records = []
    for r in range(args.rounds):
        for row, (env_id, steps, max_steps) in ROWS.items():
            order = ("kac", "kac-fp") if r % 2 == 0 else ("kac-fp", "kac")
            for algo in order:
                rate = steps_per_cpu_second(algo, env_id, steps, max_steps)
                records.append({"round": r, "row": row, "algo": algo, "steps": steps, "steps_per_cpu_s": rate})
                print(f"round {r} {row:8s} {algo:6s} {rate:,.0f} steps per CPU second", flush=True)
    frame = pd.DataFrame(records)
    from kac_gym.atomic_write import write_frame_atomic

    write_frame_atomic(args.out, frame)
    wide = frame.pivot_table(index=["row", "round"], columns="algo", values="steps_per_cpu_s")
    for row, group in wide.groupby(level="row"):
        best = group["kac-fp"].max() / group["kac"].max()
        median = (group["kac-fp"] / group["kac"]).median()
        print(f"{row}: kac {group['kac'].max():,.0f}, kac-fp {group['kac-fp'].max():,.0f} steps per CPU second "
              f"(best); kac-fp / kac: best {best:.3f}, median paired {median:.3f}")


if __name__ == "__main__":
    main()
