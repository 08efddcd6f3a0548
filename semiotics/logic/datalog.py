"""A Datalog engine: stratified negation, comparisons, semi-naive evaluation.

Rules are compiled into join plans. A plan matches the positive body atoms one
after another; the tuples matched so far are concatenated into one *row*, so a
variable is a fixed index into the row and every key, check and head is an
``operator.itemgetter`` over it (no per-tuple dictionary of bindings). Each
relation keeps hash indexes on the argument positions that plans look up,
built on first use and kept up to date as facts are added.

Evaluation is bottom-up, stratum by stratum (strongly connected components of
the predicate graph, in topological order), semi-naive inside a stratum: after
a first full pass, each rule is re-run once per recursive body atom with that
atom restricted to the facts new in the last round, placed first in the join.

With provenance on, the first derivation of each fact is kept (the plan and
the row). A fact's first derivation only uses facts known before it, so every
proof built from them is well-founded.
"""

from __future__ import annotations

import contextlib
import gc
import operator
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from typing import Any

import networkx as nx

from semiotics.errors import LogicError, SemioticsError, SignReferenceError
from semiotics.grammar.syntax import Atom, Clause, Comparison, Const, Negation, Text, Var
from semiotics.limits import how_to_raise
from semiotics.model.settings import did_you_mean
from semiotics.positions import Position

__all__ = [
    "Relation",
    "Plan",
    "Database",
    "compile_program",
    "check_arities",
    "compare",
    "COMPARISONS",
]

Row = tuple[Any, ...]
Key = Any


def _is_number(value: object) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def compare(op: str, left: object, right: object) -> bool:
    """Evaluate a comparison between two constants.

    ``=`` and ``!=`` compare any constants. The orderings compare numbers with
    numbers, identifiers with identifiers and strings with strings; between
    constants of different types they are false.

    Examples
    --------
    >>> compare("<", 2, 3.5), compare("<", "a", "b"), compare("<", 2, "b"), compare("!=", 2, "b")
    (True, True, False, True)
    """
    if op == "=":
        return left == right
    if op == "!=":
        return left != right
    same = (
        (_is_number(left) and _is_number(right))
        or (type(left) is str and type(right) is str)
        or (isinstance(left, Text) and isinstance(right, Text))
    )
    if not same:
        return False
    return bool(COMPARISONS[op](left, right))


COMPARISONS: dict[str, Callable[[Any, Any], Any]] = {
    "<": operator.lt,
    "<=": operator.le,
    ">": operator.gt,
    ">=": operator.ge,
}


class Relation:
    """The tuples of one predicate, with hash indexes on argument positions."""

    __slots__ = ("name", "arity", "tuples", "rows", "indexes")

    def __init__(self, name: str, arity: int) -> None:
        self.name = name
        self.arity = arity
        self.tuples: set[Row] = set()
        self.rows: list[Row] = []
        self.indexes: dict[tuple[int, ...], dict[Key, list[Row]]] = {}

    def add(self, row: Row) -> bool:
        if row in self.tuples:
            return False
        self.tuples.add(row)
        self.rows.append(row)
        for positions, index in self.indexes.items():
            index.setdefault(_key(row, positions), []).append(row)
        return True

    def extend_new(self, rows: list[Row]) -> None:
        """Add rows known to be absent (and distinct), indexes included."""
        self.tuples.update(rows)
        self.rows.extend(rows)
        for positions, index in self.indexes.items():
            get = operator.itemgetter(*positions)  # _key, hoisted out of the loop
            for row in rows:
                k = get(row)
                bucket = index.get(k)
                if bucket is None:
                    index[k] = [row]
                else:
                    bucket.append(row)

    def index(self, positions: tuple[int, ...]) -> dict[Key, list[Row]]:
        found = self.indexes.get(positions)
        if found is None:
            found = {}
            get = operator.itemgetter(*positions)
            for row in self.rows:
                found.setdefault(get(row), []).append(row)
            self.indexes[positions] = found
        return found


def _key(row: Row, positions: tuple[int, ...]) -> Key:
    """An index key: the value at one position, or the tuple of several
    (what ``operator.itemgetter(*positions)`` returns)."""
    return operator.itemgetter(*positions)(row)


def _getter(parts: list[tuple[bool, Any]], scalar: bool) -> Callable[[Row], Any]:
    """A function row -> key; parts are (from_row, index_or_constant)."""
    if not parts:  # a propositional atom: its only tuple is ()
        return lambda row: ()
    if all(from_row for from_row, _ in parts):
        indexes = [i for _, i in parts]
        if scalar and len(indexes) == 1:
            return operator.itemgetter(indexes[0])
        if len(indexes) == 1:
            i0 = indexes[0]
            return lambda row: (row[i0],)
        return operator.itemgetter(*indexes)
    if scalar and len(parts) == 1:
        constant = parts[0][1]
        return lambda row: constant
    frozen = tuple(parts)
    return lambda row: tuple(row[v] if from_row else v for from_row, v in frozen)


@dataclass(frozen=True)
class _Step:
    """Match one positive atom: look up an index with the bound arguments."""

    literal: int  # index of the atom in the rule body
    predicate: str
    arity: int
    key_positions: tuple[int, ...]  # argument positions bound before the step
    key: Callable[[Row], Key] | None
    equal_pairs: tuple[tuple[int, int], ...]  # repeated new variables in the atom
    delta: bool


@dataclass(frozen=True)
class _Filter:
    """A negation or comparison, run as soon as its variables are bound."""

    literal: int
    test: Callable[[Row], bool]


@dataclass(frozen=True)
class Plan:
    """One way of evaluating a rule: the join order and where each variable is."""

    rule: int
    clause: Clause
    steps: tuple[_Step, ...]
    filters_after: tuple[tuple[_Filter, ...], ...]  # filters after each step (and before any at [0])
    head: Callable[[Row], Row]
    head_predicate: str
    variables: dict[str, int] = field(hash=False, compare=False)

    def split(self, row: Row) -> dict[int, Row]:
        """The tuple each positive body atom matched, by body index."""
        out: dict[int, Row] = {}
        offset = 0
        for step in self.steps:
            out[step.literal] = row[offset : offset + step.arity]
            offset += step.arity
        return out


def _term_part(term: Var | Const, variables: dict[str, int]) -> tuple[bool, Any]:
    if isinstance(term, Var):
        return (True, variables[term.name])
    return (False, term.value)


def _filter_test(literal: Negation | Comparison, variables: dict[str, int], db: Database) -> Callable[[Row], bool]:
    if isinstance(literal, Comparison):
        left = _term_part(literal.left, variables)
        right = _term_part(literal.right, variables)
        op = literal.op
        lf, lv = left
        rf, rv = right
        if op in ("=", "!=") and lf and rf:
            eq = operator.eq if op == "=" else operator.ne
            return lambda row: bool(eq(row[lv], row[rv]))
        if op == "!=" and lf and not rf:
            return lambda row: bool(row[lv] != rv)
        return lambda row: compare(op, row[lv] if lf else lv, row[rv] if rf else rv)
    atom = literal.atom
    relation = db.relation(atom.predicate, atom.arity)
    key = _getter([_term_part(a, variables) for a in atom.args], scalar=False)
    tuples = relation.tuples
    return lambda row: key(row) not in tuples


def _plan(
    rule_id: int,
    clause: Clause,
    order: list[int],
    delta_literal: int | None,
    db: Database,
) -> Plan:
    variables: dict[str, int] = {}
    width = 0
    steps: list[_Step] = []
    filters: list[list[_Filter]] = [[]]
    pending = [i for i, lit in enumerate(clause.body) if not isinstance(lit, Atom)]
    for literal_index in order:
        atom = clause.body[literal_index]
        assert isinstance(atom, Atom)
        parts: list[tuple[bool, Any]] = []
        positions: list[int] = []
        equal_pairs: list[tuple[int, int]] = []
        fresh: dict[str, int] = {}
        for position, term in enumerate(atom.args):
            if isinstance(term, Const):
                positions.append(position)
                parts.append((False, term.value))
            elif term.name in variables:
                positions.append(position)
                parts.append((True, variables[term.name]))
            elif term.name in fresh:
                equal_pairs.append((fresh[term.name], position))
            else:
                fresh[term.name] = position
        key = _getter(parts, scalar=True) if parts else None
        steps.append(
            _Step(literal_index, atom.predicate, atom.arity, tuple(positions), key,
                  tuple(equal_pairs), delta_literal == literal_index)
        )
        for name, position in fresh.items():
            variables[name] = width + position
        width += atom.arity
        ready: list[_Filter] = []
        for i in list(pending):
            literal = clause.body[i]
            assert isinstance(literal, (Negation, Comparison))
            names = _literal_variables(literal)
            if all(n in variables for n in names):
                ready.append(_Filter(i, _filter_test(literal, variables, db)))
                pending.remove(i)
        filters.append(ready)
    # Filters with no variables at all run before the first step.
    for i in list(pending):
        literal = clause.body[i]
        assert isinstance(literal, (Negation, Comparison))
        filters[0].append(_Filter(i, _filter_test(literal, variables, db)))
    head = _getter([_term_part(a, variables) for a in clause.head.args], scalar=False)
    return Plan(rule_id, clause, tuple(steps), tuple(tuple(f) for f in filters), head,
                clause.head.predicate, variables)


def _literal_variables(literal: Atom | Negation | Comparison) -> list[str]:
    if isinstance(literal, Atom):
        return literal.variables()
    if isinstance(literal, Negation):
        return literal.atom.variables()
    return [t.name for t in (literal.left, literal.right) if isinstance(t, Var)]


def _join_order(clause: Clause, first: int | None) -> list[int]:
    """Positive atoms in join order: ``first`` (the delta atom) leads, then
    greedily the atom with the most arguments already bound."""
    remaining = [i for i, lit in enumerate(clause.body) if isinstance(lit, Atom)]
    order: list[int] = []
    bound: set[str] = set()
    if first is not None:
        remaining.remove(first)
        order.append(first)
        bound.update(_literal_variables(clause.body[first]))  # type: ignore[arg-type]
    while remaining:
        def score(i: int) -> tuple[int, int]:
            atom = clause.body[i]
            assert isinstance(atom, Atom)
            n = sum(1 for a in atom.args if isinstance(a, Const) or a.name in bound)
            return (-n, remaining.index(i))
        best = min(remaining, key=score)
        remaining.remove(best)
        order.append(best)
        bound.update(_literal_variables(clause.body[best]))  # type: ignore[arg-type]
    return order


class Database:
    """Relations by predicate, plus where each fact came from."""

    def __init__(self) -> None:
        self.relations: dict[str, Relation] = {}
        self.origins: dict[tuple[str, Row], Position | None] = {}
        self.derivations: dict[str, dict[Row, tuple[Plan, Row]]] = {}

    def relation(self, predicate: str, arity: int) -> Relation:
        rel = self.relations.get(predicate)
        if rel is None:
            rel = self.relations[predicate] = Relation(predicate, arity)
        return rel

    def add_fact(self, predicate: str, args: Row, position: Position | None) -> None:
        if self.relation(predicate, len(args)).add(args):
            self.origins[(predicate, args)] = position

    def holds(self, predicate: str, args: Row) -> bool:
        rel = self.relations.get(predicate)
        return rel is not None and args in rel.tuples


def _run_plan(plan: Plan, db: Database, delta: dict[str, list[Row]], emit: Callable[[Row], None]) -> None:
    """Enumerate the rows of a plan and call ``emit`` on each."""
    for test in plan.filters_after[0]:
        if not test.test(()):
            return
    steps = plan.steps

    def make(level: int) -> Callable[[Row], None]:
        if level == len(steps):
            return emit
        step = steps[level]
        after = tuple(f.test for f in plan.filters_after[level + 1])
        nxt = make(level + 1)
        pairs = step.equal_pairs
        if after or pairs:
            nxt = _checked(nxt, after, pairs, _offset(steps, level))
        if step.delta:
            source = delta.get(step.predicate, [])
            if step.key is None:
                return _scan(source, nxt)
            return _scan_matching(source, step.key, step.key_positions, nxt)
        relation = db.relation(step.predicate, step.arity)
        if step.key is None:
            return _scan(relation.rows, nxt)
        return _lookup(relation.index(step.key_positions).get, step.key, nxt)

    make(0)(())


def _scan(rows: list[Row], nxt: Callable[[Row], None]) -> Callable[[Row], None]:
    def run(row: Row) -> None:
        for t in rows:
            nxt(row + t)
    return run


def _scan_matching(
    rows: list[Row], key: Callable[[Row], Key], positions: tuple[int, ...], nxt: Callable[[Row], None]
) -> Callable[[Row], None]:
    def run(row: Row) -> None:
        k = key(row)
        for t in rows:
            if _key(t, positions) == k:
                nxt(row + t)
    return run


def _lookup(
    get: Callable[[Key, tuple[()]], Iterable[Row]], key: Callable[[Row], Key], nxt: Callable[[Row], None]
) -> Callable[[Row], None]:
    def run(row: Row) -> None:
        for t in get(key(row), ()):
            nxt(row + t)
    return run


def _emitter(
    plan: Plan, known: set[Row], new: dict[Row, tuple[Plan, Row] | None], provenance: bool, room: int,
    budget: _Budget,
) -> Callable[[Row], None]:
    """Keep the new facts of ``plan`` in ``new``; at most ``room`` of them (the fact budget)."""
    head = plan.head
    if provenance:
        def keep(row: Row) -> None:
            fact = head(row)
            if fact not in known and fact not in new:
                new[fact] = (plan, row)
                if len(new) > room:
                    raise budget.exceeded(plan)
        return keep

    def count(row: Row) -> None:
        fact = head(row)
        if fact not in known:
            new[fact] = None
            if len(new) > room:
                raise budget.exceeded(plan)
    return count


@dataclass
class _Budget:
    """The fact budget of one evaluation: how many facts the database may hold."""

    max_facts: int
    db: Database
    pending: dict[str, dict[Row, Any]]

    def held(self) -> int:
        """Facts held now: in the relations, and derived but not yet merged."""
        return sum(len(r.tuples) for r in self.db.relations.values()) + sum(len(p) for p in self.pending.values())

    def exceeded(self, plan: Plan) -> LogicError:
        return LogicError(
            f"rule {plan.clause} derived more facts than the budget: {self.held()} facts reached, "
            f"the limit is {self.max_facts}",
            plan.clause.position,
            how_to_raise("max_facts"),
        )


def _offset(steps: tuple[_Step, ...], level: int) -> int:
    return sum(s.arity for s in steps[:level])


def _checked(
    inner: Callable[[Row], None],
    tests: tuple[Callable[[Row], bool], ...],
    pairs: tuple[tuple[int, int], ...],
    offset: int,
) -> Callable[[Row], None]:
    absolute = tuple((offset + a, offset + b) for a, b in pairs)

    def run(row: Row) -> None:
        for a, b in absolute:
            if row[a] != row[b]:
                return
        for test in tests:
            if not test(row):
                return
        inner(row)
    return run


def check_arities(
    clauses: Iterable[Clause], facts: Iterable[tuple[str, int, Position | None]], queries: Iterable[Atom]
) -> dict[str, int]:
    """Each predicate's arity; an error where one is used with two.

    Raises
    ------
    LogicError
        At the first use with a different arity than the first one seen.
    """
    arities: dict[str, tuple[int, Position | None]] = {}
    errors: list[SemioticsError] = []

    def see(name: str, arity: int, pos: Position | None) -> None:
        first = arities.get(name)
        if first is None:
            arities[name] = (arity, pos)
        elif first[0] != arity:
            errors.append(LogicError(
                f"predicate '{name}' is used with {arity} argument{'s' * (arity != 1)} here "
                f"and {first[0]} at {first[1] or 'an earlier use'}",
                pos,
                "a predicate has one arity; rename one of them",
            ))

    for name, arity, pos in facts:
        see(name, arity, pos)
    for clause in clauses:
        see(clause.head.predicate, clause.head.arity, clause.head.position)
        for literal in clause.body:
            atom = literal.atom if isinstance(literal, Negation) else literal
            if isinstance(atom, Atom):
                see(atom.predicate, atom.arity, atom.position)
    for atom in queries:
        see(atom.predicate, atom.arity, atom.position)
    if errors:
        from semiotics.model.loader import raise_collected

        raise_collected(errors)
    return {name: arity for name, (arity, _) in arities.items()}


def _check_safety(clause: Clause, errors: list[SemioticsError]) -> None:
    positive: set[str] = set()
    for literal in clause.body:
        if isinstance(literal, Atom):
            positive.update(literal.variables())
    for term in clause.head.args:
        if isinstance(term, Var) and term.name not in positive:
            errors.append(LogicError(
                f"unsafe rule: head variable '?{term.name}' is not bound by a positive atom of the body",
                term.position or clause.position,
                f"add an atom that binds ?{term.name}, e.g. sign(?{term.name})",
            ))
    for literal in clause.body:
        if isinstance(literal, Atom):
            continue
        where = "under 'not'" if isinstance(literal, Negation) else "in a comparison"
        terms = literal.atom.args if isinstance(literal, Negation) else (literal.left, literal.right)
        for term in terms:
            if isinstance(term, Var) and term.name not in positive:
                errors.append(LogicError(
                    f"unsafe rule: variable '?{term.name}' is used only {where}",
                    term.position or literal.position,
                    f"bind ?{term.name} with a positive atom of the body",
                ))


@dataclass(frozen=True)
class _Stratum:
    predicates: frozenset[str]
    rules: tuple[int, ...]


def _stratify(clauses: list[Clause]) -> list[_Stratum]:
    graph = nx.DiGraph()
    negative: dict[tuple[str, str], Clause] = {}
    for clause in clauses:
        head = clause.head.predicate
        graph.add_node(head)
        for literal in clause.body:
            if isinstance(literal, Atom):
                graph.add_edge(literal.predicate, head)
            elif isinstance(literal, Negation):
                graph.add_edge(literal.atom.predicate, head)
                negative.setdefault((literal.atom.predicate, head), clause)
    condensed = nx.condensation(graph)
    members = condensed.graph["mapping"]
    for (body, head), clause in negative.items():
        if members[body] == members[head]:
            component = {n for n, c in members.items() if c == members[body]}
            cycle = _cycle_through(graph.subgraph(component), body, head)
            places = [
                f"  {c.head.predicate} at {c.position}" for c in clauses
                if c.head.predicate in component and c.position is not None
            ]
            if body == head:
                message = f"negation through recursion: '{head}' depends on 'not {body}' (itself)"
            else:
                message = (f"negation through recursion: '{head}' depends on 'not {body}', and "
                           f"'{body}' depends on '{head}' (cycle {' -> '.join(cycle)})")
            raise LogicError(
                message,
                _negation_position(clause, body) or clause.position,
                "the rules of the cycle:\n" + "\n".join(places),
            )
    by_head: dict[str, list[int]] = {}
    for i, clause in enumerate(clauses):
        by_head.setdefault(clause.head.predicate, []).append(i)
    strata: list[_Stratum] = []
    for component in nx.topological_sort(condensed):
        predicates = frozenset(condensed.nodes[component]["members"])
        rules = tuple(i for p in sorted(predicates) for i in by_head.get(p, []))
        if rules:
            strata.append(_Stratum(predicates, tuple(sorted(rules))))
    return strata


def _negation_position(clause: Clause, predicate: str) -> Position | None:
    for literal in clause.body:
        if isinstance(literal, Negation) and literal.atom.predicate == predicate:
            return literal.position
    return None


def _cycle_through(graph: nx.DiGraph, body: str, head: str) -> list[str]:
    try:
        path = nx.shortest_path(graph, head, body)
    except nx.NetworkXNoPath:  # pragma: no cover - same component implies a path
        path = [head]
    return [body, *path]


@dataclass
class CompiledProgram:
    """Rules checked and stratified, ready to evaluate over a database."""

    clauses: list[Clause]
    strata: list[_Stratum]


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
        _check_safety(clause, errors)
    if errors:
        from semiotics.model.loader import raise_collected

        raise_collected(errors)
    return CompiledProgram(rules, _stratify(rules))


@contextlib.contextmanager
def _collector_paused() -> Iterator[None]:
    """Pause the cyclic garbage collector while building large fact sets.

    Evaluation allocates one tuple per fact and keeps them all; the collector
    would rescan that growing heap again and again (it doubled the run time of
    the benchmark with provenance). Nothing made here forms reference cycles
    that need collecting during the run.
    """
    enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if enabled:
            # The facts built here survive; hand them to the oldest generation
            # directly rather than letting the next young collection scan them.
            gc.freeze()
            gc.unfreeze()
            gc.enable()


#: The default fact budget of :func:`evaluate_program` (given and derived facts).
MAX_FACTS = 10_000_000


def evaluate_program(
    program: CompiledProgram, db: Database, provenance: bool = True, max_facts: int = MAX_FACTS
) -> None:
    """Derive every fact the rules entail, stratum by stratum, into ``db``.

    Raises
    ------
    LogicError
        When the database would hold more than ``max_facts`` facts; the error
        names the rule deriving them and its position.
    """
    with _collector_paused():
        for stratum in program.strata:
            _evaluate_stratum(program, stratum, db, provenance, max_facts)


def _evaluate_stratum(
    program: CompiledProgram, stratum: _Stratum, db: Database, provenance: bool, max_facts: int
) -> None:
    clauses = program.clauses
    for i in stratum.rules:
        head = clauses[i].head
        db.relation(head.predicate, head.arity)
    base_plans = [_plan(i, clauses[i], _join_order(clauses[i], None), None, db) for i in stratum.rules]
    recursive: list[Plan] = []
    for i in stratum.rules:
        clause = clauses[i]
        for j, literal in enumerate(clause.body):
            if isinstance(literal, Atom) and literal.predicate in stratum.predicates:
                recursive.append(_plan(i, clause, _join_order(clause, j), j, db))
    pending: dict[str, dict[Row, tuple[Plan, Row] | None]] = {p: {} for p in stratum.predicates}
    budget = _Budget(max_facts, db, pending)  # type: ignore[arg-type]

    def run_all(plans: list[Plan], delta: dict[str, list[Row]]) -> None:
        for plan in plans:
            rel = db.relations[plan.head_predicate]
            known = rel.tuples
            new = pending[plan.head_predicate]
            room = max_facts - budget.held() + len(new)
            if room < len(new):
                raise budget.exceeded(plan)
            emit = _emitter(plan, known, new, provenance, room, budget)
            _run_plan(plan, db, delta, emit)

    def merge() -> dict[str, list[Row]]:
        delta: dict[str, list[Row]] = {}
        for predicate, facts in pending.items():
            if not facts:
                continue
            # emit() only keeps facts absent from the relation, so all are new.
            added = list(facts)
            db.relations[predicate].extend_new(added)
            if provenance:
                db.derivations.setdefault(predicate, {}).update(facts)  # type: ignore[arg-type]
            delta[predicate] = added
            pending[predicate] = {}
        return delta

    run_all(base_plans, {})
    delta = merge()
    while delta and recursive:
        run_all([p for p in recursive if p.steps[0].predicate in delta], delta)
        delta = merge()


def unknown_predicate(name: str, known: Iterable[str], position: Position | None) -> SignReferenceError:
    """The error for a query on a predicate nothing defines."""
    return SignReferenceError(
        f"unknown predicate '{name}': no fact or rule defines it",
        position,
        did_you_mean(name, set(known)),
    )


def ground_atoms(db: Database, atom: Atom) -> Iterator[tuple[Row, dict[str, Any]]]:
    """The facts matching ``atom`` (constants and repeated variables) with bindings."""
    rel = db.relations.get(atom.predicate)
    if rel is None:
        return
    bound = [(i, a.value) for i, a in enumerate(atom.args) if isinstance(a, Const)]
    if bound:
        positions = tuple(i for i, _ in bound)
        key = bound[0][1] if len(bound) == 1 else tuple(v for _, v in bound)
        candidates: Iterable[Row] = rel.index(positions).get(key, ())
    else:
        candidates = rel.rows
    for row in candidates:
        binding: dict[str, Any] = {}
        ok = True
        for value, term in zip(row, atom.args, strict=True):
            if isinstance(term, Var):
                if term.name in binding and binding[term.name] != value:
                    ok = False
                    break
                binding[term.name] = value
        if ok:
            yield row, binding
