"""Compile time: one compiled loop per run kind, compilation kept out of timings, reported by kac-bench."""

import json
import logging
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numba
import pytest

import kac_gym  # noqa: F401
from bench_helpers import TINY_CARTPOLE, run_cli
from kac_gym.agents import make_agent
from kac_gym.agents.kernels import cmac
from kac_gym.agents.loops import fused_loop
from kac_gym.agents.loops import step as agent_step
from kac_gym.agents.critic_kind import CriticKind
from kac_gym.benchmarks.execution import Job, RunResult
from kac_gym.benchmarks.execution import _first_job_of_each
from kac_gym.jit import CompileWatch, ensure_compiled


@pytest.mark.parametrize("algo, kind", [("kac", CriticKind.KALMAN), ("fast-ahc", CriticKind.RLS_TD),
                                        ("ac", CriticKind.TD)])
def test_one_loop_per_critic_kind_with_one_signature(algo, kind):
    for seed in (0, 1):  # a second agent reuses the same specialization
        first = make_agent(algo, "KACCartPole-v0", seed=seed).learn_trials(max_trials=3, max_steps=50)
    loop = fused_loop.run_trials_kernel(fused_loop.ENV_CARTPOLE, kind, cmac.HASH_PAPER)
    assert loop is fused_loop.run_trials_kernel(fused_loop.ENV_CARTPOLE, kind, cmac.HASH_PAPER)
    assert loop.py_func.__name__ == f"run_trials_cartpole_{kind.label}_paper"
    assert len(loop.signatures) == 1
    assert first.compile_s == 0.0  # ran in this process before: nothing to compile or load


@pytest.mark.slow
def test_shared_kernels_have_one_signature_across_paths(tmp_path):
    """From an empty cache, learn(), learn_trials and predict compile each shared kernel once (same types).

    (With a warm cache the callers' cached code is loaded whole and the kernels
    are not compiled at all, hence a fresh ``NUMBA_CACHE_DIR`` in a subprocess.)
    """
    code = textwrap.dedent("""
        import numpy as np
        from kac_gym.agents import KACAgent, cmac
        agent = KACAgent("KACCartPole-v0", seed=0)
        agent.learn(200)
        agent.learn_trials(max_trials=2, max_steps=50)
        agent.predict(np.zeros(4, np.float32))
        for k in (cmac.cmac_active_cells_pair, cmac.cmac_tile_codes, cmac.cmac_address_constant):
            print(k.py_func.__name__, len(k.signatures))
    """)
    root = Path(__file__).resolve().parents[1]
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path), PYTHONPATH=str(root))
    out = subprocess.run([sys.executable, "-c", code], cwd=root, env=env, capture_output=True, text=True,
                         timeout=600)
    assert out.returncode == 0, out.stderr
    counts = dict(line.split() for line in out.stdout.splitlines())
    assert counts == {"cmac_active_cells_pair": "1", "cmac_tile_codes": "1", "cmac_address_constant": "1"}


def test_unknown_specializations_are_refused():
    with pytest.raises(ValueError, match="critic kind"):
        fused_loop.run_trials_kernel(fused_loop.ENV_CARTPOLE, 9, cmac.HASH_PAPER)
    with pytest.raises(ValueError, match="env kind"):
        fused_loop.run_trials_kernel(7, CriticKind.TD, cmac.HASH_PAPER)
    with pytest.raises(ValueError, match="address mode"):
        fused_loop.run_trials_kernel(fused_loop.ENV_CARTPOLE, CriticKind.TD, 11)
    with pytest.raises(ValueError, match="critic kind"):
        agent_step.learn_step_kernel(9)


def test_ensure_compiled_and_compile_watch():
    @numba.njit  # not cached: compiles in every process
    def twice(x):
        return 2 * x

    calls = []
    with CompileWatch(on_first=lambda: calls.append(1)) as watch:
        assert ensure_compiled(twice, (3,)) > 0.0
        assert ensure_compiled(twice, (4,)) == 0.0  # same signature: ready
        assert twice(5) == 10
    assert watch.compiled and watch.compile_s > 0.0 and calls == [1]
    with CompileWatch() as again:
        twice(6)
    assert not again.compiled and again.compile_s == 0.0


def test_warm_up_takes_the_first_job_of_each_algorithm():
    jobs = [Job(algo=a, run=r, seed=r) for r in range(3) for a in ("kac", "sac", "ac")]
    first, stream = _first_job_of_each(iter(jobs), {"kac", "ac"})
    assert [j.key for j in first] == [("kac", 0), ("ac", 0)]
    assert list(stream) == jobs  # the lazy job stream loses nothing to the look-ahead
    first, stream = _first_job_of_each(iter(jobs), ())
    assert first == [] and list(stream) == jobs


def test_kac_bench_records_compile_time_and_keeps_it_out_of_wall_s(tmp_path, caplog):
    with caplog.at_level(logging.INFO, logger="kac_bench"):
        assert run_cli(*TINY_CARTPOLE, "--workers", 1, "--out", tmp_path) == 0
    config = json.loads((tmp_path / "config.json").read_text())
    compile_info = config["commands"]["cartpole"]["invocations"][-1]["numba_compile"]
    assert set(compile_info) == {"compiled", "compile_s", "warmup_load_s", "worker_load_s"}
    assert compile_info["compile_s"] >= 0.0 and compile_info["warmup_load_s"] >= 0.0
    assert compile_info["worker_load_s"] == 0.0  # --workers 1: the other runs found the loops ready
    if compile_info["compiled"]:  # an empty cache: the log said so
        assert "compiling numba kernels" in caplog.text and "compiled numba kernels in" in caplog.text


def test_run_result_compile_time_defaults_to_zero():
    assert RunResult(job=Job(algo="kac", run=0, seed=0), row={}).compile_s == 0.0
