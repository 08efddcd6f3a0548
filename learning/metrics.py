"""Transfer metrics with confidence intervals.

For curves of food per episode, shape (runs, episodes), per arm:

- **jumpstart**: food in the first episode (Taylor & Stone 2009).
- **asymptote**: mean food over the last 10% of episodes (asymptotic performance).
- **total**: food over all episodes (area under the curve; "total reward").
- **time_to_threshold**: first episode (1-based) whose moving average (window
  ``window``) reaches the threshold, default 90% of the baseline's asymptote;
  runs that never reach it count as ``episodes + 1``.

Comparing target with baseline, run by run (runs are paired: the same world seed):

- **transfer_ratio**: (area target - area baseline) / area baseline, on the
  mean curves (see :func:`transfer_ratio` for its intervals).
- **probability_of_improvement**: P(a target run's total beats a baseline
  run's), ties counting half (the Mann-Whitney statistic; rliable, Agarwal et
  al. 2021). Its interval is a two-sample (stratified) percentile bootstrap:
  target runs and baseline runs are resampled independently (rliable's
  ``StratifiedIndependentBootstrap``), so the baseline's own spread counts.
  ``ci_low``/``ci_high`` and ``boot_low``/``boot_high`` both hold that interval.
- **difference**: target minus baseline of each per-run metric, paired run by
  run (the two arms share their world seeds), with a t interval on the paired
  differences and a bootstrap resampling the pairs (:func:`difference`).

Each per-arm metric is summarised by the mean with a t-based 95% interval
(ddof=1), a percentile bootstrap 95% interval (seeded, so reproducible), and
the interquartile mean (IQM, rliable's ``aggregate_iqm``).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from scipy import stats

__all__ = ["Summary", "summarise", "iqm", "arm_metrics", "run_values", "compare_arms", "moving_average", "time_to_threshold",
           "transfer_ratio", "Difference", "difference", "Equivalence", "equivalence", "probability_of_improvement",
           "iqm_interval", "METRIC_NAMES"]

#: The per-run metrics, as :func:`run_values` names them.
METRIC_NAMES = ("jumpstart", "asymptote", "total", "time_to_threshold")


@dataclass(frozen=True)
class Summary:
    """A statistic over runs: mean, 95% intervals, IQM and the run count."""

    mean: float
    ci_low: float
    ci_high: float
    boot_low: float
    boot_high: float
    iqm: float
    n: int

    def as_dict(self) -> dict[str, float | int]:
        return asdict(self)

    def __str__(self) -> str:
        return f"{self.mean:.3g} [{self.ci_low:.3g}, {self.ci_high:.3g}]"


def iqm(values: np.ndarray) -> float:
    """Interquartile mean: the mean of the middle 50% (25% trimmed each side), by rliable.

    Examples
    --------
    >>> iqm(np.array([1.0, 2, 3, 4, 100, -100, 5, 6]))
    3.5
    """
    from rliable import metrics as rly_metrics

    x = np.asarray(values, dtype=np.float64)
    if len(x) == 0:
        return float("nan")
    return float(rly_metrics.aggregate_iqm(x[:, None]))


def _rliable_intervals(scores: Any, func: Any, confidence: float, resamples: int,
                       seed: int) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """rliable's stratified percentile bootstrap of ``func`` (one array: runs resampled;
    a list of arrays: each resampled on its own), seeded by ``seed``."""
    import warnings

    from rliable import library as rly

    # rliable 1.2's StratifiedIndependentBootstrap (a list of arrays) draws its indexes from NumPy's
    # global generator and ignores random_state: seed that for the call, and put its state back after.
    saved = np.random.get_state()
    try:
        np.random.seed(seed)
        with warnings.catch_warnings():
            # arch, under rliable, deprecates the RandomState it passes; the draws are the same.
            warnings.simplefilter("ignore", FutureWarning)
            return rly.get_interval_estimates({"x": scores}, func, reps=resamples,
                                              confidence_interval_size=confidence,
                                              random_state=np.random.RandomState(seed))
    finally:
        np.random.set_state(saved)


def iqm_interval(values: np.ndarray, *, confidence: float = 0.95, resamples: int = 2000,
                 seed: int = 0) -> tuple[float, float, float]:
    """The IQM and its percentile bootstrap interval (rliable's stratified bootstrap, seeded).

    Examples
    --------
    >>> point, low, high = iqm_interval(np.arange(20.0))
    >>> point, bool(low <= point <= high)
    (9.5, True)
    """
    from rliable import metrics as rly_metrics

    x = np.asarray(values, dtype=np.float64)
    if len(x) < 2:
        return (iqm(x), float("nan"), float("nan"))
    points, intervals = _rliable_intervals(x[:, None], lambda s: np.array([rly_metrics.aggregate_iqm(s)]),
                                           confidence, resamples, seed)
    return (float(points["x"][0]), float(intervals["x"][0, 0]), float(intervals["x"][1, 0]))


def summarise(values: np.ndarray, *, confidence: float = 0.95, resamples: int = 2000, seed: int = 0) -> Summary:
    """Mean, t interval (ddof=1), percentile bootstrap interval and IQM.

    Examples
    --------
    >>> s = summarise(np.array([1.0, 2.0, 3.0, 4.0]))
    >>> round(s.mean, 3), round(s.ci_low, 3), round(s.ci_high, 3)
    (2.5, 0.446, 4.554)
    """
    x = np.asarray(values, dtype=np.float64)
    n = len(x)
    mean = float(x.mean()) if n else float("nan")
    if n >= 2:
        half = float(stats.t.ppf(0.5 + confidence / 2, n - 1) * x.std(ddof=1) / np.sqrt(n))
        rng = np.random.default_rng(seed)
        means = x[rng.integers(0, n, size=(resamples, n))].mean(axis=1)
        low, high = np.quantile(means, [(1 - confidence) / 2, (1 + confidence) / 2])
    else:
        half, low, high = float("nan"), float("nan"), float("nan")
    return Summary(mean, mean - half, mean + half, float(low), float(high), iqm(x), n)


def moving_average(curve: np.ndarray, window: int) -> np.ndarray:
    """Trailing moving average along the last axis (the first window-1 points
    average what there is)."""
    c = np.cumsum(np.asarray(curve, dtype=np.float64), axis=-1)
    out = c.copy()
    out[..., window:] = c[..., window:] - c[..., :-window]
    counts = np.minimum(np.arange(1, curve.shape[-1] + 1), window)
    return out / counts


def time_to_threshold(curves: np.ndarray, threshold: float, window: int) -> np.ndarray:
    """Per run: the first episode (1-based) whose moving average reaches ``threshold``."""
    smooth = moving_average(curves, window)
    reached = smooth >= threshold
    first = np.where(reached.any(axis=-1), reached.argmax(axis=-1) + 1, curves.shape[-1] + 1)
    return first.astype(np.float64)


def _tail(episodes: int, fraction: float = 0.1) -> int:
    return max(1, int(round(episodes * fraction)))


def run_values(curves: np.ndarray, threshold: float, window: int = 5) -> dict[str, np.ndarray]:
    """Jumpstart, asymptote, total and time to threshold of each run of one arm (runs, episodes).

    Examples
    --------
    >>> values = run_values(np.array([[1.0, 2, 3, 4, 5, 6, 7, 8, 9, 10]]), threshold=5.0, window=1)
    >>> {k: v.tolist() for k, v in values.items()}
    {'jumpstart': [1.0], 'asymptote': [10.0], 'total': [55.0], 'time_to_threshold': [5.0]}
    """
    curves = np.asarray(curves, dtype=np.float64)
    tail = _tail(curves.shape[1])
    return {
        "jumpstart": curves[:, 0],
        "asymptote": curves[:, -tail:].mean(axis=1),
        "total": curves.sum(axis=1),
        "time_to_threshold": time_to_threshold(curves, threshold, window),
    }


def arm_metrics(curves: np.ndarray, threshold: float, window: int = 5) -> dict[str, Summary]:
    """Jumpstart, asymptote, total and time to threshold of one arm's curves (runs, episodes)."""
    return {key: summarise(values) for key, values in run_values(curves, threshold, window).items()}


def transfer_ratio(area_target: np.ndarray, area_baseline: np.ndarray, *, confidence: float = 0.95,
                   resamples: int = 2000, seed: int = 0) -> Summary:
    """(mean area target - mean area baseline) / mean area baseline, over paired runs.

    The point estimate is taken on the mean curves (Taylor & Stone 2009), not
    as a mean of per-run ratios, which runs with a small baseline area would
    dominate. The t interval is the delta-method interval of the ratio of
    means (``d_i = t_i - R * b_i``); the bootstrap resamples runs in pairs;
    the IQM is that of the per-run ratios.

    Examples
    --------
    >>> round(transfer_ratio(np.array([12.0, 8.0, 10.0]), np.array([10.0, 10.0, 10.0])).mean, 3)
    0.0
    """
    t = np.asarray(area_target, dtype=np.float64)
    b = np.asarray(area_baseline, dtype=np.float64)
    n = min(len(t), len(b))
    t, b = t[:n], b[:n]
    mean_b = b.mean() if n else float("nan")
    if n == 0 or mean_b == 0:
        nan = float("nan")
        return Summary(nan, nan, nan, nan, nan, nan, n)
    ratio = t.mean() / mean_b
    point = float(ratio - 1.0)
    per_run = (t - b) / np.where(b != 0, b, np.nan)
    if n >= 2:
        d = t - ratio * b
        half = float(stats.t.ppf(0.5 + confidence / 2, n - 1) * d.std(ddof=1) / (np.sqrt(n) * abs(mean_b)))
        rng = np.random.default_rng(seed)
        picks = rng.integers(0, n, size=(resamples, n))
        with np.errstate(divide="ignore", invalid="ignore"):  # a resample of zero baselines: dropped below
            boots = t[picks].mean(axis=1) / b[picks].mean(axis=1) - 1.0
        low, high = np.quantile(boots[np.isfinite(boots)], [(1 - confidence) / 2, (1 + confidence) / 2])
    else:
        half, low, high = float("nan"), float("nan"), float("nan")
    return Summary(point, point - half, point + half, float(low), float(high), iqm(per_run[np.isfinite(per_run)]), n)


def compare_arms(target: np.ndarray, baseline: np.ndarray, *, threshold_fraction: float = 0.9,
                 window: int = 5, paired: bool = True) -> dict[str, Any]:
    """Every metric of the module docstring for target vs baseline (runs, episodes).

    ``paired``: run i of the two arms shares its seed (a target and its
    baseline); an arm of another seed stream (a ``compare`` arm) is not.
    """
    target = np.asarray(target, dtype=np.float64)
    baseline = np.asarray(baseline, dtype=np.float64)
    tail = _tail(baseline.shape[1])
    threshold = threshold_fraction * float(baseline[:, -tail:].mean())
    area_t, area_b = target.sum(axis=1), baseline.sum(axis=1)
    values_t = run_values(target, threshold, window)
    values_b = run_values(baseline, threshold, window)
    paired = paired and len(area_t) == len(area_b)
    return {
        "threshold": threshold,
        "window": window,
        "target": {k: v.as_dict() for k, v in arm_metrics(target, threshold, window).items()},
        "baseline": {k: v.as_dict() for k, v in arm_metrics(baseline, threshold, window).items()},
        "transfer_ratio": transfer_ratio(area_t, area_b).as_dict(),
        "probability_of_improvement": probability_of_improvement(area_t, area_b).as_dict(),
        "difference": {k: difference(values_t[k], values_b[k], paired=paired).as_dict() for k in METRIC_NAMES},
    }


@dataclass(frozen=True)
class Difference:
    """A minus B of one metric: the mean difference with a t and a percentile bootstrap 95% interval.

    ``paired``: the runs were matched one to one (the interval is that of the
    per-pair differences), else the two samples are independent (Welch's t
    interval; a two-sample bootstrap).
    """

    mean: float
    ci_low: float
    ci_high: float
    boot_low: float
    boot_high: float
    n_a: int
    n_b: int
    paired: bool

    def as_dict(self) -> dict[str, float | int | bool]:
        return asdict(self)


def _welch(a: np.ndarray, b: np.ndarray) -> tuple[float, float]:
    """The standard error of mean(a) - mean(b) and Welch-Satterthwaite's degrees of freedom."""
    va, vb = a.var(ddof=1) / len(a), b.var(ddof=1) / len(b)
    se = float(np.sqrt(va + vb))
    if se == 0:
        return 0.0, float(len(a) + len(b) - 2)
    df = (va + vb) ** 2 / (va ** 2 / (len(a) - 1) + vb ** 2 / (len(b) - 1))
    return se, float(df)


def _spread(a: np.ndarray, b: np.ndarray, paired: bool) -> tuple[float, float, float]:
    """The difference of means, its standard error and degrees of freedom."""
    if paired:
        d = a - b
        return float(d.mean()), float(d.std(ddof=1) / np.sqrt(len(d))), float(len(d) - 1)
    se, df = _welch(a, b)
    return float(a.mean() - b.mean()), se, df


def difference(a: np.ndarray, b: np.ndarray, *, paired: bool, confidence: float = 0.95, resamples: int = 2000,
               seed: int = 0) -> Difference:
    """mean(a) - mean(b) with a t and a bootstrap interval, paired run by run or not.

    Paired: the t interval of the differences ``a_i - b_i`` (n - 1 degrees of
    freedom) and a bootstrap resampling the pairs. Unpaired: Welch's t
    interval and a two-sample bootstrap (each sample resampled on its own).
    The bootstrap is seeded: the same input gives the same interval.

    Examples
    --------
    >>> d = difference(np.array([3.0, 5.0, 4.0]), np.array([1.0, 2.0, 3.0]), paired=True)
    >>> round(d.mean, 3), round(d.ci_low, 3), round(d.ci_high, 3)
    (2.0, -0.484, 4.484)
    """
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    if paired and len(a) != len(b):
        raise ValueError(f"paired samples must have one value each: {len(a)} and {len(b)}")
    nan = float("nan")
    if min(len(a), len(b)) < 2:
        mean = float(a.mean() - b.mean()) if len(a) and len(b) else nan
        return Difference(mean, nan, nan, nan, nan, len(a), len(b), paired)
    mean, se, df = _spread(a, b, paired)
    half = float(stats.t.ppf(0.5 + confidence / 2, df) * se)
    rng = np.random.default_rng(seed)
    if paired:
        d = a - b
        boots = d[rng.integers(0, len(d), size=(resamples, len(d)))].mean(axis=1)
    else:
        boots = (a[rng.integers(0, len(a), size=(resamples, len(a)))].mean(axis=1)
                 - b[rng.integers(0, len(b), size=(resamples, len(b)))].mean(axis=1))
    low, high = np.quantile(boots, [(1 - confidence) / 2, (1 + confidence) / 2])
    return Difference(mean, mean - half, mean + half, float(low), float(high), len(a), len(b), paired)


@dataclass(frozen=True)
class Equivalence:
    """Two one-sided t tests (TOST) of ``|mean(a) - mean(b)| < delta`` at level ``alpha``.

    ``p_value`` is the larger of the two one-sided p values; ``equivalent``
    when it is below ``alpha``, which is when the (1 - 2 alpha) t interval
    ``[low, high]`` lies inside ``(-delta, delta)``.
    """

    delta: float
    alpha: float
    p_value: float
    low: float
    high: float
    equivalent: bool

    def as_dict(self) -> dict[str, float | bool]:
        return asdict(self)


def equivalence(a: np.ndarray, b: np.ndarray, delta: float, *, paired: bool, alpha: float = 0.05) -> Equivalence:
    """TOST for ``-delta < mean(a) - mean(b) < delta`` (paired t, or Welch's t unpaired).

    Examples
    --------
    >>> e = equivalence(np.array([10.0, 11, 12, 13]), np.array([10.5, 10.5, 12.5, 12.5]), 2.0, paired=True)
    >>> e.equivalent, round(e.p_value, 4)
    (True, 0.0031)
    """
    if not delta > 0:
        raise ValueError(f"the equivalence bound must be positive, not {delta}")
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    nan = float("nan")
    if min(len(a), len(b)) < 2:
        return Equivalence(delta, alpha, nan, nan, nan, False)
    mean, se, df = _spread(a, b, paired)
    if se == 0:
        inside = abs(mean) < delta
        return Equivalence(delta, alpha, 0.0 if inside else 1.0, mean, mean, inside)
    p_lower = float(stats.t.sf((mean + delta) / se, df))  # H0: difference <= -delta
    p_upper = float(stats.t.cdf((mean - delta) / se, df))  # H0: difference >= +delta
    half = float(stats.t.ppf(1 - alpha, df) * se)
    p = max(p_lower, p_upper)
    return Equivalence(delta, alpha, p, mean - half, mean + half, p < alpha)


def probability_of_improvement(a: np.ndarray, b: np.ndarray, *, confidence: float = 0.95, resamples: int = 2000,
                               seed: int = 0) -> Summary:
    """P(a run of A beats a run of B), ties half, with a two-sample (stratified) bootstrap interval.

    The point is the Mann-Whitney statistic U / (n_a n_b) (rliable's
    ``probability_of_improvement``); the interval resamples A's runs and
    B's runs independently (rliable's ``StratifiedIndependentBootstrap``,
    percentile, seeded). Both interval fields hold it; ``iqm`` holds the point.

    Examples
    --------
    >>> p = probability_of_improvement(np.array([5.0, 1.0]), np.array([3.0, 1.0]))
    >>> p.mean
    0.625
    """
    from rliable import metrics as rly_metrics

    x = np.asarray(a, dtype=np.float64)[:, None]
    y = np.asarray(b, dtype=np.float64)[:, None]
    point = float(rly_metrics.probability_of_improvement(x, y))
    if min(len(x), len(y)) < 2:
        nan = float("nan")
        return Summary(point, nan, nan, nan, nan, point, min(len(x), len(y)))
    _, intervals = _rliable_intervals([x, y], lambda s, t: np.array([rly_metrics.probability_of_improvement(s, t)]),
                                      confidence, resamples, seed)
    low, high = float(intervals["x"][0, 0]), float(intervals["x"][1, 0])
    return Summary(point, low, high, low, high, point, min(len(x), len(y)))
