"""Throughput of two source trees, interleaved: is a restructure slower than the commit before it?

A shared machine's speed drifts by 2x between minutes, more than the 3%
a restructure must not lose, so two ``kac-bench throughput`` runs in a row
can not tell. This script alternates the two trees row by row, each row a
fresh process (``import kac_gym`` from that tree, numba's disk cache warm)
that times the best of 3 calls after a warm-up call, for ``--rounds``
rounds, and writes every measurement; the report is the best of the rounds
per tree and row (as ``timeit``) and the median of the per-round ratios.

    git worktree add --detach /tmp/base 31e462f
    python benchmarks/experiments/throughput_pairs.py /tmp/base . --rounds 6 \\
        --out benchmarks/results/throughput_pairs/pairs.csv

``--rows acrobot`` times KACAgent's acrobot preset instead (``compiled-acrobot``:
``learn_trials``, ``gym-acrobot``: ``learn()``), the rows of the trace's support set
(``benchmarks/results/throughput_pairs/acrobot_kac_lambda.csv``); ``--rows all``
both sets. ``--clock cpu`` times the process's CPU time (``time.process_time``)
instead of the wall clock: on a loaded machine the wall clock also counts the
time other processes hold the core.
"""

from __future__ import annotations

import argparse
import csv
import statistics
import subprocess
import sys
from pathlib import Path

#: ``--rows``: the cart-pole's paper steps (the restructure check), or KACAgent's acrobot preset
#: (KAC(lambda), diagonal P, 32 tilings: the trace's support set)
ROW_SETS = {
    "cartpole": [("compiled", "kac", 1_000_000), ("compiled", "fast-ahc", 500_000), ("compiled", "ac", 1_000_000),
                 ("gym", "kac", 20_000), ("gym", "ac", 20_000)],
    "acrobot": [("compiled-acrobot", "kac", 300_000), ("gym-acrobot", "kac", 20_000)],
}
ROW_SETS["all"] = ROW_SETS["cartpole"] + ROW_SETS["acrobot"]
#: ``--clock``: the timer of a call
CLOCKS = {"wall": "perf_counter", "cpu": "process_time"}

TIMED = """
import sys, time, warnings
warnings.simplefilter("ignore")
path, algo, n, clock = sys.argv[1], sys.argv[2], int(sys.argv[3]), getattr(time, sys.argv[4])
from kac_gym import KACAgent, FastAHCAgent, ACAgent
cls = {"kac": KACAgent, "fast-ahc": FastAHCAgent, "ac": ACAgent}[algo]
def run(n):
    agent = cls("KACAcrobot-v0" if path.endswith("-acrobot") else "KACCartPole-v0", seed=0)
    t = clock()
    if path.startswith("compiled"):
        agent.learn_trials(10**6, stop_on_success=False, record_trajectory=False, total_timesteps=n)
    else:
        agent.learn(n)
    return clock() - t
run(1000)
print(n / min(run(n) for _ in range(3)))
"""


def steps_per_second(tree: Path, path: str, algo: str, n: int, clock: str = "wall") -> float:
    """Steps per second of one row in a fresh process of ``tree``: the best of 3 calls after a warm-up."""
    out = subprocess.run([sys.executable, "-c", TIMED, path, algo, str(n), CLOCKS[clock]], cwd=tree, check=True,
                         capture_output=True, text=True, env={"PYTHONPATH": str(tree), "PATH": "/usr/bin:/bin"})
    return float(out.stdout.split()[-1])


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("base", type=Path)
    parser.add_argument("head", type=Path)
    parser.add_argument("--rounds", type=int, default=6)
    parser.add_argument("--rows", choices=sorted(ROW_SETS), default="cartpole")
    parser.add_argument("--clock", choices=sorted(CLOCKS), default="wall")
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()
    rows = ROW_SETS[args.rows]
    records = []
    for r in range(1, args.rounds + 1):
        for path, algo, n in rows:
            for name, tree in (("base", args.base), ("head", args.head)):
                records.append({"round": r, "tree": name, "path": path, "algo": algo, "clock": args.clock,
                                "steps_per_s": steps_per_second(tree.resolve(), path, algo, n, args.clock)})
    args.out.parent.mkdir(parents=True, exist_ok=True)
    with open(args.out, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(records[0]))
        writer.writeheader()
        writer.writerows(records)
    report(records, rows)
    return 0


def report(records, rows) -> None:
    """Best of the rounds per tree and row, their ratio, and the median per-round ratio head / base."""
    for path, algo, _ in rows:
        mine = [x for x in records if x["path"] == path and x["algo"] == algo]
        best = {t: max(x["steps_per_s"] for x in mine if x["tree"] == t) for t in ("base", "head")}
        by_round = {}
        for x in mine:
            by_round.setdefault(x["round"], {})[x["tree"]] = x["steps_per_s"]
        ratios = [d["head"] / d["base"] for d in by_round.values() if len(d) == 2]
        print(f"{path:16s} {algo:8s} best base {best['base']:>12,.0f}  head {best['head']:>12,.0f}  "
              f"ratio {best['head'] / best['base']:.3f}  median paired {statistics.median(ratios):.3f}")


if __name__ == "__main__":
    raise SystemExit(main())
