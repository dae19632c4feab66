"""The agents' logger: SB3's ``Logger`` interface, and SB3's own loggers when asked for.

SB3's callbacks (``EvalCallback``, ...) call ``logger.record(key, value)`` and
``logger.dump(step)``; :class:`Logger` keeps the values of the current step in
``name_to_value``, keeps every dumped step in ``history`` and, when
``verbose >= 1``, prints it as a table. ``learn`` writes to ``agent.logger``,
which is this logger unless ``set_logger`` replaced it or ``tensorboard_log``
is set: then :func:`configure_sb3_logger` makes SB3's logger (formats stdout
and tensorboard, SB3's ``<tensorboard_log>/<tb_log_name>_<n>`` run folders),
which needs the ``sb3`` and ``tensorboard`` extras.

:class:`Logger` is not SB3's own ``Logger`` because importing
``stable_baselines3`` imports torch, and ``import kac_gym`` (the agents, the
envs) never imports torch: SB3 is an optional extra.
"""

from __future__ import annotations

import importlib.util
from collections import defaultdict

TENSORBOARD_INSTALL_HINT = 'pip install "kac-gym[sb3,tensorboard]"'


class Logger:
    """Key/value logger: ``record`` values, ``dump`` them once per log step."""

    def __init__(self, verbose: int = 0) -> None:
        self.verbose = verbose
        self.name_to_value: dict[str, object] = {}
        self._mean_sums: dict[str, float] = defaultdict(float)
        self._mean_counts: dict[str, int] = defaultdict(int)
        self.history: list[dict] = []

    def record(self, key: str, value, exclude=None) -> None:
        """Set ``key`` to ``value`` for the current log step."""
        self.name_to_value[key] = value

    def record_mean(self, key: str, value, exclude=None) -> None:
        """Accumulate ``value`` into the mean logged under ``key``."""
        self._mean_sums[key] += float(value)
        self._mean_counts[key] += 1
        self.name_to_value[key] = self._mean_sums[key] / self._mean_counts[key]

    def dump(self, step: int = 0) -> None:
        """Close the current log step: print it (if verbose) and keep it in ``history``."""
        if not self.name_to_value:
            return
        row = {"step": step, **self.name_to_value}
        self.history.append(row)
        if self.verbose >= 1:
            width = max(len(k) for k in row)
            lines = [f"| {k:<{width}} | {_fmt(v):>12} |" for k, v in row.items()]
            bar = "-" * len(lines[0])
            print("\n".join([bar, *lines, bar]))
        self.name_to_value = {}
        self._mean_sums.clear()
        self._mean_counts.clear()

    def get_dir(self) -> None:
        """SB3 compatibility: this logger writes no files."""
        return None

    def close(self) -> None:
        """SB3 compatibility: nothing to close."""


def check_tensorboard_log(tensorboard_log):
    """``tensorboard_log`` as a string (or None); ``ImportError`` naming the extras if they are missing.

    Only looks the packages up (no import: stable-baselines3 imports torch).
    """
    if tensorboard_log is None:
        return None
    missing = [name for name in ("stable_baselines3", "tensorboard") if importlib.util.find_spec(name) is None]
    if missing:
        raise ImportError(f"tensorboard_log={str(tensorboard_log)!r} needs {' and '.join(missing)}; "
                          f"run: {TENSORBOARD_INSTALL_HINT}")
    return str(tensorboard_log)


def configure_sb3_logger(verbose: int, tensorboard_log: str, tb_log_name: str, reset_num_timesteps: bool):
    """SB3's logger for one ``learn`` call, made as SB3's algorithms make theirs.

    ``stable_baselines3.common.utils.configure_logger`` picks the run folder
    ``<tensorboard_log>/<tb_log_name>_<n>`` (the same ``n`` again when
    continuing with ``reset_num_timesteps=False``) and the formats
    (tensorboard, plus stdout if ``verbose >= 1``) and calls
    ``stable_baselines3.common.logger.configure``.
    """
    check_tensorboard_log(tensorboard_log)
    from stable_baselines3.common.utils import configure_logger

    return configure_logger(verbose, tensorboard_log, tb_log_name, reset_num_timesteps)


def _fmt(value) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)
