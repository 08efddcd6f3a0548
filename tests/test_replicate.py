"""semiotics.learning.replicate and ``run --replicate``: N master seeds, pooled run by run."""

import json

import numpy as np
import pytest

from semiotics.cli import main
from semiotics.errors import ConfigurationError
from semiotics.learning.compare import compare_runs, load_runs
from semiotics.learning.experiment import run_experiment
from semiotics.learning.replicate import replicate_seeds, run_replicates
from semiotics.model import load
from tests.conftest import PAPER

SMALL = {"runs": 3, "steps": 2000, "episode": 500}


def test_replicate_seeds_start_with_the_files_and_are_distinct():
    seeds = replicate_seeds(4, 5)
    assert seeds[0] == 4 and len(set(seeds)) == 5 and all(0 <= s < 2 ** 63 for s in seeds)
    assert replicate_seeds(4, 3) == seeds[:3]


def test_replicates_pool_run_by_run_and_replicate_0_is_the_single_experiment(tmp_path):
    model = load(PAPER)
    done = run_replicates(model, "fig4", tmp_path / "r", 3, **SMALL)
    single = run_experiment(model, "fig4", **SMALL)
    assert np.array_equal(done.results[0].arm("target"), single.arm("target"))
    pooled = load_runs(tmp_path / "r" / "fig4")
    assert pooled.runs == 9 and np.array_equal(pooled.curves, done.pooled("target"))
    assert compare_runs(pooled, load_runs(tmp_path / "r" / "fig4", "baseline")).paired
    metrics = json.loads((tmp_path / "r" / "fig4" / "metrics.json").read_text())
    assert [r["seed"] for r in metrics["replicates"]] == list(replicate_seeds(4, 3))
    assert metrics["target_vs_baseline"]["target"]["jumpstart"]["n"] == 9
    jump = done.pooled("target")[:, 0] - done.pooled("baseline")[:, 0]
    assert metrics["target_vs_baseline"]["difference"]["jumpstart"]["mean"] == pytest.approx(jump.mean())
    # every replicate differs from the others (other seeds)
    assert not np.array_equal(done.results[1].arm("target"), done.results[2].arm("target"))


def test_replicates_refuse_bad_counts_and_a_single_experiments_folder(tmp_path):
    model = load(PAPER)
    with pytest.raises(ConfigurationError, match="from 2 to"):
        run_replicates(model, "fig4", tmp_path, 1, **SMALL)
    run_experiment(model, "fig4", out=tmp_path, **SMALL)
    with pytest.raises(ConfigurationError, match="not replaced"):
        run_replicates(model, "fig4", tmp_path, 2, **SMALL)


def test_run_replicate_flag(tmp_path, capsys):
    argv = ["run", str(PAPER), "--experiment", "fig4", "--runs", "2", "--steps", "2000", "--episode", "500",
            "--out", str(tmp_path), "--replicate", "2"]
    assert main(argv) == 0
    text = capsys.readouterr().out
    assert "fig4 rep 0" in text and "fig4 rep 1" in text and "fig4 pooled" in text
    assert (tmp_path / "fig4" / "rep_1" / "fig4" / "curves.csv").is_file()
    with pytest.raises(SystemExit) as info:  # bad usage: status 2
        main([*argv[:-1], "1"])
    assert info.value.code == 2 and "argument --replicate: must be from 2 to 100, not 1" in capsys.readouterr().err
