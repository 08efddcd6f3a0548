"""semiotics.learning.compare and the statistics under it, against hand computations."""

import json

import numpy as np
import pytest
from scipy import stats

from semiotics.cli import main
from semiotics.errors import ConfigurationError, DataError
from semiotics.learning.compare import METRICS, RunSet, compare_runs, load_runs, pair_keys
from semiotics.learning.metrics import difference, equivalence, probability_of_improvement
from tests.conftest import PAPER


def test_paired_difference_is_the_t_interval_of_the_differences():
    a, b = np.array([3.0, 5.0, 4.0, 9.0]), np.array([1.0, 2.0, 3.0, 4.0])
    d = difference(a, b, paired=True)
    diffs = [2.0, 3.0, 1.0, 5.0]  # by hand: mean 2.75, sd sqrt(((-.75)^2 + .25^2 + 1.75^2 + 2.25^2) / 3)
    sd = np.sqrt((0.5625 + 0.0625 + 3.0625 + 5.0625) / 3)
    half = stats.t.ppf(0.975, 3) * sd / 2.0
    assert d.paired and d.mean == pytest.approx(2.75) and np.mean(diffs) == pytest.approx(2.75)
    assert (d.ci_low, d.ci_high) == pytest.approx((2.75 - half, 2.75 + half))
    # The bootstrap resamples the four pairs: with seed 0, by hand with the same generator.
    picks = np.random.default_rng(0).integers(0, 4, size=(2000, 4))
    boots = np.array(diffs)[picks].mean(axis=1)
    assert (d.boot_low, d.boot_high) == pytest.approx(tuple(np.quantile(boots, [0.025, 0.975])))


def test_unpaired_difference_is_welchs_interval():
    a, b = np.array([1.0, 2.0, 3.0, 4.0]), np.array([2.0, 4.0, 6.0])
    d = difference(a, b, paired=False)
    va, vb = (5 / 3) / 4, 4.0 / 3  # sample variances 5/3 and 4, over n
    se = np.sqrt(va + vb)
    df = (va + vb) ** 2 / (va ** 2 / 3 + vb ** 2 / 2)
    half = stats.t.ppf(0.975, df) * se
    assert not d.paired and d.mean == pytest.approx(-1.5)
    assert (d.ci_low, d.ci_high) == pytest.approx((-1.5 - half, -1.5 + half))
    ci = stats.ttest_ind(a, b, equal_var=False).confidence_interval()
    assert (d.ci_low, d.ci_high) == pytest.approx((ci.low, ci.high))
    assert d.boot_low < -1.5 < d.boot_high


def test_bootstrap_is_seeded_and_deterministic():
    rng = np.random.default_rng(3)
    a, b = rng.normal(size=20), rng.normal(size=20)
    for paired in (True, False):
        assert difference(a, b, paired=paired) == difference(a, b, paired=paired)
        assert difference(a, b, paired=paired, seed=1) != difference(a, b, paired=paired, seed=2)
    assert probability_of_improvement(a, b) == probability_of_improvement(a, b)


def test_paired_samples_must_have_equal_sizes():
    with pytest.raises(ValueError, match="one value each"):
        difference(np.ones(3), np.ones(4), paired=True)


def test_probability_of_improvement_by_hand_and_two_sample_interval_is_wider():
    p = probability_of_improvement(np.array([5.0, 1.0]), np.array([3.0, 1.0]))
    assert p.mean == pytest.approx(0.625)  # 5 beats 3 and 1; 1 loses to 3, ties 1: (1 + 1 + 0 + 0.5) / 4
    rng = np.random.default_rng(0)
    a, b = rng.normal(0.3, 1, 30), rng.normal(0, 1, 30)
    two = probability_of_improvement(a, b)
    # The interval that treats B as fixed: resample only A's per-run win rates.
    wins = (a[:, None] > b[None, :]).mean(axis=1)
    fixed = wins[np.random.default_rng(0).integers(0, 30, (2000, 30))].mean(axis=1)
    low, high = np.quantile(fixed, [0.025, 0.975])
    assert two.mean == pytest.approx(wins.mean())
    assert two.ci_high - two.ci_low > 1.2 * (high - low)
    assert 0 <= two.ci_low <= two.mean <= two.ci_high <= 1


def test_tost_by_hand():
    a, b = np.array([10.0, 11, 12, 13]), np.array([10.5, 10.5, 12.5, 12.5])
    # differences -0.5, 0.5, -0.5, 0.5: mean 0, sd sqrt(1/3), se sqrt(1/3)/2
    se = np.sqrt(1 / 3) / 2
    e = equivalence(a, b, 2.0, paired=True)
    assert e.p_value == pytest.approx(stats.t.sf(2.0 / se, 3)) and e.equivalent
    assert (e.low, e.high) == pytest.approx((-stats.t.ppf(0.95, 3) * se, stats.t.ppf(0.95, 3) * se))
    narrow = equivalence(a, b, 0.3, paired=True)
    assert not narrow.equivalent and narrow.p_value == pytest.approx(stats.t.sf(0.3 / se, 3))
    with pytest.raises(ValueError):
        equivalence(a, b, 0.0, paired=True)


def test_pair_keys_pairs_shared_keys_only():
    ia, ib = pair_keys(((1, 1, 0), (1, 1, 1), (2, 1, 0)), ((2, 1, 0), (1, 1, 0)))
    assert ia.tolist() == [0, 2] and ib.tolist() == [1, 0]
    assert pair_keys(((1, 1, 0),), ((1, 0, 0),)) is None
    assert pair_keys(None, ((1, 1, 0),)) is None


def _set(label, rows, seed=1, stream=1):
    curves = np.array(rows, dtype=float)
    return RunSet(label, curves, tuple((seed, stream, i) for i in range(len(curves))), "w")


def test_compare_runs_paired_and_unpaired_by_hand():
    a = _set("a", [[3, 4, 4, 4, 4, 4, 4, 4, 4, 8], [5, 6, 6, 6, 6, 6, 6, 6, 6, 6], [4, 4, 4, 4, 4, 4, 4, 4, 4, 4]])
    b = _set("b", [[1, 4, 4, 4, 4, 4, 4, 4, 4, 4], [2, 6, 6, 6, 6, 6, 6, 6, 6, 6], [3, 4, 4, 4, 4, 4, 4, 4, 4, 4]])
    c = compare_runs(a, b)
    assert c.paired and "3 pairs" in c.pairing
    jump = c.differences["jumpstart"]  # differences 2, 3, 1: mean 2, sd 1
    half = stats.t.ppf(0.975, 2) / np.sqrt(3)
    assert (jump.mean, jump.ci_low, jump.ci_high) == pytest.approx((2.0, 2 - half, 2 + half))
    assert c.differences["area"].mean == pytest.approx((6 + 3 + 1) / 3)  # areas 43-39, 59-56, 40-39 (+4 last)
    assert c.differences["asymptote"].mean == pytest.approx(4 / 3)  # last episode: 8-4, 0, 0
    u = compare_runs(a, b, paired=False)
    assert not u.paired and "unpaired (asked for)" in u.pairing
    ci = stats.ttest_ind([3, 5, 4], [1, 2, 3], equal_var=False).confidence_interval()
    assert (u.differences["jumpstart"].ci_low, u.differences["jumpstart"].ci_high) == pytest.approx((ci.low, ci.high))
    other = _set("o", b.curves.tolist(), seed=9)
    assert not compare_runs(a, other).paired and "share no seeds" in compare_runs(a, other).pairing
    with pytest.raises(ConfigurationError, match="share no seeds"):
        compare_runs(a, other, paired=True)
    assert sorted(c.differences) == sorted(METRICS)


def test_compare_runs_tost_and_threshold_direction():
    a = _set("a", [[5, 5, 5, 5, 5], [5, 5, 5, 5, 5]])
    b = _set("b", [[0, 0, 5, 5, 5], [0, 0, 0, 5, 5]])
    c = compare_runs(a, b, improvement="threshold", window=1, equivalence_bound=1.0, equivalence_metric="asymptote")
    assert c.improvement.mean == pytest.approx(1.0)  # A reaches 4.5 in episode 1, B in 3 and 4: A is better
    assert c.equivalence is not None and c.equivalence.equivalent  # asymptotes 5 and 5
    with pytest.raises(ConfigurationError, match="unknown metric"):
        compare_runs(a, b, improvement="speed")


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    out = tmp_path_factory.mktemp("compare")
    assert main(["run", str(PAPER), "--experiment", "fig4", "--runs", "3", "--steps", "2000", "--episode", "500",
                 "--out", str(out), "-q"]) == 0
    return out


def test_folders_pair_target_with_baseline_and_not_with_the_source(runs):
    target, baseline, source = (load_runs(runs / "fig4", arm) for arm in ("target", "baseline", "source"))
    assert target.keys == baseline.keys and target.keys[0] == (4, 1, 0)
    assert compare_runs(target, baseline).paired and not compare_runs(target, source).paired
    metrics = json.loads((runs / "fig4" / "metrics.json").read_text())
    assert metrics["pairing"]["paired"] == [["target", "baseline"]]
    assert metrics["pairing"]["arms"]["source"]["stream"] == 0
    # report's metrics.json and compare give one paired difference (one implementation)
    from_json = metrics["target_vs_baseline"]["difference"]["jumpstart"]
    assert from_json["mean"] == pytest.approx(compare_runs(target, baseline).differences["jumpstart"].mean)
    assert from_json["ci_low"] == pytest.approx(compare_runs(target, baseline).differences["jumpstart"].ci_low)


def test_linked_and_missing_folders_are_refused(runs, tmp_path):
    link = tmp_path / "link"
    link.symlink_to(runs / "fig4")
    with pytest.raises(DataError, match="symbolic link"):
        load_runs(link)
    with pytest.raises(DataError, match="not found"):
        load_runs(tmp_path)
    (tmp_path / "e").mkdir()
    (tmp_path / "e" / "curves.csv").write_text((runs / "fig4" / "curves.csv").read_text())
    (tmp_path / "e" / "config.json").write_text("{}")
    with pytest.raises(DataError, match="not the config.json of an experiment"):
        load_runs(tmp_path / "e")


def test_cli_prints_the_pairing_and_the_method(runs, capsys):
    assert main(["compare", str(runs / "fig4"), f"{runs / 'fig4'}:baseline", "--equivalence", "1000"]) == 0
    text = capsys.readouterr().out
    assert "paired by seed: 3 pairs" in text and "95% paired t" in text and "95% bootstrap of pairs" in text
    assert "two-sample stratified bootstrap" in text and "TOST on area, bound +/-1000" in text
    assert main(["compare", str(runs / "fig4"), f"{runs / 'fig4'}:source"]) == 0
    text = capsys.readouterr().out
    assert "unpaired (they share no seeds)" in text and "95% Welch t" in text
    with pytest.raises(SystemExit) as info:  # bad usage: status 2
        main(["compare", str(runs / "fig4"), str(runs / "fig4"), "--resamples", "5"])
    assert info.value.code == 2 and "argument --resamples: must be from 100 to 100000, not 5" in capsys.readouterr().err


def test_the_bootstrap_leaves_numpys_global_generator_alone():
    np.random.seed(123)
    expected = np.random.random()
    np.random.seed(123)
    probability_of_improvement(np.arange(5.0), np.arange(5.0) + 1)
    assert np.random.random() == expected


def test_a_compare_arm_is_not_paired_with_the_baseline(tmp_path):
    from semiotics.learning.experiment import run_experiment
    from semiotics.model import load
    from tests.conftest import ROOT

    model = load(ROOT / "examples" / "king.sign")
    name = next((e.name for e in model.experiments if e.compare), None)
    if name is None:
        pytest.skip("no experiment with a compare arm in king.sign")
    result = run_experiment(model, name, runs=2, steps=2000, episode=500)
    extra = [k for k in result.metrics if k.endswith("_vs_baseline") and k != "target_vs_baseline"]
    assert extra and all(result.metrics[k]["difference"]["jumpstart"]["paired"] is False for k in extra)
    assert result.metrics["target_vs_baseline"]["difference"]["jumpstart"]["paired"] is True


def test_report_prints_the_paired_differences_and_names_its_methods(runs, capsys):
    assert main(["report", str(runs / "fig4"), "--format", "text"]) == 0
    text = capsys.readouterr().out
    assert "target - baseline (paired by seed)" in text and "two-sample stratified bootstrap" in text
    metrics = json.loads((runs / "fig4" / "metrics.json").read_text())
    d = metrics["target_vs_baseline"]["difference"]["jumpstart"]
    assert f"{d['mean']:+.1f} [{d['ci_low']:+.1f}, {d['ci_high']:+.1f}]" in text
