"""Run a script with numba's allocation statistics on (NUMBA_NRT_STATS is read at import)."""

import os
import subprocess
import sys
from pathlib import Path


def run_with_nrt_stats(code: str) -> str:
    """Run ``code`` in a fresh interpreter with ``NUMBA_NRT_STATS=1``; return its stdout (fails on error)."""
    root = Path(__file__).resolve().parents[1]
    env = dict(os.environ, NUMBA_NRT_STATS="1", PYTHONPATH=str(root))
    out = subprocess.run([sys.executable, "-c", code], cwd=root, env=env, capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr
    return out.stdout
