"""``run_experiment(..., save_transitions=True)`` and ``semiotics run --save-transitions``: every learning
arm's transitions beside the tables, checked on load, identical after a resume and with any --jobs."""

import re
import shutil

import numpy as np
import pytest

from semiotics import ConfigurationError, load
from semiotics.learning.experiments.run import ExperimentInterrupted, run_experiment
from semiotics.learning.transition_files import load_transitions
from semiotics.learning.transitions import COLUMNS
from tests.conftest import PAPER, ROOT

SMALL = {"runs": 4, "steps": 2000, "episode": 500}
TEAM = ROOT / "examples" / "team.sign"


@pytest.fixture(scope="module")
def model():
    return load(PAPER)


@pytest.fixture(scope="module")
def full(model, tmp_path_factory):
    out = tmp_path_factory.mktemp("full")
    result = run_experiment(model, "fig4", out=out, batch=2, save_tables=True, save_transitions=True, **SMALL)
    return result, out / "fig4"


def same(a, b):
    return a.runs == b.runs and all(np.array_equal(getattr(a, c), getattr(b, c)) for c in COLUMNS)


def test_every_learning_arm_is_saved_and_agrees_with_its_tables_and_curves(full):
    result, folder = full
    assert sorted(p.name for p in (folder / "transitions").iterdir()) == [
        "baseline.transitions.npz", "source.transitions.npz", "target.transitions.npz"]
    for arm in ("source", "target", "baseline"):
        saved = load_transitions(folder / "transitions" / f"{arm}.transitions.npz")
        assert same(saved, result.transitions[arm])
        assert saved.agent == ("typeA" if arm == "source" else "typeB") and saved.runs == SMALL["runs"]
        q, counts = result.tables[arm]
        curves = result.curves[result.arms.index(arm)]
        for k in range(saved.runs):
            taken, gathered = saved.of_run(k).rewards()
            # Each run's steps per (state, action) are its visit counts; its rewards, its food.
            assert np.array_equal(taken, counts[k].reshape(taken.shape))
            assert gathered.sum() == np.nansum(curves[k])
        assert saved.steps == SMALL["runs"] * SMALL["steps"]


def test_recording_changes_no_curve_or_table(model, full):
    plain = run_experiment(model, "fig4", batch=2, save_tables=True, **SMALL)
    assert np.array_equal(plain.curves, full[0].curves, equal_nan=True)
    for arm, (q, counts) in plain.tables.items():
        assert np.array_equal(q, full[0].tables[arm][0]) and np.array_equal(counts, full[0].tables[arm][1])
    assert plain.transitions == {}


def test_a_resumed_run_and_two_jobs_give_the_uninterrupted_transitions_bit_for_bit(model, full, tmp_path):
    def interrupt(done, total):
        if done >= 2:
            raise KeyboardInterrupt

    with pytest.raises(ExperimentInterrupted):
        run_experiment(model, "fig4", out=tmp_path, batch=2, progress=interrupt, save_transitions=True, **SMALL)
    assert not (tmp_path / "fig4" / "transitions").exists()
    resumed = run_experiment(model, "fig4", out=tmp_path, batch=2, resume=True, save_transitions=True, jobs=2,
                             **SMALL)
    for arm, recorded in full[0].transitions.items():
        assert same(resumed.transitions[arm], recorded)
        assert same(load_transitions(tmp_path / "fig4" / "transitions" / f"{arm}.transitions.npz"), recorded)


def test_resuming_runs_without_transitions_is_refused_with_its_cause(model, tmp_path):
    def interrupt(done, total):
        if done >= 2:
            raise KeyboardInterrupt

    with pytest.raises(ExperimentInterrupted):
        run_experiment(model, "fig4", out=tmp_path, batch=2, progress=interrupt, **SMALL)
    with pytest.raises(ConfigurationError, match="other settings"):
        run_experiment(model, "fig4", out=tmp_path, resume=True, save_transitions=True, **SMALL)


def _resigned(path, **changes):
    """Rewrite a run file with ``changes`` and a digest that matches them (a forged file: only the content
    checks can refuse it)."""
    from semiotics.learning.experiments.checkpoints import write_run

    with np.load(path) as archive:
        data = {k: archive[k] for k in archive.files if not k.startswith("meta_")}
        index, seed, key = int(archive["meta_run"]), int(archive["meta_seed"]), str(archive["meta_key"])
    data.update(changes)
    write_run(path, data, index, seed, key)


@pytest.mark.parametrize("damage, message", [
    (lambda rows: rows[:, :4], r"transitions_target has shape \(\d+, 4\), not \(any, 5\)"),
    (lambda rows: np.where(np.arange(5) == 0, 10**6, rows), "state holds values outside 0 .. 80"),
    (lambda rows: rows[::-1], "not sorted"),
    (lambda rows: np.where(np.arange(5) == 4, 0, rows), "count holds values below 1"),
    (lambda rows: rows.astype(np.float64), "holds float64, not int64"),
])
def test_a_run_files_bad_transitions_are_reported_and_computed_again(model, full, tmp_path, damage, message):
    shutil.copytree(full[1], tmp_path / "fig4")
    path = tmp_path / "fig4" / "runs" / "run_00001.npz"
    with np.load(path) as archive:
        rows = archive["transitions_target"]
    _resigned(path, transitions_target=damage(rows))
    warnings: list[str] = []
    result = run_experiment(model, "fig4", out=tmp_path, resume=True, warn=warnings.append, save_tables=True,
                            save_transitions=True, **SMALL)
    assert len(warnings) == 1 and "run_00001.npz" in warnings[0], warnings
    assert re.search(message, warnings[0]), warnings[0]
    assert same(result.transitions["target"], full[0].transitions["target"])


def test_a_shared_source_is_saved_once_with_its_runs(tmp_path):
    text = PAPER.read_text() + ("\nexperiment e { world paper; source typeA with greedy; target typeB with greedy; "
                                "sources aggregate 3 }\n")
    result = run_experiment(load(text), "e", out=tmp_path, save_transitions=True, **SMALL)
    source = load_transitions(tmp_path / "e" / "transitions" / "source.transitions.npz")
    assert source.runs == 3 and source.steps == 3 * SMALL["steps"] and same(source, result.transitions["source"])
    assert load_transitions(tmp_path / "e" / "transitions" / "target.transitions.npz").runs == SMALL["runs"]


def test_a_team_experiment_saves_one_file_per_member_the_same_with_two_jobs(tmp_path):
    team = load(TEAM)
    one = run_experiment(team, "share1000", out=tmp_path / "a", save_tables=True, save_transitions=True,
                         runs=3, steps=2000)
    two = run_experiment(team, "share1000", out=tmp_path / "b", save_transitions=True, jobs=2, batch=3,
                         runs=3, steps=2000)
    folder = tmp_path / "a" / "share1000" / "transitions"
    assert sorted(p.name for p in folder.iterdir()) == ["typea_0.transitions.npz", "typeb_0.transitions.npz"]
    for arm in ("typea_0", "typeb_0"):
        saved = load_transitions(folder / f"{arm}.transitions.npz")
        assert same(saved, one.transitions[arm]) and same(two.transitions[arm], saved)
        counts = one.tables[arm][1]
        for k in range(3):
            assert np.array_equal(saved.of_run(k).rewards()[0], counts[k].reshape(-1, counts.shape[-1]))


def test_the_command_saves_them_and_experience_reads_them(tmp_path, capsys):
    from semiotics.cli.main import main

    out = tmp_path / "out"
    assert main(["run", str(PAPER), "-e", "fig4", "--runs", "2", "--steps", "2000", "--save-transitions",
                 "-o", str(out), "-q"]) == 0
    saved = out / "fig4" / "transitions" / "target.transitions.npz"
    assert load_transitions(saved).steps == 4000
    facts = tmp_path / "facts.sign"
    assert main(["experience", str(PAPER), "--agent", "typeB", "--transitions", str(saved), "--run", "1",
                 "facts", "-o", str(facts)]) == 0
    assert "transition(typeB, " in facts.read_text()
    assert main(["run", str(PAPER), "-e", "fig4", "--replicate", "2", "--save-transitions", "-o", str(out)]) == 1
    assert "--save-transitions does not apply with --replicate" in capsys.readouterr().err


def test_a_link_where_the_transitions_go_is_refused_before_any_run(model, tmp_path):
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    (tmp_path / "out" / "fig4").mkdir(parents=True)
    (tmp_path / "out" / "fig4" / "transitions").symlink_to(elsewhere)
    calls = []
    with pytest.raises(ConfigurationError, match="symbolic link"):
        run_experiment(model, "fig4", out=tmp_path / "out", save_transitions=True,
                       progress=lambda done, total: calls.append(done), **SMALL)
    assert calls == [] and list(elsewhere.iterdir()) == []
