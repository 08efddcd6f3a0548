"""Several agents in one foraging world, in plain Python: the reference the compiled team step must match.

The rules (PAPER-NOTES, "Several agents in one world"): one agent per cell; a
sensor reads another agent as the agent's object sign (``"@"``, the topmost
object: agent > food > obstacle > empty); a move into a cell held by another
agent leaves the mover in place; food goes to the agent that arrives on it
and is re-created as for one agent (a uniform free cell that holds neither
food nor any agent).

Order of draws from the world's one stream (:class:`~semiotics.worlds.rng.PyStream`):

- generation: the interior obstacles, then agent 0, 1, ..., M-1 each on a
  uniform free cell that holds no earlier agent (redrawn until one fits), then
  the food items (a uniform free cell that holds neither food nor an agent);
  with one agent this is :func:`~semiotics.worlds.grid.generate` exactly;
- every step: the order of the moves, a permutation of the M agents drawn by
  Fisher-Yates (``order = [0, ..., M-1]``; for ``i = M-1`` down to 1, ``j =
  integer(i + 1)``, swap ``order[i]`` and ``order[j]``; M-1 draws, none for one
  agent), then the agents move one after another in that order, each
  re-creation of food drawing as it happens.

The learners' policy draws come before and after the step (see
:mod:`semiotics.learning.team_reference`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from semiotics.errors import ConfigurationError, LogicError
from semiotics.worlds.grid import Layout, place_obstacles
from semiotics.worlds.objects import AGENT, BORDER, EMPTY, FOOD, INTERIOR
from semiotics.worlds.observe import Observer
from semiotics.worlds.rng import PyStream

__all__ = ["TeamGenerated", "TeamWorld", "generate_team", "common_layout", "permutation"]


@dataclass(frozen=True)
class TeamGenerated:
    """A world generated for one run of a team: the grid (no agents in it), the free cells, each agent's cell."""

    grid: np.ndarray
    free: np.ndarray
    agents: tuple[int, ...]


def generate_team(layout: Layout, stream: PyStream, n_agents: int) -> TeamGenerated:
    """A new world for ``n_agents`` agents: obstacles, the agents in order, then food (draws as in the module doc).

    Examples
    --------
    >>> from semiotics.model.specs import WorldSpec
    >>> from semiotics.worlds.grid import generate, make_layout
    >>> layout = make_layout(WorldSpec("w", 5, 5, food=3))
    >>> one, team = generate(layout, PyStream(7)), generate_team(layout, PyStream(7), 1)
    >>> (one.agent,) == team.agents and bool((one.grid == team.grid).all())
    True
    >>> len(set(generate_team(layout, PyStream(7), 4).agents))
    4
    """
    free_cells = layout.width * layout.height - layout.obstacles
    if n_agents < 1 or layout.food + n_agents > free_cells:
        raise ConfigurationError(f"a world of {free_cells} free cells cannot hold {n_agents} agents and "
                                 f"{layout.food} food items")
    grid, free = place_obstacles(layout, stream)
    agents: list[int] = []
    for _ in range(n_agents):
        while True:
            cell = int(free[stream.integer(len(free))])
            if cell not in agents:
                agents.append(cell)
                break
    for _ in range(layout.food):
        while True:
            cell = int(free[stream.integer(len(free))])
            if grid[cell] == EMPTY and cell not in agents:
                grid[cell] = FOOD
                break
    return TeamGenerated(grid, free.astype(np.int64), tuple(agents))


def permutation(stream: PyStream, n: int) -> list[int]:
    """The order of the moves in one step: Fisher-Yates over ``range(n)`` (n - 1 draws).

    Examples
    --------
    >>> permutation(PyStream(3), 1)
    [0]
    >>> sorted(permutation(PyStream(3), 4))
    [0, 1, 2, 3]
    """
    order = list(range(n))
    for i in range(n - 1, 0, -1):
        j = stream.integer(i + 1)
        order[i], order[j] = order[j], order[i]
    return order


def _rebase(observer: Observer, layout: Layout) -> Observer:
    """The observer with its sensors' offsets on ``layout``'s padded grid."""
    if observer.layout == layout:
        return observer
    old = observer.layout.padded_width
    offsets = []
    for offset in observer.offsets.tolist():
        dy = round(offset / old)
        offsets.append((offset - dy * old) + dy * layout.padded_width)
    return dataclasses.replace(observer, layout=layout, offsets=np.array(offsets, dtype=np.int64))


def common_layout(observers: Sequence[Observer]) -> list[Observer]:
    """The observers of a team on one layout (the widest margin), checked for one world.

    Raises
    ------
    ConfigurationError
        When the observers are not all of one world.
    LogicError
        When, with several agents, a sensor cannot read the agent's object
        sign (it would see a teammate).
    """
    if not observers:
        raise ConfigurationError("a team needs at least one agent")
    worlds = {o.world for o in observers}
    if len(worlds) != 1:
        raise ConfigurationError("the agents of a team must be observed in one world")
    margin = max(o.layout.margin for o in observers)
    base = observers[0].layout
    layout = dataclasses.replace(base, margin=margin)
    out = [_rebase(o, layout) for o in observers]
    if len(out) > 1:
        for o in out:
            if o.coordinates:
                continue
            for k, sensor in enumerate(o.sensors):
                if o.lookup[k, AGENT] < 0:
                    raise LogicError(f"sensor '{sensor}' of '{o.agent}' cannot read the agent's object sign, "
                                     "which a teammate shows it", None,
                                     "let the sensors read it, e.g. reads(?s, agent) :- sensor(?s), not centre(?s).")
    return out


class TeamWorld:
    """M agents foraging in one world, stepped one joint action at a time.

    ``moves[i]`` are agent i's actions as (dx, dy) moves (its own action signs).

    Examples
    --------
    >>> from semiotics.model.specs import WorldSpec
    >>> from semiotics.worlds.grid import make_layout
    >>> moves = ((-1, 0), (1, 0), (0, -1), (0, 1), (0, 0))
    >>> world = TeamWorld(make_layout(WorldSpec("w", 5, 5, food=3)), PyStream(1), [moves, moves])
    >>> len(world.agents), world.step([4, 4])
    (2, [0, 0])
    """

    def __init__(self, layout: Layout, stream: PyStream, moves: Sequence[Sequence[tuple[int, int]]],
                 generated: TeamGenerated | None = None) -> None:
        self.layout = layout
        self.stream = stream
        state = generated if generated is not None else generate_team(layout, stream, len(moves))
        if len(state.agents) != len(moves):
            raise ConfigurationError(f"{len(moves)} agents' actions for a world of {len(state.agents)} agents")
        self.grid: np.ndarray = state.grid.copy()
        self.free: np.ndarray = state.free
        self.agents: list[int] = list(state.agents)
        self._moves = [[dy * layout.padded_width + dx for dx, dy in m] for m in moves]

    def step(self, actions: Sequence[int]) -> list[int]:
        """Apply one action per agent (in the order drawn for this step); return each agent's reward."""
        rewards = [0] * len(self.agents)
        for i in permutation(self.stream, len(self.agents)):
            here = self.agents[i]
            target = here + self._moves[i][actions[i]]
            if self.grid[target] in (BORDER, INTERIOR) or (target != here and target in self.agents):
                target = here
            self.agents[i] = target
            if self.grid[target] == FOOD:
                self.grid[target] = EMPTY
                self._respawn()
                rewards[i] = 1
        return rewards

    def _respawn(self) -> None:
        while True:
            cell = int(self.free[self.stream.integer(len(self.free))])
            if self.grid[cell] == EMPTY and cell not in self.agents:
                self.grid[cell] = FOOD
                return

    def view(self) -> np.ndarray:
        """The grid with every agent's cell showing the agent (what the sensors read)."""
        grid = self.grid.copy()
        grid[self.agents] = AGENT
        return grid

    def positions(self) -> list[tuple[int, int]]:
        """Each agent's field coordinates (x, y)."""
        return [self.layout.xy(cell) for cell in self.agents]
