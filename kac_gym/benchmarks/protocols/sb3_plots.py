"""Plots of an SB3 comparison folder (``sb3_cartpole`` / ``sb3_acrobot``), from its CSVs.

Three plots per comparison (PNG and SVG):

- ``<p>_success_curve``: success against env steps, the median and the
  interquartile band over runs, one line per algorithm. Cart-pole: the
  length of the last finished episode (a run that stopped at its success
  keeps its 12000 steps to the end of the budget); acrobot: the running
  mean of "the episode reached the goal" over the last ``WINDOW`` episodes
  (an episode cut by the budget is left out, as in the goal fractions).
- ``<p>_cost``: the fraction of runs solved (first success) against the
  wall-clock seconds and the CPU seconds since the run started (log x):
  the same successes, priced in compute;
- ``<p>_env_steps_to_success``: box plot of the env steps to the first
  success (successful runs).
"""

import warnings
from pathlib import Path

import numpy as np
import pandas as pd

GRID_POINTS = 200
WINDOW = 10      # acrobot: episodes in the running mean


def plot_comparison_folder(out: Path, envs) -> list[Path]:
    """Every plot of the comparisons ``sb3_<env>`` (``envs``) found in ``out``; the files written."""
    from kac_gym.benchmarks.plots import pyplot, read_results

    plt = pyplot()
    out = Path(out)
    files = []
    for env in envs:
        prefix = f"sb3_{env}"
        runs = read_results(out / f"{prefix}_runs.csv")
        if runs is None:
            continue
        trials = read_results(out / f"{prefix}_trials.csv")
        files += _comparison_plots(plt, out, prefix, runs, trials)
    plt.close("all")
    return files


def _comparison_plots(plt, out: Path, prefix: str, runs: pd.DataFrame, trials) -> list[Path]:
    """The success curve, the cost plot and env steps to the first success of one comparison."""
    from kac_gym.benchmarks.plots import box, save
    from kac_gym.benchmarks.protocols.sb3_report import comparison_protocol

    protocol = comparison_protocol(out, prefix.removeprefix("sb3_"))
    if protocol is None:
        return []
    algos = [a for a in protocol["algos"] if a in set(runs["algo"])]
    files = []
    if trials is not None and not trials.empty:
        fig = success_curve_figure(plt, runs, trials, algos, protocol)
        files += save(fig, out, f"{prefix}_success_curve")
    fig = cost_figure(plt, runs, algos, protocol)
    files += save(fig, out, f"{prefix}_cost")
    ok = runs[runs["success"].astype(bool)]
    data = {a: ok.loc[ok["algo"] == a, "success_env_steps"].to_numpy() for a in algos}
    fig = box(plt, data, "env steps to the first success",
              f"{prefix}: env steps to the first success (successful runs)", log=True)
    return files + save(fig, out, f"{prefix}_env_steps_to_success")


def episode_curve(steps: np.ndarray, values: np.ndarray, grid: np.ndarray,
                  carry: float | None = None) -> np.ndarray:
    """At each env step of ``grid``: the value of the last episode finished by then.

    NaN before the first episode ends; after the run's last episode,
    ``carry`` if given (a run that stopped at its success), else the last value.
    """
    ends = np.cumsum(steps)
    i = np.searchsorted(ends, grid, side="right") - 1
    curve = np.where(i >= 0, values[np.clip(i, 0, None)] if len(values) else np.nan, np.nan)
    if carry is not None and len(ends):
        curve = np.where(grid >= ends[-1], carry, curve)
    return curve.astype(np.float64)


def curves(runs: pd.DataFrame, trials: pd.DataFrame, algo: str, protocol: dict,
           grid: np.ndarray) -> np.ndarray:
    """(runs x grid) matrix of one algorithm's success curves."""
    rows = []
    stop_at_success = protocol["env"] == "cartpole"
    for run, t in trials[trials["algo"] == algo].groupby("run"):
        t = t.sort_values("trial")
        steps = t["steps"].to_numpy()
        if protocol["env"] == "cartpole":
            values = steps.astype(np.float64)
            success = bool(runs.loc[(runs["algo"] == algo) & (runs["run"] == run), "success"].any())
            carry = float(protocol["episode_steps"]) if stop_at_success and success else None
        else:
            reached = t["success"].astype(bool).to_numpy(np.float64)
            if len(steps) and not reached[-1] and steps[-1] < protocol["episode_steps"]:
                steps, reached = steps[:-1], reached[:-1]   # the episode cut by the budget
            values = pd.Series(reached).rolling(WINDOW, min_periods=1).mean().to_numpy()
            carry = None
        rows.append(episode_curve(steps, values, grid, carry))
    return np.array(rows) if rows else np.empty((0, len(grid)))


def algo_color(algo: str, protocol: dict) -> str:
    """One colour per algorithm of the protocol, the same in every plot and on both tasks."""
    return f"C{protocol['algos'].index(algo) % 10}"


def success_curve_figure(plt, runs, trials, algos: list[str], protocol: dict):
    """Median and IQR over runs of the success curve, one line per algorithm."""
    grid = np.linspace(0, protocol["budget"], GRID_POINTS + 1)[1:]
    fig, ax = plt.subplots(figsize=(7.5, 4.2))
    for algo in algos:
        m = curves(runs, trials, algo, protocol, grid)
        if not len(m):
            continue
        with warnings.catch_warnings():   # grid points before any run's first episode end
            warnings.simplefilter("ignore", RuntimeWarning)
            q25, q50, q75 = np.nanquantile(m, [0.25, 0.5, 0.75], axis=0)
        color = algo_color(algo, protocol)
        ax.plot(grid, q50, color=color, label=f"{algo} ({len(m)} runs)")
        ax.fill_between(grid, q25, q75, color=color, alpha=0.15)
    if protocol["env"] == "cartpole":
        ax.set_yscale("log")
        ax.set_ylabel("steps of the last episode")
        ax.set_title("cart-pole: episode length against env steps (median, IQR over runs)")
    else:
        ax.set_ylabel(f"goal reached, mean of the last {WINDOW} episodes")
        ax.set_title("acrobot: goal reached against env steps (median, IQR over runs)")
    ax.set_xlabel("env steps")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small", ncol=2)
    return fig


def solved_fraction(times: np.ndarray, n_runs: int, grid: np.ndarray) -> np.ndarray:
    """Fraction of ``n_runs`` whose first success came at or before each time of ``grid``."""
    t = np.sort(times[np.isfinite(times)])
    return np.searchsorted(t, grid, side="right") / n_runs if n_runs else np.zeros(len(grid))


def cost_figure(plt, runs: pd.DataFrame, algos: list[str], protocol: dict):
    """Fraction of runs solved against wall-clock and CPU seconds (log x)."""
    fig, axes = plt.subplots(1, 2, figsize=(11, 4), sharey=True)
    for ax, column, label in ((axes[0], "success_wall_s", "wall-clock seconds"),
                              (axes[1], "success_cpu_s", "CPU seconds (worker)")):
        times = pd.to_numeric(runs[column], errors="coerce").to_numpy(np.float64)
        positive = times[np.isfinite(times) & (times > 0)]
        low = max(positive.min() / 2, 1e-4) if positive.size else 1e-3
        high = max(float(runs["wall_s"].max()), low * 10)
        grid = np.geomspace(low, high, 400)
        for algo in algos:
            r = runs[runs["algo"] == algo]
            t = pd.to_numeric(r[column], errors="coerce").to_numpy(np.float64)
            ax.step(grid, solved_fraction(t, len(r), grid), where="post",
                    color=algo_color(algo, protocol), label=f"{algo} ({len(r)} runs)")
        ax.set_xscale("log")
        ax.set_xlabel(f"{label} since the run started")
        ax.grid(True, alpha=0.3)
    axes[0].set_ylabel("fraction of runs solved")
    axes[0].set_ylim(-0.02, 1.02)
    axes[1].legend(fontsize="small", loc="center right")
    fig.suptitle(f"{protocol['env']}: cost of a success (first success within "
                 f"{protocol['budget']} env steps)")
    return fig
