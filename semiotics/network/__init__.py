"""The network stage: the semantic network of signs, and mappings between agents' states."""

from semiotics.network.graph import build_network
from semiotics.network.mapping import Mapping, build_mapping

__all__ = ["build_network", "Mapping", "build_mapping"]
