"""Ground facts, one a line, read column by column.

Files of data are mostly lines like ``w(n1, n2, 7).``. Building a syntax tree
for each (a clause, an atom, a constant and a position per term) costs more
than evaluating them. :func:`scan_facts` reads such lines into a
:class:`FactRun`: for each predicate the rows (the tuples the engine stores)
and, compactly, the line and column of each fact. Nothing else is built per
fact; a :class:`~semiotics.grammar.syntax.Clause` or a position is made only
when someone asks for it (an error, ``explain``, pretty-printing).

The lines read here are a strict subset of the language (one fact per line,
constants that are names, integers in 64 bits or finite floats, no strings,
no comment inside a fact); the first line that is anything else ends the run,
and the parser reads on from that line.
"""

from __future__ import annotations

import math
import re
from array import array
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

from semiotics.limits import INT64_MAX, INT64_MIN
from semiotics.positions import Position, Source

__all__ = ["FactRun", "FactColumns", "scan_facts"]

# Blank or comment lines, then one fact filling its line (a comment may follow).
_LINE = re.compile(
    r"((?:[ \t\f\r]*(?:#[^\n]*)?\n)*)"  # lines holding nothing
    r"([ \t]*)([A-Za-z_][A-Za-z0-9_]*)[ \t]*\(([^()\"#?\n]*)\)[ \t]*\.[ \t\f\r]*(?:#[^\n]*)?(?:\n|\Z)"
)
_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*|_[A-Za-z0-9_]+")  # a lone '_' is the anonymous variable
_INT = re.compile(r"[+-]?[0-9]+")
_FLOAT = re.compile(r"[+-]?(?:[0-9]+\.[0-9]+(?:[eE][+-]?[0-9]+)?|[0-9]+[eE][+-]?[0-9]+)")
# Words that begin another statement where a fact's predicate would stand.
_KEYWORDS = frozenset({"sign", "query", "include", "world", "learner", "experiment"})


@dataclass(eq=False)
class FactColumns:
    """The facts of one predicate in a run: rows, and where each was written."""

    rows: list[tuple[Any, ...]] = field(default_factory=list)
    lines: array[int] = field(default_factory=lambda: array("q"))
    columns: array[int] = field(default_factory=lambda: array("q"))


@dataclass(frozen=True, eq=False)
class FactRun:
    """Ground facts read from consecutive lines of ``source``, by predicate.

    ``start`` and ``end`` are the offsets of the lines read (``end`` is a
    line start, or the end of the text); ``count`` is how many facts there are.
    Two runs are equal when they hold the same facts in the same order.

    Examples
    --------
    >>> run = scan_facts(Source("<s>", "edge(a, b).\\nedge(b, 3).\\n"), 0)
    >>> run.count, run.columns["edge"].rows
    (2, [('a', 'b'), ('b', 3)])
    >>> run.position("edge", 1)
    Position(file='<s>', line=2, column=1)
    """

    source: Source
    start: int
    end: int
    count: int
    columns: dict[str, FactColumns] = field(repr=False)

    def position(self, predicate: str, index: int) -> Position:
        """Where the ``index``-th fact of ``predicate`` in this run was written."""
        found = self.columns[predicate]
        return Position(self.source.file, found.lines[index], found.columns[index], self.source)

    def positions(self, predicate: str) -> Iterator[Position]:
        """Where each fact of ``predicate`` was written, in order."""
        found, file, source = self.columns[predicate], self.source.file, self.source
        for line, column in zip(found.lines, found.columns, strict=True):
            yield Position(file, line, column, source)


def _constant(part: str) -> Any:
    """The constant a term's text stands for; None when the fast reading does not take it."""
    text = part.strip(" \t\f\r")
    if _NAME.fullmatch(text):
        return text
    if _INT.fullmatch(text):
        if len(text.lstrip("+-").lstrip("0")) > 19 or not INT64_MIN <= int(text) <= INT64_MAX:
            return None  # the parser reports it
        return int(text)
    if _FLOAT.fullmatch(text):
        value = float(text)
        return value if math.isfinite(value) else None
    return None


def scan_facts(source: Source, start: int) -> FactRun:
    """The facts, one a line, from offset ``start`` (a line start) of ``source``.

    Reading stops at the first line that is not a plain fact (see the module's
    docstring); the run ends there (it may hold no fact).
    """
    text = source.text
    columns: dict[str, FactColumns] = {}
    constants: dict[str, Any] = {}
    get = constants.get
    at, count = start, 0
    line = text.count("\n", 0, start) + 1
    match = _LINE.match
    while True:
        # match, not finditer: a search would try every later offset (quadratic on blank lines)
        found_line = match(text, at)
        if found_line is None:
            break
        skip, indent, predicate, args = found_line.groups()
        parts = args.split(",")
        row = tuple(map(get, parts))
        if None in row:
            for part in parts:
                if part not in constants:
                    constants[part] = _constant(part)
            row = tuple(map(get, parts))
            if None in row:
                break
        found = columns.get(predicate)
        if found is None:
            if predicate in _KEYWORDS:
                break
            found = columns[predicate] = FactColumns()
        elif len(found.rows[0]) != len(row):
            break  # two arities: the parser reads it, the arity check reports it
        if skip:
            line += skip.count("\n")
        found.rows.append(row)
        found.lines.append(line)
        found.columns.append(len(indent) + 1)
        line += 1
        count += 1
        at = found_line.end()
    return FactRun(source, start, at, count, columns)
