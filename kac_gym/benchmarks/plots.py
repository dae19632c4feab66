"""Plots of the paper's tables, regenerated from an output folder's CSVs (PNG and SVG).

- ``cartpole_trials_to_success``: box plot of trials to success per algorithm
  (successful runs); for acrobot ``acrobot_steps_per_success`` (steps of the
  successful trials).
- ``<p>_learning_curve``: steps per trial against the trial index, median and
  quartiles over runs (cart-pole: a logarithmic trial axis). A run that stopped at its success counts as balancing
  for the remaining trials (it would); a run that stopped otherwise drops out.
- ``<p>_trajectory``: Fig. 5 / Fig. 7 style, one recorded trial per algorithm
  (cart-pole: angle and position; acrobot: theta1 and theta2) over time.

matplotlib is an optional extra, imported lazily with the Agg backend.
:func:`pyplot`, :func:`save` and :func:`box` are shared with the protocols'
own plots (``protocols/sb3_plots``, ``protocols/gym_report``) and the sweep's.
"""

from pathlib import Path

import numpy as np
import pandas as pd

FORMATS = ("png", "svg")


class MatplotlibMissing(ImportError):
    """matplotlib is not installed."""


#: file metadata that would change at every save: SVG's date (its element ids are fixed by
#: the ``svg.hashsalt`` set in :func:`pyplot`); PNG holds no date
_STABLE_METADATA = {"svg": {"Date": None}, "png": {}}


def pyplot():
    """matplotlib.pyplot with the Agg backend, or ``MatplotlibMissing``.

    Sets ``svg.hashsalt`` so that an SVG's element ids depend on its content
    only: the same data and matplotlib version give the same bytes.
    """
    try:
        import matplotlib
    except ImportError as exc:
        raise MatplotlibMissing(
            'plots need matplotlib; run: pip install "kac-gym[plot]"') from exc
    matplotlib.use("Agg")
    matplotlib.rcParams["svg.hashsalt"] = "kac-bench"
    import matplotlib.pyplot as plt

    return plt


def save(fig, out: Path, name: str) -> list[Path]:
    """Save ``fig`` as ``name`` in every format (atomically); close it.

    A file that already holds the same bytes is not rewritten (a rerun of a
    command leaves its plots, modification times included, as they were).
    """
    import io

    from kac_gym.atomic_write import write_bytes_atomic

    paths = []
    for fmt in FORMATS:
        path = out / f"{name}.{fmt}"
        buffer = io.BytesIO()
        fig.savefig(buffer, format=fmt, dpi=120, bbox_inches="tight", metadata=_STABLE_METADATA[fmt])
        write_bytes_atomic(path, buffer.getvalue(), if_changed=True)
        paths.append(path)
    fig.get_figure().clf()
    return paths


def read_results(path: Path):
    """The CSV at ``path`` as a DataFrame, or None if it is missing or has no rows."""
    if not Path(path).exists():
        return None
    frame = pd.read_csv(path)
    return None if frame.empty else frame


def _algo_order(runs: pd.DataFrame) -> list[str]:
    """Algorithms in the order of the (sorted) runs file."""
    return list(dict.fromkeys(runs["algo"]))


def plot_tables(out: Path, prefix: str) -> list[Path]:
    """Every plot of the table ``prefix`` (``cartpole`` or ``acrobot``) that ``out`` allows."""
    plt = pyplot()
    out = Path(out)
    runs = read_results(out / f"{prefix}_runs.csv")
    if runs is None:
        return []
    trials = read_results(out / f"{prefix}_trials.csv")
    if prefix == "acrobot":
        files = _acrobot_plots(plt, out, runs, trials)
    else:
        files = _trials_plots(plt, out, prefix, runs, trials)
    plt.close("all")
    return files


def box(plt, data: dict, ylabel: str, title: str, log: bool = False):
    """A box plot of one sample per algorithm (empty samples shown as gaps), every value as a point.

    The box spans the quartiles, the line is the median, the triangle the
    mean (a legend says so), the whiskers reach 1.5 IQR; outliers are not
    drawn twice (the jittered points show every value). ``log``: a
    logarithmic axis.
    """
    from matplotlib.lines import Line2D

    fig, ax = plt.subplots(figsize=(6, 4))
    labels = list(data)
    values = [np.asarray(v, dtype=float) if len(v) else np.array([np.nan]) for v in data.values()]
    parts = ax.boxplot(values, tick_labels=labels, showmeans=True, showfliers=False)
    for i, v in enumerate(values, start=1):
        ax.plot(np.full(len(v), i) + np.linspace(-0.08, 0.08, len(v)), v, ".", alpha=0.4)
    if log:
        ax.set_yscale("log")
    median, mean = parts["medians"][0], parts["means"][0]
    ax.legend(handles=[
        Line2D([], [], color=median.get_color(), label="median"),
        Line2D([], [], ls="", marker=mean.get_marker(), color=mean.get_markerfacecolor(), label="mean"),
        Line2D([], [], ls="", marker=".", color="grey", alpha=0.6, label="one run / trial")],
        loc="upper center", bbox_to_anchor=(0.5, -0.08), ncol=3, frameon=False, fontsize="small")
    ax.set_ylabel(f"{ylabel} (log scale)" if log else ylabel)
    ax.set_title(title)
    ax.grid(True, axis="y", alpha=0.3)
    fig.tight_layout()
    return fig


def _curve_matrix(trials: pd.DataFrame, key: str, carry: dict) -> pd.DataFrame:
    """Steps per trial as a (trial x run) matrix; runs in ``carry`` are filled forward."""
    matrix = trials.pivot_table(index="trial", columns=key, values="steps", aggfunc="first")
    for column in matrix.columns:
        if carry.get(column):
            matrix[column] = matrix[column].ffill()
    return matrix


def _learning_curve(plt, curves: dict, ylabel: str, title: str, log_x: bool = False, unit: str = "runs"):
    """Median and quartiles of steps per trial against the trial index (1-based), one panel per algorithm.

    The panels share their axes (one band per panel: bands of several
    algorithms on one axis merge into one area). ``log_x``: a logarithmic
    trial axis (the cart-pole: most runs succeed in the first ~200 of up to
    2000 trials, and a linear axis squeezes them), drawn at every trial up
    to 100 and at ~200 log-spaced trials beyond (exact quantiles at those
    trials).
    """
    n = max(1, len(curves))
    fig, axes = plt.subplots(1, n, figsize=(3.2 * n + 0.8, 3.6), sharex=True, sharey=True, squeeze=False)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i, (ax, (algo, matrix)) in enumerate(zip(axes[0], curves.items())):
        q = matrix.quantile([0.25, 0.5, 0.75], axis=1).T
        if log_x and len(q) > 300:  # every trial to 100, then ~200 log-spaced ones: a small SVG
            keep = np.concatenate([np.arange(1, 101), np.geomspace(1, q.index.max(), 200).round()])
            q = q.loc[q.index.isin(np.unique(keep))]
        color = colors[i % len(colors)]
        ax.fill_between(q.index, q[0.25], q[0.75], color=color, alpha=0.25, lw=0, label="quartiles")
        ax.plot(q.index, q[0.5], color=color, label="median")
        ax.set_title(f"{algo} ({matrix.shape[1]} {unit})")
        ax.set_yscale("log")
        if log_x:
            ax.set_xscale("log")
        ax.set_xlabel("trial (log scale)" if log_x else "trial")
        ax.grid(True, alpha=0.3)
    axes[0][0].set_ylabel(ylabel)
    axes[0][0].legend(loc="upper left", fontsize="small")
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def _trials_plots(plt, out: Path, prefix: str, runs: pd.DataFrame, trials) -> list[Path]:
    """Plots of a runs-until-success table (cart-pole)."""
    files = []
    algos = _algo_order(runs)
    ok = runs[runs["success"].astype(bool)]
    data = {a: ok.loc[ok["algo"] == a, "trials"].to_numpy() for a in algos}
    fig = box(plt, data, "trials to success", f"{prefix}: trials to success (successful runs)", log=True)
    files += save(fig, out, f"{prefix}_trials_to_success")
    if trials is not None and not trials.empty:
        curves = {}
        for algo in algos:
            carry = dict(zip(runs.loc[runs["algo"] == algo, "run"],
                             runs.loc[runs["algo"] == algo, "success"].astype(bool)))
            curves[algo] = _curve_matrix(trials[trials["algo"] == algo], "run", carry)
        fig = _learning_curve(plt, curves, "steps per trial",
                              f"{prefix}: steps per trial (median, quartiles over runs)", log_x=True)
        files += save(fig, out, f"{prefix}_learning_curve")
    if prefix == "cartpole":
        files += _trajectory_plot(plt, out, prefix, algos, [
            ("theta", "pole angle (deg)", np.degrees), ("x", "cart position (m)", None)])
    return files


def _acrobot_plots(plt, out: Path, runs: pd.DataFrame, trials) -> list[Path]:
    """Plots of the acrobot table."""
    files = []
    algos = _algo_order(runs)
    if trials is not None and not trials.empty:
        ok = trials[trials["success"].astype(bool)]
        data = {a: ok.loc[ok["algo"] == a, "steps"].to_numpy() for a in algos}
        fig = box(plt, data, "steps to the goal", "acrobot: steps of successful trials")
        files += save(fig, out, "acrobot_steps_per_success")
        curves = {a: _curve_matrix(trials[trials["algo"] == a], "seed", {}) for a in algos}
        fig = _learning_curve(plt, curves, "steps per trial",
                              "acrobot: steps per trial (median, quartiles over seeds)", unit="seeds")
        files += save(fig, out, "acrobot_learning_curve")
    files += _trajectory_plot(plt, out, "acrobot", algos, [
        ("theta1", "theta1 (rad)", None), ("theta2", "theta2 (rad)", None)])
    return files


def _trajectory_plot(plt, out: Path, prefix: str, algos: list[str], panels) -> list[Path]:
    """One panel per state variable, one line per algorithm's stored trajectory."""
    frames = {}
    for algo in algos:
        path = out / f"{prefix}_trajectory_{algo}.csv"
        if path.exists():
            frames[algo] = pd.read_csv(path)
    if not frames:
        return []
    fig, axes = plt.subplots(len(panels), 1, figsize=(8, 2.6 * len(panels)), sharex=True)
    for ax, (column, label, transform) in zip(np.atleast_1d(axes), panels):
        for algo, frame in frames.items():
            y = frame[column].to_numpy()
            y = transform(y) if transform else y
            first = frame.iloc[0]
            state = "successful" if bool(first["success"]) else "last"
            ax.plot(frame["time_s"], y, lw=0.8,
                    label=f"{algo}: run {first['run']}, {state} trial {first['trial']}")
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
    axes = np.atleast_1d(axes)
    axes[0].legend(fontsize="small")
    axes[0].set_title(f"{prefix}: states during one trial")
    axes[-1].set_xlabel("time (s)")
    return save(fig, out, f"{prefix}_trajectory")
