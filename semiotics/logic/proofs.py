"""Matching a rule body again, after evaluation: proofs and failures.

A derived fact keeps the plan that first derived it and the rank of the round
that did; :func:`derivation` finds a binding of the rule's body over facts of
lower rank, which exists because that round saw only earlier facts.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator
from typing import Any

from semiotics.errors import LogicError, SignReferenceError
from semiotics.grammar.syntax import Aggregate, Arithmetic, Atom, Clause, Comparison, Const, Negation, Var
from semiotics.logic.arithmetic import compare, evaluate_expression
from semiotics.logic.checks import aggregate_clause, aggregate_groups, assignment, local_variables
from semiotics.logic.plans import Plan
from semiotics.logic.relations import Database, Row
from semiotics.model.settings import did_you_mean
from semiotics.positions import Position

__all__ = ["literal_order", "extend", "derivation", "unify", "ground_atoms", "unknown_predicate",
           "aggregate_matches"]


def literal_order(clause: Clause, bound: Iterable[str], eager: bool = True) -> list[int]:
    """An order in which the body literals can be evaluated one by one, with
    the variables ``bound`` known at the start: each comparison and negation
    as soon as its variables are bound, an equality binding its variable as
    soon as its expression is, else the next positive atom as written. With
    ``eager`` off, the order is as written but for literals that must wait
    for their variables."""
    known = set(bound)
    remaining = list(range(len(clause.body)))
    order: list[int] = []
    locals_of = {i: local_variables(clause, i) for i in remaining if isinstance(clause.body[i], Negation)}
    while remaining:
        pick = None
        for i in remaining:
            literal = clause.body[i]
            if isinstance(literal, Atom) and not eager:
                pick = i
                break
            if isinstance(literal, Negation):
                if all(n in known or n in locals_of[i] for n in literal.atom.variables()):
                    pick = i
                    break
            elif isinstance(literal, Comparison):
                if all(n in known for n in literal.variables()) or assignment(literal, known) is not None:
                    pick = i
                    break
            elif isinstance(literal, Aggregate):
                if all(n in known for n in aggregate_groups(clause.body, i)):
                    pick = i
                    break
        if pick is None:
            atoms = [i for i in remaining if isinstance(clause.body[i], Atom)]
            pick = atoms[0] if atoms else remaining[0]
        remaining.remove(pick)
        order.append(pick)
        literal = clause.body[pick]
        if isinstance(literal, Atom):
            known.update(literal.variables())
        elif isinstance(literal, (Comparison, Aggregate)):
            known.update(literal.variables())
    return order


def extend(
    db: Database, literal: Atom | Negation | Comparison | Aggregate, binding: dict[str, Any],
    accept: Callable[[str, Row], bool] | None = None,
) -> Iterator[dict[str, Any]]:
    """The bindings that extend ``binding`` so that ``literal`` holds (an
    atom's matches, optionally only facts ``accept`` takes; a negation's
    unbound variables are existential)."""
    if isinstance(literal, Atom):
        ground = _bind_atom(literal, binding)
        for row, found in ground_atoms(db, ground):
            if accept is None or accept(literal.predicate, row):
                yield {**binding, **found}
    elif isinstance(literal, Negation):
        ground = _bind_atom(literal.atom, binding)
        if ground.variables():
            if next(ground_atoms(db, ground), None) is None:
                yield binding
        elif not db.holds(ground.predicate, tuple(a.value for a in ground.args)):  # type: ignore[union-attr]
            yield binding
    elif isinstance(literal, Aggregate):
        groups = tuple(n for n in literal.body_variables() if n in binding)
        entry = db.aggregates.get((literal, groups))
        if entry is None:
            return
        table, empty = entry
        value = table.get(tuple(binding[g] for g in groups), empty)
        if value is None:
            return
        if literal.var.name not in binding:
            yield {**binding, literal.var.name: value}
        elif binding[literal.var.name] == value:
            yield binding
    else:
        assigned = assignment(literal, binding)
        try:
            if assigned is not None:
                var, side = assigned
                expr = literal.right if side == 0 else literal.left
                yield {**binding, var.name: evaluate_expression(expr, binding)}
            elif all(n in binding for n in literal.variables()):
                if compare(literal.op, evaluate_expression(literal.left, binding),
                           evaluate_expression(literal.right, binding)):
                    yield binding
        except (ArithmeticError, TypeError):
            return


def aggregate_matches(db: Database, literal: Aggregate, binding: dict[str, Any]) -> list[dict[str, Any]]:
    """The distinct matches of the aggregate's body in the group ``binding``
    gives (the matches it counted), in the order the facts were found."""
    groups = tuple(n for n in literal.body_variables() if n in binding)
    inner = aggregate_clause(literal, groups)
    start = {g: binding[g] for g in groups}
    order = literal_order(inner, start)
    found: dict[tuple[Any, ...], dict[str, Any]] = {}
    stack: list[tuple[int, dict[str, Any]]] = [(0, start)]
    while stack:
        depth, current = stack.pop()
        if depth == len(order):
            found.setdefault(tuple(current.get(a.name) for a in inner.head.args if isinstance(a, Var)), current)
            continue
        extensions = list(extend(db, inner.body[order[depth]], current))
        stack.extend((depth + 1, b) for b in reversed(extensions))
    return list(found.values())


def _bind_atom(atom: Atom, binding: dict[str, Any]) -> Atom:
    args = tuple(Const(binding[a.name]) if isinstance(a, Var) and a.name in binding else a for a in atom.args)
    return Atom(atom.predicate, args, atom.position)


def derivation(db: Database, plan: Plan, args: Row, rank: int) -> dict[str, Any]:
    """A binding of the rule's variables that derives ``args`` from facts of
    rank below ``rank`` (one exists: the round of rank ``rank`` found it)."""
    clause = plan.clause
    binding = unify(clause.head, args)
    if binding is None:  # pragma: no cover - the rule derived this very fact
        raise LogicError(f"the head of {clause} does not match {args}", clause.position)
    binding = _inverted(clause, binding)
    order = literal_order(clause, binding)

    def earlier(predicate: str, row: Row) -> bool:
        return db.rank_of(predicate, row) < rank

    # Depth-first, one iterator per literal (no recursion: bodies are short,
    # but keep the stack flat all the same).
    stack: list[Iterator[dict[str, Any]]] = [extend(db, clause.body[order[0]], binding, earlier)] if order else []
    if not order:
        return binding
    while stack:
        found = next(stack[-1], None)
        if found is None:
            stack.pop()
            continue
        if len(stack) == len(order):
            return found
        stack.append(extend(db, clause.body[order[len(stack)]], found, earlier))
    raise LogicError(f"no derivation of {args} by {clause} was found", clause.position)  # pragma: no cover


def _inverted(clause: Clause, binding: dict[str, Any]) -> dict[str, Any]:
    """``binding`` plus the variables that an equality ``?h = ?x + c`` (or
    ``?x - c``, ``c + ?x``, ``c - ?x``) with ``?h`` bound and integers fixes.

    Head arithmetic becomes such an equality (``p(?x + 1) :- p(?x)``): solving
    it for ``?x`` turns the proof's scan of every earlier ``p`` fact into one
    membership test, so a chain of n facts is explained in O(n), not O(n^2).
    The equality itself stays in the body and is checked as before.
    """
    out = dict(binding)
    for literal in clause.body:
        if not isinstance(literal, Comparison) or literal.op != "=":
            continue
        for this, other in ((literal.left, literal.right), (literal.right, literal.left)):
            if not (isinstance(this, Var) and isinstance(out.get(this.name), int)
                    and not isinstance(out[this.name], bool) and isinstance(other, Arithmetic)
                    and other.op in ("+", "-")):
                continue
            total = out[this.name]
            left, right = other.left, other.right
            if isinstance(left, Var) and isinstance(right, Const) and type(right.value) is int and left.name not in out:
                out[left.name] = total - right.value if other.op == "+" else total + right.value
            elif isinstance(right, Var) and isinstance(left, Const) and type(left.value) is int and right.name not in out:
                out[right.name] = total - left.value if other.op == "+" else left.value - total
    return out


def unify(head: Atom, args: tuple[Any, ...]) -> dict[str, Any] | None:
    """The binding of the head's variables that makes it ``args``, if any."""
    binding: dict[str, Any] = {}
    for term, value in zip(head.args, args, strict=True):
        if isinstance(term, Const):
            if term.value != value:
                return None
        elif term.name in binding and binding[term.name] != value:
            return None
        else:
            binding[term.name] = value
    return binding


def unknown_predicate(name: str, known: Iterable[str], position: Position | None) -> SignReferenceError:
    """The error for a query on a predicate nothing defines."""
    return SignReferenceError(
        f"unknown predicate '{name}': no fact or rule defines it",
        position,
        did_you_mean(name, set(known)),
        code="unknown-predicate",
    )


def ground_atoms(db: Database, atom: Atom) -> Iterator[tuple[Row, dict[str, Any]]]:
    """The facts matching ``atom`` (constants and repeated variables) with bindings."""
    rel = db.relations.get(atom.predicate)
    if rel is None:
        return
    bound = [(i, a.value) for i, a in enumerate(atom.args) if isinstance(a, Const)]
    if len(bound) == len(atom.args):  # a ground atom: a membership test, no index
        row = tuple(v for _, v in bound)
        if row in rel.tuples:
            yield row, {}
        return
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
