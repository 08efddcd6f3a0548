"""The one exception hierarchy of the project.

Every error a user can cause derives from :class:`SemioticsError`. Errors that
point into a ``.sign`` file carry a :class:`~semiotics.positions.Position`, and
``str(error)`` renders the compiler-style report::

    paper.sign:12:5: error: unknown sign 'S10' in the percept of 'typeA'
        percept S1, S10
                    ^
    did you mean 'S1'?

The hierarchy lives at the root of the package, below every layer, so that
every layer raises the same errors.
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from semiotics.positions import Position

__all__ = [
    "SemioticsError",
    "SignSyntaxError",
    "SignReferenceError",
    "LogicError",
    "ConfigurationError",
    "UsageError",
    "DataError",
    "ErrorGroup",
    "visible",
]


class SemioticsError(Exception):
    """Root of every error the project raises for bad user input.

    Parameters
    ----------
    message
        What is wrong, in words.
    position
        Where, when the error points into a source file.
    hint
        An extra line, such as what was expected or the closest valid name.
    code
        A stable, machine-readable name of the kind of error (such as
        ``unsafe-negation``); each class has a default (``syntax-error``,
        ``logic-error``, ...). The README lists the codes.

    Examples
    --------
    >>> LogicError("no", code="cyclic-negation").code, LogicError("no").code
    ('cyclic-negation', 'logic-error')
    """

    kind = "error"
    #: The code of an error of this class when none is given.
    default_code = "error"

    def __init__(
        self,
        message: str,
        position: Position | None = None,
        hint: str | None = None,
        *,
        code: str | None = None,
    ) -> None:
        super().__init__(message)
        self.message = message
        self.position = position
        self.hint = hint
        self.code = code or self.default_code

    def as_dict(self) -> dict[str, str | int | None]:
        """The error as plain data (for JSON output): code, message, place, hint."""
        pos = self.position
        return {
            "code": self.code,
            "message": self.message,
            "file": pos.file if pos else None,
            "line": pos.line if pos else None,
            "column": pos.column if pos else None,
            "hint": self.hint,
        }

    def __str__(self) -> str:
        return self.render()

    def render(self) -> str:
        """Return the full report: location, message, source line, caret, hint."""
        pos = self.position
        if pos is None:
            head = visible(f"error: {self.message}", keep="\n")
            return head if self.hint is None else f"{head}\n{visible(self.hint, keep=chr(10))}"
        lines = [visible(f"{pos}: error: {self.message}", keep="\n")]
        source_line = pos.source_line()
        if source_line is not None:
            shown, caret = _excerpt(source_line.expandtabs(1).rstrip("\n"), max(pos.column - 1, 0))
            # Control characters are shown escaped (a file cannot clear the terminal); the caret follows.
            shown, caret = visible(shown), len(visible(shown[:caret]))
            lines.append(f"    {shown}")
            lines.append("    " + " " * caret + "^")
        if self.hint:
            lines.append(visible(self.hint, keep="\n"))
        return "\n".join(lines)

    def sort_key(self) -> tuple[str, int, int]:
        """Order errors by file, line and column (errors without a place last)."""
        pos = self.position
        if pos is None:
            return ("\uffff", 0, 0)
        return (pos.file, pos.line, pos.column)


#: Characters shown escaped in reports: C0 and C1 controls, DEL, the format
#: characters that reorder or hide text (bidirectional overrides, zero widths,
#: line separators), and the Unicode noncharacters.
_HIDDEN = re.compile("[\x00-\x1f\x7f-\x9f\u200b-\u200f\u2028-\u202e\u2066-\u2069\ufeff\ufdd0-\ufdef"
                     + "".join(chr(p * 0x10000 + 0xFFFE) + chr(p * 0x10000 + 0xFFFF) for p in range(17)) + "]")


def visible(text: str, keep: str = "") -> str:
    r"""``text`` with every control character (but those in ``keep``) written as an escape.

    Examples
    --------
    >>> visible("a\x1b[2Jb\u202e")
    'a\\x1b[2Jb\\u202e'
    >>> visible("two\nlines", keep="\n")
    'two\nlines'
    """
    if text.isprintable() or _HIDDEN.search(text) is None:  # (controls, format characters, noncharacters: not printable)
        return text
    return _HIDDEN.sub(lambda m: m.group() if m.group() in keep else ascii(m.group())[1:-1], text)


_EXCERPT = 100  # characters of a long source line shown either side of the column


def _excerpt(line: str, column: int) -> tuple[str, int]:
    """The part of ``line`` around ``column`` (0-based), and the caret's place in it."""
    if len(line) <= 2 * _EXCERPT:
        return line, column
    start = max(column - _EXCERPT, 0)
    end = min(column + _EXCERPT, len(line))
    head = "..." if start > 0 else ""
    tail = "..." if end < len(line) else ""
    return head + line[start:end] + tail, column - start + len(head)


class SignSyntaxError(SemioticsError):
    """Raised when a ``.sign`` text is not in the language: a character no token
    starts with, or a token where the grammar expects another."""

    default_code = "syntax-error"


class SignReferenceError(SemioticsError):
    """Raised when a name refers to nothing (an unknown sign, world, learner,
    agent, predicate or include file), or when a name is defined twice, or when
    includes form a cycle."""

    default_code = "reference-error"


class LogicError(SemioticsError):
    """Raised for rules the inference engine cannot evaluate soundly: unsafe
    variables, negation through recursion, a predicate used with two arities,
    or a mapping between agents that the rules do not support, or rules that
    derive more facts than the fact budget allows."""

    default_code = "logic-error"


class ConfigurationError(SemioticsError):
    """Raised for settings that are unknown, missing, of the wrong type or out
    of range (world, learner and experiment blocks, CLI options, API
    arguments)."""


class UsageError(ConfigurationError):
    """Raised for a command line whose options do not go together, or whose value
    the parser could not judge alone (an empty output path): bad usage, exit status 2."""

    default_code = "bad-usage"


class DataError(SemioticsError):
    """Raised for saved data that does not fit: a table of the wrong shape, for
    other sensors, holding objects, or a damaged file."""

    default_code = "data-error"


class ErrorGroup(SemioticsError):
    """Several errors found in one pass (``semiotics check`` reports them all).

    Examples
    --------
    >>> group = ErrorGroup([ConfigurationError("a"), ConfigurationError("b")])
    >>> len(group.errors)
    2
    """

    default_code = "several-errors"

    def __init__(self, errors: Iterable[SemioticsError]) -> None:
        self.errors = sorted(errors, key=lambda e: e.sort_key())
        first = self.errors[0] if self.errors else None
        super().__init__(
            f"{len(self.errors)} errors",
            first.position if first else None,
        )

    def render(self) -> str:
        return "\n".join(e.render() for e in self.errors)
