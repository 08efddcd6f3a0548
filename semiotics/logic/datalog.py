"""A Datalog engine: stratified negation, arithmetic, semi-naive evaluation.

Rules are compiled into plans (:mod:`semiotics.logic.plans`) over the
relations of a database (:mod:`semiotics.logic.relations`); this module runs
them. Evaluation is bottom-up, stratum by stratum (strongly connected
components of the predicate graph, in topological order), semi-naive inside a
stratum: after a first full pass, each rule is re-run once per recursive body
atom with that atom restricted to the facts new in the last round, placed
first in the join. The last match of a plan, and the assignments after it,
run as C-level ``map``/``filter`` stages over a whole index bucket, and the
candidate facts of a round are deduplicated in order with ``dict.fromkeys``
and ``filterfalse``, so the innermost loops run no Python bytecode per row
beyond the rule's own tests.

Every derived fact keeps the rule that first derived it and the *rank* of the
round that did (given facts have rank 0). A round only sees facts of earlier
rounds, so the body of that rule can be matched again, later and on demand,
with facts of lower rank (:func:`~semiotics.logic.proofs.derivation`): proofs
are well-founded and cost nothing during evaluation.
"""

from __future__ import annotations

import bisect
import functools
import math
import operator
import time
from collections import Counter, defaultdict
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from itertools import chain, filterfalse
from typing import Any

from semiotics.errors import ConfigurationError, LogicError, SemioticsError
from semiotics.grammar.syntax import Aggregate, Atom, Clause, Comparison, Const, Text, Var
from semiotics.limits import current_limits, how_to_raise
from semiotics.logic.arithmetic import COMPARISONS, compare, compile_expression, out_of_range
from semiotics.logic.checks import (
    Stratum,
    aggregate_clause,
    aggregate_groups,
    check_arities,
    check_body_size,
    check_safety,
    stratify,
)
from semiotics.logic.plans import (
    Assign,
    Plan,
    Step,
    Warnings,
    build_plan,
    join_order,
    value_test,
    value_test_parts,
)
from semiotics.logic.proofs import (
    aggregate_matches,
    derivation,
    extend,
    ground_atoms,
    literal_order,
    unify,
    unknown_predicate,
)
from semiotics.logic.relations import Database, Key, Relation, Row, collector_paused, index_rows

__all__ = [
    "Relation",
    "Plan",
    "Database",
    "compile_program",
    "check_arities",
    "compare",
    "COMPARISONS",
    "DEFAULT_MAX_FACTS",
    "evaluate_program",
    "aggregate_of",
    "derivation",
    "aggregate_matches",
    "extend",
    "literal_order",
    "unify",
    "ground_atoms",
    "unknown_predicate",
]

_EMPTY: frozenset[Row] = frozenset()

#: How many facts (given and derived) an evaluation may hold by default.
DEFAULT_MAX_FACTS = 5_000_000


#: Candidates a plan may add between two looks at the clock.
_CHUNK = 1 << 16
#: Rows a plan may match (kept or not) between two looks at the clock: a join
#: that derives nothing still looks at it, within a fraction of a second.
_WORK = 1 << 14


class _Clock:
    """The time and round budgets of one evaluation (``max_seconds``, ``max_rounds``)."""

    def __init__(self, max_seconds: int, max_rounds: int) -> None:
        self.max_seconds, self.max_rounds = max_seconds, max_rounds
        self.deadline = time.monotonic() + max_seconds

    def check(self, clause: Clause) -> None:
        """Raise when the evaluation has run past its time, naming ``clause``."""
        if time.monotonic() > self.deadline:
            raise LogicError(
                f"evaluation took more than max_seconds={self.max_seconds} s, in the rule {clause}",
                clause.position,
                f"bound the rule with a comparison, or {how_to_raise('max_seconds')}",
                code="time-budget",
            )

    def rounds(self, count: int, clause: Clause) -> None:
        """Raise when a recursive stratum has run more than ``max_rounds`` rounds."""
        if count > self.max_rounds:
            raise LogicError(
                f"the recursion did not end after max_rounds={self.max_rounds} rounds, "
                f"the rule {clause} still deriving new facts",
                clause.position,
                "a recursive rule with arithmetic can derive facts without end: bound it with a comparison "
                f"(e.g. ?n < 100), or {how_to_raise('max_rounds')}",
                code="round-budget",
            )


class _Budget:
    """The fact budget: how far an accumulator may grow before an exact count
    (and, every ``_CHUNK`` candidates, a look at the clock)."""

    def __init__(self, max_facts: int, used: int, clock: _Clock | None = None) -> None:
        self.max_facts = max_facts
        self.used = used  # facts in the database and pending in this round
        self.bound = max_facts - used  # candidates allowed before an exact count
        self.cap = min(self.bound, _CHUNK)
        self.clock = clock
        self.db: Database | None = None  # (for the error of a prelude rule)
        self.plan: Plan | None = None
        self.known: set[Row] = set()
        self.pending: set[Row] | frozenset[Row] = frozenset()
        self.work = 0  # rows matched so far (see look)
        self.next_look = _WORK

    def look(self) -> None:
        """Called when ``work`` passes ``next_look``: look at the clock (rows
        matched count as work whether or not they yield a candidate)."""
        self.next_look = self.work + _WORK
        if self.clock is not None and self.plan is not None:
            self.clock.check(self.plan.clause)

    def reset(self, used: int, plan: Plan, known: set[Row], pending: set[Row] | frozenset[Row]) -> None:
        """Start a plan's run in a round with ``used`` facts so far."""
        self.used, self.bound = used, self.max_facts - used
        self.cap = min(self.bound, _CHUNK)
        self.plan, self.known, self.pending = plan, known, pending

    def over(self, acc: list[Row]) -> None:
        """Called when ``acc`` holds more candidates than ``cap``: look at the
        clock, and count exactly once it holds more than the slack."""
        assert self.plan is not None
        if self.clock is not None:
            self.clock.check(self.plan.clause)
        if len(acc) > self.bound:
            known, pending = self.known, self.pending
            fresh = sum(1 for f in set(acc) if f not in known and f not in pending)
            slack = self.max_facts - self.used
            if fresh > slack:
                raise_budget(self.plan.clause, self.max_facts, self.used + fresh, self.db)
            self.bound = len(acc) + (slack - fresh)
        self.cap = min(self.bound, len(acc) + _CHUNK)


def _user_fact_feeding(clause: Clause, db: Database) -> tuple[str, int, Any] | None:
    """For a rule of the prelude: the body predicate with the most facts, its
    count and a position in the user's file of one of its facts (or None)."""
    sizes = []
    for literal in clause.body:
        if isinstance(literal, Atom) and literal.predicate in db.relations:
            sizes.append((len(db.relations[literal.predicate].tuples), literal.predicate))
    for count, predicate in sorted(sizes, reverse=True):
        for row in db.relations[predicate].rows:
            where = db.origins.get((predicate, row))
            if where is not None and getattr(where, "file", None) != PRELUDE_FILE:
                return predicate, count, where
    if sizes:  # derived relations only: name the largest (its facts come from the file's)
        count, predicate = max(sizes)
        return predicate, count, None
    return None


#: The file name of the framework's own rules in positions.
PRELUDE_FILE = "prelude.sign"


def raise_budget(clause: Clause, max_facts: int, reached: int, db: Database | None = None) -> None:
    """The fact-budget error, at the rule that crossed it (for a rule of the
    prelude: at a fact of the user's file that feeds it)."""
    if db is not None and getattr(clause.position, "file", None) == PRELUDE_FILE:
        fed = _user_fact_feeding(clause, db)
        if fed is not None:
            predicate, count, where = fed
            raise LogicError(
                f"fact budget exceeded: {reached} facts (more than max_facts={max_facts}) while evaluating "
                f"the framework's rule {clause} [{clause.position}], which joins the file's {count} "
                f"'{predicate}' facts" + (" (this is one)" if where is not None else " (derived from its signs and facts)"),
                where or clause.position,
                f"declare fewer signs or facts that feed it, or {how_to_raise('max_facts')}",
                code="fact-budget",
            )
    raise LogicError(
        f"fact budget exceeded: {reached} facts (more than max_facts={max_facts}) "
        f"while evaluating the rule {clause}",
        clause.position,
        f"{budget_cause(clause)}, or {how_to_raise('max_facts')} (evaluate(..., max_facts=N) in Python)",
        code="fact-budget",
    )


def budget_cause(clause: Clause) -> str:
    """What in ``clause`` can derive many facts, in words, for the fact-budget error's hint.

    Examples
    --------
    >>> from semiotics.grammar.parser import parse
    >>> def rule(text): return parse(text).statements[0]
    >>> budget_cause(rule("n(?y) :- n(?x), ?y = ?x + 1."))
    'the rule is recursive and computes new numbers, so it can derive facts without end: bound it with a comparison (e.g. ?x < 100)'
    >>> budget_cause(rule("p(?x, ?z) :- p(?x, ?y), e(?y, ?z)."))
    'the rule is recursive: it derives up to one fact per combination of the values it reaches (a transitive closure grows as the square of its nodes): narrow it with a comparison or a more selective atom'
    >>> budget_cause(rule("p(?x, ?y) :- a(?x), b(?y)."))
    'the rule joins 2 atoms that share no variable: it derives every combination of their facts; join them on a shared variable or narrow them with a comparison'
    """
    atoms = [lit for lit in clause.body if isinstance(lit, Atom)]
    recursive = any(a.predicate == clause.head.predicate for a in atoms)
    arithmetic = bool(clause.head_expressions) or any(
        isinstance(lit, Comparison) and lit.op == "=" and not all(isinstance(t, (Var, Const)) for t in (lit.left, lit.right))
        for lit in clause.body)
    if recursive and arithmetic:
        return ("the rule is recursive and computes new numbers, so it can derive facts without end: "
                "bound it with a comparison (e.g. ?x < 100)")
    if recursive:
        return ("the rule is recursive: it derives up to one fact per combination of the values it reaches "
                "(a transitive closure grows as the square of its nodes): narrow it with a comparison or a more "
                "selective atom")
    seen: set[str] = set()
    shared = False
    for atom in atoms:
        names = set(atom.named_variables())
        shared = shared or bool(names & seen)
        seen |= names
    if len(atoms) >= 2 and not shared:
        return (f"the rule joins {len(atoms)} atoms that share no variable: it derives every combination of "
                "their facts; join them on a shared variable or narrow them with a comparison")
    return "the rule derives one fact per match of its body: narrow it with a comparison or a more selective atom"


_LOW, _HIGH = -(2**63), 2**63 - 1


def raise_out_of_range(plan: Plan, literal: int, why: str) -> None:
    """The error for a derived number that no literal could denote, at its comparison."""
    comparison = plan.clause.body[literal]
    raise LogicError(
        f"arithmetic out of range in '{comparison}': {why} (while evaluating the rule {plan.clause})",
        getattr(comparison, "position", None) or plan.clause.position,
        "derived integers must fit in 64 bits and derived floats be finite, as literals are: "
        "bound the recursion with a comparison (e.g. ?x < 1000000)",
        code="arithmetic-range",
    )


def _run_plan(
    plan: Plan, db: Database, delta: dict[str, list[Row]], acc: list[Row], budget: _Budget,
    warnings: Warnings, cache: dict[int, Callable[[Row], None]] | None = None,
    tails: dict[int, Callable[[Iterable[Row]], Iterable[Row]]] | None = None,
) -> None:
    """Enumerate the rows of a plan; add each head fact to ``acc``.

    With ``cache`` and ``tails`` (kept by the caller with the same ``acc`` and
    ``budget`` objects from round to round), the operations after the delta
    step and the bulk stages are built once: only the delta step reads the
    round's new facts.
    """
    for f in plan.filters_after[0]:
        if not f.test(()):
            return
    ops = plan.ops
    head = plan.head
    n = len(ops)
    delta_level = plan.delta_level

    def make(level: int) -> Callable[[Row], None]:
        if cache is None or level <= delta_level:
            return build(level)
        found = cache.get(level)
        if found is None:
            found = cache[level] = build(level)
        return found

    def build(level: int) -> Callable[[Row], None]:
        if level == n:  # after an assignment, or a plan with no operations
            def emit(row: Row) -> None:
                acc.append(head(row))
                if len(acc) > budget.cap:
                    budget.over(acc)
            return emit
        op = ops[level]
        check = _checked(plan, level)
        if isinstance(op, Assign):
            return _assign(op, check, make(level + 1), plan, warnings)
        if level == 0 and n >= 2 and op.key is None and op.range is None and check is None:
            joined = _batched_join(plan, db, delta, acc, budget, tail)
            if joined is not None:
                return joined
        # The last atom match (only assignments after it) runs in bulk.
        last = all(isinstance(o, Assign) for o in ops[level + 1:])
        if op.delta:
            source = delta.get(op.predicate, [])
            if op.key is None:
                if last:
                    return _bulk_scan(source, tail(level), acc, budget, level == 0)
                return _scan(source, make(level + 1), check, level == 0, budget)
            get_bucket = _group(source, op.key_positions).get
        else:
            relation = db.relation(op.predicate, op.arity)
            if op.range is not None:
                column = None if op.predicate in db.growing else relation.sorted_column(op.range.position)
                if column is not None:
                    get_range = _range_getter(column, op.range.op)
                    if last:
                        return _bulk_lookup(get_range, op.range.value, tail(level), acc, budget)
                    return _lookup(get_range, op.range.value, make(level + 1), check, budget)
                check = _both(op.range.test, check)
                if last:
                    return _bulk_scan(relation.rows, tail(level, op.range.test), acc, budget, level == 0)
                return _scan(relation.rows, make(level + 1), check, level == 0, budget)
            if op.key is None:
                if last:
                    return _bulk_scan(relation.rows, tail(level), acc, budget, level == 0)
                return _scan(relation.rows, make(level + 1), check, level == 0, budget)
            get_bucket = relation.index(op.key_positions).get
        if last:
            return _bulk_lookup(get_bucket, op.key, tail(level), acc, budget)
        return _lookup(get_bucket, op.key, make(level + 1), check, budget)

    def tail(level: int, first_test: Callable[[Row], bool] | None = None) -> Callable[[Iterable[Row]], Iterable[Row]]:
        """Rows matched by the last atom -> head facts: its checks, then each
        assignment and its checks, as C-level filter/map stages (built once
        per plan with ``cache``: they do not depend on the round's facts)."""
        if tails is None or first_test is not None:
            return _build_tail(plan, level, first_test, warnings)
        found = tails.get(level)
        if found is None:
            found = tails[level] = _build_tail(plan, level, None, warnings)
        return found

    make(0)(())


def _checked(plan: Plan, level: int) -> Callable[[Row], bool] | None:
    """The test of the row after op ``level``: repeated variables, then filters."""
    ops = plan.ops
    op = ops[level]
    tests = tuple(f.test for f in plan.filters_after[level + 1])
    pairs: tuple[tuple[int, int], ...] = ()
    if isinstance(op, Step) and op.equal_pairs:
        offset = _offset(ops, level)
        pairs = tuple((offset + a, offset + b) for a, b in op.equal_pairs)
    if not tests and not pairs:
        return None
    if not pairs and len(tests) == 1:
        return tests[0]

    def check(row: Row) -> bool:
        for a, b in pairs:
            if row[a] != row[b]:
                return False
        for test in tests:
            if not test(row):
                return False
        return True
    return check


def _build_tail(
    plan: Plan, level: int, first_test: Callable[[Row], bool] | None, warnings: Warnings
) -> Callable[[Iterable[Row]], Iterable[Row]]:
    """Rows matched by the atom at ``level``, the last -> head facts (see _run_plan's ``tail``)."""
    stages, head = _tail_stages(plan, level, first_test, warnings), plan.head
    if not stages:
        return functools.partial(map, head)

    def apply(rows: Iterable[Row]) -> Iterable[Row]:
        for is_filter, fn in stages:
            rows = filter(fn, rows) if is_filter else filter(_is_row, map(fn, rows))
        return map(head, rows)
    return apply


def _tail_step(plan: Plan, warnings: Warnings) -> Callable[[Row], Row | None]:
    """The stages of ``_build_tail(plan, 0, ...)`` for one row: its head fact, or None."""
    stages, head = _tail_stages(plan, 0, None, warnings), plan.head

    def step(row: Row) -> Row | None:
        for is_filter, fn in stages:
            if is_filter:
                if not fn(row):
                    return None
            else:
                row = fn(row)
                if row is None:
                    return None
        return head(row)
    return step


def _tail_stages(
    plan: Plan, level: int, first_test: Callable[[Row], bool] | None, warnings: Warnings
) -> tuple[tuple[bool, Callable[[Row], Any]], ...]:
    """The filters (True) and extensions (False) from the row after op ``level`` to the head's row."""
    ops, n = plan.ops, len(plan.ops)
    stages: list[tuple[bool, Callable[[Row], Any]]] = []
    check = _both(first_test, _checked(plan, level))
    if check is not None:
        stages.append((True, check))
    for k in range(level + 1, n):
        op = ops[k]
        assert isinstance(op, Assign)
        tests = _value_tests(plan, k, warnings)
        if tests is not None:
            stages.append((False, _extender(op, plan, warnings, tests, _inlined_test(plan, k))))
            continue
        stages.append((False, _extender(op, plan, warnings)))
        check = _checked(plan, k)
        if check is not None:
            stages.append((True, check))
    return tuple(stages)


#: Rows of the first atom joined per batch by _batched_join, between budget checks.
_BATCH = 2048
_NO_ROWS: tuple[Row, ...] = ()


def _batched_join(
    plan: Plan, db: Database, delta: dict[str, list[Row]], acc: list[Row], budget: _Budget,
    tail: Callable[[int], Callable[[Iterable[Row]], Iterable[Row]]],
) -> Callable[[Row], None] | None:
    """A scan of the first atom then an index lookup of the second, the last
    atom (the shape of linear recursion: ``path(?x, ?z) :- edge(?x, ?y),
    path(?y, ?z)`` with either atom new): joined by one generator over a batch
    of rows instead of a call per row, the budget checked after each batch.
    None for other shapes."""
    first, second = plan.ops[0], plan.ops[1]
    if not isinstance(first, Step) or not isinstance(second, Step) or second.key is None \
            or second.range is not None or first.equal_pairs or second.equal_pairs \
            or not all(isinstance(o, Assign) for o in plan.ops[2:]) or plan.filters_after[1]:
        return None
    rows = delta.get(first.predicate, []) if first.delta else db.relation(first.predicate, first.arity).rows
    if second.delta:
        index = _group(delta.get(second.predicate, []), second.key_positions)
        size = len(delta.get(second.predicate, []))
    else:
        relation = db.relation(second.predicate, second.arity)
        index, size = relation.index(second.key_positions), len(relation.rows)
    get = index.get
    key, apply, extend = second.key, tail(1), acc.extend
    # Buckets of one or two rows: one generator; larger ones: a C-level map per bucket.
    small = size <= 2 * max(1, len(index))

    def run(row: Row) -> None:
        for start in range(0, len(rows), _BATCH):
            batch = rows[start:start + _BATCH]
            if small:
                extend(apply(r + t for r in batch for t in get(key(r), _NO_ROWS)))
            else:
                extend(apply(chain.from_iterable([map(r.__add__, get(key(r), _NO_ROWS)) for r in batch])))
            if len(acc) > budget.cap:
                budget.over(acc)
            budget.work += len(batch)
            if budget.work > budget.next_look:
                budget.look()
    return run


def _group(rows: list[Row], positions: tuple[int, ...]) -> dict[Key, list[Row]]:
    """A one-off index of ``rows`` (the delta of a round) on ``positions``."""
    out: defaultdict[Key, list[Row]] = defaultdict(list)
    index_rows(out, positions, rows)
    return out


def _offset(ops: tuple[Step | Assign, ...], level: int) -> int:
    return sum(op.arity if isinstance(op, Step) else 1 for op in ops[:level])


def _assign(
    op: Assign, check: Callable[[Row], bool] | None, nxt: Callable[[Row], None], plan: Plan, warnings: Warnings
) -> Callable[[Row], None]:
    value = op.value
    rule, clause, literal = plan.rule, plan.clause, op.literal

    def run(row: Row) -> None:
        try:
            v = value(row)
        except ZeroDivisionError:
            warnings.division_by_zero(rule, clause, literal)
            return
        except (ArithmeticError, TypeError):
            return
        why = out_of_range(v)
        if why is not None:
            raise_out_of_range(plan, literal, why)
        extended = row + (v,)
        if check is None or check(extended):
            nxt(extended)
    return run


def _scan(
    rows: list[Row], nxt: Callable[[Row], None], check: Callable[[Row], bool] | None, first: bool,
    budget: _Budget,
) -> Callable[[Row], None]:
    if first:  # the row so far is (): the matched tuple is the row
        if check is None:
            def run0(row: Row) -> None:
                for t in rows:
                    nxt(t)
            return run0

        def run0_checked(row: Row) -> None:
            for t in filter(check, rows):
                nxt(t)
        return run0_checked
    # Deeper levels count the rows they match as work (see _Budget.look).
    if check is None:
        def run(row: Row) -> None:
            for t in rows:
                nxt(row + t)
            budget.work += len(rows)
            if budget.work > budget.next_look:
                budget.look()
        return run

    def run_checked(row: Row) -> None:
        for r in filter(check, map(row.__add__, rows)):
            nxt(r)
        budget.work += len(rows)
        if budget.work > budget.next_look:
            budget.look()
    return run_checked


def _lookup(
    get: Callable[[Key], list[Row] | None], key: Callable[[Row], Key], nxt: Callable[[Row], None],
    check: Callable[[Row], bool] | None, budget: _Budget,
) -> Callable[[Row], None]:
    if check is None:
        def run(row: Row) -> None:
            bucket = get(key(row))
            if bucket is not None:
                for t in bucket:
                    nxt(row + t)
                budget.work += len(bucket)
                if budget.work > budget.next_look:
                    budget.look()
        return run

    def run_checked(row: Row) -> None:
        bucket = get(key(row))
        if bucket is not None:
            for r in filter(check, map(row.__add__, bucket)):
                nxt(r)
            budget.work += len(bucket)
            if budget.work > budget.next_look:
                budget.look()
    return run_checked


_is_row = functools.partial(operator.is_not, None)


def _both(
    first: Callable[[Row], bool] | None, second: Callable[[Row], bool] | None
) -> Callable[[Row], bool] | None:
    if first is None or second is None:
        return first or second
    return lambda row: first(row) and second(row)


def _range_getter(column: tuple[list[Any], list[Row]], op: str) -> Callable[[Any], list[Row] | None]:
    """value -> the rows whose sorted key stands in ``op`` to it."""
    keys, rows = column

    def get(value: Any) -> list[Row] | None:
        if type(value) is not int and type(value) is not float or value != value:
            return None  # an ordering with a non-number (or NaN) holds for no number
        if op == "<":
            return rows[:bisect.bisect_left(keys, value)]
        if op == "<=":
            return rows[:bisect.bisect_right(keys, value)]
        if op == ">":
            return rows[bisect.bisect_right(keys, value):]
        return rows[bisect.bisect_left(keys, value):]
    return get


def _value_tests(plan: Plan, level: int, warnings: Warnings) -> tuple[Callable[[Any], bool], ...] | None:
    """The checks after assignment ``level`` as tests of the assigned value
    alone, when every one of them can be (see ``value_test``)."""
    op = plan.ops[level]
    filters = plan.filters_after[level + 1]
    if not isinstance(op, Assign) or op.simple is None or not filters:
        return None
    column = _offset(plan.ops, level)  # where the assigned value goes
    name = next(n for n, i in plan.variables.items() if i == column)
    tests = []
    for f in filters:
        other = plan.clause.body[f.literal]
        if not isinstance(other, Comparison) or set(other.variables()) != {name}:
            return None
        test = value_test(other, name, _noting(plan, f.literal, warnings))
        if test is None:
            return None
        tests.append(test)
    return tuple(tests)


def _inlined_test(plan: Plan, level: int) -> tuple[int, tuple[Any, ...]] | None:
    """The one check after assignment ``level``, as (literal, parts) when it
    has the shape ``?v OP' c OP k`` (see ``value_test_parts``)."""
    filters = plan.filters_after[level + 1]
    if len(filters) != 1:
        return None
    literal = plan.clause.body[filters[0].literal]
    name = next(n for n, i in plan.variables.items() if i == _offset(plan.ops, level))
    parts = value_test_parts(literal, name) if isinstance(literal, Comparison) else None
    return None if parts is None else (filters[0].literal, parts)


def _noting(plan: Plan, literal: int, warnings: Warnings) -> Callable[[], None]:
    return lambda: warnings.division_by_zero(plan.rule, plan.clause, literal)


def _extender(
    op: Assign, plan: Plan, warnings: Warnings, tests: tuple[Callable[[Any], bool], ...] = (),
    inlined: tuple[int, tuple[Any, ...]] | None = None,
) -> Callable[[Row], Row | None]:
    """row -> row plus the assigned value, or None where there is no value
    (or, with ``tests``, where the value fails one; ``inlined``: the one test,
    computed here without a call)."""
    value = op.value
    rule, clause, literal = plan.rule, plan.clause, op.literal
    if op.simple is not None and inlined is not None:
        fn, i, second, second_is_var = op.simple
        test_literal, (relation, fn2, c, k) = inlined

        def fused_test(row: Row) -> Row | None:
            a = row[i]
            b = row[second] if second_is_var else second
            ta, tb = type(a), type(b)
            if (ta is int or ta is float) and (tb is int or tb is float):
                try:
                    v = fn(a, b)
                except ZeroDivisionError:
                    warnings.division_by_zero(rule, clause, literal)
                    return None
                except ArithmeticError:
                    return None
                if not _LOW <= v <= _HIGH:
                    why = out_of_range(v)
                    if why is not None:
                        raise_out_of_range(plan, literal, why)
                try:
                    if relation(fn2(v, c), k):
                        return row + (v,)
                except ZeroDivisionError:
                    warnings.division_by_zero(rule, clause, test_literal)
                except (ArithmeticError, TypeError):
                    pass
            return None
        return fused_test
    if op.simple is not None:
        fn, i, second, second_is_var = op.simple

        def fused(row: Row) -> Row | None:
            a = row[i]
            b = row[second] if second_is_var else second
            ta, tb = type(a), type(b)
            if (ta is int or ta is float) and (tb is int or tb is float):
                try:
                    v = fn(a, b)
                except ZeroDivisionError:
                    warnings.division_by_zero(rule, clause, literal)
                    return None
                except ArithmeticError:
                    return None
                if not _LOW <= v <= _HIGH:
                    why = out_of_range(v)
                    if why is not None:
                        raise_out_of_range(plan, literal, why)
                for test in tests:
                    if not test(v):
                        return None
                return row + (v,)
            return None
        return fused
    assert not tests

    def extended(row: Row) -> Row | None:
        try:
            v = value(row)
        except ZeroDivisionError:
            warnings.division_by_zero(rule, clause, literal)
            return None
        except (ArithmeticError, TypeError):
            return None
        why = out_of_range(v)
        if why is not None:
            raise_out_of_range(plan, literal, why)
        return row + (v,)
    return extended


def _bulk_scan(
    rows: list[Row], apply: Callable[[Iterable[Row]], Iterable[Row]], acc: list[Row], budget: _Budget, first: bool,
) -> Callable[[Row], None]:
    extend = acc.extend

    def run(row: Row) -> None:
        extend(apply(rows if first else map(row.__add__, rows)))
        if len(acc) > budget.cap:
            budget.over(acc)
        budget.work += len(rows)
        if budget.work > budget.next_look:
            budget.look()
    return run


def _bulk_lookup(
    get: Callable[[Key], list[Row] | None], key: Callable[[Row], Key],
    apply: Callable[[Iterable[Row]], Iterable[Row]], acc: list[Row], budget: _Budget,
) -> Callable[[Row], None]:
    extend = acc.extend

    def run(row: Row) -> None:
        bucket = get(key(row))
        if bucket is not None:
            extend(apply(map(row.__add__, bucket)))
            if len(acc) > budget.cap:
                budget.over(acc)
            budget.work += len(bucket)
            if budget.work > budget.next_look:
                budget.look()
    return run


@dataclass
class CompiledProgram:
    """Rules checked and stratified, ready to evaluate over a database."""

    clauses: list[Clause]
    strata: list[Stratum]


def compile_program(clauses: Iterable[Clause]) -> CompiledProgram:
    """Check every rule's safety and stratify the program.

    Raises
    ------
    LogicError
        For unsafe variables (all of them reported) or negation through recursion.
    """
    rules = [c for c in clauses if not c.is_fact]
    errors: list[SemioticsError] = []
    for clause in rules:
        check_body_size(clause)
        check_safety(clause, errors)
    if errors:
        from semiotics.model.loader import raise_collected

        raise_collected(errors)
    return CompiledProgram(rules, stratify(rules))


def evaluate_program(
    program: CompiledProgram, db: Database, provenance: bool = True, max_facts: int = DEFAULT_MAX_FACTS
) -> None:
    """Derive every fact the rules entail, stratum by stratum, into ``db``.

    Raises
    ------
    ConfigurationError
        When ``max_facts`` is not a positive integer.
    LogicError
        (``fact-budget``) When the database would hold more than ``max_facts`` facts.
    """
    if type(max_facts) is not int or max_facts < 1:
        raise ConfigurationError(f"max_facts must be a positive integer, not {max_facts!r}",
                                 code="bad-max-facts")
    if db.size() > max_facts:
        raise LogicError(f"fact budget exceeded: {db.size()} given facts (more than max_facts={max_facts})",
                         None, "raise the budget (evaluate(..., max_facts=N))", code="fact-budget")
    warnings = Warnings()
    limits = current_limits()
    clock = _Clock(limits.max_seconds, limits.max_rounds)
    with collector_paused():
        for stratum in program.strata:
            _evaluate_stratum(program, stratum, db, provenance, max_facts, warnings, clock)
    db.warnings.extend(warnings.found.values())


def _evaluate_stratum(
    program: CompiledProgram, stratum: Stratum, db: Database, provenance: bool, max_facts: int,
    warnings: Warnings, clock: _Clock,
) -> None:
    clauses = program.clauses
    db.growing = frozenset()  # the aggregates read complete, earlier strata only
    for i in stratum.rules:
        for k, literal in enumerate(clauses[i].body):
            if isinstance(literal, Aggregate):
                groups = aggregate_groups(clauses[i].body, k)
                if (literal, groups) not in db.aggregates:
                    db.aggregates[(literal, groups)] = _aggregate_table(
                        i, literal, groups, db, max_facts, warnings)
    db.growing = stratum.predicates
    for i in stratum.rules:
        head = clauses[i].head
        db.relation(head.predicate, head.arity)
    base_plans = [build_plan(i, clauses[i], join_order(clauses[i], None), None, db, warnings) for i in stratum.rules]
    recursive: list[Plan] = []
    for i in stratum.rules:
        clause = clauses[i]
        for j, literal in enumerate(clause.body):
            if isinstance(literal, Atom) and literal.predicate in stratum.predicates:
                recursive.append(build_plan(i, clause, join_order(clause, j), j, db, warnings))
    size = db.size()

    # Per plan, kept from round to round: its candidates list, its budget and
    # the operations built once (see _run_plan).
    direct = _delta_only(recursive, warnings)
    runners: dict[int, tuple[list[Row], _Budget, dict[int, Callable[[Row], None]],
                             dict[int, Callable[[Iterable[Row]], Iterable[Row]]]]] = {}

    def run_round(plans: list[Plan], delta: dict[str, list[Row]]) -> dict[str, list[Row]]:
        nonlocal size
        db.rank += 1
        rank = db.rank
        # The new facts of each head predicate, one list per plan that found
        # some; a set of them only once a second plan has to be checked against them.
        chunks: dict[str, list[list[Row]]] = {}
        seen: dict[str, set[Row]] = {}
        pending_count = 0
        for plan in plans:
            clock.check(plan.clause)
            predicate = plan.head_predicate
            known = db.relations[predicate].tuples
            earlier = chunks.get(predicate)
            if earlier is not None and predicate not in seen:
                seen[predicate] = {f for chunk in earlier for f in chunk}
            new = seen.get(predicate, _EMPTY)
            found = direct.get(id(plan))
            rows = delta.get(found[0], _NO_ROW_LIST) if found is not None else None
            if found is not None and rows is not None and len(rows) <= _CHUNK:
                # At most a candidate per new fact, and few: no budget checks on the way.
                candidates = filterfalse(known.__contains__, dict.fromkeys(found[1](rows)))
            else:
                state = runners.get(id(plan))
                if state is None:
                    state = runners[id(plan)] = ([], _Budget(max_facts, 0, clock), {}, {})
                    state[1].db = db
                acc, budget, cache, tails = state
                acc.clear()
                budget.reset(size + pending_count, plan, known, new)
                _run_plan(plan, db, delta, acc, budget, warnings, cache, tails)
                # In first-derived order, without a Python loop per candidate.
                candidates = filterfalse(known.__contains__, dict.fromkeys(acc))
            fresh = list(filterfalse(new.__contains__, candidates) if new else candidates)
            if not fresh:
                continue
            pending_count += len(fresh)
            if size + pending_count > max_facts:
                raise_budget(plan.clause, max_facts, size + pending_count, db)
            chunks.setdefault(predicate, []).append(fresh)
            if predicate in seen:
                seen[predicate].update(fresh)
            if provenance:
                db.log_derivations(predicate, fresh, (plan, rank))
        out: dict[str, list[Row]] = {}
        for predicate, lists in chunks.items():
            added = lists[0] if len(lists) == 1 else [f for chunk in lists for f in chunk]
            db.relations[predicate].extend_new(added)
            out[predicate] = added
        size += pending_count
        return out

    delta = run_round(base_plans, {})
    # Indexes the first pass built on this stratum's relations but no
    # recursive plan looks up would only be kept up to date for nothing.
    needed = {(op.predicate, op.key_positions) for plan in recursive for op in plan.steps
              if not op.delta and op.key is not None}
    for predicate in stratum.predicates:
        relation = db.relations[predicate] if predicate in db.relations else None
        if relation is not None:
            relation.indexes = {k: v for k, v in relation.indexes.items() if (predicate, k) in needed}
    firsts = [(p, p.steps[0].predicate) for p in recursive]
    # One recursive rule, over its own head's one new fact a round: follow the chain.
    chain = recursive[0] if len(recursive) == 1 and id(recursive[0]) in direct \
        and stratum.predicates == {recursive[0].head_predicate} else None
    rounds = 0
    while delta and recursive:
        plans = [p for p, first in firsts if first in delta]
        if chain is not None and len(delta[chain.head_predicate]) == 1:
            _follow_chain(chain, delta[chain.head_predicate][0], db, provenance, max_facts, size, rounds,
                          clock, warnings)
            return
        rounds += 1
        if plans:
            clock.rounds(rounds, plans[0].clause)
        delta = run_round(plans, delta)


def _follow_chain(
    plan: Plan, row: Row, db: Database, provenance: bool, max_facts: int, size: int, rounds: int,
    clock: _Clock, warnings: Warnings,
) -> None:
    """The rounds of a recursive rule whose body's only atom is its head's
    predicate (``num(?x + 1) :- num(?x), ?x < N``), from a round with one new
    fact: each round then has at most one new fact, the rule's head for the
    last one, so the rounds run as a loop over rows. Ranks, rounds and the
    budgets count exactly as round by round."""
    step = _tail_step(plan, warnings)
    predicate, clause = plan.head_predicate, plan.clause
    relation = db.relations[predicate]
    known, max_rounds = relation.tuples, clock.max_rounds
    found: list[Row] = []
    added: set[Row] = set()
    first_rank = db.rank + 1
    while True:
        rounds += 1
        if rounds > max_rounds:
            clock.rounds(rounds, clause)
        if not rounds & 1023:
            clock.check(clause)
        db.rank += 1
        row = step(row)  # type: ignore[assignment]
        if row is None or row in known or row in added:
            break
        size += 1
        if size > max_facts:
            raise_budget(clause, max_facts, size, db)
        found.append(row)
        added.add(row)
    if provenance and found:
        db.log_chain(predicate, found, plan, first_rank)
    relation.extend_new(found)


_NO_ROW_LIST: list[Row] = []


def _delta_only(plans: list[Plan], warnings: Warnings) -> dict[int, tuple[str, Callable[[Iterable[Row]], Iterable[Row]]]]:
    """The recursive plans whose one atom is the recursive one (then only
    arithmetic and tests, as in ``num(?x + 1) :- num(?x), ?x < 10``), by id:
    the predicate of that atom and the bulk stages from its new facts to head
    facts. A round of such a plan is one call of those stages: with one new
    fact a round (counting), the cost of a round is what matters."""
    out: dict[int, tuple[str, Callable[[Iterable[Row]], Iterable[Row]]]] = {}
    for plan in plans:
        first = plan.ops[0] if plan.ops else None
        if not isinstance(first, Step) or not first.delta or first.key is not None or first.range is not None \
                or plan.filters_after[0] or not all(isinstance(o, Assign) for o in plan.ops[1:]):
            continue
        out[id(plan)] = (first.predicate, _build_tail(plan, 0, None, warnings))
    return out


def _aggregate_table(
    rule: int, literal: Aggregate, groups: tuple[str, ...], db: Database, max_facts: int, warnings: Warnings,
) -> tuple[dict[Row, Any], Any]:
    """The aggregate's value for each group with a match, and the value of an
    empty group (0 for count and sum; None, no value, for min and max).

    The body is evaluated once, as a rule whose head holds the grouping
    variables and then the body's own variables (``_`` included), so each
    distinct match counts once.
    """
    inner = aggregate_clause(literal, groups)
    inner_warnings = Warnings()
    plan = build_plan(rule, inner, join_order(inner, None), None, db, inner_warnings)
    acc: list[Row] = []
    _run_plan(plan, db, {}, acc, _Budget(max_facts, 0), inner_warnings)
    for (_, k), found in inner_warnings.found.items():  # kept apart from the rule's own literals
        warnings.found.setdefault((-1 - rule, k), found)
    width, function = len(groups), literal.function
    distinct = dict.fromkeys(acc)  # each match once, in the order found
    keys = map(operator.itemgetter(slice(0, width)), distinct)
    if literal.target is None and function == "count":
        return dict(Counter(keys)), 0
    grouped: dict[Row, list[Any] | None] = {}
    if literal.target is None:
        for key, row in zip(keys, distinct, strict=True):
            _group_value(grouped, key, row)
    else:
        positions = {arg.name: p for p, arg in enumerate(inner.head.args) if isinstance(arg, Var)}
        if isinstance(literal.target, Var):  # a column: no value can fail
            lists: dict[Row, list[Any]] = {}
            for key, v in zip(keys, map(operator.itemgetter(positions[literal.target.name]), distinct), strict=True):
                values = lists.get(key)
                if values is None:
                    lists[key] = [v]
                else:
                    values.append(v)
            grouped.update(lists)
        else:
            target = compile_expression(literal.target, positions)
            for key, row in zip(keys, distinct, strict=True):
                try:
                    v = target(row)
                except (ArithmeticError, TypeError):  # not a number, or a division by zero:
                    grouped[key] = None  # no value for the group
                    continue
                _group_value(grouped, key, v)
    table: dict[Row, Any] = {}
    for key, values in grouped.items():  # None: a group with matches but no value (not an empty group)
        value = aggregate_of(function, values)
        why = None if value is None or function != "sum" else out_of_range(value)
        if why:  # a sum leaves the range of literals, as arithmetic may not
            raise LogicError(
                f"aggregate out of range in '{literal}': {why}", literal.position,
                "derived integers must fit in 64 bits and derived floats be finite, as literals are",
                code="arithmetic-range",
            )
        table[key] = value
    return table, (0 if function in ("count", "sum") else None)


def _group_value(grouped: dict[Row, list[Any] | None], key: Row, value: Any) -> None:
    """Add a value to its group's list (unless the group already has no value)."""
    if key in grouped:
        found = grouped[key]
        if found is not None:
            found.append(value)
    else:
        grouped[key] = [value]


_INTEGERS = {int}


def aggregate_of(function: str, values: list[Any] | None) -> Any:
    """``count``, ``sum``, ``min`` or ``max`` of a group's values (its matches,
    for count); None where the group has no value.

    ``sum`` adds numbers (ints exactly; with a float, correctly rounded, so the
    order of the matches cannot change the result); ``min`` and ``max`` compare
    numbers with numbers, identifiers with identifiers, strings with strings.
    A value of another kind than the rest gives the group no value.

    Examples
    --------
    >>> aggregate_of("sum", [1, 2, 3]), aggregate_of("sum", [0.1, 0.2, 0.3]), aggregate_of("count", [(1,), (2,)])
    (6, 0.6, 2)
    >>> aggregate_of("min", ["b", "a"]), aggregate_of("max", [1, 2.5]), aggregate_of("max", [1, "a"])
    ('a', 2.5, None)
    """
    if values is None:
        return None
    if function == "count":
        return len(values)
    if set(map(type, values)) == _INTEGERS:  # the usual case, at C speed
        return sum(values) if function == "sum" else min(values) if function == "min" else max(values)
    kinds = {_kind(v) for v in values}
    if len(kinds) != 1 or None in kinds:
        return None
    if function == "sum":
        if kinds != {"number"}:
            return None
        if all(type(v) is int for v in values):
            return sum(values)
        return math.fsum(values)
    if any(v != v for v in values):  # NaN orders with nothing
        return None
    return min(values) if function == "min" else max(values)


def _kind(value: Any) -> str | None:
    if type(value) is int or type(value) is float:
        return "number"
    if type(value) is str:
        return "identifier"
    if isinstance(value, Text):
        return "string"
    return None
