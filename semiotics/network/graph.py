"""The semantic network: signs and constants as nodes, binary facts as edges."""

from __future__ import annotations

import json
from collections.abc import Iterable
from typing import TYPE_CHECKING

import networkx as nx

from semiotics.grammar.syntax import Value, format_value

if TYPE_CHECKING:
    from semiotics.model import Model
    from semiotics.model.specs import Fact

__all__ = ["build_network", "node_id", "add_derived", "to_dot", "to_json"]


def node_id(value: Value) -> str:
    """The node of a constant: sign names as they are, strings quoted.

    Examples
    --------
    >>> from semiotics.grammar.syntax import Text
    >>> node_id("food"), node_id(Text("@")), node_id(3)
    ('food', '"@"', '3')
    """
    return format_value(value)


def _add_constant(graph: nx.MultiDiGraph, value: Value) -> str:
    node = node_id(value)
    if node not in graph:
        graph.add_node(node, kind="constant", label=node)
    return node


def _add_fact_edges(graph: nx.MultiDiGraph, facts: Iterable[Fact], derived: bool) -> None:
    for fact in facts:
        if len(fact.args) != 2:
            continue
        a = _add_constant(graph, fact.args[0])
        b = _add_constant(graph, fact.args[1])
        graph.add_edge(
            a,
            b,
            key=fact.predicate,
            relation=fact.predicate,
            position=str(fact.position) if fact.position else "",
            derived=derived,
        )


def build_network(model: Model) -> nx.MultiDiGraph:
    """Build the semantic network of a model.

    Nodes are signs (``kind`` object, sensor, agent or action), blocks
    (world, learner, experiment) and the constants facts mention
    (``kind`` constant). Every binary fact becomes an edge keyed by its
    relation, with its source ``position``; sensors carry their ``cell``, signs
    their paper ``name`` and ``meaning`` rules as node attributes. Facts of
    other arities stay in :attr:`Model.facts`.

    Examples
    --------
    >>> from semiotics import load
    >>> net = build_network(load('sign S1 { percept cell(0, 0) }  sign b { percept S1 }'))
    >>> net.nodes["S1"]["kind"], list(net.edges("b", keys=True))
    ('sensor', [('b', 'S1', 'percept')])
    """
    graph = nx.MultiDiGraph(name=model.files[0] if model.files else "")
    for sign in model.signs:
        attrs: dict[str, object] = {
            "kind": sign.kind,
            "label": sign.name,
            "position": str(sign.position) if sign.position else "",
        }
        if sign.label is not None:
            attrs["name"] = sign.label.value
        if sign.cell is not None:
            attrs["cell"] = f"{sign.cell[0]},{sign.cell[1]}"
            attrs["dx"], attrs["dy"] = sign.cell
        if sign.move is not None:
            attrs["move"] = f"{sign.move[0]},{sign.move[1]}"
        if sign.coordinates:
            attrs["coordinates"] = True
        if sign.meaning:
            attrs["meaning"] = "\n".join(str(rule) for rule in sign.meaning)
        graph.add_node(sign.name, **attrs)
    _add_fact_edges(graph, model.facts, derived=False)
    for sign in model.signs:
        for i, sensor in enumerate(sign.sensors):
            graph.edges[sign.name, sensor, "percept"]["slot"] = i
    for world in model.worlds:
        node = f"world:{world.name}"
        graph.add_node(node, kind="world", label=world.name, size=f"{world.width}x{world.height}",
                       food=world.food, border=world.border)
        if world.border in graph:
            graph.add_edge(node, world.border, key="border", relation="border", derived=False)
    for learner in model.learners:
        graph.add_node(f"learner:{learner.name}", kind="learner", label=learner.name,
                       policy=learner.policy, alpha=learner.alpha, gamma=learner.gamma,
                       epsilon=learner.epsilon, temperature=learner.temperature,
                       init=str(learner.init), update=learner.update)
    for exp in model.experiments:
        node = f"experiment:{exp.name}"
        graph.add_node(node, kind="experiment", label=exp.name, steps=exp.steps, runs=exp.runs,
                       transfer=exp.transfer)
        graph.add_edge(node, f"world:{exp.world}", key="world", relation="world", derived=False)
        for role, arm in (("source", exp.source), ("target", exp.target)):
            graph.add_edge(node, arm.agent, key=role, relation=role, derived=False)
            graph.add_edge(node, f"learner:{arm.learner}", key=f"{role}_learner",
                           relation=f"{role}_learner", derived=False)
    return graph


def add_derived(graph: nx.MultiDiGraph, facts: Iterable[Fact]) -> nx.MultiDiGraph:
    """A copy of ``graph`` with derived binary facts added as ``derived`` edges."""
    out = graph.copy()
    existing = {(a, b, k) for a, b, k in out.edges(keys=True)}
    fresh = [
        f for f in facts
        if len(f.args) == 2 and (node_id(f.args[0]), node_id(f.args[1]), f.predicate) not in existing
    ]
    _add_fact_edges(out, fresh, derived=True)
    return out


def _dot_quote(text: object) -> str:
    return '"' + str(text).replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'


_DOT_SHAPES = {"agent": "box", "sensor": "ellipse", "object": "diamond", "constant": "plaintext",
               "world": "house", "learner": "component", "experiment": "folder", "action": "cds"}


def to_dot(graph: nx.MultiDiGraph) -> str:
    """The network in Graphviz DOT (written here, so no pydot is needed)."""
    lines = ["digraph semantic_network {", "  rankdir=LR;"]
    for node, data in graph.nodes(data=True):
        shape = _DOT_SHAPES.get(str(data.get("kind")), "ellipse")
        lines.append(f"  {_dot_quote(node)} [shape={shape}, label={_dot_quote(data.get('label', node))}];")
    for a, b, data in graph.edges(data=True):
        style = ", style=dashed" if data.get("derived") else ""
        lines.append(f"  {_dot_quote(a)} -> {_dot_quote(b)} [label={_dot_quote(data.get('relation', ''))}{style}];")
    lines.append("}")
    return "\n".join(lines) + "\n"


def to_json(graph: nx.MultiDiGraph) -> str:
    """The network as node-link JSON."""
    data = nx.node_link_data(graph, edges="edges")
    return json.dumps(data, indent=2, sort_keys=True, default=str) + "\n"
