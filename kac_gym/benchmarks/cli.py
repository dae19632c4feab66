"""``kac-bench``: the command line, and the data path of a table command.

``main`` parses the arguments and calls the command's handler. A table
command (``cartpole``, ``acrobot``, ``sb3``, ``gym``: one module each in
:mod:`kac_gym.benchmarks.protocols`) runs :func:`run_table`, which reads
top-down: check -> plan -> store -> execute -> summarize -> print -> plot.
Every command is ``main([...])``-callable; bad input exits with code 2 and an
argparse-style message before any work starts.
"""

import argparse
import contextlib
import logging
import os
import sys
import warnings
from pathlib import Path

from kac_gym.benchmarks.option_checks import UsageError, float_option

DEFAULT_OUT = "kac-bench-out"


def _default_workers() -> int:
    from kac_gym.benchmarks.execution import default_workers

    return default_workers()


def _add_execution_options(p: argparse.ArgumentParser) -> None:
    """Seed, parallelism and output folder: shared by the table commands and sweep."""
    p.add_argument("--seed", type=int, default=0, help="base seed (default: 0)")
    p.add_argument("--workers", type=int, default=None,
                   help="parallel runs (default: number of usable cores)")
    p.add_argument("--backend", choices=["local", "ray"], default="local",
                   help="local processes or Ray tasks (default: local)")
    p.add_argument("--address", default=None,
                   help="Ray cluster to join (default: start a local one)")
    p.add_argument("--out", default=DEFAULT_OUT, help=f"output folder (default: {DEFAULT_OUT})")


def _add_run_options(p: argparse.ArgumentParser, algos_default: str) -> None:
    """Options shared by the table commands."""
    p.add_argument("--algos", default=algos_default,
                   help=f"comma-separated algorithms, in table order; 'frozen' and 'random' are the "
                        f"no-learning controls (default: {algos_default})")
    _add_execution_options(p)
    p.add_argument("--agent-arg", action="append", metavar="[ALGO:]KEY=VALUE",
                   help="agent keyword argument (JSON value), repeatable; ALGO: limits it "
                        "to one algorithm")
    p.add_argument("--env-arg", action="append", metavar="KEY=VALUE",
                   help="env constructor keyword argument (JSON value), repeatable")
    p.add_argument("--no-plots", action="store_true", help="do not write plots")
    p.add_argument("--trajectories", action="store_true",
                   help="cartpole, acrobot: also write one per-step trajectory CSV per algorithm "
                        "(~1.5 MB each on the cart-pole) and its plot, from the runs this "
                        "invocation runs")
    p.add_argument("--save-model", action="store_true",
                   help="cartpole, acrobot: save each run's trained agent as "
                        "OUT/models/<table>_<algo>_run<k>.zip (see 'kac-bench play')")
    p.add_argument("--quiet", action="store_true", help="no progress bar, log lines only")


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The argument parser of ``kac-bench``: the table protocols, then the other commands.

    With ``command``, only that table protocol's module is imported and given
    its options (the other table commands are listed, without options).
    """
    import functools

    from kac_gym import __version__
    from kac_gym.benchmarks import protocols

    parser = argparse.ArgumentParser(
        prog="kac-bench",
        description="Benchmarks of kac_gym: the paper's Tables II and III, SB3 baselines, "
                    "sweeps over settings, throughput, plots.")
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}",
                        help="print the kac_gym version and exit")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    for name, help_text in protocols.TABLES.items():
        p = sub.add_parser(name, help=help_text)
        if command not in (None, name):
            continue
        protocol = protocols.load(name)
        protocol.add_arguments(p)
        _add_run_options(p, protocol.DEFAULT_ALGOS)
        p.set_defaults(handler=functools.partial(run_table, protocol), parser=p)

    p = sub.add_parser("throughput", help="env steps per second of every training path")
    p.add_argument("--algos", default="kac,kac-fp,fast-ahc,ac",
                   help="comma-separated kac_gym agents to time (default: kac,kac-fp,fast-ahc,ac)")
    p.add_argument("--compiled-steps", type=int, default=1_000_000,
                   help="steps of the compiled loop per agent (default: 1000000)")
    p.add_argument("--gym-steps", type=int, default=20_000,
                   help="steps of the Gymnasium path per agent (default: 20000)")
    p.add_argument("--sb3-steps", type=int, default=2_000,
                   help="steps of SB3 SAC and PPO (default: 2000; 0 skips SB3)")
    p.add_argument("--numpy-steps", type=int, default=20_000,
                   help="steps of KAC in plain Python + NumPy, the machine-speed yardstick "
                        "(default: 20000; 0 skips it)")
    p.add_argument("--rows", default=None,
                   help="comma-separated paths to time, of compiled, compiled-acrobot, gymnasium, "
                        "sb3, numpy (default: all); e.g. --rows compiled-acrobot times only "
                        "KAC(lambda)'s acrobot preset")
    p.add_argument("--repeat", type=int, default=3,
                   help="timed repeats per row; the best is reported, and the median (default: 3)")
    p.add_argument("--hyperparams", default=None,
                   help="SB3 hyperparameter file of the SB3 rows (default: the committed "
                        "kac_gym/benchmarks/sb3_hyperparams.toml)")
    p.add_argument("--out", default=DEFAULT_OUT, help=f"output folder (default: {DEFAULT_OUT})")
    p.add_argument("--quiet", action="store_true", help="log lines only")
    p.set_defaults(handler=_lazy("kac_gym.benchmarks.throughput", "throughput_command"), parser=p)

    p = sub.add_parser("sweep", help="a protocol (Table II / III) over a grid of settings "
                                     "from a TOML file")
    p.add_argument("config", help="sweep file (TOML), e.g. benchmarks/sweeps/cartpole_hashing.toml")
    _add_execution_options(p)
    p.add_argument("--allow-commit-change", action="store_true",
                   help="resume a folder recorded at another git commit even when runs are "
                        "missing (they would run with this commit's code)")
    p.add_argument("--no-plots", action="store_true", help="do not write plots")
    p.add_argument("--quiet", action="store_true", help="no progress bar, log lines only")
    p.set_defaults(handler=_lazy("kac_gym.benchmarks.sweep.run", "sweep_command"), parser=p)

    p = sub.add_parser("tune", help="Optuna over one agent's hyperparameters on one Gymnasium env "
                                    "(selection seeds; writes a hyperparameter-file entry)")
    if command in (None, "tune"):  # imported only for its own command (or the full --help)
        from kac_gym.benchmarks.tune.run import add_arguments as add_tune_arguments

        add_tune_arguments(p)
    p.set_defaults(handler=_lazy("kac_gym.benchmarks.tune.run", "tune_command"), parser=p)

    p = sub.add_parser("energy", help="the unforced acrobot's total energy over a trial, "
                                      "per integrator (why the integrator matters)")
    p.add_argument("--theta1", type=float_option("theta1"), default=0.3,
                   help="start angle of link 1, rad, at rest (default: 0.3)")
    p.add_argument("--steps", type=int, default=300, help="0.2 s steps (default: 300, one trial)")
    p.add_argument("--out", default=DEFAULT_OUT, help=f"output folder (default: {DEFAULT_OUT})")
    p.add_argument("--no-plots", action="store_true", help="do not write the plot")
    p.add_argument("--quiet", action="store_true", help="log lines only")
    p.set_defaults(handler=_lazy("kac_gym.benchmarks.energy", "energy_command"), parser=p)

    p = sub.add_parser("play", help="evaluate a saved agent on an env; render it or record a video")
    if command in (None, "play"):  # its module only when it can run (a table command loads its route)
        from kac_gym.benchmarks.play import add_arguments as add_play_arguments

        add_play_arguments(p)
    p.set_defaults(handler=_lazy("kac_gym.benchmarks.play", "play_command"), parser=p)

    p = sub.add_parser("aggregate", help="scores of several gym folders over their tasks: IQM with "
                                         "stratified bootstrap CIs, performance profiles")
    if command in (None, "aggregate"):
        from kac_gym.benchmarks.aggregate_command import add_arguments as add_aggregate_arguments

        add_aggregate_arguments(p)
    p.set_defaults(handler=_lazy("kac_gym.benchmarks.aggregate_command", "aggregate_command"),
                   parser=p)

    p = sub.add_parser("plot", help="regenerate the plots of an output folder from its CSVs")
    p.add_argument("dir", help="output folder of a previous command")
    p.add_argument("--quiet", action="store_true", help="log lines only")
    p.set_defaults(handler=plot_command, parser=p)
    return parser


def _lazy(module: str, function: str):
    """A handler that imports ``module`` only when its command runs."""
    def handler(args):
        import importlib

        return getattr(importlib.import_module(module), function)(args)

    return handler


# ----------------------------------------------------------------------------- a table command

def run_table(protocol, args):
    """A table command end to end, top-down; returns the summary.

    check (:mod:`.option_checks`) -> plan (the protocol) -> resume check, config.json
    and the folder's files (:mod:`.store`) -> jobs and runs (:mod:`.execution`,
    each result stored as it arrives) -> summary (the protocol's, with
    :mod:`.statistics`) -> print -> plots (:mod:`.plots` or the protocol's).
    """
    from kac_gym.atomic_write import write_frame_atomic
    from kac_gym.benchmarks import execution, option_checks, store
    from kac_gym.benchmarks.csv_checks import PREFIXES as AGREEMENT_PREFIXES
    from kac_gym.benchmarks.text_table import wrap

    request = option_checks.check_table(args, protocol)
    table = protocol.plan(args, request)
    if args.save_model:
        if table.command not in ("cartpole", "acrobot"):
            raise UsageError("--save-model: the cartpole and acrobot commands only (SB3 models: "
                             "train them with SB3 itself)")
        table.params["save_model"] = True
        if (request.out / store.MODELS_DIR).exists():  # a file in its place, a read-only folder
            option_checks.require_writable_folder(request.out / store.MODELS_DIR, "--save-model's folder")
    out = request.out
    try:
        store.check_config(out, table.command, table.resume_protocol or table.protocol)
    except store.ConfigMismatch as exc:
        raise UsageError(str(exc)) from exc
    runtime = {"workers": args.workers, "backend": args.backend, "address": args.address}
    before = store.file_stamps(out)
    resuming = store.has_config_entry(out, table.command)
    if not resuming:  # a new table: its config.json entry comes before any of its results
        store.record_config(out, table.command, table.protocol, runtime, with_sb3=table.with_sb3)

    jobs = execution.build_jobs(table.algos, table.runs, args.seed, table.protocol["agent_args"],
                                table.protocol["env_args"])
    total = len(table.algos) * table.runs
    if table.schedule is not None:
        jobs = table.schedule(jobs)  # a list: fewer jobs than algos x runs when it drops some
        total = len(jobs)
    file_algos = table.file_algos or table.algos
    if args.trajectories:
        warn_trajectory_size(table)
    results = store.ResultsStore(out, table.spec, execution.protocol_run(
        file_algos, table.protocol["runs"], args.seed), trajectories=args.trajectories,
        limits=table.params if table.spec.prefix in AGREEMENT_PREFIXES else None)
    try:
        done = results.open()
    except store.CsvHeaderMismatch as exc:
        raise UsageError(f"{exc}; these are not this command's files: choose another --out") from exc
    except store.CsvRowsInvalid as exc:
        raise UsageError(str(exc)) from exc
    ours = set(table.algos)
    done = {key for key in done if key[0] in ours and key[1] < table.runs}  # of these jobs
    if table.schedule is not None:
        done &= {job.key for job in jobs}
    if len(done) < total:
        if resuming:  # this invocation adds runs: record it (a rerun that adds none writes nothing)
            store.record_config(out, table.command, table.protocol, runtime,
                                with_sb3=table.with_sb3)
        try:
            ran = execution.run_jobs(
                jobs, total, table.task, table.params, done=done, record=results.record,
                workers=args.workers, backend=args.backend, address=args.address,
                progress=not args.quiet, desc=table.command,
                warm_algos=table.algos if table.warm_algos is None else table.warm_algos,
                warmup_params=table.warmup_params)
        except store.ModelNotSaved as exc:
            raise UsageError(str(exc)) from None
        store.record_compile_times(out, table.command, ran.kernels)
    else:
        logging.getLogger("kac_bench").info("%s: all %d runs are in %s; nothing to run",
                                            table.command, total, out)

    runs, trials = results.finalize(file_algos)
    summary = table.summarize(runs, trials, file_algos)
    summary_path = results.path("summary")
    write_frame_atomic(summary_path, summary, if_changed=True)
    title = table.title(summary) if callable(table.title) else table.title
    print(f"\n{wrap(title)}\n{table.format_table(summary)}\n")
    written = [results.path("runs"), results.path("trials"), summary_path,
               *(results.trajectory_path(algo) for algo in file_algos), out / "config.json"]
    if not args.no_plots and table.plot is not None:
        written += _plot_quietly(table.plot, out)
    store.log_written(out, written, before)
    models = [p for p in sorted((out / store.MODELS_DIR).glob(f"{table.spec.prefix}_*.zip"))
              if before.get(p) != (p.stat().st_mtime_ns, p.stat().st_size)]
    if models:
        logging.getLogger("kac_bench").info(
            "saved %d trained agent%s in %s (e.g. %s); evaluate one with: kac-bench play MODEL "
            "--env ENV_ID", len(models), "" if len(models) == 1 else "s", out / store.MODELS_DIR,
            models[0].name)
    return summary


def _plot_quietly(plot, out: Path) -> list[Path]:
    """``plot(out)``'s files; if matplotlib is missing, warn and go on."""
    from kac_gym.benchmarks.plots import MatplotlibMissing

    try:
        return plot(out)
    except MatplotlibMissing as exc:
        warnings.warn(f"{exc}; skipping plots", stacklevel=2)
        return []


#: bytes of one trajectory CSV row (measured: 118 to 126 on both tasks), and the size above
#: which --trajectories warns
TRAJECTORY_ROW_BYTES, TRAJECTORY_WARN_BYTES = 128, 100 * 2**20


def warn_trajectory_size(table) -> None:
    """Warn when ``--trajectories`` may write a trajectory CSV over ``TRAJECTORY_WARN_BYTES``.

    A trajectory is one trial: at most ``success_steps`` / ``max_steps`` + 1
    rows of about ``TRAJECTORY_ROW_BYTES`` bytes, one file per algorithm.
    """
    steps = table.params.get("success_steps", table.params.get("max_steps"))
    if not table.spec.state_columns or not isinstance(steps, int):
        return
    size = (steps + 1) * TRAJECTORY_ROW_BYTES
    if size > TRAJECTORY_WARN_BYTES:
        n = len(table.algos)
        warnings.warn(f"--trajectories: each trajectory CSV may reach about {size / 2**20:,.0f} MiB "
                      f"({steps + 1:,} rows of about {TRAJECTORY_ROW_BYTES} bytes), {n} file"
                      f"{'' if n == 1 else 's'} (one per algorithm): up to "
                      f"{n * size / 2**20:,.0f} MiB in all", stacklevel=2)


def check_plot_inputs(out: Path) -> None:
    """The folder's config.json is kac-bench's and its CSVs are UTF-8 text, else ``UsageError``.

    Names the file at fault (pandas would raise a bare ``UnicodeDecodeError``).
    """
    from kac_gym.benchmarks import store
    from kac_gym.benchmarks.bounded_read import CAPS, FileRefused, read_bytes

    if (out / "config.json").exists():
        try:
            store.load_config(out)
        except store.ConfigMismatch as exc:
            raise UsageError(str(exc)) from exc
    for path in sorted([*out.glob("*.csv"), *out.glob("cells/*/*.csv")]):
        try:
            read_bytes(path, CAPS["csv"], "the CSV").decode("utf-8")
        except FileRefused as exc:
            raise UsageError(str(exc)) from None
        except UnicodeDecodeError as exc:
            raise UsageError(f"{path} is not UTF-8 text ({exc}); plot only folders written by "
                             f"kac-bench") from exc
        except OSError as exc:
            raise UsageError(f"cannot read {path} ({exc.strerror or exc})") from exc


def plot_command(args) -> None:
    """``kac-bench plot DIR``: every protocol's plots (and SB3 summaries), then a sweep's.

    Holds the folder's lock, as the commands that write it do.
    """
    from kac_gym.benchmarks import protocols, store
    from kac_gym.benchmarks.plots import MatplotlibMissing

    from kac_gym.benchmarks.store import FolderLocked, locked_out_dir

    out = Path(args.dir)
    if not out.is_dir():
        raise UsageError(f"{args.dir} is not a folder")
    try:  # it sorts the CSVs and rewrites summaries: not while a run appends to them
        args.cleanup.enter_context(locked_out_dir(out))
    except FolderLocked as exc:
        raise UsageError(str(exc)) from None
    check_plot_inputs(out)
    files = []
    try:
        for name in protocols.TABLES:
            files += protocols.load(name).plot_folder(out)
        if (out / "sweep_summary.csv").exists():
            from kac_gym.benchmarks.sweep.plots import plot_sweep

            files += plot_sweep(out)
    except MatplotlibMissing as exc:
        raise UsageError(str(exc)) from exc
    except (store.ConfigMismatch, store.CsvHeaderMismatch, store.CsvRowsInvalid) as exc:
        raise UsageError(str(exc)) from exc
    except KeyError as exc:  # a CSV without a column the plots need
        raise UsageError(f"{args.dir}: a CSV lacks the column {exc}, so it is not kac-bench's; "
                         f"plot only folders written by kac-bench") from exc
    except ValueError as exc:  # pandas' ParserError / EmptyDataError, a malformed cell
        raise UsageError(f"{args.dir}: a CSV is malformed ({exc}); plot only folders written "
                         f"by kac-bench") from exc
    if not files:
        raise UsageError(f"no kac-bench CSVs to plot in {args.dir}")
    for path in files:
        print(path)


# ----------------------------------------------------------------------------- main

class _StderrHandler(logging.StreamHandler):
    """Writes to the current ``sys.stderr`` (which tests and tools may replace)."""

    @property
    def stream(self):
        return sys.stderr

    @stream.setter
    def stream(self, value):
        pass


def _setup_logging() -> None:
    """Log lines to stderr, prefixed with the program name."""
    logger = logging.getLogger("kac_bench")
    if not logger.handlers:
        handler = _StderrHandler()
        handler.setFormatter(logging.Formatter("kac-bench: %(message)s"))
        logger.addHandler(handler)
        logger.propagate = False
    logger.setLevel(logging.INFO)


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """A warning as one line on stderr, ``kac-bench: warning: ...`` (no source line).

    Categories other than ``UserWarning`` are named, e.g.
    ``kac-bench: warning (RuntimeWarning): ...``.
    """
    kind = "" if category is UserWarning else f" ({category.__name__})"
    text = " ".join(str(message).split())  # one line
    print(f"kac-bench: warning{kind}: {text}", file=sys.stderr if file is None else file)


def console_main() -> None:
    """The ``kac-bench`` console script and ``python -m kac_gym.benchmarks``: :func:`main`, then exit.

    After an interrupt (exit code 130) the process ends with ``os._exit``:
    by then every finished run is saved (files are written atomically, the
    ``--out`` lock is released), and Python's own exit handlers would join
    the process pool's manager thread without a timeout, which can wait for
    a pool stopped halfway through its start-up.
    """
    code = main()
    if code == 130:
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(130)
    sys.exit(code)


def main(argv: list[str] | None = None) -> int:
    """Run ``kac-bench`` with ``argv`` (default ``sys.argv[1:]``); returns the exit code."""
    from kac_gym.benchmarks.interrupts import interrupted, recording_sigint

    argv = sys.argv[1:] if argv is None else list(argv)
    command = next((a for a in argv if not a.startswith("-")), None)
    try:
        with recording_sigint():  # a Ctrl-C while the command's modules are imported: 130, no traceback
            parser = build_parser(command)
            args = parser.parse_args(argv)
            if getattr(args, "workers", 0) is None:
                args.workers = _default_workers()
    except KeyboardInterrupt:
        print("kac-bench: interrupted before it started; nothing was written", file=sys.stderr)
        return 130
    _setup_logging()

    try:
        with recording_sigint(), contextlib.ExitStack() as args.cleanup:  # holds the --out lock until the end
            args.cleanup.enter_context(warnings.catch_warnings())
            warnings.showwarning = _show_warning
            args.handler(args)
            if interrupted():  # a KeyboardInterrupt swallowed by a finalizer
                raise KeyboardInterrupt
    except UsageError as exc:
        args.parser.error(str(exc))   # prints usage + message, exits with code 2
    except KeyboardInterrupt:
        print("kac-bench: interrupted; finished runs are saved, rerun the same command "
              "to resume", file=sys.stderr)
        return 130
    return 0


if __name__ == "__main__":
    sys.exit(main())
