"""``kac-bench throughput``: env steps per second of every training path.

Paths, all on KACCartPole-v0 in this process, one after the other:
- ``compiled``: ``agent.learn_trials(total_timesteps=N)``, the fused numba loop;
- ``compiled-acrobot``: the same loop for ``kac-lambda-diagonal``, KAC(lambda)
  with a diagonal P on KACAcrobot-v0 with KACAgent's acrobot preset (what
  ``kac-bench acrobot`` runs: 32 tilings, lambda 0.9, 4096 hashed cells),
  trials of 300 steps (with ``kac`` in ``--algos``), and
  ``kac-fp-diagonal``, the fixed-point KAC on the same preset (with ``kac-fp``);
- ``gymnasium``: ``agent.learn(N)`` on ``gymnasium.make("KACCartPole-v0")``;
- ``sb3``: SB3 SAC and PPO ``learn(N)`` with one torch thread (hyperparameters
  of the [cartpole.*] tables of the SB3 hyperparameter file);
- ``numpy``: KAC in plain Python + NumPy through the kernels' reference twins
  (:mod:`kac_gym.benchmarks.numpy_loop`), a rough yardstick of the
  machine's speed during the run (``vs_numpy``).
Each path is warmed up first (numba cache load / JIT, torch start-up), then
timed ``--repeat`` times, each on a fresh agent / model; ``wall_s`` and
``steps_per_s`` are the best repeat (the least disturbed one on a shared
machine, as ``timeit`` reports), ``median_steps_per_s`` the median.
``vs_fastest`` is the ratio to the fastest row, ``vs_sb3`` the ratio to the
fastest SB3 row (both from the best repeats). ``--rows`` times only some
paths (e.g. ``--rows compiled-acrobot``); the ratios to rows not timed are
then empty.
"""

import logging
import time

import pandas as pd

from kac_gym.atomic_write import write_frame_atomic
from kac_gym.benchmarks.store import log_written

log = logging.getLogger("kac_bench")
#: the rows' paths, in the table's order (``--rows``)
PATHS = ("compiled", "compiled-acrobot", "gymnasium", "sb3", "numpy")
COLUMNS = ["algo", "path", "steps", "repeats", "wall_s", "steps_per_s", "median_steps_per_s",
           "vs_fastest", "vs_sb3", "vs_numpy"]
CARTPOLE_ID = "KACCartPole-v0"
#: the compiled-acrobot rows: the algorithm that brings one -> the row's name (each on its acrobot preset)
ACROBOT_ROWS = {"kac": "kac-lambda-diagonal", "kac-fp": "kac-fp-diagonal"}
WARMUP_STEPS = 2_000
#: KAC(lambda) with a diagonal P on the generic preset's hashed tile coder (8 tilings x 4096 cells)
#: and its options (step size per tiling, TD-error scale, clipping-aware actor, gamma 0.99)


def _timed_repeats(prepare, steps: int, warmup: int, repeat: int) -> list[float]:
    """Run ``prepare(warmup)()`` once, then time ``prepare(steps)()`` ``repeat`` times.

    ``prepare(n)`` builds a fresh agent / model (outside the timing) and
    returns the call that runs ``n`` steps on it.
    """
    prepare(warmup)()
    walls = []
    for _ in range(repeat):
        run = prepare(steps)
        start = time.perf_counter()
        run()
        walls.append(time.perf_counter() - start)
    return walls


def time_compiled(algo: str, steps: int, repeat: int = 1) -> list[float]:
    """Seconds for ``steps`` steps of the compiled loop, ``repeat`` times (after a warm-up)."""
    from kac_gym.agents import make_agent

    def prepare(n):
        agent = make_agent(algo, CARTPOLE_ID, seed=0)
        return lambda: agent.learn_trials(max_trials=n, max_steps=12000, stop_on_success=False,
                                          record_trajectory=False, total_timesteps=n)

    return _timed_repeats(prepare, steps, WARMUP_STEPS, repeat)


def time_compiled_tile_coded(steps: int, repeat: int = 1, algo: str = "kac") -> list[float]:
    """Seconds for ``steps`` acrobot steps of ``algo``'s acrobot preset in the compiled loop, ``repeat`` times."""
    from kac_gym.agents import make_agent

    def prepare(n):
        agent = make_agent(algo, "KACAcrobot-v0", seed=0)  # the preset kac-bench acrobot runs (diagonal P)
        return lambda: agent.learn_trials(max_trials=n, max_steps=300, stop_on_success=False,
                                          record_trajectory=False, total_timesteps=n)

    return _timed_repeats(prepare, steps, WARMUP_STEPS, repeat)


def time_gymnasium(algo: str, steps: int, repeat: int = 1) -> list[float]:
    """Seconds for ``steps`` steps of ``agent.learn`` on the Gymnasium env, ``repeat`` times."""
    import gymnasium as gym

    from kac_gym.agents import make_agent

    def prepare(n):
        agent = make_agent(algo, gym.make(CARTPOLE_ID), seed=0)
        return lambda: agent.learn(n)

    return _timed_repeats(prepare, steps, min(steps, WARMUP_STEPS), repeat)


def time_sb3(algo: str, steps: int, hyperparams: dict, repeat: int = 1) -> list[float]:
    """Seconds for ``steps`` steps of SB3 ``learn``, ``repeat`` times (models built outside the timing)."""
    from kac_gym.benchmarks.execution import make_env
    from kac_gym.benchmarks.protocols.sb3_models import build_sb3_model

    def prepare(n):
        model = build_sb3_model(algo, make_env("cartpole", 12000), 0, hyperparams)
        return lambda: model.learn(total_timesteps=n)

    return _timed_repeats(prepare, steps, min(steps, 200), repeat)


def time_numpy(steps: int, repeat: int = 1) -> list[float]:
    """Seconds for ``steps`` steps of KAC in plain Python + NumPy, ``repeat`` times."""
    from kac_gym.benchmarks.numpy_loop import run_numpy_kac

    return _timed_repeats(lambda n: lambda: run_numpy_kac(n), steps, min(steps, 200), repeat)


def throughput_table(rows: list[dict]) -> pd.DataFrame:
    """Best and median steps/s and the ratios, from rows of ``algo, path, steps, walls``."""
    frame = pd.DataFrame(rows)
    frame["repeats"] = frame["walls"].map(len)
    frame["wall_s"] = frame["walls"].map(min)
    frame["steps_per_s"] = frame["steps"] / frame["wall_s"]
    frame["median_steps_per_s"] = frame["steps"] / frame["walls"].map(lambda w: float(pd.Series(w).median()))
    frame["vs_fastest"] = frame["steps_per_s"] / frame["steps_per_s"].max()
    sb3 = frame.loc[frame["path"] == "sb3", "steps_per_s"]
    frame["vs_sb3"] = frame["steps_per_s"] / sb3.max() if len(sb3) else float("nan")
    numpy_rows = frame.loc[frame["path"] == "numpy", "steps_per_s"]
    frame["vs_numpy"] = frame["steps_per_s"] / numpy_rows.max() if len(numpy_rows) else float("nan")
    return frame[COLUMNS]


#: the printed table's header of each column (the CSV keeps COLUMNS)
HEADERS = {"algo": "algo", "path": "path", "steps": "steps", "repeats": "repeats", "wall_s": "wall_s",
           "steps_per_s": "steps/s", "median_steps_per_s": "median", "vs_fastest": "x fastest",
           "vs_sb3": "x sb3", "vs_numpy": "x numpy"}


def format_throughput(table: pd.DataFrame, repeat: int) -> str:
    """The heading and the table, within 100 columns (compact numbers, ``-`` where there is no value)."""
    from kac_gym.benchmarks.text_table import compact, fit_table, wrap

    text = pd.DataFrame({HEADERS[c]: table[c] if c in ("algo", "path") else table[c].map(compact)
                         for c in COLUMNS})
    title = (f"Throughput on {CARTPOLE_ID} (compiled-acrobot: KACAcrobot-v0), env steps per second, "
             f"one thread each: steps/s of the best of {repeat} repeats, median: their median; "
             f"x fastest / sb3 / numpy: steps/s over the fastest row's, SB3's fastest, the NumPy loop's")
    return f"{wrap(title)}\n{fit_table(text)}"


def throughput_plan(args, algos: list[str], paths: list[str]) -> list[tuple[str, str, int]]:
    """The rows to time, ``(algo, path, steps)`` in the table's order: those of ``paths`` (``PATHS``).

    ``compiled-acrobot`` comes with ``kac`` / ``kac-fp`` in ``algos``, the SB3 rows with
    ``--sb3-steps`` > 0, the NumPy row with ``--numpy-steps`` > 0.
    """
    plan = [(a, "compiled", args.compiled_steps) for a in algos]
    for algo, row in ACROBOT_ROWS.items():
        if algo in algos:
            plan.append((row, "compiled-acrobot", args.compiled_steps))
    plan += [(a, "gymnasium", args.gym_steps) for a in algos]
    if args.sb3_steps:
        plan += [("sac", "sb3", args.sb3_steps), ("ppo", "sb3", args.sb3_steps)]
    if args.numpy_steps:
        plan.append(("kac", "numpy", args.numpy_steps))
    return [row for row in plan if row[1] in paths]


def parse_rows(text: str | None) -> list[str]:
    """``--rows``: comma-separated paths of ``PATHS`` (None: all of them), checked, order of ``PATHS``."""
    from kac_gym.benchmarks.option_checks import UsageError

    if text is None:
        return list(PATHS)
    rows = [r.strip().lower() for r in text.split(",") if r.strip()]
    if not rows:
        raise UsageError("--rows is empty; choose from " + ", ".join(PATHS))
    unknown = [r for r in rows if r not in PATHS]
    if unknown:
        raise UsageError(f"unknown row(s) {', '.join(unknown)} in --rows; choose from " + ", ".join(PATHS))
    return [p for p in PATHS if p in rows]


def run_throughput(args, algos: list[str], out, paths: list[str] | None = None) -> pd.DataFrame:
    """Measure the paths ``paths`` (default: all); print the table; write ``DIR/throughput.csv``."""
    import kac_gym  # noqa: F401  registers the env ids

    plan = throughput_plan(args, algos, list(PATHS) if paths is None else paths)
    hyperparams = {}
    if any(path == "sb3" for _, path, _ in plan):
        from kac_gym.benchmarks.protocols.sb3_models import load_hyperparams

        hyperparams = load_hyperparams("cartpole", ["sac", "ppo"], args.hyperparams)
    rows = []
    for algo, path, steps in plan:
        log.info("throughput: %s on the %s path, %d steps", algo, path, steps)
        if path == "compiled":
            walls = time_compiled(algo, steps, args.repeat)
        elif path == "compiled-acrobot":
            by_row = {row: a for a, row in ACROBOT_ROWS.items()}
            walls = time_compiled_tile_coded(steps, args.repeat, by_row[algo])
        elif path == "gymnasium":
            walls = time_gymnasium(algo, steps, args.repeat)
        elif path == "numpy":
            walls = time_numpy(steps, args.repeat)
        else:
            walls = time_sb3(algo, steps, hyperparams[algo], args.repeat)
        rows.append({"algo": algo, "path": path, "steps": steps, "walls": walls})
    table = throughput_table(rows)
    write_frame_atomic(out / "throughput.csv", table)
    print(f"\n{format_throughput(table, args.repeat)}\n")
    log_written(out, [out / "throughput.csv"])
    return table


def throughput_command(args) -> None:
    """``kac-bench throughput``: check the options, then time every path."""
    from kac_gym.agents import ALGOS
    from kac_gym.benchmarks.option_checks import (parse_algos, prepare_out_dir, require_module,
                                           require_positive, require_range)

    algos = parse_algos(args.algos, list(ALGOS))
    paths = parse_rows(getattr(args, "rows", None))
    require_positive(compiled_steps=args.compiled_steps, gym_steps=args.gym_steps, repeat=args.repeat)
    require_range("sb3_steps", args.sb3_steps, 0)
    require_range("numpy_steps", args.numpy_steps, 0)
    from kac_gym.benchmarks.option_checks import UsageError

    plan = throughput_plan(args, algos, paths)
    if not plan:
        raise UsageError(f"--rows {','.join(paths)} selects no row with --algos {','.join(algos)} "
                         f"(compiled-acrobot needs kac or kac-fp; sb3 / numpy need --sb3-steps / --numpy-steps > 0)")
    if any(path == "sb3" for _, path, _ in plan):
        require_module("stable_baselines3", "sb3", "the SB3 rows (or pass --sb3-steps 0)")
        from kac_gym.benchmarks.protocols.sb3_models import HyperparamsError, load_hyperparams

        try:  # read again by run_throughput; checked here, before any output
            load_hyperparams("cartpole", ["sac", "ppo"], args.hyperparams)
        except HyperparamsError as exc:
            raise UsageError(str(exc)) from exc
    out = prepare_out_dir(args.out, getattr(args, "cleanup", None))
    run_throughput(args, algos, out, paths)
