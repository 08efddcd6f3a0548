"""``semiotics pddl`` and ``semiotics plan`` (no planner needed): what the files hold, how
the output folder is treated, and what ``--explain`` shows."""

from __future__ import annotations

import json
import os
import re

import pytest

from semiotics import load
from semiotics.cli import main
from semiotics.logic import evaluate
from semiotics.model.specs import WorldSpec
from semiotics.network.dynamics import agent_dynamics
from semiotics.network.pddl import domain_text, plan_text, problem_text
from semiotics.network.search import search, transition_graph
from semiotics.worlds.tasks import world_task
from tests.conftest import PAPER

XY = ("pddl", str(PAPER), "--agent", "xy", "--task", "collect:2", "--seed", "3")


def _run(argv, capsys):
    try:
        status = main(list(argv))
    except SystemExit as exit_:
        status = int(exit_.code or 0)
    out, err = capsys.readouterr()
    assert "Traceback" not in err
    return status, out, err


def test_the_files_state_the_graph():
    dynamics = agent_dynamics(evaluate(load(PAPER), provenance=False), "xy", WorldSpec("w", 4, 3, food=3))
    graph = transition_graph(dynamics)
    task = world_task(dynamics, "collect:3", 5)
    domain, problem = domain_text(graph, "paper.sign"), problem_text(graph, task, "collect")
    assert domain.count("(:action ") == len(dynamics.actions)
    assert "(:requirements :strips :typing)" in domain
    facts = re.findall(r"^    \(next-(\w+) (\S+) (\S+)\)$", problem, flags=re.M)
    assert len(facts) == graph.n_edges
    for name, source, target in facts[:10]:
        assert name in dynamics.actions.names and source != target
    assert problem.count(" - state") == dynamics.n_states
    goal = re.search(r"\(:goal \(and (.*)\)\)", problem)
    assert goal is not None and goal.group(1).count("(visited ") == 3
    plan = search(graph, task)
    lines = plan_text(graph, plan)
    assert len(lines) == plan.length
    for line in lines:  # every step of the plan is a transition fact of the problem
        assert f"(next-{line[1:-1].split()[0]} {' '.join(line[1:-1].split()[1:])})" in problem


def test_an_agent_space_state_carries_its_readings():
    dynamics = agent_dynamics(evaluate(load(PAPER), provenance=False), "typeB")
    graph = transition_graph(dynamics, "any")
    problem = problem_text(graph, world_task(dynamics, "reach:@,F,0,0,0", 0, "@,0,0,0,0"))
    index = dynamics.state_index("@,F,0,0,0")
    assert f"    s{index} - state  ; @,F,0,0,0\n" in problem
    assert f"(visited s{index})" in problem


def test_pddl_writes_both_files_and_refuses_to_replace_them(tmp_path, capsys):
    out = tmp_path / "out"
    status, text, _ = _run((*XY, "-o", str(out)), capsys)
    assert status == 0 and "domain.pddl" in text
    domain = (out / "domain.pddl").read_text()
    (out / "problem.pddl").write_text("mine")
    status, _, err = _run((*XY, "-o", str(out), "--seed", "4"), capsys)
    assert status == 1 and "exists; nothing was written" in err and "--force" in err
    assert (out / "problem.pddl").read_text() == "mine" and (out / "domain.pddl").read_text() == domain
    status, _, _ = _run((*XY, "-o", str(out), "--force"), capsys)
    assert status == 0 and (out / "problem.pddl").read_text().startswith("; collect 2 of")
    assert sorted(os.listdir(out)) == ["domain.pddl", "problem.pddl"]  # no temporary file left


def test_pddl_never_writes_through_a_link(tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    victim = tmp_path / "victim.txt"
    victim.write_text("keep")
    os.symlink(victim, out / "domain.pddl")
    status, _, err = _run((*XY, "-o", str(out)), capsys)
    assert status == 1 and "exists" in err
    status, _, _ = _run((*XY, "-o", str(out), "--force"), capsys)
    assert status == 0 and victim.read_text() == "keep"
    assert not (out / "domain.pddl").is_symlink()


def test_pddl_refuses_an_output_that_is_a_file(tmp_path, capsys):
    target = tmp_path / "file"
    target.write_text("x")
    status, _, err = _run((*XY, "-o", str(target)), capsys)
    assert status == 1 and "cannot write" in err


def test_a_bad_task_is_bad_usage(capsys):
    status, _, err = _run(("plan", str(PAPER), "--agent", "xy", "--task", "collect:many"), capsys)
    assert status == 2 and "collect takes a number" in err


def test_explain_shows_preconditions_and_rule_positions(capsys):
    argv = ("plan", str(PAPER), "--agent", "xy", "--task", "collect:1", "--seed", "2", "--explain")
    status, text, _ = _run(argv, capsys)
    assert status == 0
    steps = re.findall(r"^ +\d+  \w+  ", text, flags=re.M)
    assert steps and len(re.findall(r"precondition: at\(\d+, \d+\), does\(\w+\)", text)) == len(steps)
    assert re.search(r"effect next\(x, \d+\)  \[dynamics\.sign:\d+:\d+\]", text)
    status, text, _ = _run((*argv, "--json"), capsys)
    data = json.loads(text)
    assert data["solved"] and data["length"] == len(steps)
    for step in data["plan"]:
        assert step["precondition"] and all(e["position"].startswith("dynamics.sign:") for e in step["effects"])
        assert step["assumed"] == {}


def test_a_plan_without_solution_is_an_answer(capsys):
    argv = ("plan", str(PAPER), "--agent", "typeB", "--task", "reach:@,F,0,0,0", "--from", "@,0,0,0,0")
    status, text, _ = _run(argv, capsys)
    assert status == 0 and "no plan" in text
    status, text, _ = _run((*argv, "--json"), capsys)
    assert json.loads(text)["solved"] is False and json.loads(text)["plan"] == []


@pytest.mark.parametrize("search_method", ["bfs", "astar"])
def test_plan_prints_one_action_a_line(capsys, search_method):
    argv = ("plan", str(PAPER), "--agent", "xy", "--task", "collect:3", "--seed", "1", "--search", search_method)
    status, text, _ = _run(argv, capsys)
    lines = text.splitlines()
    assert status == 0 and lines[-1].startswith("plan length 8 ")
    assert len([line for line in lines if re.match(r" +\d+  (left|right|up|down)  \d+,\d+ -> \d+,\d+$", line)]) == 8


def test_the_command_spells_the_search_constants_as_the_library_does():
    from semiotics.cli import plan_commands
    from semiotics.network import search as library

    assert plan_commands.SEARCHES == library.SEARCHES and plan_commands.MAX_NODES == library.MAX_NODES
