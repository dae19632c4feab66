"""``kac-bench aggregate FOLDER [FOLDER ...] --out OUT``: scores over a task suite, written and plotted.

Checks the options, runs :func:`kac_gym.benchmarks.aggregate.aggregate`
(the statistics: see that module), then writes into OUT, each file
atomically:

- ``aggregate_scores.csv``: per algorithm, the IQM of the normalised scores
  with its stratified bootstrap CI, the mean, the runs and tasks;
- ``aggregate_tasks.csv``: per task x algorithm, the raw mean score, the
  normalised mean and IQM, the normalisation bounds, the budget, the source
  folder (and why an algorithm was left out by ``--at-steps``);
- ``aggregate_criteria.csv``: per task, KAC against the best of ours, ours
  against PPO;
- ``aggregate_profile.csv``: per algorithm and tau, the performance profile
  and its band;
- ``config.json``: the entry ``aggregate`` (folders, seed, resamples,
  versions, git commit), as every command writes it; a rerun whose files
  all keep their bytes records no invocation (it changes no file);
- ``aggregate_iqm.png/.svg`` and ``aggregate_profile.png/.svg`` (one panel
  per algorithm, its band, the others in grey) unless ``--no-plots``.
"""

from __future__ import annotations

import logging
import warnings
from pathlib import Path

from kac_gym.benchmarks import aggregate as agg

log = logging.getLogger("kac_bench")

FILES = ("aggregate_scores.csv", "aggregate_tasks.csv", "aggregate_criteria.csv",
         "aggregate_profile.csv")


def add_arguments(p) -> None:
    """The options of ``kac-bench aggregate``."""
    p.add_argument("folders", nargs="*", metavar="FOLDER",
                   help="output folders of kac-bench gym; a task is a folder's env, and for an "
                        "(env, algo) in two folders the later folder wins")
    p.add_argument("--out", required=True, help="output folder (required)")
    p.add_argument("--at-steps", type=int, default=None, metavar="N",
                   help="score each run by its last evaluation at or before env step N (not its "
                        "final one); algorithms with a budget below N are left out")
    p.add_argument("--seed", type=int, default=agg.SEED,
                   help=f"seed of the bootstrap (default: {agg.SEED})")
    p.add_argument("--resamples", type=int, default=agg.RESAMPLES,
                   help=f"bootstrap resamples (default: {agg.RESAMPLES})")
    p.add_argument("--no-plots", action="store_true", help="do not write plots")
    p.add_argument("--quiet", action="store_true", help="log lines only")


def check_arguments(args) -> Path:
    """The options are usable, else ``UsageError``; returns --out (not yet created)."""
    from kac_gym.benchmarks.option_checks import UsageError, check_seed, require_positive

    check_seed(args.seed)
    require_positive(resamples=args.resamples)
    if args.at_steps is not None:
        require_positive(at_steps=args.at_steps)
    if not args.folders:
        raise UsageError("give at least one gym folder (e.g. benchmarks/results/gym_pendulum)")
    out = Path(args.out)
    for folder in args.folders:
        if Path(folder).exists() and out.exists() and out.resolve() == Path(folder).resolve():
            raise UsageError(f"--out {args.out} is one of the input folders; write the aggregate "
                             f"to another folder")
    return out


def aggregate_command(args) -> agg.Aggregate:
    """``kac-bench aggregate``: check, aggregate, write, print, plot."""
    from kac_gym.atomic_write import write_frame_atomic
    from kac_gym.benchmarks import store
    from kac_gym.benchmarks.option_checks import UsageError, prepare_out_dir

    out = check_arguments(args)
    try:  # every input error before --out is created
        result = agg.aggregate(args.folders, args.at_steps, args.seed, args.resamples)
    except agg.AggregateError as exc:
        raise UsageError(str(exc)) from exc
    out = prepare_out_dir(str(out), args.cleanup)
    before = store.file_stamps(out)
    protocol = agg.protocol_record(args.folders, args.at_steps, args.seed, args.resamples)
    old = store.load_config(out)["commands"].get("aggregate")
    recorded = old is None or store.compare_protocols(old["protocol"], protocol) != []
    if recorded:  # a new aggregate: its config.json entry comes before its files
        store.record_config(out, "aggregate", protocol, {})
    frames = (result.scores, result.tasks, result.criteria, result.profile)
    written = []
    for name, frame in zip(FILES, frames):
        write_frame_atomic(out / name, frame, if_changed=True)
        written.append(out / name)
    for note in result.notes:
        log.info(note)
    print(f"\n{format_scores(result, args.at_steps)}\n")
    if not args.no_plots:
        from kac_gym.benchmarks.plots import MatplotlibMissing

        try:
            written += plot_aggregate(out, result, args.at_steps)
        except MatplotlibMissing as exc:
            warnings.warn(f"{exc}; skipping plots", stacklevel=2)
    now = store.file_stamps(out)
    changed = any(before.get(p) != now.get(p) for p in written)
    if changed and not recorded:  # a rerun that changes no file records nothing
        store.record_config(out, "aggregate", protocol, {})
    store.log_written(out, [*written, out / "config.json"], before)
    return result


def format_scores(result: agg.Aggregate, at_steps: int | None) -> str:
    """The per-algorithm table, with its heading."""
    from kac_gym.benchmarks.text_table import compact, fit_table, wrap

    s = result.scores
    table = s[["algo"]].assign(
        iqm=s["iqm"].map(compact),
        **{"95% CI": [f"[{compact(lo)}, {compact(hi)}]"
                      for lo, hi in zip(s["iqm_ci_low"], s["iqm_ci_high"])]},
        mean=s["mean"].map(compact), runs=s["runs"].astype(str), tasks=s["tasks"].astype(str))
    where = f"at env step {at_steps}" if at_steps is not None else "final evaluation"
    tasks = ", ".join(dict.fromkeys(result.tasks["env"]))
    title = (f"Normalised score (0 = random, 1 = best algorithm's mean), {where}; IQM over runs "
             f"with a stratified bootstrap 95% CI. Tasks: {tasks}")
    return f"{wrap(title)}\n{fit_table(table)}"


def plot_aggregate(out: Path, result: agg.Aggregate, at_steps: int | None = None) -> list[Path]:
    """``aggregate_iqm`` (IQM and CI per algorithm) and ``aggregate_profile`` (profiles, bands)."""
    from kac_gym.benchmarks.plots import pyplot, save

    plt = pyplot()
    s = result.scores.iloc[::-1]  # best at the top
    fig, ax = plt.subplots(figsize=(6, 0.5 * len(s) + 1.2))
    y = range(len(s))
    ax.errorbar(s["iqm"], y, xerr=[s["iqm"] - s["iqm_ci_low"], s["iqm_ci_high"] - s["iqm"]],
                fmt="o", capsize=4)
    ax.set_yticks(list(y), s["algo"])
    ax.axvline(0.0, color="k", lw=0.8, ls=":")
    ax.axvline(1.0, color="k", lw=0.8, ls="--")
    ax.set_xlabel("IQM of normalised score (95% stratified bootstrap CI)")
    ax.grid(True, axis="x", alpha=0.3)
    files = save(fig, out, "aggregate_iqm")

    files += save(_profile_figure(plt, result, at_steps), out, "aggregate_profile")
    return files


def _profile_figure(plt, result: agg.Aggregate, at_steps: int | None = None):
    """One panel per algorithm: its profile and 95% band, every other algorithm's profile in grey.

    On one axis the bands of seven algorithms merge into one area; here each
    band is readable and the grey lines still compare it with the others.
    """
    import math
    import textwrap

    profiles = list(result.profile.groupby("algo", sort=False))
    runs = dict(zip(result.scores["algo"], result.scores["runs"]))
    ncols = min(4, len(profiles))
    nrows = math.ceil(len(profiles) / ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(2.9 * ncols + 0.6, 2.5 * nrows + 1.0),
                             sharex=True, sharey=True, squeeze=False)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i, (ax, (algo, group)) in enumerate(zip(axes.flat, profiles)):
        for other, g in profiles:
            if other != algo:
                ax.plot(g["tau"], g["fraction"], color="0.75", lw=0.8, drawstyle="steps-post")
        color = colors[i % len(colors)]
        ax.fill_between(group["tau"], group["ci_low"], group["ci_high"], color=color, alpha=0.3,
                        step="post", lw=0)
        ax.plot(group["tau"], group["fraction"], color=color, lw=1.8, drawstyle="steps-post")
        ax.set_title(f"{algo} ({runs.get(algo, '?')} runs)", fontsize="medium")
        ax.set_ylim(-0.02, 1.02)
        ax.grid(True, alpha=0.3)
    for k, ax in enumerate(axes.flat):
        if k >= len(profiles):
            ax.set_visible(False)
        elif k + ncols >= len(profiles):  # no panel below: its own tau axis
            ax.xaxis.set_tick_params(labelbottom=True)
            ax.set_xlabel("normalised score tau")
    for ax in axes[:, 0]:
        ax.set_ylabel("fraction of runs > tau")
    tasks = list(dict.fromkeys(result.tasks["env"]))
    where = f" at env step {at_steps}" if at_steps is not None else ""
    heading = (f"Performance profiles over {len(tasks)} tasks{where}: fraction of runs scoring above tau, "
               f"95% stratified bootstrap band; grey: the other algorithms. Tasks: {', '.join(tasks)}")
    fig.suptitle(textwrap.fill(heading, 30 * ncols), fontsize="medium")
    fig.tight_layout()
    return fig
