"""Plans over the signs: shortest action sequences in an agent's derived model.

An agent's :class:`~semiotics.network.dynamics.Dynamics` says, per state and
action, what each sensor reads after the step, or that it does not know. The
model becomes a graph of states (:func:`transition_graph`) in one of two ways:

``omit``
    A step the model determines completely is an edge; a step with an unknown
    reading is left out in that state. A plan is then certain under the model.
``any``
    A step with unknown readings leads to every state those readings allow
    (the all-outcomes determinization: the planner picks the readings). A plan
    is then one the world may allow, not one it must.

Either way a step that leaves the state as it was (staying, a move into an
obstacle) is left out: it never shortens a plan.

A :class:`Task` names a start state and the states a plan must pass through
(the food cells of a collect task, or the one observation of a reach task).
:func:`search` finds a shortest plan by breadth-first search or by A* with an
admissible heuristic (the largest exact distance to a goal not yet visited),
bounded by a node limit and a time limit.
"""

from __future__ import annotations

import heapq
import math
import time
from collections import deque
from dataclasses import dataclass

import numpy as np

from semiotics.errors import ConfigurationError
from semiotics.network.dynamics import Dynamics

__all__ = ["Graph", "Task", "Plan", "transition_graph", "count_edges", "search", "goal_distances",
           "UNKNOWN_MODES", "SEARCHES", "MAX_EDGES", "MAX_GOALS", "MAX_NODES"]

#: How a step with unknown readings is rendered (see the module docstring).
UNKNOWN_MODES = ("omit", "any")
#: The search algorithms :func:`search` runs.
SEARCHES = ("bfs", "astar")
#: The most edges (state, action, next state) one graph may hold, checked before it is built.
MAX_EDGES = 5_000_000
#: The most states a task may ask to visit (a search node is a state and the set visited).
MAX_GOALS = 16
#: The default node limit of :func:`search` (nodes stored; raise it with ``max_nodes``).
MAX_NODES = 1_000_000


@dataclass(frozen=True, eq=False)
class Graph:
    """An agent's derived model as a graph of states.

    Attributes
    ----------
    dynamics
        The model the graph was built from.
    unknown
        ``"omit"`` or ``"any"`` (see the module docstring).
    sources, actions, targets
        One entry per edge, sorted by source, action, target: from state
        ``sources[e]``, action ``actions[e]`` may lead to ``targets[e]``.
    offsets
        ``offsets[s]:offsets[s + 1]`` are the edges out of state ``s``.
    """

    dynamics: Dynamics
    unknown: str
    sources: np.ndarray
    actions: np.ndarray
    targets: np.ndarray
    offsets: np.ndarray

    @property
    def n_states(self) -> int:
        return self.dynamics.n_states

    @property
    def n_edges(self) -> int:
        return int(self.sources.size)

    def out(self, state: int) -> range:
        """The indexes of the edges out of ``state``."""
        return range(int(self.offsets[state]), int(self.offsets[state + 1]))


@dataclass(frozen=True)
class Task:
    """Start in ``start`` and pass through every state of ``visit`` (in any order).

    A reach task visits one state (a shortest plan ends there); a collect
    task visits the cells of the food items to be eaten.
    """

    start: int
    visit: tuple[int, ...]
    name: str


@dataclass(frozen=True)
class Plan:
    """The answer of :func:`search`.

    Attributes
    ----------
    solved
        False when no plan exists in the graph (the search was exhaustive).
    actions
        The action index of each step (empty when unsolved).
    states
        The state before the first step and after each step.
    nodes
        The search nodes stored (a node is a state and the goals visited).
    search
        ``"bfs"`` or ``"astar"``.
    """

    task: Task
    solved: bool
    actions: tuple[int, ...]
    states: tuple[int, ...]
    nodes: int
    search: str

    @property
    def length(self) -> int:
        return len(self.actions)


def count_edges(dynamics: Dynamics, unknown: str) -> int:
    """The edges :func:`transition_graph` would hold, self-loops included (an upper bound)."""
    known = dynamics.next >= 0
    if unknown == "omit":
        return int(known.all(axis=-1).sum())
    sizes = np.array([a.size for a in dynamics.axes], dtype=np.float64)
    per_pair = np.where(known, 1.0, sizes).prod(axis=-1)
    return int(min(per_pair.sum(), 2.0**62))


def transition_graph(dynamics: Dynamics, unknown: str = "omit", *, max_edges: int = MAX_EDGES) -> Graph:
    """The graph of ``dynamics``: an edge for each step the model allows.

    Raises
    ------
    ConfigurationError
        For an unknown mode, or more than ``max_edges`` edges (counted before
        any edge is made).

    Examples
    --------
    >>> from semiotics import load
    >>> from semiotics.logic import evaluate
    >>> from semiotics.network.dynamics import agent_dynamics
    >>> from semiotics.model.specs import WorldSpec
    >>> d = agent_dynamics(evaluate(load(open("examples/paper.sign").read())), "xy", WorldSpec("w", 3, 2))
    >>> g = transition_graph(d)
    >>> g.n_states, g.n_edges   # 3 x 2 cells, 7 moves between neighbours (both ways)
    (6, 14)
    >>> [d.actions.names[int(g.actions[e])] for e in g.out(d.state_index("0,0"))]
    ['right', 'down']
    """
    if unknown not in UNKNOWN_MODES:
        raise ConfigurationError(f"unknown readings are rendered as one of {', '.join(UNKNOWN_MODES)}, "
                                 f"not '{unknown}'")
    total = count_edges(dynamics, unknown)
    if total > max_edges:
        raise ConfigurationError(f"the model of '{dynamics.agent}' has up to {total:,} steps "
                                 f"(states x actions x outcomes); the limit is {max_edges:,}", None,
                                 "use --unknown omit, or an agent with fewer states")
    shape = dynamics.shape
    strides = np.array([math.prod(shape[k + 1:]) for k in range(len(shape))], dtype=np.int64)
    nxt = dynamics.next.astype(np.int64)
    known = nxt >= 0
    base = (np.where(known, nxt, 0) * strides).sum(axis=-1)  # (n_states, n_actions)
    parts: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
    n_states, n_actions = base.shape
    state_ids = np.broadcast_to(np.arange(n_states, dtype=np.int64)[:, None], base.shape)
    action_ids = np.broadcast_to(np.arange(n_actions, dtype=np.int64)[None, :], base.shape)
    full = known.all(axis=-1)
    parts.append((state_ids[full], action_ids[full], base[full]))
    if unknown == "any" and not full.all():
        # group the pairs by which sensors are unknown: one product of readings per group
        patterns, inverse = np.unique(~known[~full], axis=0, return_inverse=True)
        inverse = inverse.reshape(-1)
        s_part, a_part, b_part = state_ids[~full], action_ids[~full], base[~full]
        for p, pattern in enumerate(patterns):
            members = inverse == p
            combos = np.zeros(1, dtype=np.int64)
            for k in np.flatnonzero(pattern):
                combos = (combos[:, None] + np.arange(shape[k], dtype=np.int64)[None, :] * strides[k]).reshape(-1)
            parts.append((np.repeat(s_part[members], combos.size), np.repeat(a_part[members], combos.size),
                          (b_part[members][:, None] + combos[None, :]).reshape(-1)))
    sources = np.concatenate([p[0] for p in parts])
    actions = np.concatenate([p[1] for p in parts])
    targets = np.concatenate([p[2] for p in parts])
    moving = sources != targets
    sources, actions, targets = sources[moving], actions[moving], targets[moving]
    order = np.lexsort((targets, actions, sources))
    sources, actions, targets = sources[order], actions[order].astype(np.int16), targets[order]
    offsets = np.searchsorted(sources, np.arange(n_states + 1, dtype=np.int64)).astype(np.int64)
    return Graph(dynamics, unknown, sources, actions, targets, offsets)


def goal_distances(graph: Graph, goal: int) -> np.ndarray:
    """The fewest steps from every state to ``goal`` (-1 where it cannot be reached).

    Examples
    --------
    >>> from semiotics import load
    >>> from semiotics.logic import evaluate
    >>> from semiotics.network.dynamics import agent_dynamics
    >>> from semiotics.model.specs import WorldSpec
    >>> d = agent_dynamics(evaluate(load(open("examples/paper.sign").read())), "xy", WorldSpec("w", 3, 2))
    >>> goal_distances(transition_graph(d), d.state_index("2,1")).tolist()
    [3, 2, 2, 1, 1, 0]
    """
    dist = np.full(graph.n_states, -1, dtype=np.int64)
    dist[goal] = 0
    frontier = np.zeros(graph.n_states, dtype=bool)
    frontier[goal] = True
    level = 0
    while frontier.any():
        level += 1
        found = np.unique(graph.sources[frontier[graph.targets]])
        found = found[dist[found] < 0]
        dist[found] = level
        frontier[:] = False
        frontier[found] = True
    return dist


def search(graph: Graph, task: Task, method: str = "bfs", *, max_nodes: int = MAX_NODES,
           max_seconds: float | None = None) -> Plan:
    """A shortest plan for ``task`` in ``graph``, by breadth-first search or A*.

    A* orders nodes by steps so far plus the largest exact distance from the
    state to a goal not yet visited (:func:`goal_distances`): a plan must
    reach that goal, so the estimate never exceeds the true cost (admissible,
    and consistent). Both methods return a plan of the same, optimal length;
    ties between plans of that length are broken by action order.

    Raises
    ------
    ConfigurationError
        For a bad task (a state outside the model, too many goals), or when
        the search stores ``max_nodes`` nodes or runs ``max_seconds`` seconds
        (default: the ``max_seconds`` limit in force) without an answer.

    Examples
    --------
    >>> from semiotics import load
    >>> from semiotics.logic import evaluate
    >>> from semiotics.network.dynamics import agent_dynamics
    >>> from semiotics.model.specs import WorldSpec
    >>> d = agent_dynamics(evaluate(load(open("examples/paper.sign").read())), "xy", WorldSpec("w", 3, 2))
    >>> task = Task(d.state_index("0,0"), (d.state_index("2,0"), d.state_index("0,1")), "two cells")
    >>> plan = search(transition_graph(d), task, "astar")
    >>> plan.length, [d.actions.names[a] for a in plan.actions]
    (4, ['down', 'right', 'right', 'up'])
    """
    if method not in SEARCHES:
        raise ConfigurationError(f"the search is one of {', '.join(SEARCHES)}, not '{method}'")
    n = graph.n_states
    for state in (task.start, *task.visit):
        if not 0 <= state < n:
            raise ConfigurationError(f"state {state} is outside the model's {n} states")
    goals = tuple(dict.fromkeys(task.visit))
    if len(goals) > MAX_GOALS:
        raise ConfigurationError(f"a task may visit at most {MAX_GOALS} states, not {len(goals)}")
    if max_seconds is None:
        from semiotics.limits import current_limits

        max_seconds = current_limits().max_seconds
    bit = {g: 1 << i for i, g in enumerate(goals)}
    full = (1 << len(goals)) - 1
    start = (task.start, bit.get(task.start, 0))
    if method == "astar":
        distances = [goal_distances(graph, g) for g in goals]
        found, parent = _astar(graph, start, full, bit, distances, max_nodes, max_seconds)
    else:
        found, parent = _bfs(graph, start, full, bit, max_nodes, max_seconds)
    if found is None:
        return Plan(task, False, (), (), len(parent), method)
    steps: list[tuple[int, int]] = []
    node = found
    while node != start:
        prev, action = parent[node]
        steps.append((action, node[0]))
        node = prev
    steps.reverse()
    return Plan(task, True, tuple(a for a, _ in steps), (task.start, *(s for _, s in steps)), len(parent), method)


Node = tuple[int, int]


def _limit(nodes: int, max_nodes: int, deadline: float, max_seconds: float) -> None:
    if nodes >= max_nodes:
        raise ConfigurationError(f"the search stored {nodes:,} nodes without an answer (the node limit)", None,
                                 "raise it with --max-nodes N, or use --search astar")
    if time.monotonic() > deadline:
        raise ConfigurationError(f"the search ran {max_seconds:g} s without an answer (the time limit)", None,
                                 "raise it with --max-seconds N")


def _bfs(graph: Graph, start: Node, full: int, bit: dict[int, int], max_nodes: int,
         max_seconds: float) -> tuple[Node | None, dict[Node, tuple[Node, int]]]:
    deadline = time.monotonic() + max_seconds
    parent: dict[Node, tuple[Node, int]] = {start: (start, -1)}
    if start[1] == full:
        return start, parent
    queue = deque([start])
    sources_actions, targets, offsets = graph.actions, graph.targets, graph.offsets
    expanded = 0
    while queue:
        node = queue.popleft()
        expanded += 1
        state, mask = node
        for e in range(int(offsets[state]), int(offsets[state + 1])):
            t = int(targets[e])
            child = (t, mask | bit.get(t, 0))
            if child in parent:
                continue
            parent[child] = (node, int(sources_actions[e]))
            if child[1] == full:
                return child, parent
            queue.append(child)
        if len(parent) >= max_nodes or (expanded & 1023) == 0:
            _limit(len(parent), max_nodes, deadline, max_seconds)
    return None, parent


def _astar(graph: Graph, start: Node, full: int, bit: dict[int, int], distances: list[np.ndarray],
           max_nodes: int, max_seconds: float) -> tuple[Node | None, dict[Node, tuple[Node, int]]]:
    deadline = time.monotonic() + max_seconds
    goals = list(bit)
    table = np.stack(distances) if distances else np.zeros((0, graph.n_states), dtype=np.int64)

    def estimate(state: int, mask: int) -> int:
        best = 0
        for i in range(len(goals)):
            if not mask >> i & 1:
                d = int(table[i, state])
                if d < 0:
                    return -1  # a goal this state cannot reach: no plan through it
                best = max(best, d)
        return best

    parent: dict[Node, tuple[Node, int]] = {start: (start, -1)}
    cost = {start: 0}
    h0 = estimate(*start)
    if h0 < 0:
        return None, parent
    heap: list[tuple[int, int, int, Node]] = [(h0, h0, 0, start)]
    closed: set[Node] = set()
    counter = 0
    actions, targets, offsets = graph.actions, graph.targets, graph.offsets
    while heap:
        _, _, _, node = heapq.heappop(heap)
        if node in closed:
            continue
        if node[1] == full:
            return node, parent
        closed.add(node)
        state, mask = node
        g = cost[node] + 1
        for e in range(int(offsets[state]), int(offsets[state + 1])):
            t = int(targets[e])
            child = (t, mask | bit.get(t, 0))
            if child in closed or cost.get(child, g + 1) <= g:
                continue
            h = estimate(*child)
            if h < 0:
                continue
            cost[child] = g
            parent[child] = (node, int(actions[e]))
            counter += 1
            heapq.heappush(heap, (g + h, h, counter, child))
        if len(parent) >= max_nodes or (len(closed) & 1023) == 0:
            _limit(len(parent), max_nodes, deadline, max_seconds)
    return None, parent
