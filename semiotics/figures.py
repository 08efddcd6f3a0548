"""A picture of the semantic network (matplotlib, no display needed)."""

from __future__ import annotations

import io
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import networkx as nx

__all__ = ["network_png", "figure_png", "KIND_COLOURS"]

#: Colour of each node kind in the picture.
KIND_COLOURS = {
    "agent": "#d62728",
    "sensor": "#1f77b4",
    "object": "#2ca02c",
    "action": "#9467bd",
    "constant": "#bbbbbb",
    "world": "#8c564b",
    "learner": "#e377c2",
    "experiment": "#ff7f0e",
}

# Columns, left to right: what uses what.
_LAYERS = {"experiment": 0, "world": 1, "learner": 1, "agent": 2, "sensor": 3, "action": 3,
           "object": 4, "constant": 5}


def network_png(graph: nx.MultiDiGraph, title: str = "") -> bytes:
    """Draw ``graph`` in columns by node kind and return the PNG bytes.

    Agents, sensors and objects have distinct colours, explained in a legend;
    derived edges are dashed. Labels sit beside their nodes on a white
    ground, shortened where long, so they neither overflow nor hide edges.
    """
    import networkx as nx
    from matplotlib.lines import Line2D

    plt = _pyplot()
    simple = nx.DiGraph()
    for node, data in sorted(graph.nodes(data=True), key=lambda item: _natural(str(item[0]))):
        simple.add_node(node, layer=_LAYERS.get(str(data.get("kind")), 5))
    relations: dict[tuple[str, str], list[str]] = {}
    derived: set[tuple[str, str]] = set()
    for a, b, data in graph.edges(data=True):
        relations.setdefault((a, b), []).append(str(data.get("relation", "")))
        if data.get("derived"):
            derived.add((a, b))
        simple.add_edge(a, b)
    positions = nx.multipartite_layout(simple, subset_key="layer", align="vertical") if simple else {}
    height = max(6.0, 0.32 * max((sum(1 for _, d in simple.nodes(data=True) if d["layer"] == k)
                                  for k in set(_LAYERS.values())), default=1))
    fig, ax = plt.subplots(figsize=(14, height))
    colours = [KIND_COLOURS.get(str(graph.nodes[n].get("kind")), "#bbbbbb") for n in simple]
    solid = [e for e in simple.edges if e not in derived]
    nx.draw_networkx_edges(simple, positions, edgelist=solid, ax=ax, alpha=0.35, arrows=True,
                           arrowsize=8, node_size=500)
    nx.draw_networkx_edges(simple, positions, edgelist=sorted(derived), ax=ax, alpha=0.6, style="dashed",
                           edge_color="#ff7f0e", arrows=True, arrowsize=8, node_size=500)
    nx.draw_networkx_nodes(simple, positions, ax=ax, node_color=colours, node_size=500, alpha=0.9)
    spread = 1.0 / max(len(simple), 1)
    below = {n: (x, y - 0.05 - 0.5 * spread) for n, (x, y) in positions.items()}
    labels = {n: _short(str(graph.nodes[n].get("label", n))) for n in simple}
    nx.draw_networkx_labels(simple, below, labels=labels, ax=ax, font_size=7,
                            bbox={"boxstyle": "round,pad=0.15", "facecolor": "white", "edgecolor": "none",
                                  "alpha": 0.85})
    if len(relations) <= 150:
        edge_labels = {e: ", ".join(sorted(set(r))) for e, r in relations.items()}
        nx.draw_networkx_edge_labels(simple, positions, edge_labels=edge_labels, ax=ax, font_size=5,
                                     alpha=0.7, label_pos=0.6)
    present = {str(d.get("kind")) for _, d in graph.nodes(data=True)}
    handles = [Line2D([0], [0], marker="o", linestyle="", markersize=9, color=colour, label=kind)
               for kind, colour in KIND_COLOURS.items() if kind in present]
    if derived:
        handles.append(Line2D([0], [0], linestyle="--", color="#ff7f0e", label="derived"))
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=8, frameon=True)
    ax.set_title(title or "semantic network")
    ax.margins(x=0.06, y=0.06)  # room for the outermost labels
    ax.axis("off")
    return figure_png(fig, dpi=110)


def _natural(name: str) -> tuple[Any, ...]:
    """Sort key: S2 before S10."""
    import re

    return tuple(int(part) if part.isdigit() else part for part in re.split(r"(\d+)", name))


def _short(label: str, width: int = 18) -> str:
    """A label of at most ``width`` characters (an ellipsis in the middle)."""
    if len(label) <= width:
        return label
    keep = (width - 1) // 2
    return label[:keep] + "\u2026" + label[-(width - 1 - keep):]


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def figure_png(fig, dpi: int = 120) -> bytes:  # type: ignore[no-untyped-def]
    """Lay out a matplotlib figure, render it as PNG bytes and close it."""
    plt = _pyplot()
    fig.tight_layout()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=dpi)
    plt.close(fig)
    return buffer.getvalue()
