"""The text language of signs: the grammar (``sign.lark``), the parser, the syntax tree."""

from semiotics.grammar.parser import parse
from semiotics.grammar.syntax import Program, Text

__all__ = ["parse", "Program", "Text"]
