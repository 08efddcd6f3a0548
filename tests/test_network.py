"""semiotics.network.graph: the semantic network and its exports."""

import io
import json

import networkx as nx

from semiotics.model.specs import Fact
from semiotics.network.graph import add_derived, build_network, to_dot, to_json


def test_nodes_carry_their_kind(paper_model):
    net = build_network(paper_model)
    assert isinstance(net, nx.MultiDiGraph)
    kinds = nx.get_node_attributes(net, "kind")
    assert kinds["typeA"] == "agent" and kinds["S3"] == "sensor" and kinds["food"] == "object"
    assert kinds['"@"'] == "constant" and kinds["object"] == "constant"
    assert kinds["world:paper"] == "world" and kinds["learner:greedy"] == "learner"
    assert kinds["experiment:fig4"] == "experiment"
    assert net.nodes["S2"]["cell"] == "0,-1"
    assert net.nodes["food"]["name"] == "F"
    assert "avoid(up)" in net.nodes["typeA"]["meaning"]


def test_binary_facts_are_edges_keyed_by_relation_with_positions(paper_model):
    net = build_network(paper_model)
    percepts = sorted(b for a, b, k in net.edges("typeB", keys=True) if k == "percept")
    assert percepts == ["S1", "S2", "S3", "S4", "S5"]
    edge = net.edges["typeB", "S3", "percept"]
    assert edge["slot"] == 2 and edge["position"].endswith(":29:30")
    assert net.has_edge("food", "object", key="is_a")
    assert net.edges["food", "object", "is_a"]["position"].endswith(":33:1")
    assert net.has_edge("food", '"F"', key="name")


def test_every_binary_fact_is_an_edge(paper_model):
    net = build_network(paper_model)
    binary = [f for f in paper_model.facts if len(f.args) == 2]
    fact_edges = [(a, b, k) for a, b, k, d in net.edges(keys=True, data=True) if d.get("position")]
    assert len(fact_edges) == len(binary)


def test_derived_edges_are_marked(paper_model):
    out = add_derived(build_network(paper_model), [Fact("shares", ("typeB", "typeA")), Fact("is_a", ("food", "object"))])
    assert out.edges["typeB", "typeA", "shares"]["derived"] is True
    assert out.edges["food", "object", "is_a"]["derived"] is False
    assert not build_network(paper_model).has_edge("typeB", "typeA")


def test_exports_read_back(paper_model):
    net = build_network(paper_model)
    buffer = io.BytesIO()
    nx.write_graphml(net, buffer)
    back = nx.read_graphml(io.BytesIO(buffer.getvalue()), force_multigraph=True)
    assert set(back.nodes) == set(net.nodes)
    assert back.number_of_edges() == net.number_of_edges()
    data = json.loads(to_json(net))
    assert len(data["nodes"]) == net.number_of_nodes()
    dot = to_dot(net)
    assert dot.startswith("digraph") and '"typeA" -> "S1" [label="percept"]' in dot
