"""Save one model file per critic kind with the code of this checkout (PYTHONPATH), for the load-compat test."""
import sys
import warnings

warnings.simplefilter("ignore")
from kac_gym.agents import KACAgent, FastAHCAgent, ACAgent
out = sys.argv[1]
cases = {
    "kac_full": (KACAgent, "KACCartPole-v0", {}),
    "kac_diagonal": (KACAgent, "KACCartPole-v0", {"covariance": "diagonal"}),
    "fast_ahc": (FastAHCAgent, "KACCartPole-v0", {}),
    "ac": (ACAgent, "KACCartPole-v0", {}),
    "kac_lambda_diagonal": (KACAgent, "Pendulum-v1", {"critic_cells": 2048, "actor_cells": 256}),
    "kac_lambda_full": (KACAgent, "Pendulum-v1", {"critic_cells": 64, "actor_cells": 64}),
    "ac_residual": (ACAgent, "Pendulum-v1", {"objective": "residual", "critic_cells": 64, "actor_cells": 64}),
}
for name, (cls, env, kw) in cases.items():
    agent = cls(env, seed=1, **kw)
    agent.learn(250)  # mid-episode: the traces are nonzero
    agent.save(f"{out}/{name}.zip")
print("ok")
