"""``semiotics pddl`` and ``semiotics plan``: an agent's derived model as PDDL, and plans over it."""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path
from typing import Any

from semiotics.cli.options import plan_task_options, positive_int
from semiotics.cli.output import Command, out
from semiotics.errors import ConfigurationError

__all__ = ["COMMANDS", "SEARCHES", "MAX_NODES"]

#: semiotics.network.search's SEARCHES and MAX_NODES, spelled here so that building the
#: parser imports no numerics (tests/test_pddl.py holds them equal).
SEARCHES = ("bfs", "astar")
MAX_NODES = 1_000_000
#: The framework's per-pair facts: what a step's precondition consists of.
_PAIR_FACTS = ("observes", "at", "does")


def _pddl_args(p: argparse.ArgumentParser) -> None:
    plan_task_options(p)
    p.add_argument("-o", "--out", required=True, metavar="DIR",
                   help="the folder to write domain.pddl and problem.pddl in")
    p.add_argument("--force", action="store_true", help="replace domain.pddl and problem.pddl found in DIR")


def _plan_args(p: argparse.ArgumentParser) -> None:
    plan_task_options(p)
    p.add_argument("--search", choices=SEARCHES, default="bfs",
                   help="breadth-first, or A* with the largest exact distance to a goal not yet visited "
                        "(admissible) (default: bfs)")
    p.add_argument("--max-nodes", type=positive_int, default=MAX_NODES, metavar="N",
                   help=f"the most search nodes stored before giving up (default {MAX_NODES:,}); --max-seconds "
                        "bounds the search's time as it bounds an evaluation's")
    p.add_argument("--explain", action="store_true",
                   help="each step's precondition and effects, with the rules' positions")
    p.add_argument("--json", action="store_true", help="print JSON")


def _graph_and_task(args: argparse.Namespace) -> tuple[Any, Any]:
    from semiotics.logic.inference import evaluate
    from semiotics.model import load
    from semiotics.network.dynamics import agent_dynamics
    from semiotics.network.search import transition_graph
    from semiotics.worlds.tasks import parse_task, world_task

    parse_task(args.task)  # bad usage of --task is reported before the file is read
    model = load(Path(args.file))
    model.agent(args.agent)
    if args.world is not None:
        model.world(args.world)
    dynamics = agent_dynamics(evaluate(model, provenance=False), args.agent, args.world)
    task = world_task(dynamics, args.task, args.seed, args.start)
    return transition_graph(dynamics, args.unknown), task


def _pddl(args: argparse.Namespace) -> int:
    from semiotics.files import atomic_write_text, output_directory
    from semiotics.network.pddl import domain_text, problem_text

    graph, task = _graph_and_task(args)
    domain = domain_text(graph, os.path.basename(args.file))
    problem = problem_text(graph, task, args.task.partition(":")[0])
    folder = output_directory(args.out)
    targets = [folder / "domain.pddl", folder / "problem.pddl"]
    found = [t for t in targets if os.path.lexists(t)]
    if found and not args.force:
        raise ConfigurationError(f"'{found[0]}' exists; nothing was written", None,
                                 "give --force to replace it, or another --out")
    for target in targets:
        if os.path.lexists(target) and not (target.is_file() or target.is_symlink()):
            raise ConfigurationError(f"'{target}' is not a regular file; it cannot be replaced")
    atomic_write_text(targets[0], domain)
    atomic_write_text(targets[1], problem)
    d = graph.dynamics
    out(f"wrote {targets[0]} ({len(d.actions)} actions of {d.agent}) and {targets[1]} ({task.name}: "
        f"{graph.n_states} states, {graph.n_edges} transitions, unknown readings: {graph.unknown})\n")
    return 0


def _plan(args: argparse.Namespace) -> int:
    from semiotics.network.pddl import plan_text
    from semiotics.network.search import search

    graph, task = _graph_and_task(args)
    plan = search(graph, task, args.search, max_nodes=args.max_nodes)
    d = graph.dynamics
    steps = [(d.actions.names[a], d.labels(plan.states[i]), d.labels(plan.states[i + 1]))
             for i, a in enumerate(plan.actions)]
    explained = [_explain(graph, plan.states[i], a, plan.states[i + 1]) for i, a in enumerate(plan.actions)] \
        if args.explain else []
    if args.json:
        pddl = plan_text(graph, plan)
        body: dict[str, Any] = {
            "agent": d.agent, "world": d.world.name, "task": task.name, "start": d.labels(task.start),
            "visit": [d.labels(s) for s in task.visit], "search": plan.search, "unknown": graph.unknown,
            "solved": plan.solved, "length": plan.length if plan.solved else None, "nodes": plan.nodes,
            "plan": [{"action": a, "from": s, "to": t, "pddl": p} for (a, s, t), p in zip(steps, pddl, strict=True)]}
        if args.explain:
            for row, step in zip(body["plan"], explained, strict=True):
                row.update(step)
        out(json.dumps(body, indent=2) + "\n")
        return 0
    out(f"{task.name}: {d.agent} in {d.world.name} from {d.labels(task.start)}, to visit "
        f"{' '.join(d.labels(s) for s in task.visit)} ({plan.search}; unknown readings: {graph.unknown})\n")
    if not plan.solved:
        out(f"no plan: the model reaches no state that completes the task ({plan.nodes} nodes searched)\n")
        return 0
    for k, (action, before, after) in enumerate(steps):
        out(f"{k + 1:>3}  {action}  {before} -> {after}\n")
        if args.explain:
            out(_render(explained[k]))
    out(f"plan length {plan.length} ({plan.nodes} nodes stored)\n")
    return 0


def _explain(graph: Any, state: int, action: int, target: int) -> dict[str, Any]:
    """A step's precondition (the readings its effects depend on), each effect with
    its rule's position, and the readings the plan assumed where the model knows none."""
    d = graph.dynamics
    readings, reward = d.predict(state, action)
    after = d.labels(target).split(",")
    atoms = [f"next({axis.sensor}, {value})" for axis, value in zip(d.axes, readings, strict=True)
             if value is not None]
    if reward is not None:
        atoms.append(f"reward({int(reward) if reward == int(reward) else reward})")
    precondition: dict[str, None] = {}
    effects = []
    for atom in atoms:
        proof = d.explain(state, action, atom)
        effects.append({"atom": atom, "rule": str(proof.rule) if proof.rule is not None else None,
                        "position": str(proof.position) if proof.position else None})
        stack = [proof]
        while stack:
            node = stack.pop()
            if node.rule is None and node.note is None and node.fact.predicate in _PAIR_FACTS:
                precondition[str(node.fact)] = None
            stack.extend(node.children)
    assumed = {axis.sensor: d.axes[k].alphabet[d.axes[k].labels.index(after[k])]
               for k, (axis, value) in enumerate(zip(d.axes, readings, strict=True)) if value is None}
    return {"precondition": sorted(precondition), "effects": effects, "assumed": assumed}


def _render(step: dict[str, Any]) -> str:
    lines = [f"       precondition: {', '.join(step['precondition']) or 'none'}\n"]
    for effect in step["effects"]:
        where = f"  [{effect['position']}]" if effect["position"] else ""
        lines.append(f"       effect {effect['atom']}{where}\n")
    for sensor, value in step["assumed"].items():
        lines.append(f"       assumed next({sensor}, {value}): the model does not know it\n")
    return "".join(lines)


COMMANDS = (
    Command("pddl", "write an agent's derived model as a PDDL domain and a task (collect food, or reach an "
            "observation) as a PDDL problem, for a classical planner", _pddl_args, _pddl),
    Command("plan", "a shortest plan for a task over an agent's derived model (breadth-first or A*), one action "
            "a line; --explain shows each step's precondition and effects with the rules' positions",
            _plan_args, _plan),
)
