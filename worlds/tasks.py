"""Planning tasks on a foraging world: collect food items, or reach an observation.

A task is written ``collect:K`` (the K food items nearest the agent's start,
or ``collect:all``) or ``reach:READINGS`` (one state of the agent, its
readings in percept order, such as ``reach:@,F,0,0,0``, or a cell
``reach:3,4`` for a problem-space agent). A collect task needs a
problem-space agent (``xy``): its states are the cells, so the food's cells are
states it can visit. The world is the one the world stream ``seed`` generates
(:func:`~semiotics.worlds.foraging.grid.generate`): obstacles, the agent's
start, then the food.
"""

from __future__ import annotations

import numpy as np

from semiotics.errors import ConfigurationError
from semiotics.network.dynamics import Dynamics
from semiotics.network.search import MAX_GOALS, Task
from semiotics.worlds.foraging.grid import generate, make_layout
from semiotics.worlds.foraging.objects import FOOD
from semiotics.worlds.rng import PyStream

__all__ = ["parse_task", "world_task", "TASK_SYNTAX"]

TASK_SYNTAX = "collect:K, collect:all or reach:READINGS"


def parse_task(text: str) -> tuple[str, str]:
    """``(kind, argument)`` of a task's text.

    Examples
    --------
    >>> parse_task("collect:3"), parse_task("reach:@,F,0,0,0")
    (('collect', '3'), ('reach', '@,F,0,0,0'))
    >>> parse_task("eat:3")
    Traceback (most recent call last):
    ...
    semiotics.errors.ConfigurationError: error: 'eat:3' is not a task
    write collect:K, collect:all or reach:READINGS
    """
    kind, colon, argument = text.partition(":")
    kind = kind.strip()
    if not colon or kind not in ("collect", "reach") or not argument.strip():
        raise ConfigurationError(f"'{text}' is not a task", None, f"write {TASK_SYNTAX}")
    argument = argument.strip()
    if kind == "collect" and argument != "all":
        if not argument.isdigit() or int(argument) < 1:
            raise ConfigurationError(f"'{text}': collect takes a number of food items >= 1, or all")
        if int(argument) > MAX_GOALS:
            raise ConfigurationError(f"'{text}': a task collects at most {MAX_GOALS} food items")
    return kind, argument


def _coordinates(dynamics: Dynamics) -> bool:
    return len(dynamics.axes) == 2 and dynamics.axes[0].sensor == "x" and dynamics.axes[1].sensor == "y"


def world_task(dynamics: Dynamics, text: str, seed: int = 0, start: str | None = None) -> Task:
    """The task ``text`` for the agent of ``dynamics`` in the world stream ``seed`` generates.

    ``start`` (readings, or a cell ``x,y``) overrides the start; a reach task
    of an agent-space agent needs it (its start is an observation, not a cell).

    Raises
    ------
    ConfigurationError
        For a task that does not parse, a collect task of an agent-space agent
        or in a world without food, more items than the world holds, and
        readings the agent cannot have.

    Examples
    --------
    >>> from semiotics import load
    >>> from semiotics.logic import evaluate
    >>> from semiotics.network.dynamics import agent_dynamics
    >>> from semiotics.model.specs import WorldSpec
    >>> d = agent_dynamics(evaluate(load(open("examples/paper.sign").read())), "xy", WorldSpec("w", 4, 4, food=3))
    >>> task = world_task(d, "collect:2", seed=1)
    >>> task.name, [d.labels(s) for s in (task.start, *task.visit)]
    ('collect 2 of 3 food items', ['1,2', '3,2', '3,1'])
    """
    kind, argument = parse_task(text)
    if seed < 0:
        raise ConfigurationError(f"the seed must be >= 0, not {seed}")
    coordinates = _coordinates(dynamics)
    if kind == "reach":
        goal = dynamics.state_index(argument)
        if start is None and not coordinates:
            raise ConfigurationError(f"a reach task of agent-space agent '{dynamics.agent}' needs a start "
                                     "observation", None, 'give it with --from READINGS (e.g. --from "@,0,0,0,0")')
        origin = dynamics.state_index(start) if start is not None else _world(dynamics, seed)[0]
        return Task(origin, (goal,), f"reach {dynamics.labels(goal)}")
    if not coordinates:
        raise ConfigurationError(f"a collect task needs a problem-space agent (its states are cells); "
                                 f"'{dynamics.agent}' observes readings", None,
                                 "use reach:READINGS, or an agent with percept position")
    if dynamics.world.food < 1:
        raise ConfigurationError(f"world '{dynamics.world.name}' has no food to collect", dynamics.world.position)
    cell, food = _world(dynamics, seed)
    origin = dynamics.state_index(start) if start is not None else cell
    count = len(food) if argument == "all" else int(argument)
    if count > len(food):
        raise ConfigurationError(f"world '{dynamics.world.name}' holds {len(food)} food items, not {count}",
                                 dynamics.world.position)
    if count > MAX_GOALS:
        raise ConfigurationError(f"a task collects at most {MAX_GOALS} food items, not {count}", None,
                                 f"give collect:K with K <= {MAX_GOALS}")
    height = dynamics.world.height
    ox, oy = divmod(origin, height)
    nearest = sorted(food, key=lambda s: (abs(s // height - ox) + abs(s % height - oy), s % height, s // height))
    return Task(origin, tuple(nearest[:count]), f"collect {count} of {len(food)} food items")


def _world(dynamics: Dynamics, seed: int) -> tuple[int, list[int]]:
    """(the agent's start, the food cells) as state indexes of a problem-space agent."""
    layout = make_layout(dynamics.world)
    generated = generate(layout, PyStream(seed))
    height = dynamics.world.height

    def index(flat: int) -> int:
        x, y = layout.xy(flat)
        return x * height + y

    return index(generated.agent), [index(int(c)) for c in np.flatnonzero(generated.grid == FOOD)]
