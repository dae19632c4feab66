"""Run in a subprocess with NUMBA_BOUNDSCHECK=1 by tests/test_observation_checks.py.

Every observation learn() and predict() accept (the space's shape, finite, any magnitude) goes
through the compiled feature kernels of every address mode; an index outside an array raises
IndexError under NUMBA_BOUNDSCHECK=1, which this script lets escape (exit code 1).
"""

import gymnasium as gym
import numpy as np

import kac_gym  # noqa: F401
from kac_gym.agents import ACAgent, KACAgent

F32 = float(np.finfo(np.float32).max)
#: accepted observations: inside, on the bounds, far outside, float32 extremes, float64 huge
OBSERVATIONS = [np.zeros(4), np.full(4, 2.4), np.full(4, -2.4), np.array([1e300, -1e300, 5.0, -5.0]),
                np.full(4, F32), np.full(4, -F32), np.array([1e-300, -0.0, 0.0, 3.0]),
                np.arange(4, dtype=np.int64), np.arange(4, dtype=np.uint8)]


class Scripted(gym.ObservationWrapper):
    """Replaces every observation by the next one of OBSERVATIONS (cycling)."""

    def __init__(self, env):
        super().__init__(env)
        self.i = 0

    def observation(self, observation):
        self.i += 1
        return OBSERVATIONS[self.i % len(OBSERVATIONS)]


for cls in (ACAgent, KACAgent):
    for hashing in ("paper", "mixed_radix", "hash", "none"):
        kwargs = {"n_partitions": 3} if hashing == "none" else {}
        agent = cls(Scripted(gym.make("KACCartPole-v0")), hashing=hashing, seed=0, **kwargs)
        agent.learn(4 * len(OBSERVATIONS))
        agent.predict(np.stack([o.astype(np.float64) for o in OBSERVATIONS]))
        for o in OBSERVATIONS:
            agent.value(o)
print("ok")
