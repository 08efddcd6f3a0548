"""Inference over a model: the prelude and the file's rules, evaluated.

:func:`evaluate` returns an :class:`Interpretation`, which answers queries and
explains its answers (:meth:`Interpretation.explain`) or their absence
(:meth:`Interpretation.whynot`).
"""

from __future__ import annotations

import functools
import operator
from collections.abc import Iterator
from dataclasses import dataclass
from importlib import resources
from typing import TYPE_CHECKING, Any

from semiotics.errors import LogicError, SemioticsError
from semiotics.grammar.facts import FactRun
from semiotics.grammar.parser import parse, parse_lone_atom
from semiotics.grammar.syntax import (
    HEAD_PREFIX,
    Aggregate,
    Arithmetic,
    Atom,
    Clause,
    Comparison,
    Const,
    Expr,
    Minus,
    Negation,
    Text,
    Var,
    format_value,
)
from semiotics.limits import collector_paused, current_limits
from semiotics.logic.checks import assignment, body_atoms
from semiotics.logic.datalog import (
    DEFAULT_MAX_FACTS,
    Database,
    aggregate_matches,
    check_arities,
    compile_program,
    derivation,
    evaluate_program,
    extend,
    ground_atoms,
    literal_order,
    unify,
    unknown_predicate,
)
from semiotics.model.specs import Fact
from semiotics.positions import Position

if TYPE_CHECKING:
    from semiotics.model import Model

__all__ = [
    "evaluate",
    "Interpretation",
    "Proof",
    "WhyNot",
    "Reason",
    "prelude",
    "parse_atom",
    "undefined_predicates",
    "DEFAULT_MAX_FACTS",
]

PRELUDE_NAME = "prelude.sign"


@functools.lru_cache(maxsize=1)
def prelude() -> tuple[Clause, ...]:
    """The framework's rules (``semiotics/prelude.sign``, shipped with the package)."""
    text = resources.files("semiotics.logic").joinpath(PRELUDE_NAME).read_text("utf-8")
    return tuple(s for s in parse(text, PRELUDE_NAME).statements if isinstance(s, Clause))


def parse_atom(text: str) -> Atom:
    """Read one atom, such as ``corresponds(typeB, S2, typeA, ?s)``.

    Examples
    --------
    >>> str(parse_atom("p(a, ?x)"))
    'p(a, ?x)'
    """
    source = text.strip()
    if source.startswith("query "):
        source = source[len("query "):]
    source = source.rstrip(".").rstrip()
    return parse_lone_atom(source, "<query>")


def _sort_key(value: Any) -> tuple[int, Any]:
    if isinstance(value, (int, float)):
        return (0, value)
    if isinstance(value, Text):
        return (2, value.value)
    return (1, str(value))


@dataclass(frozen=True)
class Proof:
    """Why a fact holds: the rule that derived it and the proofs of its body.

    A fact of the file (or of a sign block) is a leaf whose ``position`` is
    where it was written; ``rule`` is None there. Negations and comparisons in
    a rule body appear as leaves with a ``note``.
    """

    fact: Fact
    rule: Clause | None
    position: Position | None
    children: tuple[Proof, ...] = ()
    note: str | None = None

    def __repr__(self) -> str:  # shallow: proofs can be thousands of levels deep
        return f"Proof({self.fact}, rule={self.rule}, children={len(self.children)})"

    def render(self) -> str:
        """The proof as an indented tree, one line a step, with positions."""
        lines: list[str] = []
        stack: list[tuple[Proof, int]] = [(self, 0)]
        while stack:
            node, depth = stack.pop()
            pad = "  " * depth
            where = f"  [{node.position}]" if node.position else ""
            if node.note is not None:
                lines.append(f"{pad}{node.note}")
            elif node.rule is None:
                lines.append(f"{pad}{node.fact}  fact{where}")
            else:
                lines.append(f"{pad}{node.fact}  by rule {node.rule}{where}")
            for child in reversed(node.children):
                stack.append((child, depth + 1))
        return "\n".join(lines)

    def depth(self) -> int:
        """Length of the longest path to a leaf (a fact has depth 0)."""
        best = 0
        stack: list[tuple[Proof, int]] = [(self, 0)]
        while stack:
            node, d = stack.pop()
            best = max(best, d)
            stack.extend((c, d + 1) for c in node.children)
        return best


@dataclass(frozen=True)
class Reason:
    """Why one candidate rule does not derive the fact."""

    rule: Clause
    literal: str
    explanation: str


@dataclass(frozen=True)
class WhyNot:
    """Why a fact does not hold: a reason for each rule whose head matches."""

    fact: Fact
    holds: bool
    reasons: tuple[Reason, ...]
    is_fact_predicate: bool

    def render(self) -> str:
        if self.holds:
            return f"{self.fact} holds (see --explain)"
        lines = [f"{self.fact} does not hold:"]
        if not self.reasons:
            what = "no such fact was given" if self.is_fact_predicate else "no fact or rule has this predicate"
            lines.append(f"  no rule derives it and {what}")
        for reason in self.reasons:
            where = f" [{reason.rule.position}]" if reason.rule.position else ""
            lines.append(f"  rule {reason.rule}{where}")
            lines.append(f"    fails at {reason.literal}: {reason.explanation}")
        return "\n".join(lines)


class Interpretation:
    """The facts a model's rules entail, with their derivations.

    ``warnings`` holds what evaluation noticed without failing (a division by
    zero, once per rule literal), as errors with a ``code`` and a position.
    """

    def __init__(self, model: Model | None, db: Database, rules: list[Clause], arities: dict[str, int]) -> None:
        self.model = model
        self.db = db
        self.rules = rules
        self.arities = arities
        self.warnings: tuple[SemioticsError, ...] = tuple(db.warnings)

    def require_model(self) -> Model:
        """The model this interpretation is of (an error for one built from bare clauses)."""
        if self.model is None:
            raise SemioticsError("this interpretation was built without a model")
        return self.model

    # ---- facts ----------------------------------------------------------
    def facts(self, predicate: str) -> set[tuple[Any, ...]]:
        """Every tuple of ``predicate`` (given and derived)."""
        rel = self.db.relations.get(predicate)
        return set(rel.tuples) if rel is not None else set()

    def holds(self, predicate: str, args: tuple[Any, ...]) -> bool:
        return self.db.holds(predicate, args)

    def derived_facts(self) -> Iterator[Fact]:
        """The facts the rules derived that were not given, in derivation order."""
        for predicate, derivations in self.db.derivations.items():
            for args, (plan, _) in derivations.items():
                yield Fact(predicate, args, plan.clause.position)

    def _check_predicate(self, atom: Atom) -> None:
        if atom.predicate not in self.arities and atom.predicate not in self.db.relations:
            raise unknown_predicate(atom.predicate, self.arities, atom.position)
        arity = self.arities.get(atom.predicate)
        if arity is not None and arity != atom.arity:
            raise LogicError(
                f"'{atom.predicate}' takes {arity} argument{'s' * (arity != 1)}, not {atom.arity}",
                atom.position,
                code="arity-mismatch",
            )

    def query(self, atom: Atom | str) -> list[dict[str, Any]]:
        """The bindings of the atom's variables for which it holds, sorted.

        Raises
        ------
        SignReferenceError
            For a predicate no fact or rule defines (the closest is suggested).
        """
        if isinstance(atom, str):
            atom = parse_atom(atom)
        names, out = self.rows(atom)
        out.sort(key=lambda r: tuple(_sort_key(v) for v in r))
        return [dict(zip(names, row, strict=True)) for row in out]

    def rows(self, atom: Atom | str) -> tuple[list[str], list[tuple[Any, ...]]]:
        """The atom's variable names, and the distinct tuples of their values for
        which it holds, in the order the facts were derived (unsorted: for large answers).

        Examples
        --------
        >>> from semiotics import load
        >>> evaluate(load("p(b). p(a).")).rows("p(?x)")
        (['x'], [('b',), ('a',)])
        """
        if isinstance(atom, str):
            atom = parse_atom(atom)
        self._check_predicate(atom)
        names = list(dict.fromkeys(atom.named_variables()))
        relation = self.db.relations.get(atom.predicate)
        if relation is not None and len(names) == len(atom.args) and all(isinstance(a, Var) for a in atom.args):
            return names, list(relation.rows)  # distinct variables only: the relation's rows, as they are
        seen: set[tuple[Any, ...]] = set()
        out: list[tuple[Any, ...]] = []
        for _, binding in ground_atoms(self.db, atom):
            row = tuple(binding[n] for n in names)
            if row not in seen:
                seen.add(row)
                out.append(row)
        return names, out

    # ---- provenance -----------------------------------------------------------
    def _ground(self, atom: Atom | str | Fact) -> Fact:
        if isinstance(atom, Fact):
            return atom
        if isinstance(atom, str):
            atom = parse_atom(atom)
        self._check_predicate(atom)
        if atom.variables():
            raise SemioticsError(
                f"explain and whynot take a ground fact, not {atom} (it has variables)",
                atom.position,
                "query it first, then explain one of the answers",
                code="not-ground",
            )
        return Fact(atom.predicate, tuple(a.value for a in atom.args if isinstance(a, Const)), atom.position)

    def explain(self, fact: Atom | str | Fact) -> Proof:
        """The proof tree of a fact that holds (built without recursion, so deep
        proofs are fine).

        Raises
        ------
        SemioticsError
            When the fact does not hold (see :meth:`whynot`).
        """
        goal = self._ground(fact)
        if not self.db.holds(goal.predicate, goal.args):
            raise SemioticsError(f"{goal} does not hold, so it has no proof", goal.position,
                                 "ask whynot for the reason", code="no-proof")
        memo: dict[tuple[str, tuple[Any, ...]], Proof] = {}
        bindings: dict[tuple[str, tuple[Any, ...]], dict[str, Any]] = {}
        stack: list[tuple[str, tuple[Any, ...], bool]] = [(goal.predicate, goal.args, False)]
        while stack:
            predicate, args, expanded = stack.pop()
            key = (predicate, args)
            if key in memo:
                continue
            found = self.db.derivations.get(predicate, {}).get(args)
            if found is None:
                memo[key] = Proof(Fact(predicate, args), None, self.db.origins.get(key))
                continue
            plan, rank = found
            binding = bindings.get(key)
            if binding is None:
                binding = bindings[key] = derivation(self.db, plan, args, rank)
            body = plan.clause.body
            body_keys = [(lit.predicate, _ground_args(lit, binding)) for lit in body if isinstance(lit, Atom)]
            if not expanded:
                stack.append((predicate, args, True))
                stack.extend((p, a, False) for p, a in body_keys if (p, a) not in memo)
                continue
            children: list[Proof] = []
            for literal in body:
                if isinstance(literal, Atom):
                    children.append(memo[(literal.predicate, _ground_args(literal, binding))])
                elif isinstance(literal, Aggregate):
                    children.append(self._aggregate_proof(literal, binding))
                else:
                    children.append(Proof(Fact("check", ()), None, literal.position,
                                          note=_note(literal, binding)))
            memo[key] = Proof(Fact(predicate, args), plan.clause, plan.clause.position, tuple(children))
        return memo[(goal.predicate, goal.args)]

    def _aggregate_proof(self, literal: Aggregate, binding: dict[str, Any], shown: int = 20) -> Proof:
        """The aggregate's value in this group, with the facts of each match it counted."""
        matches = aggregate_matches(self.db, literal, binding)
        value = format_value(binding[literal.var.name])
        lines = []
        for match in matches[:shown]:
            atoms = [_bind_atom(a, match) for a in literal.body if isinstance(a, Atom)]
            lines.append(Proof(Fact("check", ()), None, literal.position,
                               note=", ".join(str(a) for a in atoms) + "  counted"))
        if len(matches) > shown:
            lines.append(Proof(Fact("check", ()), None, None, note=f"... and {len(matches) - shown} more"))
        text = _substitute(literal, {k: v for k, v in binding.items() if k != literal.var.name})
        note = f"{text} = {value}  over {len(matches)} match{'es' * (len(matches) != 1)}"
        return Proof(Fact("check", ()), None, literal.position, tuple(lines), note=note)

    def whynot(self, fact: Atom | str | Fact) -> WhyNot:
        """For each rule whose head matches, the first body literal that fails."""
        goal = self._ground(fact)
        if self.db.holds(goal.predicate, goal.args):
            return WhyNot(goal, True, (), False)
        reasons = []
        for rule in self.rules:
            if rule.head.predicate != goal.predicate or rule.head.arity != len(goal.args):
                continue
            binding = unify(rule.head, goal.args)
            if binding is None:
                reasons.append(Reason(rule, str(rule.head), f"the head does not match {goal}"))
                continue
            literal, explanation = self._first_failure(rule, binding)
            reasons.append(Reason(rule, literal, explanation))
        is_fact_predicate = any(p == goal.predicate for p, _ in self.db.origins) if reasons == [] else True
        return WhyNot(goal, False, tuple(reasons), is_fact_predicate)

    def _first_failure(self, rule: Clause, binding: dict[str, Any]) -> tuple[str, str]:
        """Search the body in evaluation order; report the literal where the
        deepest partial match stops."""
        order = literal_order(rule, binding, eager=False)
        best = (-1, binding)
        stack: list[tuple[int, dict[str, Any]]] = [(0, binding)]
        explored = 0
        while stack and explored < 100_000:
            depth, current = stack.pop()
            explored += 1
            if depth > best[0]:
                best = (depth, current)
            if depth == len(order):
                break
            for extended in self.extend(rule.body[order[depth]], current):
                stack.append((depth + 1, extended))
        depth, current = best
        if depth >= len(order):  # pragma: no cover - the fact would hold
            return (str(rule.head), "every literal holds")
        literal = rule.body[order[depth]]
        text = _substitute(literal, current)
        if isinstance(literal, Atom):
            return (text, f"no fact matches {text}")
        if isinstance(literal, Negation):
            return (text, f"{_substitute(literal.atom, current)} holds")
        if isinstance(literal, Aggregate):
            return (text, "the aggregate has no value for this group" if literal.var.name not in current
                    else f"the aggregate's value is not {format_value(current[literal.var.name])}")
        return (text, "the comparison is false")

    def extend(self, literal: Atom | Negation | Comparison | Aggregate,
               binding: dict[str, Any]) -> Iterator[dict[str, Any]]:
        """Every extension of ``binding`` (variable name -> value) that makes
        ``literal`` true here: an atom's matches; a negation when no fact
        matches it (its unbound variables are existential); a comparison
        whose variables are bound, or an equality that binds its variable."""
        return extend(self.db, literal, binding)


def _ground_args(atom: Atom, binding: dict[str, Any]) -> tuple[Any, ...]:
    return tuple(binding[a.name] if isinstance(a, Var) else a.value for a in atom.args)


def _show_expr(expr: Expr, binding: dict[str, Any]) -> str:
    """An expression with the bound variables replaced by their values."""
    if isinstance(expr, Var):
        return format_value(binding[expr.name]) if expr.name in binding else str(expr)
    if isinstance(expr, Const):
        return str(expr)
    if isinstance(expr, Minus):
        return str(Minus(_constant_of(expr.operand, binding)))
    return str(Arithmetic(expr.op, _constant_of(expr.left, binding), _constant_of(expr.right, binding)))


def _constant_of(expr: Expr, binding: dict[str, Any]) -> Expr:
    if isinstance(expr, Var):
        return Const(binding[expr.name]) if expr.name in binding else expr
    if isinstance(expr, Minus):
        return Minus(_constant_of(expr.operand, binding))
    if isinstance(expr, Arithmetic):
        return Arithmetic(expr.op, _constant_of(expr.left, binding), _constant_of(expr.right, binding))
    return expr


def _bind_atom(atom: Atom, binding: dict[str, Any]) -> Atom:
    args = tuple(Const(binding[a.name]) if isinstance(a, Var) and a.name in binding else a for a in atom.args)
    return Atom(atom.predicate, args, atom.position)


def _substitute(literal: Atom | Negation | Comparison | Aggregate, binding: dict[str, Any]) -> str:
    if isinstance(literal, Atom):
        return str(_bind_atom(literal, binding))
    if isinstance(literal, Negation):
        return f"not {_bind_atom(literal.atom, binding)}"
    if isinstance(literal, Aggregate):
        body = tuple(_bind_atom(b, binding) if isinstance(b, Atom) else
                     Negation(_bind_atom(b.atom, binding)) if isinstance(b, Negation) else b for b in literal.body)
        shown = Aggregate(literal.var, literal.function, literal.target, body)
        return str(shown) if literal.var.name not in binding else \
            str(shown).replace(str(literal.var), format_value(binding[literal.var.name]), 1)
    return f"{_show_expr(literal.left, binding)} {literal.op} {_show_expr(literal.right, binding)}"


def _note(literal: Negation | Comparison, binding: dict[str, Any]) -> str:
    """A leaf of a proof: a negation or comparison, as it held."""
    text = _substitute(literal, binding)
    if isinstance(literal, Negation):
        return f"{text}  holds: no such fact"
    arithmetic = any(isinstance(side, (Arithmetic, Minus)) for side in (literal.left, literal.right))
    if literal.op == "=" and arithmetic:
        # The step that computed a value: show the expression and its value.
        unbound = {n: v for n, v in binding.items()}
        for side in (literal.left, literal.right):
            if isinstance(side, Var):
                unbound.pop(side.name, None)
        found = assignment(literal, unbound)
        if found is not None:
            var, side_index = found
            expr = literal.right if side_index == 0 else literal.left
            name = f"head {expr}" if var.name.startswith(HEAD_PREFIX) else str(var)
            return f"{name} = {_show_expr(expr, binding)} = {format_value(binding[var.name])}  computed"
    return f"{text}  holds"


def undefined_predicates(model: Model) -> list[tuple[str, Position | None, str | None]]:
    """Predicates a rule body uses that no fact, rule or prelude relation defines:
    (name, where it is used, the closest defined name)."""
    from semiotics.model.settings import closest

    defined = model.facts.predicates() | model.clauses.head_predicates()
    defined |= {c.head.predicate for c in prelude()}
    found = []
    seen: set[str] = set()
    for clause in model.rules:
        for atom, _ in body_atoms(clause.body):
            if atom.predicate not in defined and atom.predicate not in seen:
                seen.add(atom.predicate)
                found.append((atom.predicate, atom.position, closest(atom.predicate, defined)))
    return found


_FACT_PARTS = operator.attrgetter("predicate", "args", "position")


def _fact_of(clause: Clause) -> Fact:
    return Fact(clause.head.predicate, tuple(a.value for a in clause.head.args if isinstance(a, Const)),
                clause.head.position)


def _arity_uses(given: list[list[Fact] | FactRun]) -> Iterator[tuple[str, int, Position | None]]:
    """Each given fact's predicate, arity and place; a run's predicates once
    each (the first fact's place: the run holds one arity a predicate)."""
    for part in given:
        if isinstance(part, FactRun):
            for predicate, columns in part.columns.items():
                yield predicate, len(columns.rows[0]), part.position(predicate, 0)
        else:
            yield from ((f.predicate, len(f.args), f.position) for f in part)


def _check_joins(model: Model) -> None:
    """The sizes of the prelude's joins over the model's signs, before evaluating them."""
    from semiotics.limits import check_prelude_joins
    from semiotics.logic.joins import prelude_joins

    counts = {kind + "s": (len(found), found[0] if found else None)
              for kind in ("agent", "action", "sensor") for found in [model.signs_of_kind(kind)]}
    check_prelude_joins(counts, prelude_joins(model.signs))


def evaluate(model: Model | None = None, *, clauses: tuple[Clause, ...] = (), facts: tuple[Fact, ...] = (),
             provenance: bool = True, use_prelude: bool = True, max_facts: int | None = None) -> Interpretation:
    """Evaluate the prelude and the model's rules over the model's facts.

    Parameters
    ----------
    model
        The model whose facts and rules to use (may be None with ``clauses``).
    clauses, facts
        More rules and facts (used by benchmarks and tests without a model).
    provenance
        Keep each derived fact's first derivation, for :meth:`Interpretation.explain`.
    use_prelude
        Include the framework's prelude rules.
    max_facts
        The fact budget: how many facts (given and derived) evaluation may
        hold before it stops with a ``fact-budget`` error (a recursive rule
        with arithmetic can derive facts without end). Default: the limit in
        force (:func:`semiotics.limits.current_limits`, ``--max-facts``).

    Raises
    ------
    LogicError
        For unsafe rules, negation through recursion, a predicate with two
        arities, or more facts than ``max_facts``; ``error.code`` says which.
    ConfigurationError
        For a ``max_facts`` that is not a positive integer.

    Examples
    --------
    >>> from semiotics import load
    >>> model = load("edge(a, b). edge(b, c). path(?x, ?y) :- edge(?x, ?y). "
    ...              "path(?x, ?z) :- edge(?x, ?y), path(?y, ?z).")
    >>> evaluate(model).query("path(a, ?to)")
    [{'to': 'b'}, {'to': 'c'}]
    >>> print(evaluate(model).explain("path(a, c)").render())  # doctest: +NORMALIZE_WHITESPACE
    path(a, c)  by rule path(?x, ?z) :- edge(?x, ?y), path(?y, ?z).  [<string>:1:55]
      edge(a, b)  fact  [<string>:1:1]
      path(b, c)  by rule path(?x, ?y) :- edge(?x, ?y).  [<string>:1:25]
        edge(b, c)  fact  [<string>:1:13]
    """
    if use_prelude and model is not None:
        _check_joins(model)
    base = prelude() if use_prelude else ()
    rules: list[Clause] = [c for c in base if not c.is_fact]
    # The given facts in order: lists of single facts, and runs read column by column.
    given: list[list[Fact] | FactRun] = [[_fact_of(c) for c in base if c.is_fact]]
    queries: list[Atom] = []
    if model is not None:
        rules.extend(model.rules)
        for part in model.facts.parts():
            if isinstance(part, FactRun):
                given.append(part)
            elif isinstance(given[-1], list):
                given[-1].append(part)
            else:
                given.append([part])
        queries.extend(q.atom for q in model.queries)
    rules.extend(c for c in clauses if not c.is_fact)
    given.append([*facts, *(_fact_of(c) for c in clauses if c.is_fact)])
    arities = check_arities(rules, _arity_uses(given), queries)
    program = compile_program(rules)
    db = Database()
    with collector_paused():  # a tuple per given fact, all kept (see collector_paused)
        for segment in given:
            if isinstance(segment, FactRun):
                for predicate, columns in segment.columns.items():
                    db.add_rows(predicate, columns.rows, functools.partial(segment.positions, predicate))
            else:
                db.add_facts(map(_FACT_PARTS, segment))
    budget = current_limits().max_facts if max_facts is None else max_facts
    evaluate_program(program, db, provenance, budget)
    return Interpretation(model, db, program.clauses, arities)
