"""An agent's actions, as the file's signs and the prelude define them.

Actions are signs (``sign left { action move(-1, 0) }``); a file that declares
none has the paper's five. Every agent has every action unless the file gives
it its own list with ``agent_action(AGENT, ACTION)`` facts. The prelude turns
this into the relation ``acts(?agent, ?action)``; :func:`agent_actions` reads
it into the order of the table's action axis: the order in which the action
signs are declared (the paper's ``left right up down stay`` by default).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from semiotics.errors import LogicError

if TYPE_CHECKING:
    from semiotics.logic.inference import Interpretation
    from semiotics.model import Model
    from semiotics.positions import Position

__all__ = ["Actions", "agent_actions", "PAPER_ACTIONS"]

#: The paper's actions in table order, used when a file declares no action sign.
PAPER_ACTIONS = ("left", "right", "up", "down", "stay")
#: The most actions one agent may have (a table has one entry per state and action).
MAX_ACTIONS = 256


@dataclass(frozen=True)
class Actions:
    """The actions of one agent, in the order of its table's action axis.

    Examples
    --------
    >>> acts = Actions(("left", "stay"), ((-1, 0), (0, 0)))
    >>> len(acts), acts.index("stay"), acts.move("left")
    (2, 1, (-1, 0))
    """

    names: tuple[str, ...]
    moves: tuple[tuple[int, int], ...]

    def __len__(self) -> int:
        return len(self.names)

    def index(self, name: str) -> int:
        """The table index of action ``name``."""
        return self.names.index(name)

    def move(self, name: str) -> tuple[int, int]:
        """The move (dx, dy) of action ``name``."""
        return self.moves[self.index(name)]

    @property
    def reach(self) -> int:
        """The longest step any action makes (Chebyshev distance)."""
        return max((max(abs(dx), abs(dy)) for dx, dy in self.moves), default=0)


def agent_actions(interpretation: Interpretation, agent: str) -> Actions:
    """The actions ``agent`` can take, in table order.

    Raises
    ------
    LogicError
        When the agent has no action, or an action has no single move.

    Examples
    --------
    >>> from semiotics import load
    >>> from semiotics.logic import evaluate
    >>> agent_actions(evaluate(load("examples/paper.sign")), "typeB").names
    ('left', 'right', 'up', 'down', 'stay')
    """
    model = interpretation.require_model()
    sign = model.agent(agent)
    moves: dict[str, set[tuple[int, int]]] = {}
    for name, dx, dy in interpretation.facts("action"):
        if not all(isinstance(v, int) and not isinstance(v, bool) for v in (dx, dy)):
            raise LogicError(f"action {name}: a move is two integers, not ({dx}, {dy})", _fact_position(model, name),
                             "write the move as integers, e.g. action(jump, 2, 0)")
        moves.setdefault(str(name), set()).add((int(dx), int(dy)))
    agents = {s.name for s in model.signs_of_kind("agent")}
    for fact in model.facts:
        if fact.predicate == "agent_action" and fact.args and str(fact.args[0]) not in agents:
            raise LogicError(f"agent_action({', '.join(str(a) for a in fact.args)}): '{fact.args[0]}' is not an agent",
                             fact.position, "agents: " + ", ".join(sorted(agents)))
        if fact.predicate == "agent_action" and len(fact.args) == 2 and str(fact.args[0]) == agent \
                and str(fact.args[1]) not in moves:
            raise LogicError(f"agent_action({agent}, {fact.args[1]}): '{fact.args[1]}' is not an action",
                             fact.position, "actions: " + ", ".join(sorted(moves)))
    names = {str(a) for g, a in interpretation.facts("acts") if str(g) == agent}
    declared = {s.name: i for i, s in enumerate(model.signs_of_kind("action"))}

    def order(name: str) -> tuple[int, int, str]:
        if name in declared:
            return (0, declared[name], name)
        if name in PAPER_ACTIONS:
            return (1, PAPER_ACTIONS.index(name), name)
        return (2, 0, name)

    ordered = sorted(names, key=order)
    if len(ordered) > MAX_ACTIONS:
        raise LogicError(f"agent '{agent}' has {len(ordered)} actions; the limit is {MAX_ACTIONS}", sign.position)
    if not ordered:
        raise LogicError(f"agent '{agent}' has no action", sign.position,
                         "declare action signs, or list the agent's actions with agent_action facts")
    for name in ordered:
        if len(moves.get(name, ())) != 1:
            found = ", ".join(f"move{m}" for m in sorted(moves.get(name, ()))) or "none"
            raise LogicError(f"action '{name}' of '{agent}' must have exactly one move (found {found})",
                             sign.position)
    return Actions(tuple(ordered), tuple(next(iter(moves[n])) for n in ordered))


def _fact_position(model: Model, name: object) -> Position | None:
    for fact in model.facts:
        if fact.predicate in ("action", "move") and fact.args and fact.args[0] == name:
            return fact.position
    return None
