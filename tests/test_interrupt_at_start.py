"""A Ctrl-C while kac-bench imports its command's modules exits 130 without a traceback (issue 30, case 11)."""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

CHILD = """
import os, signal, sys, time
import kac_gym.benchmarks.cli as cli

real = cli.build_parser

def interrupted_build(command):
    os.kill(os.getpid(), signal.SIGINT)   # the terminal's Ctrl-C, in the middle of the imports
    time.sleep(1.0)
    return real(command)

cli.build_parser = interrupted_build
sys.exit(cli.main(["cartpole", "--runs", "1", "--out", sys.argv[1]]))
"""


def test_sigint_during_build_parser(tmp_path):
    proc = subprocess.run([sys.executable, "-c", CHILD, str(tmp_path / "out")], capture_output=True,
                          text=True, timeout=120, cwd=ROOT, env={"PYTHONPATH": str(ROOT),
                                                                  "PATH": "/usr/bin:/bin"})
    assert proc.returncode == 130, proc.stderr
    assert "Traceback" not in proc.stderr
    assert "interrupted before it started" in proc.stderr
    assert not (tmp_path / "out").exists()
