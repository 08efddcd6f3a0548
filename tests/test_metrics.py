"""semiotics.learning.metrics: each definition on cases small enough to check by hand."""

import numpy as np
import pytest
from scipy import stats

from semiotics.learning.metrics import (
    arm_metrics,
    compare_arms,
    iqm,
    moving_average,
    summarise,
    time_to_threshold,
    transfer_ratio,
)


def test_t_interval_is_the_textbook_one():
    x = np.array([3.0, 5.0, 4.0, 8.0, 6.0])
    s = summarise(x)
    half = stats.t.ppf(0.975, 4) * x.std(ddof=1) / np.sqrt(5)
    assert s.mean == pytest.approx(5.2) and s.ci_low == pytest.approx(5.2 - half) and s.ci_high == pytest.approx(5.2 + half)
    assert s.boot_low <= s.mean <= s.boot_high and s.n == 5
    assert summarise(x) == summarise(x)  # the bootstrap is seeded


def test_iqm_trims_a_quarter_each_side():
    assert iqm(np.array([0.0, 1, 2, 3, 4, 5, 6, 100])) == pytest.approx(3.5)
    assert iqm(np.array([7.0])) == 7.0


def test_moving_average_and_time_to_threshold_by_hand():
    curve = np.array([[0.0, 2, 4, 6, 8]])
    assert moving_average(curve, 2).tolist() == [[0.0, 1.0, 3.0, 5.0, 7.0]]
    assert time_to_threshold(curve, 3.0, 2).tolist() == [3.0]  # episode 3 (1-based) reaches 3
    assert time_to_threshold(curve, 100.0, 2).tolist() == [6.0]  # never: episodes + 1


def test_arm_metrics_by_hand():
    curves = np.array([[1.0, 2, 3, 4, 5, 6, 7, 8, 9, 10], [3.0, 3, 3, 3, 3, 3, 3, 3, 3, 3]])
    m = arm_metrics(curves, threshold=3.0, window=1)
    assert m["jumpstart"].mean == 2.0  # first episodes 1 and 3
    assert m["asymptote"].mean == 6.5  # last 10%: 10 and 3
    assert m["total"].mean == (55 + 30) / 2
    assert m["time_to_threshold"].mean == 2.0  # episodes 3 and 1


def test_transfer_ratio_is_taken_on_the_mean_curves():
    target = np.array([30.0, 10.0])
    baseline = np.array([10.0, 30.0])
    r = transfer_ratio(target, baseline)
    assert r.mean == pytest.approx(0.0)  # equal mean areas, although per-run ratios are +2 and -2/3
    assert r.iqm == pytest.approx((2.0 - 2 / 3) / 2)
    assert transfer_ratio(np.array([12.0, 11, 13]), np.array([10.0, 10, 10])).mean == pytest.approx(0.2)


def test_probability_of_improvement_counts_ties_half():
    target = np.array([[5.0], [1.0]])
    baseline = np.array([[3.0], [1.0]])
    p = compare_arms(target, baseline)["probability_of_improvement"]
    # target 5 beats both (1.0); target 1 loses to 3 and ties 1 (0.25): mean 0.625
    assert p["mean"] == pytest.approx(0.625)
    assert 0.0 <= p["ci_low"] <= p["ci_high"] <= 1.0


def test_threshold_defaults_to_90_percent_of_the_baselines_asymptote():
    baseline = np.tile(np.arange(1.0, 11.0), (3, 1))
    result = compare_arms(baseline + 1, baseline)
    assert result["threshold"] == pytest.approx(0.9 * 10.0)
