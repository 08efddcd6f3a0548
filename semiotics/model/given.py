"""A model's clauses and given facts, with runs of plain facts kept columnar.

A data file of a million facts becomes a few
:class:`~semiotics.grammar.facts.FactRun` objects (rows and positions by
predicate), not a million clauses. :class:`Clauses` and :class:`Facts` are the
sequences the model shows: reading them one by one builds the clauses and
:class:`~semiotics.model.specs.Fact` objects, once; the engine and the checks
read the runs' columns directly (:meth:`Facts.parts`).
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Sequence
from typing import Any, overload

from semiotics.grammar.facts import FactRun
from semiotics.grammar.parser import fact_clauses
from semiotics.grammar.syntax import Clause, Const
from semiotics.model.specs import Fact

__all__ = ["Clauses", "Facts"]


class _Lazy:
    """A sequence of parts, some runs of facts, each run read one by one on first use."""

    __slots__ = ("_parts", "_items", "_length")

    def __init__(self, parts: Iterable[Any]) -> None:
        self._parts: tuple[Any, ...] = tuple(parts)
        self._items: tuple[Any, ...] | None = None
        self._length = sum(p.count if isinstance(p, FactRun) else 1 for p in self._parts)

    def _expand(self, run: FactRun) -> Iterable[Any]:
        raise NotImplementedError

    def _all(self) -> tuple[Any, ...]:
        if self._items is None:
            items: list[Any] = []
            for part in self._parts:
                if isinstance(part, FactRun):
                    items.extend(self._expand(part))
                else:
                    items.append(part)
            self._items = tuple(items)
        return self._items

    def __len__(self) -> int:
        return self._length

    def __iter__(self) -> Iterator[Any]:
        return iter(self._all())

    def __hash__(self) -> int:
        return hash(self._all())

    def __repr__(self) -> str:
        return f"{type(self).__name__}({len(self)} items)"


class Clauses(_Lazy, Sequence[Clause]):
    """The file's own clauses (facts and rules) in order.

    Examples
    --------
    >>> from semiotics.grammar.parser import parse
    >>> clauses = Clauses(parse("e(a, b).\\ne(b, c).\\np(?x) :- e(?x, _).", columnar=True).statements)
    >>> len(clauses), [str(c) for c in clauses.rules]
    (3, ['p(?x) :- e(?x, _).'])
    >>> str(clauses[1]), str(clauses[1].head.position)
    ('e(b, c).', '<string>:2:1')
    """

    __slots__ = ("rules",)

    def __init__(self, parts: Iterable[Clause | FactRun]) -> None:
        super().__init__(parts)
        #: The clauses with a body, in order.
        self.rules: tuple[Clause, ...] = tuple(p for p in self._parts if isinstance(p, Clause) and not p.is_fact)

    def _expand(self, run: FactRun) -> Iterable[Clause]:
        return fact_clauses(run)

    def __eq__(self, other: object) -> bool:
        if isinstance(other, (Clauses, tuple)):
            return self._all() == tuple(other)
        return NotImplemented

    __hash__ = _Lazy.__hash__

    @overload
    def __getitem__(self, index: int) -> Clause: ...
    @overload
    def __getitem__(self, index: slice) -> tuple[Clause, ...]: ...
    def __getitem__(self, index: int | slice) -> Clause | tuple[Clause, ...]:
        return self._all()[index]  # type: ignore[no-any-return]

    def head_predicates(self) -> set[str]:
        """The predicates of every clause's head (the runs' without reading them one by one)."""
        found: set[str] = set()
        for part in self._parts:
            if isinstance(part, FactRun):
                found.update(part.columns)
            else:
                found.add(part.head.predicate)
        return found


class Facts(_Lazy, Sequence[Fact]):
    """Every extensional fact, in order: those the signs stand for, then the file's.

    Examples
    --------
    >>> from semiotics.grammar.parser import parse
    >>> run = parse("e(a, b).\\ne(b, 2).", columnar=True).statements[0]
    >>> facts = Facts([(Fact("s", ("x",)),), run])
    >>> len(facts), [str(f) for f in facts], str(facts[2].position)
    (3, ['s(x)', 'e(a, b)', 'e(b, 2)'], '<string>:2:1')
    """

    __slots__ = ()

    def __init__(self, parts: Iterable[tuple[Fact, ...] | FactRun]) -> None:
        flat: list[Fact | FactRun] = []
        for part in parts:
            if isinstance(part, tuple):
                flat.extend(part)
            else:
                flat.append(part)
        super().__init__(flat)

    def _expand(self, run: FactRun) -> Iterable[Fact]:
        for clause in fact_clauses(run):
            head = clause.head
            yield Fact(head.predicate, tuple(a.value for a in head.args if isinstance(a, Const)), head.position)

    def __eq__(self, other: object) -> bool:
        if isinstance(other, (Facts, tuple)):
            return self._all() == tuple(other)
        return NotImplemented

    __hash__ = _Lazy.__hash__

    @overload
    def __getitem__(self, index: int) -> Fact: ...
    @overload
    def __getitem__(self, index: slice) -> tuple[Fact, ...]: ...
    def __getitem__(self, index: int | slice) -> Fact | tuple[Fact, ...]:
        return self._all()[index]  # type: ignore[no-any-return]

    def parts(self) -> Iterator[Fact | FactRun]:
        """The facts as they are held: single facts, and runs read column by column."""
        return iter(self._parts)

    def predicates(self) -> set[str]:
        """The predicates of every fact (the runs' without reading them one by one)."""
        found: set[str] = set()
        for part in self._parts:
            if isinstance(part, FactRun):
                found.update(part.columns)
            else:
                found.add(part.predicate)
        return found
