"""Plots of a sweep folder, from its ``sweep_summary.csv`` (PNG and SVG).

- ``sweep_success_rate``: success rate per point, one line per algorithm,
  with the 95% Wilson interval;
- ``sweep_mean_trials`` (cart-pole) / ``sweep_mean_steps`` (acrobot): mean
  trials to success (steps per successful trial) with the bootstrap 95% CI;
  points without successes are left out;
- with exactly two swept settings, also ``sweep_heatmap_success_rate`` and
  ``sweep_heatmap_mean_<unit>``: one panel per algorithm;
- with one numeric swept setting among several (e.g. the torque bound
  crossed with the integrator), also ``sweep_success_rate_vs_<setting>`` and
  ``sweep_mean_<unit>_vs_<setting>``: that setting on the x axis, one panel
  per combination of the other settings (and point names), one line per
  algorithm, so that both the transition and the algorithms' order show.

With one numeric swept setting the x axis is that setting (log scale if it
spans more than a factor 20); otherwise it is the points, labelled by name or
by their swept settings.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from kac_gym.benchmarks.plots import pyplot, save

STAT_COLUMNS_START = "algo"


def _setting_columns(summary: pd.DataFrame) -> list[str]:
    """The settings columns (between ``name`` and ``algo``) that vary across points."""
    cols = list(summary.columns)
    settings = cols[cols.index("name") + 1: cols.index(STAT_COLUMNS_START)]
    per_point = summary.drop_duplicates("point")
    return [c for c in settings if per_point[c].astype(str).nunique() > 1]


def _labels(summary: pd.DataFrame, swept: list[str]) -> dict[int, str]:
    """Name plus the swept settings that tell apart points of that name."""
    per_point = summary.drop_duplicates("point").copy()
    per_point["name"] = per_point["name"].where(per_point["name"].notna(), "").astype(str)
    labels = {}
    for row in per_point.to_dict("records"):
        same = per_point[per_point["name"] == row["name"]]
        keys = [c for c in swept if same[c].astype(str).nunique() > 1] if row["name"] else swept
        text = ", ".join(f"{c.split('.', 1)[1]}={row[c]}" for c in keys)
        labels[row["point"]] = ", ".join(t for t in (row["name"], text) if t) or \
            f"point {row['point']}"
    return labels


def _numeric(series: pd.Series) -> bool:
    return pd.api.types.is_numeric_dtype(series) and series.notna().all()


def plot_sweep(out: Path) -> list[Path]:
    """Write the sweep plots of ``out``; return the files."""
    plt = pyplot()
    out = Path(out)
    summary = pd.read_csv(out / "sweep_summary.csv", keep_default_na=False,
                          na_values=[""])
    unit = "trials" if "mean_trials" in summary.columns else "steps"
    swept = _setting_columns(summary)
    labels = _labels(summary, swept)
    algos = list(dict.fromkeys(summary["algo"]))
    files = []
    metrics = [("success_rate", "success rate", "success_ci_low", "success_ci_high"),
               (f"mean_{unit}", f"mean {unit} (successful " + ("runs)" if unit == "trials"
                                                              else "trials)"),
                "mean_ci_low", "mean_ci_high")]
    numeric_x = len(swept) == 1 and _numeric(summary[swept[0]])
    for column, ylabel, lo, hi in metrics:
        fig, ax = plt.subplots(figsize=(max(6, 0.6 * len(labels) + 3), 4.2))
        for k, algo in enumerate(algos):
            s = summary[summary["algo"] == algo].sort_values(
                swept[0] if numeric_x else "point")
            s = s[s[column].notna()]
            if numeric_x:
                x = s[swept[0]].to_numpy(dtype=float)
            else:
                x = s["point"].map({p: i for i, p in enumerate(labels)}).to_numpy(float)
                x = x + (k - (len(algos) - 1) / 2) * 0.08
            y = s[column].to_numpy(dtype=float)
            err = np.vstack([y - s[lo].to_numpy(float), s[hi].to_numpy(float) - y])
            ax.errorbar(x, y, yerr=np.nan_to_num(err), marker="o", capsize=3, label=algo,
                        lw=1 if numeric_x else 0.6, alpha=0.9)
        if numeric_x:
            values = summary[swept[0]].to_numpy(float)
            if values.min() > 0 and values.max() / values.min() > 20:
                ax.set_xscale("log")
            ax.set_xlabel(swept[0])
        else:
            ax.set_xticks(range(len(labels)), list(labels.values()), rotation=30, ha="right",
                          fontsize="small")
        if column == "success_rate":
            ax.set_ylim(-0.03, 1.03)
        ax.set_ylabel(ylabel)
        ax.set_title(f"{out.name}: {ylabel} (95% CI)")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="small")
        files += save(fig, out, f"sweep_{column}")
    if len(swept) == 2:
        for column, ylabel, _, _ in metrics:
            files += _heatmap(plt, out, summary, swept, algos, column, ylabel)
    numeric = [c for c in swept if _numeric(summary[c])]
    if len(numeric) == 1 and len(swept) + summary["name"].astype(str).ne("").any() > 1:
        for metric in metrics:
            files += _panels(plt, out, summary, numeric[0], [c for c in swept if c != numeric[0]],
                             algos, *metric)
    plt.close("all")
    return files


def _panels(plt, out, summary, x_key, other_keys, algos, column, ylabel, lo, hi) -> list[Path]:
    """``column`` against the numeric setting ``x_key``: a panel per value of the other settings."""
    summary = summary.copy()
    summary["_panel"] = summary["name"].where(summary["name"].notna(), "").astype(str)
    for key in other_keys:
        text = key.split(".", 1)[1] + "=" + summary[key].astype(str)
        summary["_panel"] = np.where(summary["_panel"] == "", text, summary["_panel"] + ", " + text)
    panels = list(dict.fromkeys(summary["_panel"]))
    ncols = min(3, len(panels))
    nrows = (len(panels) + ncols - 1) // ncols
    fig, axes = plt.subplots(nrows, ncols, figsize=(4.2 * ncols, 3.2 * nrows), squeeze=False,
                             sharex=True, sharey=True)
    values = summary[x_key].to_numpy(float)
    log_x = values.min() > 0 and values.max() / values.min() > 20
    for ax, panel in zip(axes.flat, panels):
        for algo in algos:
            s = summary[(summary["_panel"] == panel) & (summary["algo"] == algo)].sort_values(x_key)
            s = s[s[column].notna()]
            x = s[x_key].to_numpy(float)
            y = s[column].to_numpy(float)
            err = np.vstack([y - s[lo].to_numpy(float), s[hi].to_numpy(float) - y])
            ax.errorbar(x, y, yerr=np.nan_to_num(err), marker="o", ms=3, capsize=2, lw=1,
                        label=algo)
        if log_x:
            ax.set_xscale("log")
        ax.set_title(panel, fontsize="small")
        ax.grid(True, alpha=0.3)
    for ax in axes.flat[len(panels):]:
        ax.set_visible(False)
    for ax in axes[-1]:
        ax.set_xlabel(x_key)
    for ax in axes[:, 0]:
        ax.set_ylabel(ylabel)
    if column == "success_rate":
        axes[0][0].set_ylim(-0.03, 1.03)
    axes[0][0].legend(fontsize="small")
    fig.suptitle(f"{out.name}: {ylabel} against {x_key} (95% CI)")
    fig.tight_layout()
    return save(fig, out, f"sweep_{column}_vs_{x_key.split('.', 1)[1]}")


def _heatmap(plt, out, summary, swept, algos, column, label) -> list[Path]:
    """One annotated panel per algorithm: ``column`` over the two swept settings."""
    rows_key, cols_key = swept

    def label_of(value) -> str:  # a setting's label; a point without it (NaN / NA) is "-"
        return "-" if pd.isna(value) else str(value)

    row_values = list(dict.fromkeys(label_of(v) for v in summary[rows_key]))
    col_values = list(dict.fromkeys(label_of(v) for v in summary[cols_key]))
    fig, axes = plt.subplots(1, len(algos), figsize=(3.2 + 2.2 * len(algos) * max(
        1, len(col_values) / 3), 0.6 * len(row_values) + 2.2), squeeze=False)
    finite = summary[column][np.isfinite(summary[column].astype(float))]
    vmin, vmax = (0.0, 1.0) if column == "success_rate" else (
        (float(finite.min()), float(finite.max())) if len(finite) else (0.0, 1.0))
    for ax, algo in zip(axes[0], algos):
        s = summary[summary["algo"] == algo]
        grid = np.full((len(row_values), len(col_values)), np.nan)
        for r in s.to_dict("records"):
            grid[row_values.index(label_of(r[rows_key])), col_values.index(label_of(r[cols_key]))] = r[column]
        image = ax.imshow(grid, vmin=vmin, vmax=vmax, cmap="viridis", aspect="auto")
        for (i, j), value in np.ndenumerate(grid):
            text = "-" if not np.isfinite(value) else (
                f"{value:.0%}" if column == "success_rate" else f"{value:.0f}")
            bright = np.isfinite(value) and (value - vmin) > 0.6 * (vmax - vmin)
            ax.text(j, i, text, ha="center", va="center", color="k" if bright else "w",
                    fontsize="small")
        ax.set_xticks(range(len(col_values)), col_values, rotation=30, ha="right",
                      fontsize="small")
        ax.set_yticks(range(len(row_values)), row_values, fontsize="small")
        ax.set_xlabel(cols_key)
        if ax is axes[0][0]:
            ax.set_ylabel(rows_key)
        ax.set_title(algo)
    fig.colorbar(image, ax=list(axes[0]), label=label, shrink=0.8)
    fig.suptitle(f"{out.name}: {label}")
    return save(fig, out, f"sweep_heatmap_{column}")

