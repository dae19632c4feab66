"""``python -m kac_gym.hyperparams ENV_ID [STEPS [SEED]]``: an entry's warm-up observation ranges."""

import math


def main(argv=None) -> int:
    """``python -m kac_gym.hyperparams ENV_ID [STEPS [SEED]]``: print the warm-up ranges as TOML lines.

    The ``obs_low`` / ``obs_high`` lines of an entry with ``status = "ranges"``
    (defaults: :data:`~kac_gym.hyperparams.obs_ranges.WARMUP_STEPS` steps, seed 0).
    """
    import sys

    import gymnasium as gym

    import kac_gym  # noqa: F401  registers the env ids
    from kac_gym.hyperparams.files import format_entry
    from kac_gym.hyperparams.obs_ranges import WARMUP_STEPS, warmup_ranges

    args = sys.argv[1:] if argv is None else list(argv)
    if not 1 <= len(args) <= 3:
        print(main.__doc__.splitlines()[0].strip("`: "), file=sys.stderr)
        return 2
    steps = int(args[1]) if len(args) > 1 else WARMUP_STEPS
    seed = int(args[2]) if len(args) > 2 else 0
    env = gym.make(args[0])
    low, high = warmup_ranges(env, steps=steps, seed=seed)
    command = f"python -m kac_gym.hyperparams {args[0]} {steps} {seed}"
    print(format_entry(args[0], {"status": "ranges", "source": command,
                                 "obs_low": [math.floor(x * 1e4) / 1e4 for x in low],  # 4 decimals, outwards
                                 "obs_high": [math.ceil(x * 1e4) / 1e4 for x in high]}), end="")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
