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
  al. 2021); its intervals are clipped to [0, 1].

Each is summarised by the mean with a t-based 95% interval (ddof=1), a
percentile bootstrap 95% interval (seeded, so reproducible), and the
interquartile mean (IQM, rliable).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from scipy import stats

__all__ = ["Summary", "summarise", "iqm", "arm_metrics", "run_values", "compare_arms", "moving_average", "time_to_threshold",
           "transfer_ratio"]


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
    """Interquartile mean: the mean of the middle 50% (25% trimmed each side).

    Examples
    --------
    >>> iqm(np.array([1.0, 2, 3, 4, 100, -100, 5, 6]))
    3.5
    """
    x = np.sort(np.asarray(values, dtype=np.float64))
    n = len(x)
    if n == 0:
        return float("nan")
    cut = int(np.floor(n * 0.25))
    middle = x[cut:n - cut] if n - 2 * cut > 0 else x
    return float(middle.mean())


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
        boots = t[picks].mean(axis=1) / b[picks].mean(axis=1) - 1.0
        low, high = np.quantile(boots[np.isfinite(boots)], [(1 - confidence) / 2, (1 + confidence) / 2])
    else:
        half, low, high = float("nan"), float("nan"), float("nan")
    return Summary(point, point - half, point + half, float(low), float(high), iqm(per_run[np.isfinite(per_run)]), n)


def _clipped(summary: Summary) -> Summary:
    """A probability's intervals, clipped to [0, 1]."""
    return Summary(summary.mean, max(summary.ci_low, 0.0), min(summary.ci_high, 1.0),
                   max(summary.boot_low, 0.0), min(summary.boot_high, 1.0), summary.iqm, summary.n)


def compare_arms(target: np.ndarray, baseline: np.ndarray, *, threshold_fraction: float = 0.9,
                 window: int = 5) -> dict[str, Any]:
    """Every metric of the module docstring for target vs baseline (runs, episodes)."""
    target = np.asarray(target, dtype=np.float64)
    baseline = np.asarray(baseline, dtype=np.float64)
    tail = _tail(baseline.shape[1])
    threshold = threshold_fraction * float(baseline[:, -tail:].mean())
    area_t, area_b = target.sum(axis=1), baseline.sum(axis=1)
    wins = (area_t[:, None] > area_b[None, :]).astype(float) + 0.5 * (area_t[:, None] == area_b[None, :])
    per_target_run = wins.mean(axis=1)  # each target run's probability of beating a baseline run
    return {
        "threshold": threshold,
        "window": window,
        "target": {k: v.as_dict() for k, v in arm_metrics(target, threshold, window).items()},
        "baseline": {k: v.as_dict() for k, v in arm_metrics(baseline, threshold, window).items()},
        "transfer_ratio": transfer_ratio(area_t, area_b).as_dict(),
        "probability_of_improvement": _clipped(summarise(per_target_run)).as_dict(),
    }
