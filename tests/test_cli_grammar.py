"""One command-line grammar: options anywhere after the command, its own usage on an error,
one spelling per shared option, the load options on every command that reads a .sign file."""

from __future__ import annotations

import argparse

import pytest

from semiotics.cli import COMMANDS, build_parser, main
from semiotics.cli.main import parse_arguments
from tests.conftest import ROOT

EXAMPLES = ROOT / "examples"
PAPER = str(EXAMPLES / "paper.sign")
MEANING = str(EXAMPLES / "meaning.sign")
TEAM = str(EXAMPLES / "team.sign")


def _subparsers() -> dict[str, argparse.ArgumentParser]:
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(sub.choices)


def _status(argv: list[str]) -> int:
    try:
        return main(argv)
    except SystemExit as exit_:
        return int(exit_.code or 0)


def test_the_load_options_follow_the_table_flag():
    parsers = _subparsers()
    for command in COMMANDS:
        options = {o for a in parsers[command.name]._actions for o in a.option_strings}
        has = {"--include-path", "--max-facts", "--max-seconds"} <= options
        assert has == command.reads_sign, command.name
        assert not has or not ({"--include-path", "--max-facts"} - options)
    reading = {c.name for c in COMMANDS if c.reads_sign}
    assert {"meaning", "experience", "sweep", "team", "run", "check", "query", "format", "signs"} <= reading
    assert {c.name for c in COMMANDS if not c.reads_sign} == {"plot", "report", "compare"}


#: One command line per command, options first and positionals last (the reverse of the usual order).
OPTIONS_FIRST = {
    "check": ["check", "--max-facts", "100000", "--include-path", str(EXAMPLES), PAPER],
    "graph": ["graph", "--format", "json", PAPER],
    "signs": ["signs", "--include-path", str(EXAMPLES), PAPER],
    "format": ["format", "--include-path", str(EXAMPLES), PAPER],
    "query": ["query", "--json", PAPER, "--include-path", str(EXAMPLES), "corresponds(typeB, ?t, typeA, ?s)"],
    "generates": ["generates", "--source", "typeA", "--target", "typeB", "--count", PAPER],
    "mapping": ["mapping", "--source", "typeA", "--target", "typeB", PAPER],
    "meaning": ["meaning", "--agent", "carefulB", "--world", "paper", "--json", MEANING],
    "render": ["render", "--world", "paper", "--steps", "2", PAPER],
    "run": ["run", "-e", "fig4", "--runs", "2", "--steps", "2000", "-q", "-o", "{W}/run", PAPER],
    "team": ["team", "--experiment", "pair", "--runs", "2", "--steps", "1000", "-q", "--out", "{W}/team", TEAM],
    "sweep": ["sweep", "-e", "fig4", "--grid", "learner.greedy.alpha=0.1", "--runs", "2", "-q",
              "--set", "experiment.fig4.steps=2000", "-o", "{W}/sweep", PAPER],
    "plot": ["plot", "-o", "{W}/p.png", "{W}/run/fig4"],
    "report": ["report", "--format", "text", "{W}/run/fig4"],
    "transfer": ["transfer", "--source", "typeA", "--target", "typeB", "--table", "{W}/t.npz",
                 "-o", "{W}/t2.npz", PAPER],
    "experience": ["experience", "--agent", "typeA", "--table", "{W}/a.npz", "--max-rules", "2", PAPER, "rules"],
    "dynamics": ["dynamics", "--agent", "typeB", "--json", PAPER],
    "plan": ["plan", "--agent", "xy", "--task", "collect:2", "--search", "astar", "--seed", "1", PAPER],
    "pddl": ["pddl", "--agent", "xy", "--task", "collect:2", "-o", "{W}/pddl", "--seed", "1", PAPER],
    "compare": ["compare", "--metric", "jumpstart", "--resamples", "100", "{W}/run/fig4", "{W}/run/fig4:baseline"],
}


@pytest.fixture(scope="module")
def tables(tmp_path_factory):
    """A folder with two saved typeA tables (random values, one visit per entry)."""
    import numpy as np

    from semiotics import load
    from semiotics.learning.tables import save_table
    from semiotics.logic.inference import evaluate
    from semiotics.worlds.sensing import build_observer

    w = tmp_path_factory.mktemp("grammar")
    model = load(PAPER)
    interpretation = evaluate(model)
    for agent, name in (("typeA", "t.npz"), ("typeA", "a.npz")):
        obs = build_observer(interpretation, agent, model.world("paper"))
        shape = (*obs.shape, len(obs.actions))
        q = np.random.default_rng(0).random(shape)
        save_table(w / name, q, np.ones(shape, np.int64), agent=agent, sensors=obs.sensors,
                   alphabets=tuple(a for _, a in obs.axes), actions=obs.actions.names)
    return w


def test_every_command_has_an_options_first_line():
    assert sorted(OPTIONS_FIRST) == sorted(c.name for c in COMMANDS)


@pytest.mark.parametrize("command", list(OPTIONS_FIRST))
def test_options_anywhere(command, tables, capsys):
    argv = [a.replace("{W}", str(tables)) for a in OPTIONS_FIRST[command]]
    if command in ("plot", "report", "compare"):  # they read a run's outputs
        assert _status([a.replace("{W}", str(tables)) for a in OPTIONS_FIRST["run"]]) == 0
    assert _status(argv) == 0, capsys.readouterr().err
    capsys.readouterr()


def test_the_issue_example_reads_its_atom_after_an_option():
    args = parse_arguments(["query", PAPER, "--include-path", str(EXAMPLES), "bump(?s, ?a)"])
    assert (args.file, args.atom, args.include_path) == (PAPER, "bump(?s, ?a)", [str(EXAMPLES)])


@pytest.mark.parametrize("command", [c.name for c in COMMANDS])
def test_an_unknown_argument_prints_the_commands_usage(command, capsys):
    assert _status([command, "--nothere"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"usage: semiotics {command} ")
    assert "unrecognized arguments: --nothere" in err or "required" in err


def test_an_unknown_command_prints_the_top_level_usage(capsys):
    assert _status(["nothere"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("usage: semiotics ") and "invalid choice: 'nothere'" in err


@pytest.mark.parametrize("command", ["run", "sweep", "team"])
def test_one_spelling_for_the_experiment_options(command):
    """``-e/--experiment`` and ``-o/--out`` are the same options in the three commands that run."""
    actions = {a.dest: tuple(a.option_strings) for a in _subparsers()[command]._actions}
    assert actions["experiment"] == ("-e", "--experiment") and actions["out"] == ("-o", "--out")
    assert actions["quiet"] == ("-q", "--quiet")


def test_a_range_error_is_bad_usage(capsys):
    assert _status(["render", PAPER, "--world", "paper", "--fps", "0", "-o", "x.gif"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("usage: semiotics render") and "argument --fps: must be positive, not 0" in err


def test_max_facts_applies_to_the_commands_that_evaluate(capsys, tmp_path):
    for argv in (["check", PAPER], ["query", PAPER], ["meaning", MEANING, "--agent", "carefulB"],
                 ["team", TEAM, "-e", "pair", "-o", str(tmp_path / "team")]):
        assert _status([*argv, "--max-facts", "1"]) == 1, argv
        err = capsys.readouterr().err  # the budget while evaluating, or the framework's joins sized before it
        assert "more than max_facts=1" in err or "raise the limit with --max-facts N" in err, err
    assert not (tmp_path / "team").exists()


def test_run_runs_the_team_experiments_of_a_file(tmp_path):
    assert _status(["run", TEAM, "-e", "pair", "--runs", "1", "--steps", "1000", "-o", str(tmp_path), "-q"]) == 0
    assert (tmp_path / "pair" / "curves.csv").read_text().startswith("arm,run,episode,food\n")
