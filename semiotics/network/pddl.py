"""An agent's derived model and a task, written as PDDL for a classical planner.

The encoding is flat, one PDDL object per state of the agent:

- the **domain** has one action per action sign of the agent, with the
  parameters ``?from ?to - state``, the precondition ``(in ?from)`` and
  ``(next-A ?from ?to)``, and the effect: the agent leaves ``?from``, is in
  ``?to`` and has visited it;
- the **problem** lists the states as objects (each one's readings in a
  comment), the transition relation ``next-A`` as static facts (the edges of
  :func:`~semiotics.network.search.transition_graph`, so an unknown reading is
  rendered as the graph renders it: left out, or any reading), the start, and
  the goal: every state of the task visited.

Nothing here is hand-written per world: the facts come from the agent's
:class:`~semiotics.network.dynamics.Dynamics`. The files use only ``:strips``
and ``:typing``, so any classical planner reads them.
"""

from __future__ import annotations

import re
from collections.abc import Sequence

from semiotics.errors import ConfigurationError
from semiotics.network.search import Graph, Plan, Task

__all__ = ["domain_text", "problem_text", "plan_text", "state_name", "action_name", "MAX_PDDL_STATES",
           "MAX_PDDL_EDGES"]

#: The most states (objects) one problem file may hold.
MAX_PDDL_STATES = 200_000
#: The most transition facts one problem file may hold.
MAX_PDDL_EDGES = 1_000_000

_NAME = re.compile(r"[a-z][a-z0-9_-]*\Z")


def state_name(graph: Graph, state: int) -> str:
    """The PDDL object of a state: ``x3_y4`` for a cell, ``s17`` for a sensor reading.

    Examples
    --------
    >>> from semiotics import load
    >>> from semiotics.logic import evaluate
    >>> from semiotics.network.dynamics import agent_dynamics
    >>> from semiotics.network.search import transition_graph
    >>> from semiotics.model.specs import WorldSpec
    >>> d = agent_dynamics(evaluate(load(open("examples/paper.sign").read())), "xy", WorldSpec("w", 3, 2))
    >>> state_name(transition_graph(d), d.state_index("2,1"))
    'x2_y1'
    """
    axes = graph.dynamics.axes
    if len(axes) == 2 and axes[0].sensor == "x" and axes[1].sensor == "y":
        x, y = graph.dynamics.labels(state).split(",")
        return f"x{x}_y{y}"
    return f"s{state}"


def action_name(graph: Graph, action: int) -> str:
    """The PDDL action of an action sign: its name in lower case (PDDL ignores case).

    Raises
    ------
    ConfigurationError
        When an action's name is not a PDDL name, or two differ only in case.
    """
    names = [n.lower() for n in graph.dynamics.actions.names]
    name = names[action]
    if not _NAME.match(name) or name in ("in", "visited", "state"):
        raise ConfigurationError(f"action '{graph.dynamics.actions.names[action]}' of '{graph.dynamics.agent}' "
                                 "has no PDDL name (a letter, then letters, digits, '-' or '_'; not in, visited "
                                 "or state)")
    if names.count(name) > 1:
        raise ConfigurationError(f"two actions of '{graph.dynamics.agent}' are both '{name}' in PDDL, which "
                                 "ignores case")
    return name


def _domain_name(graph: Graph) -> str:
    name = f"{graph.dynamics.agent}-in-{graph.dynamics.world.name}".lower().replace("_", "-")
    return name if _NAME.match(name) else "sign-model"


def _check_size(graph: Graph) -> None:
    if graph.n_states > MAX_PDDL_STATES:
        raise ConfigurationError(f"the model of '{graph.dynamics.agent}' has {graph.n_states:,} states; a PDDL "
                                 f"problem holds at most {MAX_PDDL_STATES:,} (one object per state)")
    if graph.n_edges > MAX_PDDL_EDGES:
        raise ConfigurationError(f"the model of '{graph.dynamics.agent}' has {graph.n_edges:,} steps; a PDDL "
                                 f"problem holds at most {MAX_PDDL_EDGES:,} transition facts", None,
                                 "use --unknown omit, or an agent with fewer states")


def domain_text(graph: Graph, source: str = "") -> str:
    """The PDDL domain of ``graph``'s agent: one action per action sign.

    Examples
    --------
    >>> from semiotics import load
    >>> from semiotics.logic import evaluate
    >>> from semiotics.network.dynamics import agent_dynamics
    >>> from semiotics.network.search import transition_graph
    >>> from semiotics.model.specs import WorldSpec
    >>> d = agent_dynamics(evaluate(load(open("examples/paper.sign").read())), "xy", WorldSpec("w", 3, 2))
    >>> print(domain_text(transition_graph(d)).splitlines()[4])
    (define (domain xy-in-w)
    """
    _check_size(graph)
    d = graph.dynamics
    names = [action_name(graph, a) for a in range(len(d.actions))]
    lines = [f"; The action model of agent {d.agent} in world {d.world.name}, derived from its signs"
             + (f" ({source})" if source else "") + ".",
             "; Flat encoding: one object per state; the problem states the transition relation next-ACTION.",
             f"; Unknown readings: {_unknown_words(graph.unknown)}",
             "; Steps that leave the state as it was (staying, a blocked move) are left out.",
             f"(define (domain {_domain_name(graph)})",
             "  (:requirements :strips :typing)",
             "  (:types state)",
             "  (:predicates (in ?s - state) (visited ?s - state)",
             *[f"    (next-{n} ?from ?to - state)" for n in names],
             "  )"]
    for name, sign in zip(names, d.actions.names, strict=True):
        lines += [f"  ; action sign {sign}",
                  f"  (:action {name}",
                  "    :parameters (?from ?to - state)",
                  f"    :precondition (and (in ?from) (next-{name} ?from ?to))",
                  "    :effect (and (not (in ?from)) (in ?to) (visited ?to)))"]
    lines.append(")")
    return "\n".join(lines) + "\n"


def _unknown_words(unknown: str) -> str:
    if unknown == "omit":
        return "omit (a step with an unknown reading is left out in that state)"
    return "any (a step with unknown readings may lead to every state they allow)"


def problem_text(graph: Graph, task: Task, name: str = "task") -> str:
    """The PDDL problem of ``task``: the states, the transition facts, the start and the goal.

    Examples
    --------
    >>> from semiotics import load
    >>> from semiotics.logic import evaluate
    >>> from semiotics.network.dynamics import agent_dynamics
    >>> from semiotics.network.search import Task, transition_graph
    >>> from semiotics.model.specs import WorldSpec
    >>> d = agent_dynamics(evaluate(load(open("examples/paper.sign").read())), "xy", WorldSpec("w", 3, 2))
    >>> text = problem_text(transition_graph(d), Task(0, (5,), "reach 2,1"))
    >>> [line for line in text.splitlines() if "goal" in line]
    ['  (:goal (and (visited x2_y1)))']
    """
    _check_size(graph)
    d = graph.dynamics
    problem = name.lower() if _NAME.match(name.lower()) else "task"
    names = [action_name(graph, a) for a in range(len(d.actions))]
    objects = [state_name(graph, s) for s in range(graph.n_states)]
    lines = [f"; {task.name}: agent {d.agent} in world {d.world.name}",
             f"(define (problem {problem})",
             f"  (:domain {_domain_name(graph)})",
             "  (:objects"]
    coordinates = objects[0].startswith("x") if objects else False
    for s, obj in enumerate(objects):
        lines.append(f"    {obj} - state" + ("" if coordinates else f"  ; {d.labels(s)}"))
    start = objects[task.start]
    lines += ["  )", "  (:init", f"    (in {start})", f"    (visited {start})"]
    for e in range(graph.n_edges):
        lines.append(f"    (next-{names[int(graph.actions[e])]} {objects[int(graph.sources[e])]} "
                     f"{objects[int(graph.targets[e])]})")
    goal = " ".join(f"(visited {objects[g]})" for g in dict.fromkeys(task.visit))
    lines += ["  )", f"  (:goal (and {goal}))", ")"]
    return "\n".join(lines) + "\n"


def plan_text(graph: Graph, plan: Plan) -> list[str]:
    """The plan as PDDL action instances, one a step: ``(up x1_y1 x1_y0)``."""
    steps: Sequence[int] = plan.actions
    return [f"({action_name(graph, a)} {state_name(graph, plan.states[i])} {state_name(graph, plan.states[i + 1])})"
            for i, a in enumerate(steps)]
