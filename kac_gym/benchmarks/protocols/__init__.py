"""The protocols of ``kac-bench``: one module per table command, registered in ``TABLES``.

A protocol module is what one run of a table does and how its table reads.
It defines:

- ``DEFAULT_ALGOS`` and ``add_arguments(parser)``, its own options (the
  common ones, ``--algos
  --seed --workers --backend --address --out --agent-arg --env-arg
  --no-plots --quiet``, are added by :mod:`kac_gym.benchmarks.cli`);
- for :func:`kac_gym.benchmarks.option_checks.check_table`: ``counts(args)`` (the
  options that must be >= 1) and ``env_factory(args, env_args)`` (the env
  the agents are probed on); optionally ``known_algos()`` (default: the
  kac_gym agents and the controls) and ``hyperparams_env(args)`` (the SB3
  hyperparameter section; default: no SB3 algorithms);
- ``plan(args, request) -> TableRun``: the protocol record (what decides the
  results), the task (a module-level ``run_*(job, params) -> RunResult``,
  run by the workers), the output files, the summary and the printed table;
- ``plot_folder(out) -> list[Path]``: its plots (and summaries) of a folder,
  for ``kac-bench plot DIR``; [] when the folder holds none of its files.

Adding a protocol is one new module here plus its line in ``TABLES``. A
module is imported only when its command runs (or ``kac-bench plot`` looks
for its files), so one command never loads another's code.
"""

import importlib

#: the table commands (module name: one-line help), in ``kac-bench --help`` order
TABLES = {
    "cartpole": "Table II: runs until the first long-enough trial",
    "acrobot": "Table III: consecutive swing-up trials per seed",
    "sb3": "every algorithm, SB3 ones included, on one step budget",
    "gym": "any Gymnasium env with a Box action: evaluation return every K env steps, "
           "ours beside SB3",
}


def load(name: str):
    """The protocol module ``name`` of ``TABLES``."""
    return importlib.import_module(f"{__name__}.{name}")
