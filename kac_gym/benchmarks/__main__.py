"""``python -m kac_gym.benchmarks`` is ``kac-bench``."""

from kac_gym.benchmarks.cli import console_main

if __name__ == "__main__":  # guard: spawned workers import this module as __mp_main__
    console_main()
