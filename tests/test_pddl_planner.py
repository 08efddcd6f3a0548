"""The exported PDDL against unified-planning (extra ``planning``): its reader parses
both files, its optimal planner agrees with ``semiotics plan`` on solvability and
plan length on random small tasks, and its validator accepts every plan of ours."""

from __future__ import annotations

import functools

import numpy as np
import pytest

from semiotics import load
from semiotics.logic import evaluate
from semiotics.model.specs import WorldSpec
from semiotics.network.dynamics import agent_dynamics
from semiotics.network.pddl import domain_text, plan_text, problem_text
from semiotics.network.search import search, transition_graph
from semiotics.worlds.tasks import world_task
from tests.conftest import ROOT

up = pytest.importorskip("unified_planning")
pytest.importorskip("up_pyperplan")

from unified_planning.engines import PlanGenerationResultStatus, ValidationResultStatus  # noqa: E402
from unified_planning.io import PDDLReader  # noqa: E402
from unified_planning.plans import ActionInstance, SequentialPlan  # noqa: E402
from unified_planning.shortcuts import OneshotPlanner, PlanValidator, get_environment  # noqa: E402

get_environment().credits_stream = None
SOLVED = (PlanGenerationResultStatus.SOLVED_SATISFICING, PlanGenerationResultStatus.SOLVED_OPTIMALLY)
SMALL = ROOT / "tests" / "data" / "plan_small.sign"


@functools.lru_cache(maxsize=1)
def _interpretation():
    return evaluate(load(SMALL), provenance=False)


def _random_tasks(count: int, seed: int) -> list[tuple]:
    """(agent, world, task, start, unknown, seed): xy collect and reach tasks on worlds of
    2 to 5 cells a side (some with an interior obstacle: the model leaves those moves
    unknown), and reach tasks of three agent-space agents of 9 to 27 states."""
    rng = np.random.default_rng(seed)
    tasks = []
    for i in range(count):
        unknown = ("omit", "any")[int(rng.integers(2))]
        if i % 3 == 2:
            agent = ("pair", "line", "column", "column")[int(rng.integers(4))]
            readings, size = ("F", "#", "0"), 3 if agent == "column" else 2
            goal = "@," + ",".join(readings[int(r)] for r in rng.integers(3, size=size))
            start = "@," + ",".join(readings[int(r)] for r in rng.integers(3, size=size))
            tasks.append((agent, WorldSpec("tiny", 4, 3, food=2), f"reach:{goal}", start, unknown, 0))
            continue
        width, height = (int(v) for v in rng.integers(2, 6, size=2))
        obstacles = int(rng.random() < 0.25)
        food = int(rng.integers(1, min(4, width * height - obstacles - 1) + 1))
        world = WorldSpec(f"w{i}", width, height, food=food, obstacles=obstacles)
        if rng.random() < 0.3:
            task = f"reach:{int(rng.integers(width))},{int(rng.integers(height))}"
        else:
            task = f"collect:{int(rng.integers(1, food + 1))}"
        tasks.append(("xy", world, task, None, unknown, int(rng.integers(1000))))
    return tasks


def _write(tmp_path, graph, task, name):
    folder = tmp_path / name
    folder.mkdir()
    (folder / "domain.pddl").write_text(domain_text(graph))
    (folder / "problem.pddl").write_text(problem_text(graph, task))
    return PDDLReader().parse_problem(str(folder / "domain.pddl"), str(folder / "problem.pddl"))


def _as_up_plan(problem, lines):
    steps = []
    for line in lines:
        name, *objects = line.strip("()").split()
        steps.append(ActionInstance(problem.action(name), tuple(problem.object(o) for o in objects)))
    return SequentialPlan(steps)


def test_plans_agree_with_pyperplan_opt_on_random_small_tasks(tmp_path):
    tasks = _random_tasks(54, seed=21)
    solved = unsolved = 0
    with OneshotPlanner(name="pyperplan-opt") as planner, PlanValidator(name="sequential_plan_validator") as check:
        for k, (agent, world, text, start, unknown, seed) in enumerate(tasks):
            dynamics = agent_dynamics(_interpretation(), agent, world)
            graph = transition_graph(dynamics, unknown)
            task = world_task(dynamics, text, seed, start)
            ours = search(graph, task, "bfs")
            assert search(graph, task, "astar").length == ours.length
            problem = _write(tmp_path, graph, task, f"t{k}")
            theirs = planner.solve(problem)
            where = f"task {k}: {agent} in {world}, {text} from {start}, unknown {unknown}, seed {seed}"
            assert (theirs.status in SOLVED) == ours.solved, where
            if not ours.solved:
                unsolved += 1
                continue
            solved += 1
            assert len(theirs.plan.actions) == ours.length, where
            verdict = check.validate(problem, _as_up_plan(problem, plan_text(graph, ours)))
            assert verdict.status == ValidationResultStatus.VALID, where
    assert solved >= 30 and unsolved >= 5, (solved, unsolved)


def test_a_wrong_plan_is_refused_by_the_validator(tmp_path):
    """The validation above can fail: a plan with one step dropped is invalid."""
    dynamics = agent_dynamics(_interpretation(), "xy", WorldSpec("w", 4, 3, food=3))
    graph = transition_graph(dynamics)
    task = world_task(dynamics, "collect:3", 2)
    plan = search(graph, task)
    assert plan.length >= 3
    problem = _write(tmp_path, graph, task, "wrong")
    lines = plan_text(graph, plan)
    with PlanValidator(name="sequential_plan_validator") as check:
        assert check.validate(problem, _as_up_plan(problem, lines)).status == ValidationResultStatus.VALID
        broken = lines[:1] + lines[2:]
        assert check.validate(problem, _as_up_plan(problem, broken)).status == ValidationResultStatus.INVALID


def test_the_paper_agents_export_parses(tmp_path):
    """typeB of the paper: 81 states, its 5 actions; with unknown readings left out no move is
    certain (each reveals cells), so reaching another observation has no plan, for either planner."""
    interpretation = evaluate(load(ROOT / "examples" / "paper.sign"), provenance=False)
    dynamics = agent_dynamics(interpretation, "typeB")
    graph = transition_graph(dynamics, "omit")
    task = world_task(dynamics, "reach:@,F,F,0,0", 0, "@,#,0,0,#")
    problem = _write(tmp_path, graph, task, "paper")
    assert len(problem.actions) == 5 and len(problem.all_objects) == 81
    assert not search(graph, task).solved
    with OneshotPlanner(name="pyperplan-opt") as planner:
        assert planner.solve(problem).status not in SOLVED


def test_fast_downward_agrees_too(tmp_path):
    """Fast Downward's seq-opt-lmcut (up-fast-downward) on a few of the random tasks."""
    pytest.importorskip("up_fast_downward")
    with OneshotPlanner(name="fast-downward-opt") as planner:
        for k, (agent, world, text, start, unknown, seed) in enumerate(_random_tasks(6, seed=5)):
            dynamics = agent_dynamics(_interpretation(), agent, world)
            graph = transition_graph(dynamics, unknown)
            task = world_task(dynamics, text, seed, start)
            ours = search(graph, task, "astar")
            theirs = planner.solve(_write(tmp_path, graph, task, f"fd{k}"))
            assert (theirs.status in SOLVED) == ours.solved
            if ours.solved:
                assert len(theirs.plan.actions) == ours.length
