"""The text language of signs: grammar, parser and syntax tree."""

from grammar.errors import (
    ConfigurationError,
    DataError,
    ErrorGroup,
    LogicError,
    SemioticsError,
    SignReferenceError,
    SignSyntaxError,
)
from grammar.parser import parse
from grammar.syntax import Position, Program, Source, Text

__all__ = [
    "parse",
    "Position",
    "Program",
    "Source",
    "Text",
    "SemioticsError",
    "SignSyntaxError",
    "SignReferenceError",
    "LogicError",
    "ConfigurationError",
    "DataError",
    "ErrorGroup",
]
