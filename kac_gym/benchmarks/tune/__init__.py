"""``kac-bench tune``: Optuna over one agent's hyperparameters on one Gymnasium env, on selection seeds.

- :mod:`.space`: the search space of each agent (data, recorded in config.json);
- :mod:`.objective`: one trial, its runs on the selection seeds, the
  evaluations it reports to the pruner;
- :mod:`.run`: the command: checks, the folder (lock, config.json, the Optuna
  sqlite storage, resume), the seeded TPE sampler and median pruner, the records
  (``tune_trials.csv``, ``best.json``, ``best.toml`` in the hyperparameter-file
  format of :mod:`kac_gym.hyperparams`).

Optuna is the optional extra ``tune``, imported only when the command runs.
"""
