"""Places in source files, shared by every layer (errors point at them).

A :class:`Position` is a file, a 1-based line and column, and (optionally) the
:class:`Source` text, so that an error can quote the line and put a caret
under the column.
"""

from __future__ import annotations

from dataclasses import dataclass, field

__all__ = ["Source", "Position"]


@dataclass(frozen=True)
class Source:
    """A text and the file it came from, so errors can quote the line."""

    file: str
    text: str = field(repr=False)

    def line(self, number: int) -> str | None:
        """Line ``number`` (from 1) as the lexer counts lines: ended by ``\\n`` only
        (``str.splitlines`` would also end one at a form feed or U+0085).

        Examples
        --------
        >>> Source("f", "a\\x0cb\\r\\nc").line(1), Source("f", "a").line(2)
        ('a\\x0cb', None)
        """
        lines = self.text.split("\n")
        if self.text.endswith("\n"):
            lines.pop()
        if 1 <= number <= len(lines):
            return lines[number - 1].removesuffix("\r")
        return None


@dataclass(frozen=True)
class Position:
    """A place in a source file (1-based line and column).

    Examples
    --------
    >>> str(Position("paper.sign", 3, 7))
    'paper.sign:3:7'
    """

    file: str
    line: int
    column: int
    source: Source | None = field(default=None, compare=False, repr=False, hash=False)

    def __str__(self) -> str:
        if self.line <= 0:  # a whole file (a saved table, say), no line in it
            return self.file
        return f"{self.file}:{self.line}:{self.column}"

    def source_line(self) -> str | None:
        return None if self.source is None else self.source.line(self.line)

