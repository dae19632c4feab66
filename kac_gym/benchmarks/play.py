"""``kac-bench play MODEL --env ID``: evaluate a saved agent; render it or record a video.

The model is a file written by ``agent.save`` or by a table command's
``--save-model`` (``OUT/models/<table>_<algo>_run<k>.zip``). The agent acts
greedily (``predict(obs, deterministic=True)``; ``--stochastic`` samples the
exploration noise) for ``--episodes`` episodes, the i-th reset with seed
``--seed + i``, and does not learn. Each episode's return and length are
printed, then their mean and standard deviation.

``--render`` shows the episodes in a window (``render_mode="human"``);
``--video DIR`` records episode i to ``DIR/<model>-episode-<i>.mp4``
(``render_mode="rgb_array"``), each frame streamed to the file as it is
drawn (:mod:`kac_gym.benchmarks.video`), under a progress bar. Rendering
needs the ``render`` extra (pygame-ce), a video also PyAV (the ``video``
extra); both are imported only when asked for, and the missing ones are one
usage error naming every extra to install. A model whose spaces do not
match the env's, a ``--video`` folder that cannot be written and a write that
fails (a full disk: the partial file is removed) are usage errors too.
"""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

from kac_gym.benchmarks.option_checks import (MAX_SEED, UsageError, check_seed, require_range,
                                       require_writable_folder)

#: (module, package, extra) that --render and --video import
RENDER_NEEDS = [("pygame", "pygame-ce", "render")]
VIDEO_NEEDS = [*RENDER_NEEDS, ("av", "av", "video")]


def add_arguments(p) -> None:
    """The options of ``kac-bench play``."""
    p.add_argument("model", help="a saved agent (agent.save, or OUT/models/*.zip of --save-model)")
    p.add_argument("--env", required=True,
                   help="env id to play on, e.g. KACCartPole-v0 (the model's spaces must match)")
    p.add_argument("--env-arg", action="append", metavar="KEY=VALUE",
                   help="env constructor keyword argument (JSON value), repeatable")
    p.add_argument("--episodes", type=int, default=1, help="episodes to play (default: 1)")
    p.add_argument("--max-episode-steps", type=int, default=None,
                   help="time limit of an episode (default: the env's registered one, e.g. "
                        "12000 steps on KACCartPole-v0: give a smaller one for a short video)")
    p.add_argument("--seed", type=int, default=0,
                   help="reset seed of the first episode; episode i uses seed + i (default: 0)")
    p.add_argument("--stochastic", action="store_true",
                   help="sample the exploration noise (default: the greedy action)")
    p.add_argument("--render", action="store_true", help="show the episodes in a window")
    p.add_argument("--video", metavar="DIR", default=None,
                   help="record every episode as an MP4 in DIR (DIR/<model>-episode-<i>.mp4)")
    p.add_argument("--quiet", action="store_true", help="log lines only (no progress bar)")


def require_extras(option: str, needs: list[tuple[str, str, str]]) -> None:
    """Every module of ``needs`` is importable, else one ``UsageError`` naming all missing extras."""
    missing = [(package, extra) for module, package, extra in needs
               if importlib.util.find_spec(module) is None]
    if missing:
        packages = " and ".join(package for package, _ in missing)
        extras = ",".join(dict.fromkeys(extra for _, extra in missing))
        raise UsageError(f"{option} needs {packages}, which {'is' if len(missing) == 1 else 'are'}"
                         f' not installed; run: pip install "kac-gym[{extras}]"')


def _check_numbers(args) -> None:
    """--episodes, --max-episode-steps and --seed are within their caps (checks.OPTION_CAPS)."""
    require_range("episodes", args.episodes, 1)
    if args.max_episode_steps is not None:
        require_range("max_episode_steps", args.max_episode_steps, 1)
    check_seed(args.seed)
    if args.seed + args.episodes - 1 > MAX_SEED:
        raise UsageError(f"--seed + --episodes - 1 must be <= {MAX_SEED} (episode i uses seed + i)")


def _load(path: str):
    from kac_gym.agents import BaseAgent

    model = Path(path)
    if model.is_dir():
        raise UsageError(f"{path}: a folder, not a model file")
    if not model.is_file():
        raise UsageError(f"{path}: no such model file")
    try:
        return BaseAgent.load(path)
    except (ValueError, OSError) as exc:  # CorruptModelError is a ValueError
        message = str(exc)
        raise UsageError(message if str(path) in message else f"{path}: {message}") from None


def _make_env(args, render_mode: str | None):
    import gymnasium as gym

    import kac_gym  # noqa: F401  (registers the envs)
    from kac_gym.benchmarks.option_checks import parse_key_values

    env_kwargs = parse_key_values(args.env_arg, "--env-arg")
    if args.max_episode_steps is not None:
        env_kwargs["max_episode_steps"] = args.max_episode_steps
    try:
        return gym.make(args.env, render_mode=render_mode, **env_kwargs)
    except (gym.error.Error, TypeError, ValueError) as exc:
        raise UsageError(f"--env {args.env}: {exc}") from None


def _episode(env, agent, seed: int, stochastic: bool, frame=None, bar=None):
    """Play one episode from ``env.reset(seed=seed)``; return (return, length, terminated).

    ``frame(image)`` receives each rendered frame (the reset's, then one per step).
    """
    obs, _ = env.reset(seed=seed)
    if frame is not None:
        frame(env.render())
    total, length, terminated, truncated = 0.0, 0, False, False
    while not (terminated or truncated):
        action, _ = agent.predict(obs, deterministic=not stochastic)
        obs, reward, terminated, truncated, _ = env.step(action)
        total += float(reward)
        length += 1
        if frame is not None:
            frame(env.render())
        if bar is not None:
            bar.update()
    return total, length, terminated


def play_command(args) -> list[tuple[float, int]]:
    """Play the episodes; return their (return, length)."""
    _check_numbers(args)
    if args.render and args.video:
        raise UsageError("choose --render or --video, not both")
    if args.video is not None:
        require_extras("--video", VIDEO_NEEDS)
    elif args.render:
        require_extras("--render", RENDER_NEEDS)
    agent = _load(args.model)
    folder = require_writable_folder(args.video, "--video") if args.video is not None else None
    render_mode = "rgb_array" if folder is not None else ("human" if args.render else None)
    env = _make_env(args, render_mode)
    try:
        agent.set_env(env)
    except ValueError as exc:
        env.close()
        raise UsageError(f"{args.model} does not fit --env {args.env}: {exc}") from None
    episodes = []
    try:
        for i in range(args.episodes):
            if folder is None:
                total, length, terminated = _episode(env, agent, args.seed + i, args.stochastic)
            else:
                path = folder / f"{Path(args.model).stem}-episode-{i}.mp4"
                total, length, terminated = _record(env, agent, args, i, path)
            episodes.append((total, length))
            print(f"episode {i + 1}: return {total:.6g}, length {length}"
                  + (", terminated" if terminated else ", truncated")
                  + ("" if folder is None else f", video {path}"))
    finally:
        env.close()
    returns = [r for r, _ in episodes]
    mean = sum(returns) / len(returns)
    std = math.sqrt(sum((r - mean) ** 2 for r in returns) / len(returns))
    print(f"{args.env}: mean return {mean:.6g} +/- {std:.3g} over {len(returns)} episode"
          f"{'' if len(returns) == 1 else 's'} ({'stochastic' if args.stochastic else 'greedy'} "
          f"actions of {Path(args.model).name})")
    return episodes


def _record(env, agent, args, i: int, path: Path) -> tuple[float, int, bool]:
    """Play episode ``i`` into the MP4 ``path`` under a progress bar; a failed write is a UsageError."""
    from tqdm import tqdm

    from kac_gym.benchmarks.video import mp4_writer

    limit = env.spec.max_episode_steps if env.spec is not None else None
    try:
        with tqdm(total=limit, desc=f"episode {i + 1} -> {path.name}", unit="step",
                  disable=args.quiet, leave=False, dynamic_ncols=True) as bar, \
                mp4_writer(path, env.metadata.get("render_fps", 30)) as write:
            return _episode(env, agent, args.seed + i, args.stochastic, write, bar)
    except OSError as exc:
        raise UsageError(f"cannot write the video {path} ({exc.strerror or exc}); "
                         "no partial file is left") from None
