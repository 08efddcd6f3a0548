"""The foraging dynamics, in plain Python: the reference the compiled step must match.

An action is a move (dx, dy) (the agent's action signs; the paper's are left,
right, up, down, stay). Moving into an obstacle leaves the agent in place. Arriving on food gives reward 1; the item is removed and
at once re-created on a uniform empty cell (no obstacle, no food, not the
agent's cell).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from semiotics.worlds.grid import Generated, Layout, generate
from semiotics.worlds.objects import BORDER, EMPTY, FOOD, INTERIOR
from semiotics.worlds.rng import PyStream

__all__ = ["ForagingWorld"]


class ForagingWorld:
    """One foraging world, stepped one action at a time.

    Examples
    --------
    >>> from semiotics.model.specs import WorldSpec
    >>> from semiotics.worlds.grid import make_layout
    >>> moves = ((-1, 0), (1, 0), (0, -1), (0, 1), (0, 0))
    >>> world = ForagingWorld(make_layout(WorldSpec("w", 5, 5, food=3)), PyStream(1), moves)
    >>> int((world.grid == FOOD).sum())
    3
    >>> world.step(4)
    0
    """

    def __init__(self, layout: Layout, stream: PyStream, moves: Sequence[tuple[int, int]],
                 generated: Generated | None = None) -> None:
        self.layout = layout
        self.stream = stream
        state = generated if generated is not None else generate(layout, stream)
        self.grid: np.ndarray = state.grid.copy()
        self.free: np.ndarray = state.free
        self.agent: int = state.agent
        self._moves = [dy * layout.padded_width + dx for dx, dy in moves]

    def step(self, action: int) -> int:
        """Apply one action; return the reward (1 when arriving on food)."""
        target = self.agent + self._moves[action]
        if self.grid[target] in (BORDER, INTERIOR):
            target = self.agent
        self.agent = target
        if self.grid[target] == FOOD:
            self.grid[target] = EMPTY
            self._respawn()
            return 1
        return 0

    def _respawn(self) -> None:
        while True:
            cell = int(self.free[self.stream.integer(len(self.free))])
            if self.grid[cell] == EMPTY and cell != self.agent:
                self.grid[cell] = FOOD
                return

    def position(self) -> tuple[int, int]:
        """The agent's field coordinates (x, y)."""
        return self.layout.xy(self.agent)
