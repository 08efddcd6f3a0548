"""semiotics.logic.order against networkx: the same components, in a topological order."""

import random

import networkx as nx
import pytest

from semiotics.logic.order import components_in_order, shortest_path


@pytest.mark.parametrize("seed", range(20))
def test_components_and_their_order_agree_with_networkx(seed):
    rng = random.Random(seed)
    nodes = [f"p{i}" for i in range(rng.randint(1, 30))]
    edges = [(rng.choice(nodes), rng.choice(nodes)) for _ in range(rng.randint(0, 60))]
    found = components_in_order(nodes, edges)
    graph = nx.DiGraph()
    graph.add_nodes_from(nodes)
    graph.add_edges_from(edges)
    assert sorted(map(sorted, found)) == sorted(map(sorted, nx.strongly_connected_components(graph)))
    position = {node: k for k, component in enumerate(found) for node in component}
    assert all(position[a] <= position[b] for a, b in edges)  # every edge points forward (or inside)
    for a, b in edges[:5]:
        path = shortest_path(edges, a, b)
        assert len(path) == (1 if a == b else nx.shortest_path_length(graph, a, b) + 1)
