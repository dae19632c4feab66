"""learn() checks every observation's shape and dtype (issue 19, item 1).

An observation longer than the space used to make the compiled feature kernels index outside the
CMAC's arrays (SIGSEGV, exit 139); shorter ones, even shape (0,), trained silently. The cases run
in subprocesses, so that a crash fails the test instead of killing pytest.
"""

import json
import os
import subprocess
import sys
from collections import Counter
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import kac_gym  # noqa: F401
from kac_gym.agents import ACAgent, KACAgent
from kac_gym.agents.api.observation_checks import checked_observation

ROOT = Path(__file__).resolve().parent.parent
TESTS = Path(__file__).resolve().parent

REPRO = """
import gymnasium as gym, numpy as np, kac_gym
from kac_gym.agents import ACAgent
class W(gym.ObservationWrapper):
    def observation(self, o):
        return np.tile(o, 64) * 50
ACAgent(W(gym.make('KACCartPole-v0')), hashing='none', n_partitions=3).learn(3000)
"""


def _run(args, env=None, timeout=600):
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), str(TESTS)]), **(env or {})}
    return subprocess.run([sys.executable, *args], capture_output=True, text=True, env=env,
                          timeout=timeout, cwd=ROOT)


def test_the_issue_repro_is_a_value_error_not_a_segfault():
    proc = _run(["-c", REPRO])
    assert proc.returncode == 1, (proc.returncode, proc.stderr[-2000:])
    last = proc.stderr.strip().splitlines()[-1]
    assert last.startswith("ValueError: the env returned an observation of shape (256,)"), last
    assert "observation space has shape (4,)" in last


def test_every_wrong_observation_is_a_value_error():
    """Longer, shorter, empty, 2-D, scalar; complex, bool, object, str dtypes; a ragged list:
    for the three agents, the four address modes, from reset and from step."""
    proc = _run([str(TESTS / "obs_fault_cases.py"), "300"])
    assert proc.returncode == 0, (proc.returncode, proc.stderr[-2000:])
    rows = [json.loads(line) for line in proc.stdout.splitlines()]
    outcomes = Counter((r["case"], r["outcome"].split(":")[0]) for r in rows)
    cases = {r["case"] for r in rows}
    assert len(cases) == 12 and len(rows) == 12 * 3 * 4 * 2
    assert outcomes == Counter({(case, "ValueError"): 24 for case in cases}), outcomes
    for r in rows:
        assert "the env returned" in r["outcome"]


@pytest.mark.slow
def test_the_kernels_stay_inside_their_arrays_for_every_accepted_observation(request, tmp_path_factory):
    """Under NUMBA_BOUNDSCHECK=1 (kernels compiled with bounds checks, in their own cache):
    observations of any magnitude, the bounds, float32 extremes and int dtypes through learn(),
    predict() and value() for every address mode raise no IndexError."""
    pytest_cache = getattr(request.config, "cache", None)  # absent with -p no:cacheprovider
    cache = (pytest_cache.mkdir("numba-boundscheck") if pytest_cache is not None
             else tmp_path_factory.mktemp("numba-boundscheck"))
    proc = _run([str(TESTS / "obs_bounds_cases.py")],
                env={"NUMBA_BOUNDSCHECK": "1", "NUMBA_CACHE_DIR": str(cache)}, timeout=900)
    assert proc.returncode == 0 and proc.stdout.strip() == "ok", proc.stderr[-3000:]


def test_accepted_observations_are_converted_to_float64():
    for obs in (np.zeros(4, np.float32), np.arange(4), np.arange(4, dtype=np.uint8), [0.0, 1, 2, 3],
                np.full(4, 1e300)):
        out = checked_observation(obs, (4,))
        assert out.dtype == np.float64 and out.shape == (4,)
        assert np.array_equal(out, np.asarray(obs, dtype=np.float64))


def test_a_float64_observation_of_a_float32_space_trains():
    """The space's exact dtype is not required (SB3 accepts it too)."""

    class To64(gym.ObservationWrapper):
        def observation(self, observation):
            return observation.astype(np.float64)

    agent = KACAgent(To64(gym.make("KACCartPole-v0")), seed=0).learn(200)
    assert agent.num_timesteps == 200 and np.isfinite(agent.v).all()


def test_right_shape_learning_is_unchanged():
    """The checks change nothing for a correct env: learn() twice from one seed, same weights."""
    a = ACAgent("KACCartPole-v0", seed=3).learn(500)
    b = ACAgent("KACCartPole-v0", seed=3).learn(500)
    assert np.array_equal(a.w, b.w) and np.array_equal(a.v, b.v)
