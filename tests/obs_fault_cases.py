"""Run in a subprocess by tests/test_observation_checks.py: wrong observations from a wrapper.

Prints one JSON line per case: ``{"case", "agent", "hashing", "outcome"}`` where outcome is
``"ValueError: ..."``, ``"trained"`` or another exception's name. A crash of the interpreter
(the segfault of issue 19) shows as the subprocess' exit code.
"""

import json
import sys

import gymnasium as gym
import numpy as np

import kac_gym  # noqa: F401
from kac_gym.agents import ACAgent, FastAHCAgent, KACAgent

AGENTS = {"ac": ACAgent, "fast_ahc": FastAHCAgent, "kac": KACAgent}

#: case name -> observation function of the wrapper (o: the env's float32[4] observation)
CASES = {
    "tile64x50": lambda o: np.tile(o, 64) * 50,  # the repro
    "one_longer": lambda o: np.append(o, 0.0),
    "shorter": lambda o: o[:2],
    "one_shorter": lambda o: o[:3],
    "empty": lambda o: o[:0],
    "2d": lambda o: o[None, :],
    "scalar": lambda o: np.float32(o[0]),
    "complex": lambda o: o.astype(np.complex128) + 1j,
    "bool": lambda o: o > 0,
    "object": lambda o: np.array(list(o) + [None])[:4],
    "string": lambda o: o.astype(str),
    "ragged_list": lambda o: [o[0], [o[1], o[2]], o[3]],
}


class OnReset(gym.ObservationWrapper):
    """The wrong observation from reset and step (observation_space unchanged)."""

    def __init__(self, env, fn):
        super().__init__(env)
        self.fn = fn

    def observation(self, observation):
        return self.fn(observation)


class OnStep(gym.Wrapper):
    """The wrong observation from step only (reset is fine): learn()'s s' path."""

    def __init__(self, env, fn):
        super().__init__(env)
        self.fn = fn

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        return self.fn(obs), reward, terminated, truncated, info


def outcome(agent_name, hashing, wrapper, fn, steps):
    kwargs = {"n_partitions": 3} if hashing == "none" else {}
    try:
        agent = AGENTS[agent_name](wrapper(gym.make("KACCartPole-v0"), fn), hashing=hashing, seed=0, **kwargs)
        agent.learn(steps)
    except ValueError as exc:
        return f"ValueError: {exc}"
    except Exception as exc:  # noqa: BLE001 - reported, the test decides
        return f"{type(exc).__name__}: {exc}"
    return "trained"


def main(argv):
    steps = int(argv[1]) if len(argv) > 1 else 3000
    for case, fn in CASES.items():
        for agent_name in AGENTS:
            for hashing in ("paper", "mixed_radix", "hash", "none"):
                for wrapper in (OnReset, OnStep):
                    print(json.dumps({"case": case, "agent": agent_name, "hashing": hashing,
                                      "wrapper": wrapper.__name__,
                                      "outcome": outcome(agent_name, hashing, wrapper, fn, steps)}),
                          flush=True)


if __name__ == "__main__":
    main(sys.argv)
