"""What makes a program evaluable: arities, safe variables, stratified negation.

Every error here is a :class:`~semiotics.errors.LogicError` with a stable
``code``: ``arity-mismatch``, ``unbound-head-variable``, ``unsafe-comparison``,
``unsafe-negation``, ``unsafe-aggregate``, ``cyclic-negation`` and ``cyclic-aggregate``.

An aggregate ``?n = sum ?k : BODY`` binds ``?n`` once its *grouping*
variables are bound: the variables of BODY that occur in the rule's other
literals (which must bind them). The other variables of BODY, ``_`` included,
are its own: the aggregate ranges over their distinct values.

A variable is *bound* by a positive body atom, or by ``?v = EXPR`` (either
way round) once every variable of EXPR is bound. A variable that occurs in
one negated atom and nowhere else in the rule is *local* to it: ``not r(?x, ?y)``
then means "there is no ``?y`` with ``r(?x, ?y)``" (``_`` is always local).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

from semiotics.errors import LogicError, SemioticsError
from semiotics.grammar.syntax import (
    HEAD_PREFIX,
    Aggregate,
    Arithmetic,
    Atom,
    Clause,
    Comparison,
    Minus,
    Negation,
    Var,
    expression_variables,
)
from semiotics.limits import current_limits, how_to_raise
from semiotics.logic.order import components_in_order, shortest_path
from semiotics.positions import Position

__all__ = [
    "check_arities",
    "check_safety",
    "bound_by_equalities",
    "assignment",
    "local_variables",
    "aggregate_groups",
    "aggregate_clause",
    "body_atoms",
    "stratify",
    "Stratum",
]


def _raise_collected(errors: list[SemioticsError]) -> None:
    from semiotics.model.loader import raise_collected

    raise_collected(errors)


def check_arities(
    clauses: Iterable[Clause], facts: Iterable[tuple[str, int, Position | None]], queries: Iterable[Atom]
) -> dict[str, int]:
    """Each predicate's arity; an error where one is used with two.

    Raises
    ------
    LogicError
        (``arity-mismatch``) At each use with another arity than the first one seen.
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
                code="arity-mismatch",
            ))

    for name, arity, pos in facts:  # (the test of see, inline: files hold many facts)
        first = arities.get(name)
        if first is None:
            arities[name] = (arity, pos)
        elif first[0] != arity:
            see(name, arity, pos)
    for clause in clauses:
        see(clause.head.predicate, clause.head.arity, clause.head.position)
        for atom, _ in body_atoms(clause.body):
            see(atom.predicate, atom.arity, atom.position)
    for atom in queries:
        see(atom.predicate, atom.arity, atom.position)
    if errors:
        _raise_collected(errors)
    return {name: arity for name, (arity, _) in arities.items()}


def body_atoms(body: Iterable[object]) -> Iterable[tuple[Atom, str]]:
    """The atoms of a body with how they are used: ``positive``, ``negative``
    (under ``not``) or ``aggregate`` (inside an aggregate's body, negated or not)."""
    for literal in body:
        if isinstance(literal, Atom):
            yield literal, "positive"
        elif isinstance(literal, Negation):
            yield literal.atom, "negative"
        elif isinstance(literal, Aggregate):
            for atom, _ in body_atoms(literal.body):
                yield atom, "aggregate"


def aggregate_groups(body: tuple[object, ...], index: int) -> tuple[str, ...]:
    """The grouping variables of the aggregate ``body[index]``: the variables of
    its body that occur in another literal of the rule body (another
    aggregate's body is its own: only its result counts)."""
    literal = body[index]
    assert isinstance(literal, Aggregate)
    elsewhere: set[str] = set()
    for j, other in enumerate(body):
        if j == index:
            continue
        if isinstance(other, Atom):
            elsewhere.update(other.variables())
        elif isinstance(other, Negation):
            elsewhere.update(other.atom.variables())
        elif isinstance(other, (Comparison, Aggregate)):
            elsewhere.update(other.variables())
    return tuple(n for n in literal.body_variables() if n in elsewhere)


def aggregate_clause(aggregate: Aggregate, groups: tuple[str, ...]) -> Clause:
    """The aggregate's body as a rule whose head holds the grouping variables
    first, then every other variable of the body (``_`` included): its facts
    are the distinct matches the aggregate ranges over.

    Examples
    --------
    >>> from semiotics.grammar.parser import parse
    >>> rule = parse("v(?s, ?n) :- state(?s), ?n = sum ?k : visits(?s, _, ?k).").statements[0]
    >>> str(aggregate_clause(rule.body[1], ("s",)).head)
    'aggregate(?s, ?k, _)'
    """
    # A variable only under a 'not' is local to it, so not one the aggregate ranges over.
    names = list(dict.fromkeys(n for lit in aggregate.body if not isinstance(lit, Negation)
                               for n in lit.variables() if n not in groups))
    named = [n for n in names if not Var(n).is_anonymous]
    ordered = [*groups, *named, *(n for n in names if Var(n).is_anonymous)]
    head = Atom("aggregate", tuple(Var(n) for n in ordered), aggregate.position)
    return Clause(head, aggregate.body, aggregate.position)


def assignment(literal: Comparison, bound: set[str] | dict[str, Any]) -> tuple[Var, int] | None:
    """For ``?v = EXPR`` (or ``EXPR = ?v``) with ``?v`` unbound and EXPR's
    variables bound: the variable and the side (0 left, 1 right) it is on."""
    if literal.op != "=":
        return None
    for side, (this, other) in enumerate(((literal.left, literal.right), (literal.right, literal.left))):
        if isinstance(this, Var) and this.name not in bound:
            if all(n in bound for n in expression_variables(other)):
                return (this, side)
    return None


def bound_by_equalities(body: tuple[object, ...], bound: set[str]) -> set[str]:
    """``bound`` plus every variable an equality binds, to a fixpoint."""
    out = set(bound)
    changed = True
    while changed:
        changed = False
        for index, literal in enumerate(body):
            if isinstance(literal, Comparison):
                found = assignment(literal, out)
                if found is not None:
                    out.add(found[0].name)
                    changed = True
            elif isinstance(literal, Aggregate) and literal.var.name not in out:
                if all(n in out for n in aggregate_groups(body, index)):
                    out.add(literal.var.name)
                    changed = True
    return out


def local_variables(clause: Clause, index: int) -> set[str]:
    """The variables of the negated atom ``clause.body[index]`` that occur
    nowhere else in the clause (existential inside the negation)."""
    literal = clause.body[index]
    assert isinstance(literal, Negation)
    elsewhere: set[str] = set(clause.head.variables())
    for j, other in enumerate(clause.body):
        if j == index:
            continue
        if isinstance(other, Atom):
            elsewhere.update(other.variables())
        elif isinstance(other, Negation):
            elsewhere.update(other.atom.variables())
        else:
            elsewhere.update(other.variables())
    return set(literal.atom.variables()) - elsewhere


def check_body_size(clause: Clause) -> None:
    """Raise when ``clause``'s body, or an aggregate's, has more literals than ``max_body_literals``.

    The error is at the first literal past the limit.

    Examples
    --------
    >>> from semiotics.grammar.parser import parse
    >>> from semiotics.limits import Limits, use_limits
    >>> rule = parse("p(?x) :- q(?x), r(?x), s(?x).", "<doc>").statements[0]
    >>> with use_limits(Limits(max_body_literals=2)):
    ...     check_body_size(rule)
    Traceback (most recent call last):
    ...
    semiotics.errors.LogicError: <doc>:1:24: error: the rule has 3 literals in its body, above the limit max_body_literals = 2
        p(?x) :- q(?x), r(?x), s(?x).
                               ^
    split the rule into rules over intermediate relations, or raise the limit with SEMIOTICS_MAX_BODY_LITERALS=N
    """
    bound = current_limits().max_body_literals
    bodies: list[tuple[str, tuple[Any, ...], Any]] = [("the rule", clause.body, clause)]
    bodies += [("the aggregate", lit.body, lit) for lit in clause.body if isinstance(lit, Aggregate)]
    for what, body, owner in bodies:
        if len(body) > bound:
            raise LogicError(
                f"{what} has {len(body)} literals in its body, above the limit max_body_literals = {bound}",
                getattr(body[bound], "position", None) or owner.position,
                "split the rule into rules over intermediate relations, or " + how_to_raise("max_body_literals"),
                code="body-literals",
            )


def check_safety(clause: Clause, errors: list[SemioticsError]) -> None:
    """Append an error for each variable of ``clause`` that nothing binds."""
    positive: set[str] = set()
    for literal in clause.body:
        if isinstance(literal, Atom):
            positive.update(literal.variables())
    bound = bound_by_equalities(clause.body, positive)
    inside_aggregates = {n for lit in clause.body if isinstance(lit, Aggregate) for n in lit.body_variables()}
    results = {lit.var.name for lit in clause.body if isinstance(lit, Aggregate)}  # _check_aggregate says why
    for term in clause.head.args:
        if isinstance(term, Var) and term.name not in bound and not term.name.startswith(HEAD_PREFIX) \
                and term.name not in results:
            if term.name in inside_aggregates:
                hint = (f"{term} occurs only inside an aggregate, whose variables are its own: to group by "
                        f"it, bind it with an atom outside the aggregate, e.g. state({term})")
            elif term.is_anonymous:
                hint = "a head cannot hold '_': write a variable that the body binds"
            else:
                hint = f"add an atom that binds {term}, e.g. sign({term})"
            errors.append(LogicError(
                f"unsafe rule: head variable '{term}' is not bound by a positive atom of the body"
                + (" or an equality" if any(isinstance(lit, Comparison) for lit in clause.body) else ""),
                term.position or clause.position,
                hint,
                code="unbound-head-variable",
            ))
    for index, literal in enumerate(clause.body):
        if isinstance(literal, Aggregate):
            _check_aggregate(clause, index, bound, errors)
    for literal in clause.body:
        if isinstance(literal, Comparison):
            reported: set[str] = set()
            for term in _vars_of_comparison(literal):
                if term.name not in bound and term.name not in reported and not term.name.startswith(HEAD_PREFIX):
                    reported.add(term.name)
                    if isinstance(literal.left, Var) and literal.left.name.startswith(HEAD_PREFIX):
                        errors.append(LogicError(
                            f"unsafe rule: variable '{term}' of the head's expression {literal.right} "
                            "is not bound by a positive atom of the body",
                            term.position or literal.position,
                            f"add an atom that binds {term}",
                            code="unbound-head-variable",
                        ))
                        continue
                    errors.append(LogicError(
                        f"unsafe rule: variable '{term}' is used only in a comparison",
                        term.position or literal.position,
                        f"bind {term} with a positive atom of the body, or with {term} = EXPR "
                        "where EXPR's variables are bound",
                        code="unsafe-comparison",
                    ))
    _check_negations(clause, bound, errors)


def _check_aggregate(clause: Clause, index: int, bound: set[str], errors: list[SemioticsError]) -> None:
    """An aggregate's grouping variables are bound outside it, its body is
    safe on its own, and its value and target use variables its body binds."""
    aggregate = clause.body[index]
    assert isinstance(aggregate, Aggregate)
    groups = aggregate_groups(clause.body, index)
    for name in groups:
        if name not in bound:
            errors.append(LogicError(
                f"unsafe rule: the aggregate {aggregate} groups by ?{name}, which no positive atom "
                "outside it binds",
                aggregate.position or clause.position,
                f"bind ?{name} with an atom outside the aggregate, or rename it inside to make it the aggregate's own",
                code="unsafe-aggregate",
            ))
    if aggregate.var.name in aggregate.body_variables():
        errors.append(LogicError(
            f"unsafe rule: the aggregate {aggregate} uses its own result {aggregate.var} in its body",
            aggregate.var.position or aggregate.position,
            "give the result a variable of its own",
            code="unsafe-aggregate",
        ))
    inner = aggregate_clause(aggregate, groups)
    positive = {n for lit in inner.body if isinstance(lit, Atom) for n in lit.variables()}
    inner_bound = bound_by_equalities(inner.body, positive)
    for name in [*groups, *(expression_variables(aggregate.target) if aggregate.target is not None else [])]:
        if name not in inner_bound:
            errors.append(LogicError(
                f"unsafe rule: ?{name} in the aggregate {aggregate} is not bound by a positive atom of its body",
                aggregate.position or clause.position,
                f"add an atom inside the aggregate that binds ?{name}",
                code="unsafe-aggregate",
            ))
            return
    found: list[SemioticsError] = []
    check_safety(inner, found)
    errors.extend(found)


def _vars_of_comparison(literal: Comparison) -> list[Var]:
    found: list[Var] = []
    stack: list[object] = [literal.right, literal.left]
    while stack:
        e = stack.pop()
        if isinstance(e, Var):
            found.append(e)
        elif isinstance(e, Arithmetic):
            stack.extend((e.right, e.left))
        elif isinstance(e, Minus):
            stack.append(e.operand)
    return found


def _check_negations(clause: Clause, bound: set[str], errors: list[SemioticsError]) -> None:
    """A variable under 'not' is bound, local to its atom, or an error when it
    occurs under two negations and nowhere that binds it."""
    first_negation: dict[str, int] = {}
    for i, literal in enumerate(clause.body):
        if not isinstance(literal, Negation):
            continue
        local = local_variables(clause, i)
        reported: set[str] = set()
        for term in literal.atom.args:
            if not isinstance(term, Var) or term.name in bound or term.name in local:
                continue
            if term.name in reported:
                continue
            reported.add(term.name)
            if term.name in first_negation:
                other = clause.body[first_negation[term.name]]
                errors.append(LogicError(
                    f"unsafe rule: variable '{term}' is shared by two negated atoms ({other} and {literal}) "
                    "and bound by no positive atom",
                    term.position or literal.position,
                    f"a variable that occurs in one negated atom only means 'there is none'; bind {term} "
                    "with a positive atom, or rename it in one of the two",
                    code="unsafe-negation",
                ))
            else:
                first_negation[term.name] = i


@dataclass(frozen=True)
class Stratum:
    """Predicates defined together (one strongly connected component) and their rules."""

    predicates: frozenset[str]
    rules: tuple[int, ...]


def stratify(clauses: list[Clause]) -> list[Stratum]:
    """The strata of the rules, in evaluation order.

    Raises
    ------
    LogicError
        (``cyclic-negation``) When a predicate depends on its own negation.
    """
    nodes: dict[str, None] = {}
    edges: dict[tuple[str, str], None] = {}
    negative: dict[tuple[str, str], tuple[Clause, str]] = {}
    for clause in clauses:
        head = clause.head.predicate
        nodes.setdefault(head)
        for atom, use in body_atoms(clause.body):
            edges.setdefault((atom.predicate, head))
            if use != "positive":
                negative.setdefault((atom.predicate, head), (clause, use))
    # Our own components (semiotics.logic.order): importing networkx here cost every start a fifth of a second.
    components = components_in_order(nodes, edges)
    members = {node: k for k, component in enumerate(components) for node in component}
    for (body, head), (clause, use) in negative.items():
        if members[body] == members[head]:
            _raise_cycle(clauses, list(edges), members, clause, body, head, use)
    by_head: dict[str, list[int]] = {}
    for i, clause in enumerate(clauses):
        by_head.setdefault(clause.head.predicate, []).append(i)
    strata: list[Stratum] = []
    for component in components:
        predicates = frozenset(component)
        rules = tuple(i for p in sorted(predicates) for i in by_head.get(p, []))
        if rules:
            strata.append(Stratum(predicates, tuple(sorted(rules))))
    return strata


def _raise_cycle(
    clauses: list[Clause], edges: list[tuple[str, str]], members: dict[str, int], clause: Clause, body: str, head: str,
    use: str = "negative",
) -> None:
    component = {n for n, c in members.items() if c == members[body]}
    path = shortest_path([(a, b) for a, b in edges if a in component and b in component], head, body)
    cycle = [body, *path]
    places = [
        f"  {c.head.predicate} at {c.position}" for c in clauses
        if c.head.predicate in component and c.position is not None
    ]
    if use == "aggregate":
        what, through, code = "aggregate", f"an aggregate over '{body}'", "cyclic-aggregate"
        position = next((lit.position for lit in clause.body if isinstance(lit, Aggregate)
                         and any(a.predicate == body for a, _ in body_atoms(lit.body))), None)
    else:
        what, through, code = "negation", f"'not {body}'", "cyclic-negation"
        position = next((lit.position for lit in clause.body
                         if isinstance(lit, Negation) and lit.atom.predicate == body), None)
    if body == head:
        message = f"{what} through recursion: '{head}' depends on {through} (itself)"
    else:
        message = (f"{what} through recursion: '{head}' depends on {through}, and "
                   f"'{body}' depends on '{head}' (cycle {' -> '.join(cycle)})")
    raise LogicError(
        message,
        position or clause.position,
        "the rules of the cycle:\n" + "\n".join(places),
        code=code,
    )
