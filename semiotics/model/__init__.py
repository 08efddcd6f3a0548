"""The model stage: a ``.sign`` file's signs, facts, rules and blocks as frozen specifications.

:func:`load` reads a file (and its includes), validates it and returns a
:class:`Model`; :mod:`~semiotics.model.specs` holds the dataclasses passed to
the layers above.
"""

from semiotics.model.model import Model, load

__all__ = ["Model", "load"]
