"""What a step of KAC(lambda) (diagonal P) costs on the acrobot: tilings and traces, measured in one run.

The acrobot preset of KACAgent (32 tilings, lambda 0.9, diagonal P, 4096
hashed cells) runs far below the paper step's speed in ``kac-bench
throughput``. Each row here changes one setting of the preset and times
``learn_trials`` (300k env steps, best of 3, after a warm-up call), the rows
interleaved round by round so that the machine's drift hits all of them:

    python benchmarks/experiments/acrobot_kac_lambda_cost.py [--rounds 3]
"""

from __future__ import annotations

import argparse
import time
import warnings

import numpy as np

ROWS = {"preset (32 tilings, lambda 0.9)": {}, "lambda 0.5": {"lam": 0.5},
        "lambda 0.001 (trace <= 7 steps' cells)": {"lam": 1e-3},
        "lambda 0 (diagonal KAC, no trace)": {"lam": 0.0},
        "8 tilings": {"n_tilings": 8}, "8 tilings, lambda 0.001": {"n_tilings": 8, "lam": 1e-3}}


def steps_per_second(kwargs: dict, steps: int = 300_000) -> tuple[float, int]:
    """Env steps per second of ``learn_trials`` and the trace's nonzero entries at the end."""
    from kac_gym import KACAgent

    agent = KACAgent("KACAcrobot-v0", seed=0, **kwargs)
    agent.learn_trials(5, stop_on_success=False, record_trajectory=False)  # compile / load, warm up
    start = time.perf_counter()
    result = agent.learn_trials(10**6, stop_on_success=False, record_trajectory=False, total_timesteps=steps)
    return result.env_steps / (time.perf_counter() - start), int(np.count_nonzero(agent.trace))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    warnings.simplefilter("ignore")
    best = {name: 0.0 for name in ROWS}
    support = {}
    for _ in range(args.rounds):
        for name, kwargs in ROWS.items():
            rate, support[name] = steps_per_second(kwargs)
            best[name] = max(best[name], rate)
    base = best[next(iter(ROWS))]
    print(f"{'setting':42s} {'steps/s':>12s}  {'vs preset':>9s}  trace nonzeros at the end")
    for name, rate in best.items():
        print(f"{name:42s} {rate:>12,.0f}  x{rate / base:<8.2f}  {support[name]}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
