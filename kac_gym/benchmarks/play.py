"""``kac-bench play MODEL --env ID``: evaluate a saved agent; render it or record a video.

The model is a file written by ``agent.save`` or by a table command's
``--save-model`` (``OUT/models/<table>_<algo>_run<k>.zip``). The agent acts
greedily (``predict(obs, deterministic=True)``; ``--stochastic`` samples the
exploration noise) for ``--episodes`` episodes, the i-th reset with seed
``--seed + i``, and does not learn. Each episode's return and length are
printed, then their mean and standard deviation.

``--render`` shows the episodes in a window (``render_mode="human"``);
``--video DIR`` records every episode to ``DIR`` with Gymnasium's
``RecordVideo`` (``render_mode="rgb_array"``). Rendering needs the ``render``
extra (pygame-ce), a video also moviepy (the ``video`` extra); both are
imported only when asked for, and a missing one is a usage error naming the
extra. A model whose spaces do not match the env's is a usage error too.
"""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

from kac_gym.benchmarks.checks import UsageError


def add_arguments(p) -> None:
    """The options of ``kac-bench play``."""
    p.add_argument("model", help="a saved agent (agent.save, or OUT/models/*.zip of --save-model)")
    p.add_argument("--env", required=True,
                   help="env id to play on, e.g. KACCartPole-v0 (the model's spaces must match)")
    p.add_argument("--env-arg", action="append", metavar="KEY=VALUE",
                   help="env constructor keyword argument (JSON value), repeatable")
    p.add_argument("--episodes", type=int, default=1, help="episodes to play (default: 1)")
    p.add_argument("--max-episode-steps", type=int, default=None,
                   help="time limit of an episode (default: the env's registered one)")
    p.add_argument("--seed", type=int, default=0,
                   help="reset seed of the first episode; episode i uses seed + i (default: 0)")
    p.add_argument("--stochastic", action="store_true",
                   help="sample the exploration noise (default: the greedy action)")
    p.add_argument("--render", action="store_true", help="show the episodes in a window")
    p.add_argument("--video", metavar="DIR", default=None,
                   help="record every episode as an MP4 in DIR (Gymnasium's RecordVideo)")
    p.add_argument("--quiet", action="store_true", help="log lines only")


def _require(module: str, what: str, extra: str) -> None:
    if importlib.util.find_spec(module) is None:
        raise UsageError(f"{what} needs {module}, which is not installed; run: "
                         f'pip install "kac-gym[{extra}]"')


def _load(path: str):
    from kac_gym.agents import BaseAgent

    if not Path(path).is_file():
        raise UsageError(f"{path}: no such model file")
    try:
        return BaseAgent.load(path)
    except (ValueError, OSError) as exc:  # CorruptModelError is a ValueError
        raise UsageError(f"{path}: {exc}") from None


def _make_env(args, render_mode: str | None):
    import gymnasium as gym

    import kac_gym  # noqa: F401  (registers the envs)
    from kac_gym.benchmarks.checks import parse_key_values

    env_kwargs = parse_key_values(args.env_arg, "--env-arg")
    if args.max_episode_steps is not None:
        env_kwargs["max_episode_steps"] = args.max_episode_steps
    try:
        return gym.make(args.env, render_mode=render_mode, **env_kwargs)
    except (gym.error.Error, TypeError, ValueError) as exc:
        raise UsageError(f"--env {args.env}: {exc}") from None


def play_command(args) -> list[tuple[float, int]]:
    """Play the episodes; return their (return, length)."""
    if args.episodes < 1:
        raise UsageError(f"--episodes must be >= 1, got {args.episodes}")
    if args.max_episode_steps is not None and args.max_episode_steps < 1:
        raise UsageError(f"--max-episode-steps must be >= 1, got {args.max_episode_steps}")
    if args.render and args.video:
        raise UsageError("choose --render or --video, not both")
    render_mode = "rgb_array" if args.video else ("human" if args.render else None)
    if render_mode is not None:
        _require("pygame", "--video" if args.video else "--render", "render")
    if args.video:
        _require("moviepy", "--video", "video")
    agent = _load(args.model)
    env = _make_env(args, render_mode)
    try:
        agent.set_env(env)
    except ValueError as exc:
        env.close()
        raise UsageError(f"{args.model} does not fit --env {args.env}: {exc}") from None
    if args.video:
        from gymnasium.wrappers import RecordVideo

        Path(args.video).mkdir(parents=True, exist_ok=True)
        env = RecordVideo(env, video_folder=str(args.video), episode_trigger=lambda _: True,
                          name_prefix=Path(args.model).stem)
    episodes = []
    try:
        for i in range(args.episodes):
            obs, _ = env.reset(seed=args.seed + i)
            total, length, done = 0.0, 0, False
            while not done:
                action, _ = agent.predict(obs, deterministic=not args.stochastic)
                obs, reward, terminated, truncated, _ = env.step(action)
                total += float(reward)
                length += 1
                done = terminated or truncated
            episodes.append((total, length))
            print(f"episode {i + 1}: return {total:.6g}, length {length}"
                  + (", terminated" if terminated else ", truncated"))
    finally:
        env.close()
    returns = [r for r, _ in episodes]
    mean = sum(returns) / len(returns)
    std = math.sqrt(sum((r - mean) ** 2 for r in returns) / len(returns))
    print(f"{args.env}: mean return {mean:.6g} +/- {std:.3g} over {len(returns)} episode"
          f"{'' if len(returns) == 1 else 's'} ({'stochastic' if args.stochastic else 'greedy'} "
          f"actions of {Path(args.model).name})")
    if args.video:
        print(f"videos in {args.video}")
    return episodes
