"""Relations and the database of facts the engine evaluates into.

A relation keeps its tuples as a set (membership), a list (scans, in the order
they were added) and hash indexes on argument positions, built on first use
and kept up to date; a sorted column answers orderings as ranges.
"""

from __future__ import annotations

import functools
import operator
from collections import defaultdict
from collections.abc import Callable, Iterable
from typing import Any

from semiotics.errors import SemioticsError
from semiotics.limits import collector_paused
from semiotics.positions import Position

__all__ = ["Relation", "Database", "Row", "Key", "index_rows", "collector_paused"]


Row = tuple[Any, ...]
Key = Any


class Relation:
    """The tuples of one predicate, with hash indexes on argument positions."""

    __slots__ = ("name", "arity", "tuples", "rows", "indexes", "sorted")

    def __init__(self, name: str, arity: int) -> None:
        self.name = name
        self.arity = arity
        self.tuples: set[Row] = set()
        self.rows: list[Row] = []
        self.indexes: dict[tuple[int, ...], defaultdict[Key, list[Row]]] = {}
        self.sorted: dict[int, tuple[int, tuple[list[Any], list[Row]] | None]] = {}

    def sorted_column(self, position: int) -> tuple[list[Any], list[Row]] | None:
        """The rows sorted by one column, with the sorted keys; None unless
        every value there is a number (other types do not order with numbers)."""
        cached = self.sorted.get(position)
        if cached is not None and cached[0] == len(self.rows):
            return cached[1]
        column = [row[position] for row in self.rows]
        found: tuple[list[Any], list[Row]] | None = None
        if all(type(v) is int or (type(v) is float and v == v) for v in column):
            order = sorted(range(len(column)), key=column.__getitem__)
            found = ([column[i] for i in order], [self.rows[i] for i in order])
        self.sorted[position] = (len(self.rows), found)
        return found

    def add(self, row: Row) -> bool:
        if row in self.tuples:
            return False
        self.extend_new([row])
        return True

    def extend_new(self, rows: list[Row]) -> None:
        """Add rows known to be absent (and distinct), indexes included."""
        self.tuples.update(rows)
        self.rows.extend(rows)
        for positions, index in self.indexes.items():
            index_rows(index, positions, rows)

    def index(self, positions: tuple[int, ...]) -> dict[Key, list[Row]]:
        """The index on ``positions`` (keys: a value, or a tuple of several).

        Read it with ``get`` or ``in`` only: it is a ``defaultdict``.
        """
        found = self.indexes.get(positions)
        if found is None:
            found = self.indexes[positions] = defaultdict(list)
            with collector_paused():  # after evaluation too (explain, whynot, queries)
                index_rows(found, positions, self.rows)
        return found


def index_rows(index: defaultdict[Key, list[Row]], positions: tuple[int, ...], rows: list[Row]) -> None:
    for k, row in zip(map(operator.itemgetter(*positions), rows), rows, strict=True):
        index[k].append(row)


class Database:
    """Relations by predicate, where each given fact was written, and how each
    derived fact was first derived: ``derivations[p][args] = (plan, rank)``."""

    def __init__(self) -> None:
        self.relations: dict[str, Relation] = {}
        self._origins: dict[tuple[str, Row], Position | None] = {}
        # Runs of given facts whose places are not in _origins yet: (predicate,
        # rows, their places): read on the first look at origins.
        self._unplaced: list[tuple[str, list[Row], Callable[[], Iterable[Position | None]]]] = []
        # (predicate, facts, (plan, rank)) in derivation order; a Plan is of
        # semiotics.logic.plans (not imported here: plans import this module).
        # A fourth item True: the facts' ranks count up from the tag's, one a fact.
        self._log: list[tuple[str, list[Row], tuple[Any, int], bool]] = []
        self._derivations: dict[str, dict[Row, tuple[Any, int]]] = {}
        self._logged = 0
        self.warnings: list[SemioticsError] = []
        self.rank = 0
        # The predicates of the stratum being evaluated (their relations grow).
        self.growing: frozenset[str] = frozenset()
        # (aggregate, grouping variables) -> (group values -> value, value of an
        # empty group or None): filled before the stratum that uses it.
        self.aggregates: dict[tuple[Any, tuple[str, ...]], tuple[dict[Row, Any], Any]] = {}

    def log_derivations(self, predicate: str, facts: list[Row], tag: tuple[Any, int]) -> None:
        """Record that ``facts`` (new, distinct) were first derived by ``tag = (plan, rank)``.

        Only the list is kept: the by-fact dictionary is built when first read.
        """
        self._log.append((predicate, facts, tag, False))

    def log_chain(self, predicate: str, facts: list[Row], plan: Any, first_rank: int) -> None:
        """Record that ``facts`` (new, distinct) were derived by ``plan`` one a
        round, the first in round ``first_rank``, the next in the round after."""
        self._log.append((predicate, facts, (plan, first_rank), True))

    @property
    def derivations(self) -> dict[str, dict[Row, tuple[Any, int]]]:
        """``derivations[p][args] = (plan, rank)`` for every derived fact, in derivation order."""
        if self._logged < len(self._log):
            with collector_paused():
                for predicate, facts, tag, counting in self._log[self._logged:]:
                    found = self._derivations.setdefault(predicate, {})
                    if counting:
                        plan, first = tag
                        found.update(zip(facts, [(plan, first + i) for i in range(len(facts))], strict=True))
                    else:
                        found.update(dict.fromkeys(facts, tag))
            self._logged = len(self._log)
        return self._derivations

    def relation(self, predicate: str, arity: int) -> Relation:
        rel = self.relations.get(predicate)
        if rel is None:
            rel = self.relations[predicate] = Relation(predicate, arity)
        return rel

    @property
    def origins(self) -> dict[tuple[str, Row], Position | None]:
        """Where each given fact was first written: ``origins[(predicate, args)]``."""
        if self._unplaced:
            origins = self._origins
            with collector_paused():
                for predicate, rows, places in self._unplaced:
                    for row, place in zip(rows, places(), strict=True):
                        key = (predicate, row)
                        if key not in origins:
                            origins[key] = place
            self._unplaced = []
        return self._origins

    def add_fact(self, predicate: str, args: Row, position: Position | None) -> None:
        if self.relation(predicate, len(args)).add(args):
            self.origins[(predicate, args)] = position

    def add_facts(self, facts: Iterable[tuple[str, Row, Position | None]]) -> None:
        """Add given facts in bulk (the first place a repeated fact is written is kept)."""
        by_predicate: dict[str, dict[Row, Position | None]] = {}
        for predicate, args, position in facts:
            rows = by_predicate.get(predicate)
            if rows is None:
                rows = by_predicate[predicate] = {}
            if args not in rows:
                rows[args] = position
        for predicate, rows in by_predicate.items():
            relation = self.relation(predicate, len(next(iter(rows))))
            known = relation.tuples
            fresh = [r for r in rows if r not in known]
            relation.extend_new(fresh)
            self._unplaced.append((predicate, fresh, functools.partial(map, rows.__getitem__, fresh)))

    def add_rows(self, predicate: str, rows: list[Row], places: Callable[[], Iterable[Position | None]]) -> None:
        """Add the given facts ``predicate(row)`` of ``rows`` (all of one arity,
        repeats allowed), written where ``places()`` says, one a row, in order;
        the places are read only when someone looks at :attr:`origins`."""
        if not rows:
            return
        relation = self.relation(predicate, len(rows[0]))
        known = relation.tuples
        fresh = [r for r in dict.fromkeys(rows) if r not in known]
        relation.extend_new(fresh)
        self._unplaced.append((predicate, rows, places))

    def holds(self, predicate: str, args: Row) -> bool:
        rel = self.relations.get(predicate)
        return rel is not None and args in rel.tuples

    def rank_of(self, predicate: str, args: Row) -> int:
        """The round that derived a fact (0 for a given fact)."""
        derived = self.derivations.get(predicate)
        tag = derived.get(args) if derived is not None else None
        return 0 if tag is None else tag[1]

    def size(self) -> int:
        """How many facts the database holds."""
        return sum(len(r.tuples) for r in self.relations.values())
