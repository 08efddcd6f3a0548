"""The project's exceptions (defined in :mod:`grammar.errors`, the lowest layer)."""

from grammar.errors import (
    ConfigurationError,
    DataError,
    ErrorGroup,
    LogicError,
    SemioticsError,
    SignReferenceError,
    SignSyntaxError,
)

__all__ = [
    "SemioticsError",
    "SignSyntaxError",
    "SignReferenceError",
    "LogicError",
    "ConfigurationError",
    "DataError",
    "ErrorGroup",
]
