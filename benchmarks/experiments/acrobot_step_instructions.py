"""Instructions and branch mispredictions per env step of KAC(lambda) on the acrobot (valgrind's callgrind).

Wall-clock steps/s on a shared machine drift by 2x; callgrind's instruction
count does not (the same count for the same binary and inputs, whatever else
runs). Each row runs ``learn_trials`` for ``--steps`` env steps and for 0
steps (the same imports, construction and warm-up call) under callgrind, and
reports the differences divided by ``--steps``: instructions, and the
mispredicted branches of callgrind's branch-predictor model
(``--branch-sim=yes``; a model, not the CPU's own predictor). Under valgrind
numba sees another CPU and compiles again (about 30 G instructions): a first
run under valgrind fills that cache before anything is counted, and each
count is the smaller of two runs. ``--tree`` counts another source tree
(``git worktree add --detach /tmp/base <commit>``):

    python benchmarks/experiments/acrobot_step_instructions.py [--steps 20000] [--tree .] [--rows preset]

Needs valgrind (``apt-get install valgrind``); slow (about a minute a run).
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

#: ``--rows``: name -> (label, KACAgent arguments)
ROWS = {"preset": ("preset (32 tilings, lambda 0.9)", {}),
        "short-trace": ("lambda 0.001 (trace <= 7 steps' cells)", {"lam": 1e-3}),
        "8-tilings": ("8 tilings, lambda 0.001", {"n_tilings": 8, "lam": 1e-3})}

RUN = """
import json, sys, warnings
warnings.simplefilter("ignore")
from kac_gym import KACAgent
steps, kwargs = int(sys.argv[1]), json.loads(sys.argv[2])
agent = KACAgent("KACAcrobot-v0", seed=0, **kwargs)
agent.learn_trials(2, stop_on_success=False, record_trajectory=False)
if steps:
    agent.learn_trials(10**6, stop_on_success=False, record_trajectory=False, total_timesteps=steps)
"""


def counts(tree: Path, steps: int, kwargs: dict) -> tuple[int, int]:
    """callgrind's totals of one run: instructions and mispredicted (conditional + indirect) branches."""
    python = os.path.realpath(sys.executable)  # valgrind needs the real binary, not a pyenv shim
    with tempfile.TemporaryDirectory() as tmp:
        out = subprocess.run(["valgrind", "--tool=callgrind", "--branch-sim=yes", f"--callgrind-out-file={tmp}/cg.out", python, "-c",
                              RUN, str(steps), json.dumps(kwargs)], cwd=tree, capture_output=True, text=True,
                             env={**os.environ, "PYTHONPATH": str(tree)}, check=True)
    ir, _, bcm, _, bim = map(int, re.search(r"Collected : ([\d ]+)", out.stderr).group(1).split())
    return ir, bcm + bim


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20_000)
    parser.add_argument("--tree", type=Path, default=Path("."))
    parser.add_argument("--rows", default=",".join(ROWS), help=f"comma-separated, of {', '.join(ROWS)}")
    args = parser.parse_args()
    tree = args.tree.resolve()
    print(f"per env step ({args.steps} steps, tree {tree}):")
    print(f"{'setting':42s} {'instructions':>12s} {'mispredicts':>12s}")
    for key in args.rows.split(","):
        name, kwargs = ROWS[key]
        counts(tree, 10, kwargs)  # fills numba's disk cache for valgrind's CPU
        # each count is the smaller of two runs: a run that misses numba's cache only adds
        run = min(counts(tree, args.steps, kwargs), counts(tree, args.steps, kwargs))
        base = min(counts(tree, 0, kwargs), counts(tree, 0, kwargs))
        ir, miss = ((a - b) / args.steps for a, b in zip(run, base))
        print(f"{name:42s} {ir:>12,.0f} {miss:>12,.1f}", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
