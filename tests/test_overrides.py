"""semiotics.model.overrides: settings from the command line, validated as in the file."""

import json

import numpy as np
import pytest

from semiotics import load
from semiotics.cli import main
from semiotics.errors import ConfigurationError, SemioticsError, SignReferenceError, SignSyntaxError
from semiotics.learning.experiment import run_experiment
from semiotics.model.overrides import apply_overrides, parse_override
from tests.conftest import PAPER

SMALL = {"runs": 3, "steps": 3000, "episode": 500}


def test_override_gives_a_new_model_and_leaves_the_old_one(paper_model):
    new = apply_overrides(paper_model, {"learner.greedy.alpha": 0.3, "world.paper.food": 50,
                                        "experiment.fig4.transfer": "weighted", "world.paper.size": "20 x 12",
                                        "learner.boltz.init": "constant(0.5)"})
    assert new.learner("greedy").alpha == 0.3 and paper_model.learner("greedy").alpha == 0.1
    assert (new.world("paper").food, new.world("paper").width, new.world("paper").height) == (50, 20, 12)
    assert new.experiment("fig4").transfer == "weighted" and new.learner("boltz").init.kind == "constant"
    assert new.learner("boltz") != paper_model.learner("boltz")
    assert new.files == paper_model.files and new.signs == paper_model.signs


@pytest.mark.parametrize("override, line", [
    ("learner.greedy.alpha=0.3", "learner greedy { policy argmax; epsilon 0.05; alpha 0.3; gamma 0.9; init uniform(0, 1) }"),
    ("learner.greedy.init=zeros", "learner greedy { policy argmax; epsilon 0.05; alpha 0.1; gamma 0.9; init zeros }"),
    ("learner.greedy.update=sarsa", "learner greedy { policy argmax; epsilon 0.05; alpha 0.1; gamma 0.9; init uniform(0, 1); update sarsa }"),
])
def test_an_override_equals_the_edited_file(paper_model, override, line, tmp_path):
    text = PAPER.read_text()
    original = "learner greedy { policy argmax; epsilon 0.05; alpha 0.1; gamma 0.9; init uniform(0, 1) }"
    assert original in text
    edited = tmp_path / "paper.sign"
    edited.write_text(text.replace(original, line))
    assert apply_overrides(paper_model, [override]) == load(edited)


def test_experiment_settings_equal_the_edited_file(paper_model, tmp_path):
    text = PAPER.read_text().replace("    transfer average\n    steps 300000\n    runs 30\n    episode 1000\n    seed 4\n",
                                     "    transfer weighted\n    steps 300000\n    runs 30\n    episode 1000\n    seed 4\n"
                                     "    sources aggregate 3\n    source_steps 5000\n", 1)
    edited = tmp_path / "paper.sign"
    edited.write_text(text)
    new = apply_overrides(paper_model, ["experiment.fig4.transfer=weighted", "experiment.fig4.sources=aggregate 3",
                                        "experiment.fig4.source_steps=5000"])
    assert new == load(edited)
    assert new.experiment("fig4").source_budget == 5000 and paper_model.experiment("fig4").source_budget == 300000


GOLDEN = [
    ("learner.greedy.alfa=0.3", ConfigurationError,
     "--set learner.greedy.alfa=0.3: error: unknown setting 'alfa' of learner 'greedy' (did you mean 'alpha'?)\n"
     "    --set learner.greedy.alfa=0.3\n"
     "                         ^"),
    ("learner.greedy.alpha=2", ConfigurationError,
     "--set learner.greedy.alpha=2: error: 'alpha' must be in [0, 1], not 2\n"
     "    --set learner.greedy.alpha=2\n"
     "                               ^"),
    ("learner.greedy.alpha=abc", ConfigurationError,
     "--set learner.greedy.alpha=abc: error: 'alpha' takes a number, not abc\n"
     "    --set learner.greedy.alpha=abc\n"
     "                               ^"),
    ("world.papr.food=3", SignReferenceError,
     "--set world.papr.food=3: error: unknown world 'papr' (did you mean 'paper'?)\n"
     "    --set world.papr.food=3\n"
     "                ^"),
    ("lerner.greedy.alpha=1", ConfigurationError,
     "--set lerner.greedy.alpha=1: error: unknown block kind 'lerner' (did you mean 'learner'?)\n"
     "    --set lerner.greedy.alpha=1\n"
     "          ^\n"
     "an override changes a world, learner or experiment block"),
    ("world.paper.food=5000", ConfigurationError,
     "--set world.paper.food=5000: error: world 'paper' is too small for its food: 5000 items, but only 224 cells "
     "are free besides the agent's\n"
     "    --set world.paper.food=5000\n"
     "                           ^\n"
     "make the world larger or the food fewer"),
    ("experiment.fig4.world=nope", SignReferenceError,
     "--set experiment.fig4.world=nope: error: experiment 'fig4' names unknown world 'nope'\n"
     "    --set experiment.fig4.world=nope\n"
     "                                ^"),
    ("experiment.fig4.transfer=weigted", ConfigurationError,
     "--set experiment.fig4.transfer=weigted: error: 'transfer' must be one of average, weighted, rules, not 'weigted'\n"
     "    --set experiment.fig4.transfer=weigted\n"
     "                                   ^\n"
     "did you mean 'weighted'?"),
    ("learner.greedy.init=uniform(1, 0)", ConfigurationError,
     "--set learner.greedy.init=uniform(1, 0): error: 'uniform' needs LOW < HIGH, not uniform(1, 0)\n"
     "    --set learner.greedy.init=uniform(1, 0)\n"
     "                              ^"),
    ("learner.greedy.alpha=0.3; epsilon 1", ConfigurationError,
     "--set learner.greedy.alpha=0.3; epsilon 1: error: an override sets one setting (no ';' or braces in its value)\n"
     "    --set learner.greedy.alpha=0.3; epsilon 1\n"
     "                               ^"),
    ("learner.greedy", ConfigurationError,
     "--set learner.greedy: error: an override is KIND.NAME.SETTING=VALUE\n"
     "    --set learner.greedy\n"
     "                        ^"),
]


@pytest.mark.parametrize("override, kind, report", GOLDEN, ids=[g[0] for g in GOLDEN])
def test_bad_overrides_are_quoted_and_pointed_at(paper_model, override, kind, report):
    with pytest.raises(kind) as info:
        apply_overrides(paper_model, [override])
    assert info.value.render() == report


def test_a_syntax_error_in_a_value_points_into_the_override(paper_model):
    with pytest.raises(SignSyntaxError) as info:
        apply_overrides(paper_model, ["learner.greedy.alpha=("])
    assert info.value.render().splitlines()[:3] == [
        "--set learner.greedy.alpha=(: error: unexpected '('", "    --set learner.greedy.alpha=(",
        "                               ^"]


def test_overriding_one_setting_twice_is_an_error_but_compare_accumulates(paper_model):
    with pytest.raises(ConfigurationError, match="overridden twice"):
        apply_overrides(paper_model, ["learner.greedy.alpha=0.3", "learner.greedy.alpha=0.4"])
    new = apply_overrides(paper_model, ["experiment.fig4.compare=xy with greedy", "experiment.fig4.compare=typeB with boltz"])
    assert [str(arm) for arm in new.experiment("fig4").compare] == ["xy with greedy", "typeB with boltz"]


def test_python_values_become_block_text(paper_model):
    assert parse_override("world.paper.food=7").value == "7"
    with pytest.raises(ConfigurationError, match="number or text"):
        apply_overrides(paper_model, {"learner.greedy.alpha": True})
    with pytest.raises(ConfigurationError, match="takes an integer"):
        apply_overrides(paper_model, {"world.paper.food": 2.5})
    assert apply_overrides(paper_model, {"world.paper.food": np.int64(7)}).world("paper").food == 7


def test_run_experiment_takes_overrides_and_records_them(paper_model, tmp_path):
    result = run_experiment(paper_model, "fig4", out=tmp_path, overrides={"learner.greedy.alpha": 0.3}, **SMALL)
    config = json.loads((tmp_path / "fig4" / "config.json").read_text())
    assert config["overrides"] == {"learner.greedy.alpha": "0.3"}
    assert config["learners"]["greedy"]["alpha"] == 0.3
    same = run_experiment(apply_overrides(paper_model, ["learner.greedy.alpha=0.3"]), "fig4", **SMALL)
    plain = run_experiment(paper_model, "fig4", **SMALL)
    assert np.array_equal(result.curves, same.curves) and not np.array_equal(result.curves, plain.curves)


def test_cli_run_set_records_overrides_and_reports_bad_ones(capsys, tmp_path):
    code = main(["run", str(PAPER), "--experiment", "fig4", "--runs", "2", "--steps", "2000", "--episode", "500",
                 "--out", str(tmp_path), "-q", "--set", "learner.greedy.alpha=0.3", "--set", "world.paper.food=50"])
    assert code == 0
    config = json.loads((tmp_path / "fig4" / "config.json").read_text())
    assert config["overrides"] == {"learner.greedy.alpha": "0.3", "world.paper.food": "50"}
    assert config["world"]["food"] == 50
    code = main(["run", str(PAPER), "--out", str(tmp_path / "bad"), "--set", "learner.greedy.alfa=0.3"])
    err = capsys.readouterr().err
    assert code == 1 and err.startswith("--set learner.greedy.alfa=0.3: error: unknown setting 'alfa'")
    assert "Traceback" not in err and not (tmp_path / "bad").exists()


def test_every_error_is_a_semiotics_error(paper_model):
    for text in ["", "=", "a.b.c=", "learner..alpha=1", "learner.greedy.alpha=\n1", "experiment.fig4.runs=0"]:
        with pytest.raises(SemioticsError):
            apply_overrides(paper_model, [text])


def test_source_steps_must_be_whole_episodes(paper_model):
    with pytest.raises(ConfigurationError, match=r"source_steps \(1200\) is not a whole number of episodes"):
        run_experiment(paper_model, "fig4", overrides={"experiment.fig4.source_steps": 1200}, **SMALL)
    result = run_experiment(paper_model, "fig4", overrides={"experiment.fig4.source_steps": 1000}, **SMALL)
    assert result.arm("source").shape == (3, 2) and result.arm("target").shape == (3, 6)
