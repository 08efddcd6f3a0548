"""The search over an agent's derived model: the graph is the model's, BFS and A* find
shortest plans (checked against networkx on a graph built from ``Dynamics.successors``),
tasks come from the generated world, and the limits hold."""

from __future__ import annotations

import functools
import itertools

import networkx as nx
import numpy as np
import pytest

from semiotics import load
from semiotics.errors import ConfigurationError
from semiotics.logic import evaluate
from semiotics.model.specs import WorldSpec
from semiotics.network.dynamics import agent_dynamics
from semiotics.network.search import Task, count_edges, goal_distances, search, transition_graph
from semiotics.worlds.foraging.grid import generate, make_layout
from semiotics.worlds.foraging.objects import FOOD
from semiotics.worlds.rng import PyStream
from semiotics.worlds.tasks import world_task
from tests.conftest import PAPER, ROOT

SMALL = ROOT / "tests" / "data" / "plan_small.sign"


@functools.lru_cache(maxsize=2)
def _interpretation(path=PAPER):
    return evaluate(load(path), provenance=False)


def _reference(dynamics, unknown):
    """The model as a networkx graph, built from ``Dynamics.successors`` (not from the graph code)."""
    g = nx.DiGraph()
    g.add_nodes_from(range(dynamics.n_states))
    for s in range(dynamics.n_states):
        for a in range(len(dynamics.actions)):
            if unknown == "omit" and (dynamics.next[s, a] < 0).any():
                continue
            g.add_edges_from((s, t) for t in dynamics.successors(s, a) if t != s)
    return g


def _shortest(reference, task):
    """The fewest steps through every goal: every order of the goals, pairwise distances."""
    lengths = dict(nx.all_pairs_shortest_path_length(reference))
    goals = [g for g in dict.fromkeys(task.visit) if g != task.start]
    best = None
    for order in itertools.permutations(goals):
        total, here = 0, task.start
        for g in order:
            if g not in lengths[here]:
                break
            total, here = total + lengths[here][g], g
        else:
            best = total if best is None else min(best, total)
    return best


@pytest.mark.parametrize(("path", "agent", "world", "unknown"), [
    (PAPER, "typeB", None, "any"), (PAPER, "typeB", None, "omit"),
    (PAPER, "xy", WorldSpec("w", 5, 4, food=3), "omit"), (PAPER, "xy", WorldSpec("w", 4, 4, obstacles=2), "any"),
    (SMALL, "line", None, "any")])
def test_the_graph_is_the_models(path, agent, world, unknown):
    dynamics = agent_dynamics(_interpretation(path), agent, world)
    graph = transition_graph(dynamics, unknown)
    assert count_edges(dynamics, unknown) >= graph.n_edges
    edges = set(zip(graph.sources.tolist(), graph.targets.tolist(), strict=True))
    assert {(s, t) for s, t in edges} == set(_reference(dynamics, unknown).edges)
    shape = dynamics.shape
    for e in range(0, graph.n_edges, max(1, graph.n_edges // 200)):
        s, a, t = int(graph.sources[e]), int(graph.actions[e]), int(graph.targets[e])
        predicted = dynamics.next[s, a]
        after = np.unravel_index(t, shape)
        assert all(p < 0 or p == r for p, r in zip(predicted, after, strict=True))
        assert s != t
    assert (np.diff(graph.sources) >= 0).all()


def test_typeB_with_unknowns_left_out_has_no_move():
    """Every move of typeB either reveals a cell (unknown) or is blocked (no change)."""
    graph = transition_graph(agent_dynamics(_interpretation(), "typeB"), "omit")
    assert graph.n_edges == 0


@pytest.mark.parametrize("seed", range(8))
def test_bfs_and_astar_find_shortest_plans(seed):
    rng = np.random.default_rng(seed)
    width, height = (int(v) for v in rng.integers(3, 7, size=2))
    world = WorldSpec("w", width, height, food=4, obstacles=int(seed % 3 == 0))
    dynamics = agent_dynamics(_interpretation(), "xy", world)
    for unknown in ("omit", "any"):
        graph = transition_graph(dynamics, unknown)
        task = world_task(dynamics, f"collect:{1 + seed % 3}", seed)
        expected = _shortest(_reference(dynamics, unknown), task)
        bfs, astar = search(graph, task, "bfs"), search(graph, task, "astar")
        assert bfs.solved == astar.solved == (expected is not None)
        if expected is None:
            continue
        assert bfs.length == astar.length == expected
        for plan in (bfs, astar):
            assert set(task.visit) <= set(plan.states) and plan.states[0] == task.start
            for a, s, t in zip(plan.actions, plan.states, plan.states[1:], strict=False):
                assert t in {int(graph.targets[e]) for e in graph.out(s) if int(graph.actions[e]) == a}


def test_a_reach_plan_of_an_agent_space_agent():
    dynamics = agent_dynamics(_interpretation(), "typeB")
    graph = transition_graph(dynamics, "any")
    task = world_task(dynamics, "reach:@,F,F,0,0", 0, "@,#,0,0,#")
    plan = search(graph, task, "astar")
    reference = _reference(dynamics, "any")
    assert plan.solved and plan.length == nx.shortest_path_length(reference, task.start, task.visit[0])
    assert plan.states[-1] == dynamics.state_index("@,F,F,0,0")


def test_the_heuristic_is_the_exact_distance():
    dynamics = agent_dynamics(_interpretation(), "xy", WorldSpec("w", 5, 3))
    graph = transition_graph(dynamics)
    goal = dynamics.state_index("4,2")
    dist = goal_distances(graph, goal)
    for s in range(dynamics.n_states):
        x, y = (int(v) for v in dynamics.labels(s).split(","))
        assert dist[s] == abs(4 - x) + abs(2 - y)


def test_unsolvable_tasks_are_answered_not_raised():
    dynamics = agent_dynamics(_interpretation(), "xy", WorldSpec("w", 4, 4, food=2, obstacles=1))
    graph = transition_graph(dynamics, "omit")  # an interior obstacle: moves inside the field are unknown
    task = Task(dynamics.state_index("1,1"), (dynamics.state_index("2,2"),), "reach 2,2")
    for method in ("bfs", "astar"):
        plan = search(graph, task, method)
        assert not plan.solved and plan.actions == () and plan.length == 0


def test_the_start_may_already_complete_the_task():
    dynamics = agent_dynamics(_interpretation(), "xy", WorldSpec("w", 3, 3))
    graph = transition_graph(dynamics)
    plan = search(graph, Task(4, (4,), "here"), "astar")
    assert plan.solved and plan.length == 0 and plan.states == (4,)


def test_search_is_deterministic():
    dynamics = agent_dynamics(_interpretation(), "xy", WorldSpec("w", 6, 6, food=6))
    task = world_task(dynamics, "collect:4", 3)
    plans = [search(transition_graph(dynamics), task, m) for m in ("bfs", "bfs", "astar", "astar")]
    assert plans[0] == plans[1] and plans[2] == plans[3]


def test_limits():
    dynamics = agent_dynamics(_interpretation(), "xy", WorldSpec("w", 10, 10, food=8))
    with pytest.raises(ConfigurationError, match="the limit is 10"):
        transition_graph(dynamics, max_edges=10)
    graph = transition_graph(dynamics)
    task = world_task(dynamics, "collect:8", 1)
    with pytest.raises(ConfigurationError, match="the node limit"):
        search(graph, task, max_nodes=50)
    for method in ("bfs", "astar"):
        with pytest.raises(ConfigurationError, match="the time limit"):
            search(graph, task, method, max_seconds=1e-9)
    with pytest.raises(ConfigurationError, match="at most 16"):
        search(graph, Task(0, tuple(range(1, 18)), "many"))
    with pytest.raises(ConfigurationError, match="outside the model"):
        search(graph, Task(0, (500,), "far"))
    with pytest.raises(ConfigurationError, match="not 'dfs'"):
        search(graph, task, "dfs")
    with pytest.raises(ConfigurationError, match="not 'maybe'"):
        transition_graph(dynamics, "maybe")


def test_collect_takes_the_nearest_food_of_the_generated_world():
    world = WorldSpec("w", 6, 5, food=5, obstacles=2)
    dynamics = agent_dynamics(_interpretation(), "xy", world)
    layout = make_layout(world)
    generated = generate(layout, PyStream(9))
    food = {layout.xy(int(c)) for c in np.flatnonzero(generated.grid == FOOD)}
    task = world_task(dynamics, "collect:all", 9)
    start = layout.xy(generated.agent)
    assert dynamics.labels(task.start) == f"{start[0]},{start[1]}"
    cells = [tuple(int(v) for v in dynamics.labels(s).split(",")) for s in task.visit]
    assert set(cells) == food
    distances = [abs(x - start[0]) + abs(y - start[1]) for x, y in cells]
    assert distances == sorted(distances)
    assert world_task(dynamics, "collect:2", 9).visit == task.visit[:2]


@pytest.mark.parametrize(("agent", "world", "text", "start", "message"), [
    ("typeB", None, "collect:2", None, "needs a problem-space agent"),
    ("xy", WorldSpec("w", 4, 4, food=0), "collect:1", None, "has no food"),
    ("xy", WorldSpec("w", 4, 4, food=2), "collect:3", None, "holds 2 food items, not 3"),
    ("xy", WorldSpec("w", 4, 4, food=2), "collect:0", None, ">= 1"),
    ("typeB", None, "reach:@,F,0,0,0", None, "needs a start"),
    ("typeB", None, "reach:@,F,0,0", "@,0,0,0,0", "5"),
    ("xy", WorldSpec("w", 4, 4, food=2), "reach:4,0", None, "4"),
])
def test_bad_tasks(agent, world, text, start, message):
    dynamics = agent_dynamics(_interpretation(), agent, world)
    with pytest.raises(ConfigurationError, match=message):
        world_task(dynamics, text, 0, start)
