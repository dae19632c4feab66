"""``python -m kac_gym.hyperparams ENV_ID [STEPS [SEED]]``: an entry's warm-up observation ranges."""

import argparse
import math


def main(argv=None) -> int:
    """``python -m kac_gym.hyperparams ENV_ID [STEPS [SEED]]``: print the warm-up ranges as TOML lines.

    The ``obs_low`` / ``obs_high`` lines of an entry with ``status = "ranges"``
    (defaults: :data:`~kac_gym.hyperparams.obs_ranges.WARMUP_STEPS` steps, seed 0).
    A bad argument or an env that can not be made is a usage error (exit 2).
    """
    import gymnasium as gym

    import kac_gym  # noqa: F401  registers the env ids
    from kac_gym.agents.limits import MAX_TIMESTEPS
    from kac_gym.hyperparams.files import format_entry
    from kac_gym.hyperparams.obs_ranges import WARMUP_STEPS, warmup_ranges

    parser = argparse.ArgumentParser(prog="python -m kac_gym.hyperparams",
                                     description="Warm-up CMAC input ranges of a Gymnasium env, as the lines of "
                                                 "a hyperparameter-file entry (status = \"ranges\").")
    parser.add_argument("env_id", help="Gymnasium env id, e.g. Reacher-v5")
    parser.add_argument("steps", nargs="?", type=int, default=WARMUP_STEPS,
                        help=f"random-policy steps (default: {WARMUP_STEPS})")
    parser.add_argument("seed", nargs="?", type=int, default=0, help="seed (default: 0)")
    args = parser.parse_args(argv)
    if not 1 <= args.steps <= MAX_TIMESTEPS or args.seed < 0:
        parser.error(f"steps must be in [1, {MAX_TIMESTEPS}] and seed >= 0, got {args.steps} and {args.seed}")
    try:
        env = gym.make(args.env_id)
        low, high = warmup_ranges(env, steps=args.steps, seed=args.seed)
    except (gym.error.Error, TypeError, ValueError) as exc:
        parser.error(f"{args.env_id!r}: {exc}")
    command = f"python -m kac_gym.hyperparams {args.env_id} {args.steps} {args.seed}"
    print(format_entry(args.env_id, {"status": "ranges", "source": command,
                                     "obs_low": [math.floor(x * 1e4) / 1e4 for x in low],  # 4 decimals, outwards
                                     "obs_high": [math.ceil(x * 1e4) / 1e4 for x in high]}), end="")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
