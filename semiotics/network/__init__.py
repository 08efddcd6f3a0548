"""The network stage: the semantic network of signs, and mappings between agents' states."""

from __future__ import annotations

from typing import Any

__all__ = ["build_network", "Mapping", "build_mapping"]


def __getattr__(name: str) -> Any:
    # Imported on first use: networkx (the semantic network) costs a fifth of a
    # second, which a command that only needs a mapping should not pay.
    if name == "build_network":
        from semiotics.network.graph import build_network

        return build_network
    if name in ("Mapping", "build_mapping"):
        from semiotics.network import mapping

        return getattr(mapping, name)
    raise AttributeError(f"module 'semiotics.network' has no attribute '{name}'")
