"""The search spaces of ``kac-bench tune``: which hyperparameters of each agent, over which ranges.

Each space is data (``{name: [kind, ...]}``, recorded in config.json), around
the generic preset (:mod:`kac_gym.agents.generic_preset`: gamma 0.99, alpha
0.1, k1 1.0 with k2 = 0, lam 0.9, KAC / Fast-AHC beta 1.0, AC critic_lr 0.1):

- ``["categorical", [values]]``: one of the values (gamma: the horizons the
  preset selection tried, 0.95 and 0.99 among them);
- ``["log", low, high]``: log-uniform in [low, high] (step sizes, beta);
- ``["float", low, high]``: uniform in [low, high] (k1: exploration std
  k1 / 2 in [0.1, 1] action units; lam).

On a Discrete action space the softmax actor's temperature ``tau``
(``["log", 0.1, 10.0]``) takes the place of k1, which plays no part there.

A hyperparameter given with ``--agent-arg`` is fixed, not searched.
"""

#: the common part: discount, actor step size (per tiling), exploration
COMMON_SPACE = {
    "gamma": ["categorical", [0.9, 0.95, 0.98, 0.99, 0.995]],
    "alpha": ["log", 0.01, 1.0],
    "k1": ["float", 0.2, 2.0],
}

#: the agents' spaces (kac_gym.agents.ALGOS names)
SPACES = {
    "kac": {**COMMON_SPACE, "lam": ["float", 0.5, 0.99], "beta": ["log", 0.01, 10.0]},
    "kac-fp": {**COMMON_SPACE, "lam": ["float", 0.5, 0.99], "beta": ["log", 0.01, 10.0]},
    "fast-ahc": {**COMMON_SPACE, "lam": ["float", 0.5, 0.99], "beta": ["log", 0.01, 10.0]},
    "ac": {**COMMON_SPACE, "lam": ["float", 0.5, 0.99], "critic_lr": ["log", 0.01, 1.0]},
}


#: the softmax actor's exploration (Discrete actions), in the place of k1
DISCRETE_SPACE = {"tau": ["log", 0.1, 10.0]}


def search_space(algo: str, fixed: dict, discrete: bool = False) -> dict:
    """The space of ``algo`` without the hyperparameters in ``fixed`` (given by ``--agent-arg``);
    with ``discrete``, tau in the place of k1."""
    space = SPACES[algo]
    if discrete:
        space = {("tau" if name == "k1" else name): (DISCRETE_SPACE["tau"] if name == "k1" else spec)
                 for name, spec in space.items()}
    return {name: list(spec) for name, spec in space.items() if name not in fixed}


def suggest(trial, space: dict) -> dict:
    """One point of ``space`` from an Optuna trial (define-by-run, in the space's key order)."""
    params = {}
    for name, (kind, *args) in space.items():
        if kind == "categorical":
            params[name] = trial.suggest_categorical(name, list(args[0]))
        elif kind == "log":
            params[name] = trial.suggest_float(name, args[0], args[1], log=True)
        elif kind == "float":
            params[name] = trial.suggest_float(name, args[0], args[1])
        else:
            raise ValueError(f"unknown search-space kind {kind!r} for {name}")
    return params
