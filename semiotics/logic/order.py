"""The dependency order of predicates: strongly connected components, in topological order.

Stratifying a program needs only this, and importing networkx for it would
cost every ``semiotics check`` a fifth of a second; the network stage still
uses networkx for the semantic network.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Hashable, Iterable
from typing import TypeVar

Node = TypeVar("Node", bound=Hashable)

__all__ = ["components_in_order", "shortest_path"]


def components_in_order(nodes: Iterable[Node], edges: Iterable[tuple[Node, Node]]) -> list[list[Node]]:
    """The strongly connected components of a directed graph, each before every
    component it has an edge to (Tarjan's algorithm, without recursion); of the
    components free to go next, the one whose first member was seen first.

    Examples
    --------
    >>> components_in_order("abcd", [("a", "b"), ("b", "a"), ("b", "c"), ("d", "c")])
    [['a', 'b'], ['d'], ['c']]
    """
    successors: dict[Node, list[Node]] = {}
    for node in nodes:
        successors.setdefault(node, [])
    for a, b in edges:
        successors.setdefault(a, []).append(b)
        successors.setdefault(b, [])
    index: dict[Node, int] = {}
    low: dict[Node, int] = {}
    on_stack: set[Node] = set()
    stack: list[Node] = []
    found: list[list[Node]] = []
    for root in successors:
        if root in index:
            continue
        work: list[tuple[Node, int]] = [(root, 0)]
        while work:
            node, i = work.pop()
            if i == 0:
                index[node] = low[node] = len(index)
                stack.append(node)
                on_stack.add(node)
            children = successors[node]
            if i < len(children):
                work.append((node, i + 1))
                child = children[i]
                if child not in index:
                    work.append((child, 0))
                elif child in on_stack:
                    low[node] = min(low[node], index[child])
                continue
            if work:  # back in the parent: pass the low link up
                parent = work[-1][0]
                low[parent] = min(low[parent], low[node])
            if low[node] == index[node]:
                component = []
                while True:
                    member = stack.pop()
                    on_stack.discard(member)
                    component.append(member)
                    if member == node:
                        break
                order = {n: k for k, n in enumerate(successors)}
                found.append(sorted(component, key=order.__getitem__))
    return _in_order(found, successors)


def _in_order(found: list[list[Node]], successors: dict[Node, list[Node]]) -> list[list[Node]]:
    """The components topologically sorted, of those free to go next the one whose
    first member was seen first (so independent rules keep the file's order)."""
    import heapq

    first = {node: k for k, node in enumerate(successors)}
    of = {node: c for c, component in enumerate(found) for node in component}
    after: list[set[int]] = [set() for _ in found]
    waiting = [0] * len(found)
    for node, children in successors.items():
        for child in children:
            a, b = of[node], of[child]
            if a != b and b not in after[a]:
                after[a].add(b)
                waiting[b] += 1
    ready = [(first[found[c][0]], c) for c in range(len(found)) if waiting[c] == 0]
    heapq.heapify(ready)
    ordered: list[list[Node]] = []
    while ready:
        _, c = heapq.heappop(ready)
        ordered.append(found[c])
        for b in after[c]:
            waiting[b] -= 1
            if waiting[b] == 0:
                heapq.heappush(ready, (first[found[b][0]], b))
    return ordered


def shortest_path(edges: Iterable[tuple[Node, Node]], start: Node, goal: Node) -> list[Node]:
    """A shortest path from ``start`` to ``goal`` (breadth first); ``[start]`` when
    they are one node or no path joins them.

    Examples
    --------
    >>> shortest_path([("a", "b"), ("b", "c"), ("a", "c")], "a", "c")
    ['a', 'c']
    """
    if start == goal:
        return [start]
    successors: dict[Node, list[Node]] = {}
    for a, b in edges:
        successors.setdefault(a, []).append(b)
    previous: dict[Node, Node] = {start: start}
    queue = deque([start])
    while queue and goal not in previous:
        node = queue.popleft()
        for child in successors.get(node, ()):
            if child not in previous:
                previous[child] = node
                queue.append(child)
    if goal not in previous:
        return [start]
    path = [goal]
    while path[-1] != start:
        path.append(previous[path[-1]])
    return path[::-1]
