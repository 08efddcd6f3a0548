"""semiotics.learning.experiment: outputs, seeds, sources, interrupt and resume."""

import json

import numpy as np
import pytest

from semiotics import ConfigurationError, load
from semiotics.cli import main
from semiotics.learning.experiment import ExperimentInterrupted, run_experiment
from semiotics.learning.plots import read_curves_csv
from semiotics.learning.tables import load_table, save_result
from semiotics.logic.inference import evaluate
from semiotics.network.mapping import build_mapping
from tests.conftest import PAPER, ROOT, train_agent

SMALL = {"runs": 6, "steps": 3000, "episode": 500}


@pytest.fixture(scope="module")
def model():
    return load(PAPER)


def test_outputs_are_written_and_consistent(model, tmp_path):
    result = run_experiment(model, "fig4", out=tmp_path, save_tables=True, **SMALL)
    d = tmp_path / "fig4"
    assert sorted(p.name for p in d.iterdir() if p.name != ".lock") == ["config.json", "curves.csv", "curves.png", "metrics.json", "runs", "tables"]
    arms, curves = read_curves_csv(d / "curves.csv")
    assert arms == ("source", "target", "baseline") == result.arms
    assert np.array_equal(curves, result.curves)
    assert curves.shape == (3, 6, 6)
    metrics = json.loads((d / "metrics.json").read_text())
    tvb = metrics["target_vs_baseline"]
    assert tvb["target"]["jumpstart"]["mean"] == pytest.approx(curves[1, :, 0].mean())
    assert set(tvb) >= {"transfer_ratio", "probability_of_improvement", "threshold"}
    config = json.loads((d / "config.json").read_text())
    assert config["experiment"]["runs"] == 6 and len(config["file_sha256"]) == 64
    assert config["seeds"]["target_and_baseline"] == [4, 1]
    table = load_table(d / "tables" / "target.npz")
    assert table.q.shape == (6, 1, 3, 3, 3, 3, 5) and table.counts.sum() == 6 * 3000


def test_target_starts_from_the_baselines_initial_table_with_transferred_values(model):
    from semiotics.learning.train import initial_tables
    from semiotics.learning.transfer import transfer
    from semiotics.worlds.rng import phase_seed, run_seeds

    result = run_experiment(model, "fig4", save_tables=True, **SMALL)
    q_target, counts_target = result.tables["target"]
    q_base, counts_base = result.tables["baseline"]
    q_source, counts_source = result.tables["source"]
    init = initial_tables(model.learner("greedy"), 81, 5, run_seeds(phase_seed(4, 1), 6)).reshape(q_base.shape)
    mapping = build_mapping(evaluate(model), "typeA", "typeB")
    for i in range(6):
        start = transfer(q_source[i], counts_source[i], mapping, "average", init[i])
        assert not np.array_equal(start, init[i])  # the transfer wrote something
        assert np.array_equal(q_base[i][counts_base[i] == 0], init[i][counts_base[i] == 0])
        assert np.array_equal(q_target[i][counts_target[i] == 0], start[counts_target[i] == 0])


def test_same_seed_same_results_and_jobs_do_not_matter(model):
    a = run_experiment(model, "fig4", jobs=1, **SMALL)
    b = run_experiment(model, "fig4", jobs=2, **SMALL)
    assert np.array_equal(a.curves, b.curves)
    c = run_experiment(model, "fig4", jobs=1, **{**SMALL, "seed": 5})
    assert not np.array_equal(a.curves, c.curves)


def test_interrupted_run_keeps_completed_runs_and_resume_is_identical(model, tmp_path):
    full = run_experiment(model, "fig4", out=tmp_path / "full", batch=2, **SMALL)
    calls = []

    def interrupt_after_first_batch(done, total):
        calls.append(done)
        if done >= 2:
            raise KeyboardInterrupt

    with pytest.raises(ExperimentInterrupted) as info:
        run_experiment(model, "fig4", out=tmp_path / "part", batch=2, progress=interrupt_after_first_batch, **SMALL)
    assert info.value.done == 2 and "--resume" in info.value.render()
    kept = sorted(p.name for p in (tmp_path / "part" / "fig4" / "runs").glob("run_*.npz"))
    assert kept == ["run_00000.npz", "run_00001.npz"]
    assert not (tmp_path / "part" / "fig4" / "curves.csv").exists()
    resumed = run_experiment(model, "fig4", out=tmp_path / "part", batch=2, resume=True, **SMALL)
    assert np.array_equal(resumed.curves, full.curves)
    assert (tmp_path / "part" / "fig4" / "curves.csv").read_text() == (tmp_path / "full" / "fig4" / "curves.csv").read_text()


def test_resume_refuses_runs_made_with_other_settings(model, tmp_path):
    run_experiment(model, "fig4", out=tmp_path, **SMALL)
    with pytest.raises(ConfigurationError, match="other settings"):
        run_experiment(model, "fig4", out=tmp_path, resume=True, **{**SMALL, "steps": 2000})


@pytest.mark.parametrize("sources, source_runs", [("shared", 1), ("aggregate 3", 3)])
def test_shared_and_aggregate_sources(sources, source_runs, tmp_path):
    text = PAPER.read_text() + f"\nexperiment e {{ world paper; source typeA with greedy; target typeB with greedy; sources {sources} }}\n"
    m = load(text)
    result = run_experiment(m, "e", **SMALL)
    assert result.arm("source").shape == (source_runs, 6)
    assert result.arm("target").shape == (6, 6)
    again = run_experiment(m, "e", **SMALL)
    assert np.array_equal(result.curves, again.curves, equal_nan=True)


def test_source_from_a_saved_table(model, tmp_path):
    table = tmp_path / "a.npz"
    save_result(table, train_agent(model, "typeA", "greedy", "paper", steps=5000, runs=1, seed=2), run=0)
    text = PAPER.read_text() + f'\nexperiment e {{ world paper; source typeA with greedy from "{table}"; target typeB with greedy }}\n'
    result = run_experiment(load(text), "e", **SMALL)
    assert result.arms == ("target", "baseline")


def test_compare_arm(model):
    text = PAPER.read_text() + "\nexperiment e { world paper; source typeA with greedy; target typeB with greedy; compare xy with greedy }\n"
    result = run_experiment(load(text), "e", **SMALL)
    assert result.arms == ("source", "target", "baseline", "xy_greedy")
    assert "xy_greedy_vs_baseline" in result.metrics


def test_overrides_are_checked(model):
    with pytest.raises(ConfigurationError, match="runs must be positive"):
        run_experiment(model, "fig4", runs=0)
    with pytest.raises(ConfigurationError, match="cannot override"):
        run_experiment(model, "fig4", world="other")


def test_cli_run_plot_and_transfer(tmp_path, capsys):
    code = main(["run", str(PAPER), "--experiment", "fig4", "--out", str(tmp_path), "--runs", "3", "--steps", "2000",
                 "--save-tables"])
    out, err = capsys.readouterr()
    assert code == 0, err
    assert out.splitlines()[0].split()[0] == "experiment" and "fig4" in out
    assert main(["plot", str(tmp_path / "fig4"), "-o", str(tmp_path / "again.png")]) == 0
    assert (tmp_path / "again.png").read_bytes()[:4] == b"\x89PNG"
    assert main(["plot", str(tmp_path / "fig4"), str(tmp_path / "fig4"), "-o", str(tmp_path / "both.png")]) == 0
    source = tmp_path / "fig4" / "tables" / "source.npz"
    assert main(["transfer", str(PAPER), "--source", "typeA", "--target", "typeB", "--table", str(source),
                 "--method", "weighted", "-o", str(tmp_path / "b.npz")]) == 0
    assert load_table(tmp_path / "b.npz").q.shape == (3, 1, 3, 3, 3, 3, 5)
    capsys.readouterr()
    assert main(["run", str(PAPER), "--experiment", "fig9"]) == 1
    assert "unknown experiment 'fig9'" in capsys.readouterr().err


def test_bad_curves_file_is_a_positioned_error(tmp_path, capsys):
    d = tmp_path / "x"
    d.mkdir()
    (d / "curves.csv").write_text("arm,run,episode,food\ntarget,0,1,5\ntarget,zero,2,3\n")
    assert main(["plot", str(d)]) == 1
    assert capsys.readouterr().err.startswith(f"{d / 'curves.csv'}:3:1: error: bad row")


def test_packaged_paper_file_is_the_example():
    assert (ROOT / "semiotics" / "data" / "paper.sign").read_bytes() == PAPER.read_bytes()


def test_probability_of_improvement_intervals_stay_within_0_and_1():
    from semiotics.learning.metrics import compare_arms

    rng = np.random.default_rng(0)
    result = compare_arms(rng.integers(0, 50, (3, 20)), rng.integers(0, 50, (3, 20)))
    p = result["probability_of_improvement"]
    assert 0.0 <= p["ci_low"] <= p["mean"] <= p["ci_high"] <= 1.0
