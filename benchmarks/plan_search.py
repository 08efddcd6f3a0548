"""The project's plan search against unified-planning's optimal planners, on the same tasks.

For each task: the time of ``semiotics.network.search.search`` (BFS and A*; the
graph of the model built once per agent and world, its time printed apart)
and of unified-planning's ``pyperplan-opt`` (and ``fast-downward-opt`` when
up-fast-downward is installed) solving the problem already parsed from the
exported PDDL. Medians over the tasks, the ratio of the medians, whether the
plan lengths agree, and the machine's load, all from one run. Needs the
``planning`` extra.

    python benchmarks/plan_search.py [--tasks 5] [--no-fast-downward]
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent


def _tasks(count: int, seed: int) -> list[tuple[str, object, str, str | None, str, int]]:
    """(agent, world, task, start, unknown, world seed): xy collecting 3 food items in an
    8 x 8 world, and typeB (81 states) reaching a random observation, unknown readings as any."""
    from semiotics.model.specs import WorldSpec

    rng = np.random.default_rng(seed)
    tasks: list[tuple[str, object, str, str | None, str, int]] = []
    labels = ("F", "#", "0")
    for i in range(count):
        tasks.append(("xy", WorldSpec("eight", 8, 8, food=10), "collect:3", None, "omit", i))
    for _ in range(count):
        goal, start = ("@," + ",".join(labels[int(r)] for r in rng.integers(3, size=4)) for _ in range(2))
        tasks.append(("typeB", None, f"reach:{goal}", start, "any", 0))
    return tasks


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tasks", type=int, default=5, help="tasks of each kind (default 5)")
    parser.add_argument("--seed", type=int, default=0, help="the seed the typeB tasks are drawn with")
    parser.add_argument("--no-fast-downward", action="store_true", help="leave Fast Downward out")
    args = parser.parse_args()

    from unified_planning.io import PDDLReader
    from unified_planning.shortcuts import OneshotPlanner, get_environment

    from semiotics import load
    from semiotics.logic import evaluate
    from semiotics.network.dynamics import agent_dynamics
    from semiotics.network.pddl import domain_text, problem_text
    from semiotics.network.search import search, transition_graph
    from semiotics.worlds.tasks import world_task

    get_environment().credits_stream = None
    planners = ["pyperplan-opt"]
    if not args.no_fast_downward:
        try:
            import up_fast_downward  # noqa: F401
            planners.append("fast-downward-opt")
        except ModuleNotFoundError:
            pass
    interpretation = evaluate(load(ROOT / "examples" / "paper.sign"), provenance=False)
    print(f"load before: {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f} {os.getloadavg()[2]:.2f} "
          f"(1, 5, 15 min) on {os.cpu_count()} CPUs")
    rows: dict[str, dict[str, list[float]]] = {}
    agree = disagree = 0
    graphs: dict[tuple[str, str, str], tuple[object, float]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for k, (agent, world, text, start, unknown, seed) in enumerate(_tasks(args.tasks, args.seed)):
            family = f"{agent} {text.split(':')[0]} ({unknown})"
            times = rows.setdefault(family, {})
            key = (agent, str(world), unknown)
            if key not in graphs:
                t0 = time.perf_counter()
                dynamics = agent_dynamics(interpretation, agent, world)  # type: ignore[arg-type]
                graphs[key] = (transition_graph(dynamics, unknown), time.perf_counter() - t0)
                times.setdefault("model and graph (once)", []).append(graphs[key][1])
            graph, _ = graphs[key]
            task = world_task(graph.dynamics, text, seed, start)  # type: ignore[attr-defined]
            lengths = {}
            for method in ("bfs", "astar"):
                t0 = time.perf_counter()
                plan = search(graph, task, method)  # type: ignore[arg-type]
                times.setdefault(f"semiotics {method}", []).append(time.perf_counter() - t0)
                lengths[method] = plan.length if plan.solved else None
            folder = Path(tmp) / f"t{k}"
            folder.mkdir()
            (folder / "domain.pddl").write_text(domain_text(graph))  # type: ignore[arg-type]
            (folder / "problem.pddl").write_text(problem_text(graph, task))  # type: ignore[arg-type]
            problem = PDDLReader().parse_problem(str(folder / "domain.pddl"), str(folder / "problem.pddl"))
            for name in planners:
                with OneshotPlanner(name=name) as planner:
                    t0 = time.perf_counter()
                    result = planner.solve(problem)
                    times.setdefault(name, []).append(time.perf_counter() - t0)
                theirs = len(result.plan.actions) if result.plan is not None else None
                if theirs == lengths["bfs"] == lengths["astar"]:
                    agree += 1
                else:
                    disagree += 1
    print(f"load after: {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f} {os.getloadavg()[2]:.2f}")
    for family, times in rows.items():
        print(f"\n{family}: {len(times['semiotics bfs'])} tasks, median seconds per task")
        base = statistics.median(times["semiotics astar"])
        for name, values in times.items():
            median = statistics.median(values)
            times_base = median / base
            shown = f"{times_base:,.0f}" if times_base >= 10 else f"{times_base:.2f}"
            ratio = "" if name.startswith("model") else f"  ({shown} x semiotics astar)"
            print(f"  {name:<24} {median:10.4f}{ratio}")
    print(f"\nplan lengths (or no plan) agree in {agree} of {agree + disagree} planner runs")


if __name__ == "__main__":
    main()
