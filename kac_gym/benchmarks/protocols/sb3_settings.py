"""The SB3 settings of a hyperparameter file, checked before SB3 sees them.

SB3 checks few of its arguments: ``buffer_size = 0`` or ``batch_size = 0``
run and give results, ``buffer_size = 1e12`` allocates terabytes,
``gradient_steps = 1e9`` never finishes, ``device = "cuda"`` clashes with
the ``device="cpu"`` kac-bench passes, and NaN, negative or string learning
rates end in tracebacks deep inside torch. :func:`settings_problem` checks
every key of one algorithm's table:

- the key is an argument of the algorithm's SB3 class (:data:`ACCEPTED`,
  the SB3 2.x signatures, checked against the installed SB3 by the tests)
  or one of kac-bench's own (``policy``, ``noise_type``, ``noise_std``;
  ``normalize`` for ``kac-bench gym``); arguments kac-bench sets itself
  (``env``, ``seed``, ``device``, ``verbose``, ``action_noise``, ...) and
  those that take Python objects (buffer classes) are refused;
- the value has the key's type and lies in its range (:data:`RULES`, the
  caps table of ``docs/robustness.md``): for example ``learning_rate`` a
  finite number in (0, 1], ``buffer_size`` a whole number in [1, 10^7],
  ``gradient_steps`` -1 or [1, 1000];
- ``policy_kwargs`` is a table of known keys; ``net_arch`` a list of at most
  16 layer widths in [1, 4096] (or ``pi`` / ``vf`` / ``qf`` lists) with at
  most 10^7 weights between consecutive layers.

A problem is one phrase naming the key and the value;
:func:`~kac_gym.benchmarks.protocols.sb3_models.load_hyperparams` prefixes
the file and table.
"""

from __future__ import annotations

import math
import numbers

__all__ = ["ACCEPTED", "OWN_KEYS", "RULES", "settings_problem"]

_OFF_POLICY = ("learning_rate", "buffer_size", "learning_starts", "batch_size", "tau", "gamma",
               "train_freq", "gradient_steps", "optimize_memory_usage", "n_steps", "policy_kwargs")
_ON_POLICY = ("learning_rate", "n_steps", "gamma", "gae_lambda", "ent_coef", "vf_coef",
              "max_grad_norm", "use_sde", "sde_sample_freq", "normalize_advantage",
              "stats_window_size", "policy_kwargs")
#: the SB3 arguments a file may set, per algorithm (SB3 2.x ``__init__`` signatures)
ACCEPTED = {
    "sac": (*_OFF_POLICY, "stats_window_size", "ent_coef", "target_update_interval",
            "target_entropy", "use_sde", "sde_sample_freq", "use_sde_at_warmup"),
    "td3": (*_OFF_POLICY, "stats_window_size", "policy_delay", "target_policy_noise", "target_noise_clip"),
    "ddpg": _OFF_POLICY,
    "ppo": (*_ON_POLICY, "batch_size", "n_epochs", "clip_range", "clip_range_vf", "target_kl"),
    "a2c": (*_ON_POLICY, "rms_prop_eps", "use_rms_prop"),
    "dqn": (*_OFF_POLICY, "stats_window_size", "target_update_interval", "exploration_fraction",
            "exploration_initial_eps", "exploration_final_eps", "max_grad_norm"),
}
#: kac-bench's own keys (popped before the SB3 class is built)
OWN_KEYS = ("policy", "noise_type", "noise_std")
#: the largest step count of a setting (kac-bench's budget cap)
MAX_STEPS = 10**15


def _int(low: int, high: int, also=()):
    return ("int", low, high, tuple(also))


def _real(low: float, high: float, low_open: bool = False, none: bool = False):
    return ("real", low, high, low_open, none)


#: key -> rule: ``("int", low, high, extra allowed values)``, ``("real", low, high, low open,
#: None allowed)``, ``("bool",)``, ``("choice", values)``; ent_coef, target_entropy, train_freq
#: and policy_kwargs have their own checks
RULES = {
    "learning_rate": _real(0.0, 1.0, low_open=True),
    "buffer_size": _int(1, 10**7),
    "learning_starts": _int(0, MAX_STEPS),
    "batch_size": _int(1, 10**6),
    "tau": _real(0.0, 1.0, low_open=True),
    "gamma": _real(0.0, 1.0),
    "gradient_steps": _int(1, 1000, also=(-1,)),
    "optimize_memory_usage": ("bool",),
    "n_steps": _int(1, 10**6),
    "stats_window_size": _int(1, 10**6),
    "target_update_interval": _int(1, 10**6),
    "use_sde": ("bool",),
    "sde_sample_freq": _int(1, 10**6, also=(-1,)),
    "use_sde_at_warmup": ("bool",),
    "policy_delay": _int(1, 1000),
    "target_policy_noise": _real(0.0, 1e3),
    "target_noise_clip": _real(0.0, 1e3),
    "gae_lambda": _real(0.0, 1.0),
    "vf_coef": _real(0.0, 1e3),
    "max_grad_norm": _real(0.0, 1e6, low_open=True),
    "exploration_fraction": _real(0.0, 1.0),
    "exploration_initial_eps": _real(0.0, 1.0),
    "exploration_final_eps": _real(0.0, 1.0),
    "normalize_advantage": ("bool",),
    "n_epochs": _int(1, 1000),
    "clip_range": _real(0.0, 1e3, low_open=True),
    "clip_range_vf": _real(0.0, 1e3, low_open=True, none=True),
    "target_kl": _real(0.0, 1e3, low_open=True, none=True),
    "rms_prop_eps": _real(0.0, 1.0, low_open=True),
    "use_rms_prop": ("bool",),
    "policy": ("choice", ("MlpPolicy",)),
    "noise_type": ("choice", ("normal", "ornstein-uhlenbeck")),
    "noise_std": _real(0.0, 1e3),
    "normalize": ("bool",),
}
#: policy_kwargs keys -> rule (net_arch: its own check)
POLICY_RULES = {
    "log_std_init": _real(-20.0, 20.0),
    "ortho_init": ("bool",),
    "use_expln": ("bool",),
    "full_std": ("bool",),
    "squash_output": ("bool",),
    "n_critics": _int(1, 10),
    "share_features_extractor": ("bool",),
}
#: caps of net_arch: layers, width of a layer, weights between consecutive layers
MAX_LAYERS, MAX_WIDTH, MAX_WEIGHTS = 16, 4096, 10**7


def _is_int(value) -> bool:
    return isinstance(value, numbers.Integral) and not isinstance(value, bool)


def _is_real(value) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def _rule_problem(key: str, value, rule) -> str:
    """What is wrong with ``key = value`` under ``rule``, or ''."""
    kind = rule[0]
    if kind == "bool":
        return "" if isinstance(value, bool) else f"{key} must be true or false, got {value!r}"
    if kind == "choice":
        return "" if value in rule[1] else f"{key} must be one of {list(rule[1])}, got {value!r}"
    if kind == "int":
        _, low, high, also = rule
        if _is_int(value) and (low <= value <= high or value in also):
            return ""
        extra = f" (or {', '.join(map(str, also))})" if also else ""
        return f"{key} must be a whole number in [{low}, {high}]{extra}, got {value!r}"
    _, low, high, low_open, none = rule
    if none and value is None:
        return ""
    ok = _is_real(value) and math.isfinite(value) and (value > low if low_open else value >= low)
    if ok and value <= high:
        return ""
    return f"{key} must be a finite number in {'(' if low_open else '['}{low}, {high}], got {value!r}"


def _ent_coef_problem(algo: str, value) -> str:
    if algo == "sac" and isinstance(value, str):
        if value == "auto":
            return ""
        if value.startswith("auto_"):
            try:
                initial = float(value[5:])
            except ValueError:
                initial = math.nan
            if math.isfinite(initial) and initial > 0:
                return ""
        return f"ent_coef must be a number >= 0, 'auto' or 'auto_<initial value>', got {value!r}"
    return _rule_problem("ent_coef", value, _real(0.0, 1e3))


def _train_freq_problem(value) -> str:
    if _is_int(value) and 1 <= value <= 10**6:
        return ""
    if (isinstance(value, list) and len(value) == 2 and _is_int(value[0]) and 1 <= value[0] <= 10**6
            and value[1] in ("step", "episode")):
        return ""
    return f"train_freq must be a whole number in [1, 1000000] or [n, \"step\" | \"episode\"], got {value!r}"


def _layers_problem(name: str, layers) -> str:
    if (not isinstance(layers, list) or len(layers) > MAX_LAYERS
            or not all(_is_int(w) and 1 <= w <= MAX_WIDTH for w in layers)):
        return (f"policy_kwargs.{name} must be a list of at most {MAX_LAYERS} layer widths in "
                f"[1, {MAX_WIDTH}], got {layers!r}")
    weights = sum(a * b for a, b in zip(layers, layers[1:]))
    if weights > MAX_WEIGHTS:
        return f"policy_kwargs.{name} = {layers} has {weights} weights, more than the cap of {MAX_WEIGHTS}"
    return ""


def _policy_kwargs_problem(value) -> str:
    if not isinstance(value, dict):
        return f"policy_kwargs must be a table, got {value!r}"
    for key, item in value.items():
        if key == "net_arch":
            parts = item.items() if isinstance(item, dict) else [("net_arch", item)]
            for part, layers in parts:
                if isinstance(item, dict) and part not in ("pi", "vf", "qf"):
                    return f"policy_kwargs.net_arch has the key {part!r}; use pi, vf or qf"
                name = "net_arch" if part == "net_arch" else f"net_arch.{part}"
                problem = _layers_problem(name, layers)
                if problem:
                    return problem
        elif key in POLICY_RULES:
            problem = _rule_problem(f"policy_kwargs.{key}", item, POLICY_RULES[key])
            if problem:
                return problem
        else:
            return (f"policy_kwargs has the key {key!r}, which kac-bench does not pass to SB3 "
                    f"(accepted: net_arch, {', '.join(POLICY_RULES)})")
    return ""


def settings_problem(algo: str, settings: dict, extra_keys=()) -> str:
    """What is wrong with the SB3 settings of ``algo`` (one table of the file), or ''.

    ``extra_keys``: more of kac-bench's own keys this command takes (``normalize``).
    """
    accepted = (*ACCEPTED[algo], *OWN_KEYS, *extra_keys)
    for key, value in settings.items():
        if key not in accepted:
            return (f"{key!r} is not a setting kac-bench passes to SB3's {algo.upper()} "
                    f"(accepted: {', '.join(sorted(accepted))})")
        if key == "ent_coef":
            problem = _ent_coef_problem(algo, value)
        elif key == "target_entropy":
            problem = "" if value == "auto" else _rule_problem(key, value, _real(-1e6, 1e6))
        elif key == "train_freq":
            problem = _train_freq_problem(value)
        elif key == "policy_kwargs":
            problem = _policy_kwargs_problem(value)
        else:
            problem = _rule_problem(key, value, RULES[key])
        if problem:
            return problem
    return ""
