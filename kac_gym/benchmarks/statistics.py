"""Summary statistics of benchmark results, with 95% confidence intervals.

- :func:`bootstrap_mean_ci`: percentile bootstrap of the mean
  (``scipy.stats.bootstrap``'s resamples, a fixed seed, so every rerun gives
  the same CI): the trials-to-success CIs of Table II, the return CIs of
  ``kac-bench gym``;
- :func:`cluster_bootstrap_mean_ci`: the same, resampling whole seeds (the
  trials of one acrobot seed are one agent's learning curve; scipy's paired
  bootstrap of the per-seed sums and counts);
- :func:`wilson_interval`: a success rate's Wilson score interval;
- :func:`iqm` / :func:`iqm_ci`: the interquartile mean and its percentile
  bootstrap CI from ``scipy.stats.bootstrap``, as rliable (Agarwal et al.,
  NeurIPS 2021) recommends for the SB3 comparison;
- :func:`number_text` / :func:`paper_cells`: how the printed tables show
  numbers and the paper's values beside ours.

Both bootstraps take scipy's bootstrap distribution and its percentiles with
``numpy.quantile``: the committed CIs were computed so, and scipy's own
percentile step differs from ``numpy.quantile`` in the last bits
(``tests/test_statistics_committed.py`` checks the plain one against the
committed summaries and the cluster one against the hand-written code it
replaced, bit for bit). :func:`wilson_interval` stays a formula:
``scipy.stats.binomtest(k, n).proportion_ci(method="wilson")`` agrees to
1e-12 but not bit for bit (half of all k <= n <= 200 differ in the last
bits, which would rewrite the committed summaries), and it takes no ``z``
(the sweeps' ``SWEEP_Z``).

Parent process only (pandas and scipy are imported here, never by workers).
"""

import numpy as np
import pandas as pd
from scipy import stats

BOOTSTRAP_SEED = 20140706   # fixed: the CI must be the same on every rerun
BOOTSTRAP_SAMPLES = 10_000
LEVEL = 0.95


def _percentile_ci(distribution, level: float) -> tuple[float, float]:
    """The percentile interval of a bootstrap distribution (``numpy.quantile``, linear)."""
    tail = (1.0 - level) / 2.0
    low, high = np.quantile(distribution, [tail, 1.0 - tail])
    return (float(low), float(high))


def _bootstrap_distribution(data: tuple, statistic, samples: int, seed: int, paired: bool = False):
    """``scipy.stats.bootstrap``'s distribution of ``statistic`` (vectorized) over ``samples`` resamples."""
    return stats.bootstrap(data, statistic, n_resamples=samples, method="percentile", paired=paired,
                           vectorized=True, rng=np.random.default_rng(seed)).bootstrap_distribution


def bootstrap_mean_ci(values, level: float = LEVEL, samples: int = BOOTSTRAP_SAMPLES,
                      seed: int = BOOTSTRAP_SEED) -> tuple[float, float]:
    """Percentile bootstrap CI of the mean of ``values`` (NaN, NaN if empty; the value if one)."""
    x = np.asarray(values, dtype=np.float64)
    if x.size == 0:
        return (np.nan, np.nan)
    if x.size == 1:  # every resample is the value (scipy needs two)
        return (float(x[0]), float(x[0]))
    return _percentile_ci(_bootstrap_distribution((x,), np.mean, samples, seed), level)


def _pooled_mean(sums, counts, axis=-1):
    return sums.sum(axis=axis) / counts.sum(axis=axis)


def cluster_bootstrap_mean_ci(values, groups, level: float = LEVEL, samples: int = BOOTSTRAP_SAMPLES,
                              seed: int = BOOTSTRAP_SEED) -> tuple[float, float]:
    """Percentile bootstrap CI of the pooled mean of ``values``, resampling whole ``groups``.

    For the acrobot's steps per successful trial: the trials of one seed
    (one learning agent) are not independent, so the seeds are resampled
    with replacement (a cluster bootstrap: scipy's paired bootstrap of each
    seed's sum and count) and each resample's statistic is sum(steps) /
    count over the trials of its seeds. Cost O(samples x groups).
    """
    x = np.asarray(values, dtype=np.float64)
    if x.size == 0:
        return (np.nan, np.nan)
    _, group_index = np.unique(np.asarray(groups), return_inverse=True)
    sums = np.bincount(group_index, weights=x)
    counts = np.bincount(group_index).astype(np.float64)
    if sums.size == 1:  # one group: every resample is its mean
        return (float(sums[0] / counts[0]),) * 2
    return _percentile_ci(_bootstrap_distribution((sums, counts), _pooled_mean, samples, seed, paired=True),
                          level)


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
