"""Summary statistics of benchmark results, with 95% confidence intervals.

- :func:`bootstrap_mean_ci`: percentile bootstrap of the mean (NumPy, a
  fixed seed, so every rerun gives the same CI): the trials-to-success CIs
  of Table II, the return CIs of ``kac-bench gym``;
- :func:`cluster_bootstrap_mean_ci`: the same, resampling whole seeds (the
  trials of one acrobot seed are one agent's learning curve);
- :func:`wilson_interval`: a success rate's Wilson score interval;
- :func:`iqm` / :func:`iqm_ci`: the interquartile mean and its percentile
  bootstrap CI from ``scipy.stats.bootstrap``, as rliable (Agarwal et al.,
  NeurIPS 2021) recommends for the SB3 comparison;
- :func:`number_text` / :func:`paper_cells`: how the printed tables show
  numbers and the paper's values beside ours.

Parent process only (pandas and scipy are imported here, never by workers).
"""

import numpy as np
import pandas as pd
from scipy import stats

BOOTSTRAP_SEED = 20140706   # fixed: the CI must be the same on every rerun
BOOTSTRAP_SAMPLES = 10_000
LEVEL = 0.95


def bootstrap_mean_ci(values, level: float = LEVEL, samples: int = BOOTSTRAP_SAMPLES,
                      seed: int = BOOTSTRAP_SEED) -> tuple[float, float]:
    """Percentile bootstrap CI of the mean of ``values`` (NaN, NaN if empty)."""
    x = np.asarray(values, dtype=np.float64)
    if x.size == 0:
        return (np.nan, np.nan)
    rng = np.random.default_rng(seed)
    means = x[rng.integers(0, x.size, size=(samples, x.size))].mean(axis=1)
    tail = (1.0 - level) / 2.0
    low, high = np.quantile(means, [tail, 1.0 - tail])
    return (float(low), float(high))


def cluster_bootstrap_mean_ci(values, groups, level: float = LEVEL, samples: int = BOOTSTRAP_SAMPLES,
                              seed: int = BOOTSTRAP_SEED) -> tuple[float, float]:
    """Percentile bootstrap CI of the pooled mean of ``values``, resampling whole ``groups``.

    For the acrobot's steps per successful trial: the trials of one seed
    (one learning agent) are not independent, so the seeds are resampled
    with replacement (a cluster bootstrap) and each resample's statistic is
    sum(steps) / count over the trials of its seeds. Cost O(samples x groups).
    """
    x = np.asarray(values, dtype=np.float64)
    if x.size == 0:
        return (np.nan, np.nan)
    _, group_index = np.unique(np.asarray(groups), return_inverse=True)
    sums = np.bincount(group_index, weights=x)
    counts = np.bincount(group_index).astype(np.float64)
    rng = np.random.default_rng(seed)
    pick = rng.integers(0, sums.size, size=(samples, sums.size))
    means = sums[pick].sum(axis=1) / counts[pick].sum(axis=1)
    tail = (1.0 - level) / 2.0
    low, high = np.quantile(means, [tail, 1.0 - tail])
    return (float(low), float(high))


def wilson_interval(successes: int, n: int, level: float = LEVEL,
                    z: float | None = None) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion (NaN, NaN if ``n == 0``).

    centre = (p + z^2 / 2n) / (1 + z^2 / n), half-width
    z sqrt(p (1 - p) / n + z^2 / 4n^2) / (1 + z^2 / n), with ``z`` the normal
    quantile of ``level`` unless given.
    """
    if n == 0:
        return (np.nan, np.nan)
    if z is None:
        z = stats.norm.ppf(0.5 + level / 2)
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return (max(0.0, centre - half), min(1.0, centre + half))


def iqm(values) -> float:
    """Interquartile mean: the mean of the middle 50% (25% trimmed from each end)."""
    x = np.asarray(values, dtype=np.float64)
    return float(stats.trim_mean(x, 0.25)) if x.size else np.nan


def iqm_ci(values, level: float = LEVEL) -> tuple[float, float]:
    """Percentile bootstrap CI of the IQM (``scipy.stats.bootstrap``); NaN if < 2 values.

    With identical values the interval is that value.
    """
    x = np.asarray(values, dtype=np.float64)
    if x.size < 2:
        return (np.nan, np.nan)
    if np.all(x == x[0]):
        return (float(x[0]), float(x[0]))
    res = stats.bootstrap((x,), lambda s, axis: stats.trim_mean(s, 0.25, axis=axis),
                          confidence_level=level, n_resamples=BOOTSTRAP_SAMPLES,
                          method="percentile", rng=np.random.default_rng(BOOTSTRAP_SEED))
    return (float(res.confidence_interval.low), float(res.confidence_interval.high))


def number_text(value, digits: int = 0) -> str:
    """A number for a printed table, '-' when missing."""
    if value is None or pd.isna(value):
        return "-"
    return f"{value:.{digits}f}"


def paper_cells(algo: str, paper: dict | None) -> dict:
    """The paper's min / max / mean / success for ``algo`` (dashes if absent)."""
    if paper is None or algo not in paper:
        return {"paper min/max/mean": "-", "paper success": "-"}
    lo, hi, mean, rate = paper[algo]
    return {"paper min/max/mean": f"{lo}/{hi}/{mean}", "paper success": f"{rate:.1%}"}
