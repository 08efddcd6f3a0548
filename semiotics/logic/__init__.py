"""The logic stage: the Datalog engine, the prelude, and a model's interpretation.

:func:`evaluate` runs the prelude and a model's rules once and returns an
:class:`Interpretation`, which the network, the mapping, the worlds and the
experiments share.
"""

from semiotics.logic.inference import Interpretation, evaluate, parse_atom

__all__ = ["Interpretation", "evaluate", "parse_atom"]
