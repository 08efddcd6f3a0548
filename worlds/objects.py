"""What a cell can hold, and the actions.

Cells hold at most one static thing (codes below); the agent is kept apart.
A sensor reports the topmost object of its cell: agent > food > obstacle > empty.
"""

from __future__ import annotations

__all__ = ["EMPTY", "BORDER", "INTERIOR", "FOOD", "AGENT", "CODES", "MOVES", "ACTION_NAMES", "N_ACTIONS"]

EMPTY = 0
BORDER = 1  # the obstacle around the field
INTERIOR = 2  # an obstacle inside the field
FOOD = 3
AGENT = 4  # never stored in the grid: only what the centre of the agent's cell shows

#: Code -> what it is.
CODES = {EMPTY: "empty", BORDER: "border obstacle", INTERIOR: "interior obstacle", FOOD: "food", AGENT: "agent"}

# The actions are the sign model's (semiotics.model.specs): 0 left, 1 right, 2 up, 3 down, 4 stay.
from semiotics.model.specs import ACTION_NAMES, MOVES, N_ACTIONS  # noqa: E402
