"""The CMAC input ranges an agent starts with: given, from the preset / entry, the space, or a warm-up.

:func:`observation_ranges` decides, in this order:

1. ``obs_low`` / ``obs_high`` given as keyword arguments: used as given
   (with ``obs_range="warmup"`` as well: ``ValueError``, pass one of them);
2. ``obs_range="warmup"``: :func:`warmup_ranges` on the env the agent is
   given, seeded from the agent's ``seed``;
3. ranges of the preset (the paper presets) or of the env's entry in the
   hyperparameter file: used, unless a wrapper changes the observation
   space (shape or bounds differ from the unwrapped env's, e.g.
   ``NormalizeObservation``, or a rescaling ``TransformObservation`` that
   states its new space). Those ranges are for the raw env, so the agent is
   *re-ranged*, with a one-line ``UserWarning``: to the wrapped space's
   bounds when they are all finite, else by the warm-up;
4. otherwise the observation space's bounds (in the agent); an unbounded
   space (an infinite bound, or +-float32 max) is a ``ValueError`` here that
   says what to pass.

A wrapper that changes observations but not the space it reports (e.g.
``TransformObservation(env, f, None)``) can not be detected.

**Gymnasium's** ``NormalizeObservation`` (:func:`normalized_ranges`) maps
each input through running statistics that change at every step, so every
CMAC tile would move while the agent learns (cart-pole: 10-step episodes
after 50k steps, 6870 without the wrapper). With its statistics updating
and no ``obs_low`` / ``obs_high`` given, the agent refuses it with a
``ValueError`` naming the fixes. With its statistics frozen
(``env.update_running_mean = False``, for instance after a warm-up), the
map is fixed: the raw env's ranges (the preset's or entry's, else the raw
space's finite bounds) are mapped through it, and the agent learns as on
the raw env (the same tiles, in normalised units).

Warnings name the line of the caller outside kac_gym (:func:`user_stacklevel`).

**The warm-up** (:func:`warmup_ranges`): ``steps`` env steps (default
:data:`WARMUP_STEPS`) of a uniform random policy over the action box (or the Discrete actions); the
first reset is seeded and every action drawn from one Generator (from
``SeedSequence(seed)``, a stream of its own: the agent's noise and its env
seed are unchanged), so the ranges are a function of the seed. Per
dimension, the range is [min, max] of every observation seen (resets
included) widened by ``margin`` (default :data:`WARMUP_MARGIN`, 10%) of its
width on each side (by 1.0 if the dimension never changed), then clipped to
the space's finite bounds. The steps are taken on the env the agent is
given, so its wrappers see them (a ``NormalizeObservation`` starts from their
statistics); the agent's first reset re-seeds the env.
"""

from __future__ import annotations

import warnings

import numpy as np

#: env steps of the warm-up
WARMUP_STEPS = 10_000
#: the warm-up range is widened by this fraction of its width on each side
WARMUP_MARGIN = 0.1
#: the values of the agents' ``obs_range`` argument (None: rules 1, 3, 4 of the module docstring)
OBS_RANGES = (None, "warmup")


def warmup_generator(seed) -> np.random.Generator:
    """The warm-up's Generator: the third stream spawned from ``SeedSequence(seed)`` (unseeded if None, itself if a Generator).

    The agent's noise and its env seed are the first two (``seeded_streams``).
    """
    if seed is None:
        return np.random.default_rng()
    if isinstance(seed, np.random.Generator):
        return seed
    return np.random.default_rng(np.random.SeedSequence(int(seed)).spawn(3)[2])


def _finite_bounds(space) -> tuple[np.ndarray, np.ndarray]:
    """The space's bounds as float64, with +-inf where unbounded (+-float32 max counts as unbounded)."""
    big = np.finfo(np.float32).max
    low = np.asarray(space.low, dtype=np.float64).copy()
    high = np.asarray(space.high, dtype=np.float64).copy()
    low[~np.isfinite(low) | (low <= -big)] = -np.inf
    high[~np.isfinite(high) | (high >= big)] = np.inf
    return low, high


def warmup_ranges(env, steps: int = WARMUP_STEPS, seed=None,
                  margin: float = WARMUP_MARGIN) -> tuple[list[float], list[float]]:
    """``(obs_low, obs_high)`` from ``steps`` random-policy steps on ``env`` (module docstring)."""
    from kac_gym.agents.limits import MAX_TIMESTEPS, check_int

    steps = check_int("warm-up steps", steps, minimum=1, maximum=MAX_TIMESTEPS)
    if not (isinstance(margin, (int, float)) and 0.0 <= margin < 1e6):
        raise ValueError(f"warm-up margin must be a number >= 0, got {margin!r}")
    import gymnasium as gym

    act = env.action_space
    discrete = isinstance(act, gym.spaces.Discrete)
    if not discrete and not (np.all(np.isfinite(act.low)) and np.all(np.isfinite(act.high))):
        raise ValueError("the warm-up needs a bounded Box action space (or a Discrete one)")
    rng = warmup_generator(seed)
    obs, _ = env.reset(seed=int(rng.integers(2**32)))
    lo = hi = _observation(obs)
    for _ in range(steps):
        if discrete:
            action = np.int64(int(act.start) + int(rng.integers(int(act.n))))
        else:
            action = rng.uniform(act.low, act.high).astype(act.dtype)
        obs, _, terminated, truncated, _ = env.step(action)
        o = _observation(obs)
        lo, hi = np.minimum(lo, o), np.maximum(hi, o)
        if terminated or truncated:
            o = _observation(env.reset()[0])
            lo, hi = np.minimum(lo, o), np.maximum(hi, o)
    width = hi - lo
    pad = np.where(width > 0.0, margin * width, 1.0)
    space_low, space_high = _finite_bounds(env.observation_space)
    low = np.maximum(lo - pad, space_low)
    high = np.minimum(hi + pad, space_high)
    return [float(x) for x in low], [float(x) for x in high]


def _observation(obs) -> np.ndarray:
    o = np.asarray(obs, dtype=np.float64).ravel()
    if not np.all(np.isfinite(o)):
        raise ValueError(f"the env returned a non-finite observation during the warm-up: {o.tolist()}")
    return o


def user_stacklevel() -> int:
    """``warnings.warn``'s ``stacklevel`` (for its caller) of the first frame outside kac_gym: the user's line."""
    import os
    import sys

    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))  # the kac_gym package
    frame, level = sys._getframe(1), 1
    while frame is not None and os.path.abspath(frame.f_code.co_filename).startswith(root + os.sep):
        frame, level = frame.f_back, level + 1
    return level


#: why an updating NormalizeObservation is refused, and the fixes
LIVE_NORMALIZATION = (
    "{name}: gymnasium's NormalizeObservation updates its statistics at every step, so every CMAC "
    "tile of {agent} would move while it learns (it does not learn under it); drop the wrapper (the "
    "CMAC ranges obs_low / obs_high already scale each input), or freeze its statistics "
    "(env.update_running_mean = False, e.g. after a warm-up) and {agent} maps its ranges through them, "
    "or pass obs_low / obs_high in normalised units yourself")


def _normalize_wrapper(env):
    """The ``gymnasium.wrappers.NormalizeObservation`` in ``env``'s wrapper chain, or None."""
    import gymnasium as gym

    while isinstance(env, gym.Wrapper):
        if isinstance(env, gym.wrappers.NormalizeObservation):
            return env
        env = env.env
    return None


def normalized_ranges(norm, space, raw_low, raw_high) -> dict | None:
    """The raw ranges mapped through a frozen ``NormalizeObservation`` ``norm``, or None if they can not be.

    ``(x - mean) / sqrt(var + epsilon)`` per input: the wrapper's own map, so
    a CMAC over the mapped ranges has the tiles of the raw ranges. None when
    ``norm`` is not directly over the raw env (another wrapper changes the
    space in between or outside it) or a raw range is not finite.
    """
    base = norm.unwrapped.observation_space
    raw_low, raw_high = np.asarray(raw_low, np.float64), np.asarray(raw_high, np.float64)
    if (space_changed(norm.env.observation_space, base) or space_changed(space, norm.observation_space)
            or raw_low.shape != base.shape or not np.all(np.isfinite(raw_low) & np.isfinite(raw_high))):
        return None
    rms = norm.obs_rms
    scale = np.sqrt(np.asarray(rms.var, np.float64) + norm.epsilon)
    mean = np.asarray(rms.mean, np.float64)
    return {"obs_low": [float(x) for x in (raw_low - mean) / scale],
            "obs_high": [float(x) for x in (raw_high - mean) / scale]}


def space_changed(space, base) -> bool:
    """Whether two Box spaces differ in shape or bounds (dtype alone does not count)."""
    if space.shape != base.shape:
        return True
    return not (np.array_equal(np.asarray(space.low, np.float64), np.asarray(base.low, np.float64))
                and np.array_equal(np.asarray(space.high, np.float64), np.asarray(base.high, np.float64)))


def observation_ranges(env, preset: dict, given: dict, obs_range, seed, agent_name: str = "the agent") -> dict:
    """``{"obs_low": ..., "obs_high": ...}`` to put over the preset, or {} (module docstring)."""
    import gymnasium as gym

    from kac_gym.hyperparams.lookup import env_id_of

    if obs_range not in OBS_RANGES:
        raise ValueError(f"obs_range must be None or 'warmup', got {obs_range!r}")
    if "obs_low" in given or "obs_high" in given:
        if obs_range is not None:
            raise ValueError("pass either obs_range='warmup' or obs_low / obs_high, not both")
        return {}
    space = getattr(env, "observation_space", None)
    act = getattr(env, "action_space", None)
    if (not isinstance(space, gym.spaces.Box) or len(space.shape) != 1
            or not (isinstance(act, gym.spaces.Discrete) or (isinstance(act, gym.spaces.Box) and len(act.shape) == 1))):
        return {}  # spaces the agent does not take: it refuses them with its own message
    name = env_id_of(env) or type(getattr(env, "unwrapped", env)).__name__
    norm = _normalize_wrapper(env)
    if norm is not None and getattr(norm, "update_running_mean", True):
        raise ValueError(LIVE_NORMALIZATION.format(name=name, agent=agent_name))
    if obs_range == "warmup":  # a vector env (kac_gym.agents.api.vec_envs) warms up on its first env
        target = env.warmup_env() if hasattr(env, "warmup_env") else env
        return dict(zip(("obs_low", "obs_high"), warmup_ranges(target, seed=seed)))
    if norm is not None:  # frozen statistics: the raw env's ranges through them
        raw_space = norm.unwrapped.observation_space
        raw = (preset["obs_low"], preset["obs_high"]) if preset.get("obs_low") is not None \
            else _finite_bounds(raw_space)
        mapped = normalized_ranges(norm, space, *raw)
        if mapped is not None:
            return mapped
    if preset.get("obs_low") is not None or preset.get("obs_high") is not None:
        base = getattr(getattr(env, "unwrapped", env), "observation_space", None)
        if isinstance(base, gym.spaces.Box) and base is not space and space_changed(space, base):
            low, high = _finite_bounds(space)
            bounded = bool(np.all(np.isfinite(low)) and np.all(np.isfinite(high)))
            how = ("the wrapped space's bounds" if bounded else
                   f"ranges from a {WARMUP_STEPS}-step random-policy warm-up (obs_range='warmup')")
            warnings.warn(f"{name}: a wrapper changes the observation space (shape {space.shape}, bounds "
                          f"differ from the env's), so the preset's CMAC ranges do not fit; {agent_name} "
                          f"uses {how}; pass obs_low / obs_high to choose them", UserWarning,
                          stacklevel=user_stacklevel())
            if bounded:
                return {"obs_low": [float(x) for x in low], "obs_high": [float(x) for x in high]}
            return dict(zip(("obs_low", "obs_high"), warmup_ranges(env.warmup_env() if hasattr(env, "warmup_env") else env, seed=seed)))
        return {}
    low, high = _finite_bounds(space)
    open_dims = [i for i in range(space.shape[0]) if not (np.isfinite(low[i]) and np.isfinite(high[i]))]
    if open_dims:
        n = space.shape[0]
        raise ValueError(
            f"the observation space of {name} is unbounded in dimension(s) {open_dims} (obs_low / obs_high "
            f"not finite) and its hyperparameter file has no ranges for it: pass explicit CMAC input ranges "
            f"obs_low=[...] and obs_high=[...] ({n} values each), or obs_range='warmup' (ranges from "
            f"{WARMUP_STEPS} random-policy steps)")
    return {}

