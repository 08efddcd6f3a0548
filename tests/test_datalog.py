"""semiotics.logic.datalog: semantics against a brute-force evaluator, and the checks."""

import itertools
import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from semiotics import LogicError, SemioticsError, SignReferenceError, load
from semiotics.grammar import parse
from semiotics.grammar.syntax import (
    Aggregate,
    Arithmetic,
    Atom,
    Comparison,
    Const,
    Minus,
    Negation,
    Text,
    Var,
)
from semiotics.logic.datalog import compare
from semiotics.logic.inference import evaluate

# ---- a brute-force evaluator, independent of the engine -------------------------

def _match(atom, fact, binding):
    out = dict(binding)
    for term, value in zip(atom.args, fact, strict=True):
        if isinstance(term, Const):
            if term.value != value:
                return None
        elif term.name in out:
            if out[term.name] != value:
                return None
        else:
            out[term.name] = value
    return out


def _value(term, binding):
    return term.value if isinstance(term, Const) else binding[term.name]


class _False(Exception):
    """An expression with no value (a division by zero, a non-number operand)."""


def _number(value):
    if type(value) not in (int, float):
        raise _False
    return value


def _eval(expr, binding):
    """The value of an expression, by the language's rules, written out plainly."""
    if isinstance(expr, Const):
        return expr.value
    if isinstance(expr, Var):
        return binding[expr.name]
    if isinstance(expr, Minus):
        return -_number(_eval(expr.operand, binding))
    a, b = _number(_eval(expr.left, binding)), _number(_eval(expr.right, binding))
    if expr.op in "/%" and b == 0:
        raise _False
    if expr.op == "+":
        return a + b
    if expr.op == "-":
        return a - b
    if expr.op == "*":
        return a * b
    if expr.op == "%":
        return a % b
    return math.floor(a / b) if type(a) is int and type(b) is int and abs(a) < 2**50 else a / b


def _names(expr):
    if isinstance(expr, Var):
        return {expr.name}
    if isinstance(expr, Arithmetic):
        return _names(expr.left) | _names(expr.right)
    if isinstance(expr, Minus):
        return _names(expr.operand)
    return set()


def _others_hold(others, binding, db):
    """Try the non-atom literals in any order that works: a comparison once its
    variables are bound (an '=' with one side a lone unbound variable binds it),
    a negation once the variables it shares with the rule are bound; variables
    of a negation that nothing else binds range over every value."""
    todo = list(others)
    while todo:
        for lit in todo:
            if isinstance(lit, Aggregate):
                outside = {n for other in others if other is not lit for n in _literal_names(other)}
                if (_aggregate_names(lit) & outside) - set(binding):
                    continue
                value = _aggregate(lit, binding, db)
                if value is None:
                    return None
                if lit.var.name in binding:
                    if binding[lit.var.name] != value:
                        return None
                else:
                    binding = {**binding, lit.var.name: value}
                break
            if isinstance(lit, Negation):
                free = {t.name for t in lit.atom.args if isinstance(t, Var)} - set(binding)
                shared = {n for other in todo if other is not lit for n in _literal_names(other)}
                if free & shared:
                    continue
                if any(_match(lit.atom, fact, binding) is not None for fact in db.get(lit.atom.predicate, set())):
                    return None
                break
            names = _names(lit.left) | _names(lit.right)
            unbound = names - set(binding)
            try:
                if not unbound:
                    if not compare(lit.op, _eval(lit.left, binding), _eval(lit.right, binding)):
                        return None
                    break
                if lit.op == "=":
                    for this, other in ((lit.left, lit.right), (lit.right, lit.left)):
                        if isinstance(this, Var) and this.name in unbound and not (_names(other) - set(binding)):
                            binding = {**binding, this.name: _eval(other, binding)}
                            break
                    else:
                        continue
                    break
            except _False:
                return None
        else:
            raise AssertionError(f"no literal of {todo} can be evaluated with {binding}")
        todo.remove(lit)
    return binding


def _literal_names(lit):
    if isinstance(lit, Negation):
        return {t.name for t in lit.atom.args if isinstance(t, Var)}
    if isinstance(lit, Aggregate):
        return {lit.var.name}
    return _names(lit.left) | _names(lit.right)


def _aggregate_names(lit):
    names = set()
    for inner in lit.body:
        names |= {t.name for t in (inner.atom if isinstance(inner, Negation) else inner).args
                  if isinstance(t, Var)} if not isinstance(inner, Comparison) else _literal_names(inner)
    return names | (_names(lit.target) if lit.target is not None else set())


def _bodies(atoms, others, binding, db):
    """Every binding of a body (atoms joined by brute force, then the rest)."""
    pools = [sorted(db.get(a.predicate, set()), key=repr) for a in atoms]
    for combo in itertools.product(*pools):
        current = dict(binding)
        for atom, fact in zip(atoms, combo, strict=True):
            current = _match(atom, fact, current)
            if current is None:
                break
        if current is not None:
            current = _others_hold(others, current, db)
            if current is not None:
                yield current


def _kind(v):
    return "number" if type(v) in (int, float) else type(v).__name__


def _aggregate(lit, binding, db):
    """The aggregate's value by its definition: over the distinct bindings of the
    variables of its positive atoms and comparisons; 0 for an empty count or sum."""
    atoms = [b for b in lit.body if isinstance(b, Atom)]
    others = [b for b in lit.body if not isinstance(b, Atom)]
    own = sorted({t.name for a in atoms for t in a.args if isinstance(t, Var)}
                 | {n for c in others if isinstance(c, Comparison) for n in _literal_names(c)})
    matches = {tuple(b[n] for n in own): b for b in _bodies(atoms, others, binding, db)}
    if lit.function == "count":
        return len(matches)
    try:
        values = [_eval(lit.target, b) for b in matches.values()]
    except _False:
        return None
    if not values:
        return 0 if lit.function == "sum" else None
    if len({_kind(v) for v in values}) != 1:
        return None
    if lit.function == "sum":
        return math.fsum(values) if any(type(v) is float for v in values) else sum(values) \
            if _kind(values[0]) == "number" else None
    return min(values) if lit.function == "min" else max(values)


def _head(rule, binding):
    """The head as written (expressions evaluated here, not by the engine's equalities)."""
    args = [_value(t, binding) if isinstance(t, Const) or not t.name.startswith("#") else None
            for t in rule.head.args]
    for position, expr in rule.head_expressions:
        args[position] = _eval(expr, binding)
    return tuple(args)


def naive(facts, strata):
    """Naive fixpoint, stratum by stratum (strata given by hand): every rule is
    re-applied to every combination of facts until nothing new appears."""
    db = {}
    for predicate, args in facts:
        db.setdefault(predicate, set()).add(args)
    for rules in strata:
        changed = True
        while changed:
            changed = False
            for rule in rules:
                # The written body: without the equalities the parser adds for head expressions.
                body = rule.body[:len(rule.body) - len(rule.head_expressions)]
                atoms = [b for b in body if isinstance(b, Atom)]
                others = [b for b in body if not isinstance(b, Atom)]
                for binding in list(_bodies(atoms, others, {}, db)):
                    try:
                        head = _head(rule, binding)
                    except _False:
                        continue
                    bucket = db.setdefault(rule.head.predicate, set())
                    if head not in bucket:
                        bucket.add(head)
                        changed = True
    return db


def rules_of(text):
    return [s for s in parse(text).statements if s.body]


def run_both(facts, strata_texts, **options):
    strata = [rules_of(t) for t in strata_texts]
    expected = naive(facts, strata)
    clauses = tuple(r for stratum in strata for r in stratum)
    from semiotics.model.specs import Fact

    result = evaluate(None, clauses=clauses, facts=tuple(Fact(p, a) for p, a in facts), use_prelude=False, **options)
    return expected, result


edges = st.lists(st.tuples(st.integers(0, 7), st.integers(0, 7)), max_size=18)

TC = "path(?x, ?y) :- edge(?x, ?y).  path(?x, ?z) :- path(?x, ?y), edge(?y, ?z)."
TC_NONLINEAR = "path(?x, ?y) :- edge(?x, ?y).  path(?x, ?z) :- path(?x, ?y), path(?y, ?z)."


@settings(max_examples=40, deadline=None)
@given(edges)
@pytest.mark.parametrize("rules", [TC, TC_NONLINEAR])
def test_transitive_closure_matches_brute_force(rules, graph):
    facts = [("edge", e) for e in graph]
    expected, result = run_both(facts, [rules])
    assert result.facts("path") == expected.get("path", set())


@settings(max_examples=30, deadline=None)
@given(edges)
def test_same_generation_matches_brute_force(graph):
    facts = [("parent", e) for e in graph] + [("person", (i,)) for i in range(8)]
    rules = ("sg(?x, ?x) :- person(?x).  "
             "sg(?x, ?y) :- parent(?xp, ?x), sg(?xp, ?yp), parent(?yp, ?y).")
    expected, result = run_both(facts, [rules])
    assert result.facts("sg") == expected["sg"]


@settings(max_examples=30, deadline=None)
@given(edges, st.integers(0, 7))
def test_stratified_negation_unreachable_matches_brute_force(graph, start):
    facts = [("edge", e) for e in graph] + [("node", (i,)) for i in range(8)] + [("start", (start,))]
    strata = [
        "reach(?x) :- start(?x).  reach(?y) :- reach(?x), edge(?x, ?y).",
        "unreachable(?x) :- node(?x), not reach(?x).",
    ]
    expected, result = run_both(facts, strata)
    assert result.facts("unreachable") == expected.get("unreachable", set())
    assert result.facts("reach") | result.facts("unreachable") == {(i,) for i in range(8)}


@settings(max_examples=30, deadline=None)
@given(edges)
def test_comparisons_match_brute_force(graph):
    facts = [("edge", e) for e in graph]
    rules = ("up(?x, ?y) :- edge(?x, ?y), ?x < ?y.  down(?x, ?y) :- edge(?x, ?y), ?x >= ?y.  "
             "loop(?x) :- edge(?x, ?y), ?x = ?y.  far(?x, ?y) :- edge(?x, ?y), ?y != 3, ?x <= 5, ?y > 1.")
    expected, result = run_both(facts, [rules])
    for predicate in ("up", "down", "loop", "far"):
        assert result.facts(predicate) == expected.get(predicate, set())


def test_constants_repeated_variables_and_strings_in_rules():
    model = load('p(a, a, "x"). p(a, b, "x"). p(b, b, "y"). '
                 'same(?v) :- p(?v, ?v, "x"). pair(?u, ?w) :- p(a, ?u, ?s), p(?u, ?w, ?s).')
    result = evaluate(model, use_prelude=False)
    assert result.facts("same") == {("a",)}
    assert result.facts("pair") == {("a", "a"), ("a", "b")}


def test_comparisons_across_types_are_false_but_equality_works():
    model = load('v(1). v(2.5). v(a). v("s"). small(?x) :- v(?x), ?x < 2. named(?x) :- v(?x), ?x != 1, ?x != 2.5.')
    result = evaluate(model, use_prelude=False)
    assert result.facts("small") == {(1,)}
    assert len(result.facts("named")) == 2


def test_negation_in_a_cycle_is_rejected_with_the_cycle_and_positions():
    text = "p(a).\nwin(?x) :- jump(?x, ?y), not win(?y).\njump(a, b)."
    with pytest.raises(LogicError) as info:
        evaluate(load(text, name="g.sign"))
    report = info.value.render()
    assert report.splitlines()[0].startswith("g.sign:2:26: error: negation through recursion: 'win' depends on 'not win' (itself)")
    assert "win at g.sign:2:1" in report


def test_negation_through_a_longer_cycle_is_rejected():
    text = "a(?x) :- c(?x), not b(?x).\nb(?x) :- c(?x), a(?x).\nc(1)."
    with pytest.raises(LogicError, match="cycle"):
        evaluate(load(text))


@pytest.mark.parametrize("text, message", [
    ("p(?x) :- q(?y).", "f.sign:1:3: error: unsafe rule: head variable '?x' is not bound"),
    ("p(?x) :- q(?x), not r(?y), not s(?y).",
     "f.sign:1:34: error: unsafe rule: variable '?y' is shared by two negated atoms (not r(?y) and not s(?y))"),
    ("p(?x) :- q(?x), ?y = ?z + 1.", "f.sign:1:17: error: unsafe rule: variable '?y' is used only in a comparison"),
    ("p(?y) :- q(?x), ?x = ?y * 2.", "f.sign:1:3: error: unsafe rule: head variable '?y' is not bound"),
    ("p(_) :- q(?x).", "f.sign:1:3: error: unsafe rule: head variable '_' is not bound"),
    ("p(?x) :- q(?x), ?y > 1.", "f.sign:1:17: error: unsafe rule: variable '?y' is used only in a comparison"),
    ("q(a, b).\np(?x) :- q(?x).", "f.sign:2:10: error: predicate 'q' is used with 1 argument here and 2 at f.sign:1:1"),
])
def test_unsafe_or_inconsistent_rules_give_positioned_errors(text, message):
    with pytest.raises(SemioticsError) as info:
        evaluate(load(text, name="f.sign"))
    assert info.value.render().splitlines()[0].startswith(message)


def test_query_on_unknown_predicate_suggests_the_closest():
    result = evaluate(load("edge(a, b)."))
    with pytest.raises(SignReferenceError) as info:
        result.query("egde(?x, ?y)")
    assert info.value.hint == "did you mean 'edge'?"


def test_file_rules_can_extend_prelude_relations(paper_model):
    model = load(open("examples/paper.sign").read() + "\nreads(S1, food).\n")
    alphabet = sorted(row[1] for row in evaluate(model).facts("reads") if row[0] == "S1")
    assert alphabet == ["agent", "food"]


def test_results_do_not_depend_on_rule_order():
    a = evaluate(load(TC + " edge(1, 2). edge(2, 3). edge(3, 1)."), use_prelude=False)
    b = evaluate(load(" edge(3, 1). edge(2, 3). edge(1, 2). " + TC.split("  ")[1] + " " + TC.split("  ")[0]),
                 use_prelude=False)
    assert a.facts("path") == b.facts("path")


def test_vars_and_const_objects_are_the_syntax_types():
    (rule,) = rules_of("p(?x) :- q(?x), ?x != 1, not r(?x).")
    assert isinstance(rule.head.args[0], Var)
    assert isinstance(rule.body[1], Comparison) and isinstance(rule.body[2], Negation)


def test_propositional_atoms_in_heads_and_under_not():
    model = load("p(a). p(b). q(b). some_q :- q(?x). lonely(?x) :- p(?x), not q(?x). "
                 "quiet :- p(?x), not some_q. loud :- some_q.")
    result = evaluate(model, use_prelude=False)
    assert result.facts("some_q") == {()} and result.facts("loud") == {()}
    assert result.facts("quiet") == set()
    assert result.query("lonely(?x)") == [{"x": "a"}]
    assert result.query("loud") == [{}]


# ---- arithmetic, '_' and variables local to a negation ---------------------------

OPS = st.sampled_from(["+", "-", "*", "/", "%"])
CMPS = st.sampled_from(["=", "!=", "<", "<=", ">", ">="])
SMALL = st.integers(-3, 3)


@st.composite
def arithmetic_programs(draw):
    """Two strata of rules over edge/2 and node/1: arithmetic in assignments and
    comparisons (recursion through arithmetic bounded by a comparison), '_',
    and negated atoms with variables of their own."""
    op1, op2 = draw(OPS), draw(OPS)
    k1, k2, bound = draw(SMALL), draw(SMALL), draw(st.integers(2, 9))
    cmp1, cmp2, op3, k3 = draw(CMPS), draw(CMPS), draw(OPS), draw(SMALL)
    first = (
        f"step(?x, ?y, ?z) :- edge(?x, ?y), ?z = ?y {op1} {k1}, ?z {cmp1} -(?x {op2} {k2}). "
        f"dist(?x, 0) :- node(?x), ?x = 0. "
        f"dist(?y, ?n) :- dist(?x, ?m), edge(?x, ?y), ?n = ?m + 1, ?n <= {bound}. "
        f"reach(?y) :- edge(_, ?y). "
        f"far(?x, ?d) :- dist(?x, ?d), ?d * 2 > {bound} - ?x % 3. "
        f"mod(?x, ?w) :- edge(?x, ?y), ?w = ?y {op1} {k1}, ?w {op3} {k3} {cmp2} 1, ?w != {k2}. "
        f"mod1(?x, ?w) :- edge(?x, ?y), ?w = ?x {op2} ?y, ?w {op3} {k3} {cmp2} {k1}."
    )
    second = "".join(f"lonely{k}(?x) :- node(?x), {neg}.  " for k, neg in enumerate(NEGATIONS))
    second += "gap(?x, ?y) :- node(?x), node(?y), ?y = ?x + 2, not reach(?y)."
    return [first, second]


NEGATIONS = ["not edge(?x, _)", "not edge(?x, ?w)", "not edge(_, ?x)", "not edge(?x, ?x)",
             "not step(?x, ?w, ?w)", "not step(_, ?x, _)", "not step(?x, _, _), ?x > 1",
             "not tri(?x, ?w, ?w)", "not tri(?w, ?x, ?w)", "not tri(_, _, _)"]


@settings(max_examples=60, deadline=None)
@given(edges, st.lists(st.tuples(*[st.integers(0, 3)] * 3), max_size=10), arithmetic_programs())
def test_random_programs_with_arithmetic_anonymous_and_local_variables_match_brute_force(graph, triples, strata):
    facts = [("edge", e) for e in graph] + [("node", (i,)) for i in range(8)] + [("tri", t) for t in triples]
    expected, result = run_both(facts, strata)
    lonely = [f"lonely{k}" for k in range(len(NEGATIONS))]
    for predicate in ("step", "dist", "reach", "far", "mod", "mod1", "gap", *lonely):
        assert result.facts(predicate) == expected.get(predicate, set()), predicate


@settings(max_examples=30, deadline=None)
@given(st.lists(st.tuples(st.integers(-5, 5), st.integers(-5, 5)), max_size=12), OPS, CMPS, SMALL)
def test_comparisons_between_expressions_match_brute_force(pairs, op, cmp, k):
    facts = [("v", p) for p in pairs] + [("f", (0.5,)), ("w", ("a", 1))]
    rules = (f"r(?x, ?y) :- v(?x, ?y), ?x {op} ?y {cmp} ?y {op} {k}.  "
             f"q(?z) :- v(?x, ?y), ?z = (?x - ?y) {op} (?y + {k}).  "
             f"g(?z) :- f(?h), v(?x, _), ?z = ?x {op} ?h.  "
             f"s(?z) :- w(?n, ?m), ?z = ?n {op} ?m.")
    expected, result = run_both(facts, [rules])
    for predicate in ("r", "q", "g", "s"):
        assert result.facts(predicate) == expected.get(predicate, set()), predicate


def test_integer_division_floors_and_remainders_follow_the_divisor():
    result = evaluate(load("n(7). n(-7). d(?x, ?q, ?r) :- n(?x), ?q = ?x / 2, ?r = ?x % 2. "
                           "f(?q) :- n(?x), ?q = ?x / 2.0."), use_prelude=False)
    assert result.facts("d") == {(7, 3, 1), (-7, -4, 1)}
    assert result.facts("f") == {(3.5,), (-3.5,)}


def test_division_by_zero_makes_the_literal_false_and_warns_once_per_literal():
    result = evaluate(load("n(0). n(1). n(2). inv(?x, ?y) :- n(?x), ?y = 6 / ?x. "
                           "small(?x) :- n(?x), 1 % ?x = 1.", name="z.sign"), use_prelude=False)
    assert result.facts("inv") == {(1, 6), (2, 3)}
    assert result.facts("small") == {(2,)}
    assert sorted((w.code, w.position.column) for w in result.warnings) == [
        ("division-by-zero", 41), ("division-by-zero", 74)]
    assert "division by zero in ?y = 6 / ?x" in result.warnings[0].message


def test_arithmetic_on_names_or_strings_is_false_not_concatenation():
    result = evaluate(load('w(a). w("s"). w(2). d(?y) :- w(?x), ?y = ?x * 2. e(?y) :- w(?x), ?y = ?x + ?x.'),
                      use_prelude=False)
    assert result.facts("d") == {(4,)} and result.facts("e") == {(4,)}


def test_anonymous_variables_are_fresh_at_each_occurrence():
    result = evaluate(load("e(1, 2). e(3, 3). p(?x) :- e(?x, _). both :- e(_, _). same(?x) :- e(?x, ?x)."),
                      use_prelude=False)
    assert result.facts("p") == {(1,), (3,)} and result.facts("both") == {()}
    assert result.query("e(_, ?y)") == [{"y": 2}, {"y": 3}]
    assert result.query("e(_, _)") == [{}]


def test_negation_with_local_variables_means_there_is_none():
    text = "n(1). n(2). n(3). e(1, 2). e(2, 2). "
    for rule in ("sink(?x) :- n(?x), not e(?x, _).", "sink(?x) :- n(?x), not e(?x, ?y).",
                 "sink(?x) :- n(?x), not e(?x, ?y), ?x > 0."):
        assert evaluate(load(text + rule), use_prelude=False).facts("sink") == {(3,)}, rule
    loops = evaluate(load(text + "noloop(?x) :- n(?x), not e(?y, ?y), ?x = 1. none :- not e(_, _)."),
                     use_prelude=False)
    assert loops.facts("noloop") == set() and loops.facts("none") == set()


def test_recursion_through_arithmetic_stops_at_the_fact_budget():
    with pytest.raises(LogicError) as info:
        evaluate(load("nat(0).\nnat(?y) :- nat(?x), ?y = ?x + 1.", name="n.sign"), use_prelude=False,
                 max_facts=500)
    err = info.value
    assert err.code == "fact-budget"
    assert err.render().splitlines()[0] == (
        "n.sign:2:1: error: fact budget exceeded: 501 facts (more than max_facts=500) "
        "while evaluating the rule nat(?y) :- nat(?x), ?y = ?x + 1.")
    bounded = evaluate(load("nat(0). nat(?y) :- nat(?x), ?y = ?x + 1, ?y < 500."), use_prelude=False, max_facts=500)
    assert len(bounded.facts("nat")) == 500


def test_the_fact_budget_also_stops_one_large_round():
    text = "n(0). n(1). n(2). n(3). n(4). n(5). n(6). n(7). n(8). n(9). t(?a, ?b, ?c) :- n(?a), n(?b), n(?c)."
    with pytest.raises(LogicError, match="fact budget exceeded") as info:
        evaluate(load(text), use_prelude=False, max_facts=300)
    assert info.value.code == "fact-budget"
    with pytest.raises(SemioticsError, match="max_facts must be a positive integer"):
        evaluate(load(text), use_prelude=False, max_facts=0)


@pytest.mark.parametrize("text, code", [
    ("p(?x) :- q(?y).", "unbound-head-variable"),
    ("p(?x) :- q(?x), not r(?y), not s(?y).", "unsafe-negation"),
    ("p(?x) :- q(?x), ?y > 1.", "unsafe-comparison"),
    ("q(a, b).\np(?x) :- q(?x).", "arity-mismatch"),
    ("p(a). win(?x) :- p(?x), not win(?x).", "cyclic-negation"),
    ("p(?x).", "fact-with-variables"),
])
def test_logic_errors_carry_a_stable_code(text, code):
    with pytest.raises(SemioticsError) as info:
        evaluate(load(text))
    assert info.value.code == code


def test_unknown_predicates_and_bad_query_arities_have_codes():
    result = evaluate(load("edge(a, b)."))
    with pytest.raises(SignReferenceError) as info:
        result.query("egde(?x, ?y)")
    assert info.value.code == "unknown-predicate"
    with pytest.raises(LogicError) as arity:
        result.query("edge(?x)")
    assert arity.value.code == "arity-mismatch"


def test_explain_shows_the_arithmetic_step():
    result = evaluate(load("n(4). m(?y) :- n(?x), ?y = (?x + 2) * 3, ?y > ?x."), use_prelude=False)
    text = result.explain("m(18)").render()
    assert "?y = (4 + 2) * 3 = 18  computed" in text
    assert "18 > 4  holds" in text


def test_the_readme_program_in_the_style_of_souffle_and_nemo():
    text = """
    Node(0). Node(1). Node(2). Node(3). Edge(0, 1). Edge(1, 2). dist(0, 0).
    node(?x) :- Node(?x). edge(?x, ?y) :- Edge(?x, ?y).
    reach(?y) :- edge(_, ?y).
    sink(?x) :- node(?x), not edge(?x, _).
    lonely(?x) :- node(?x), not edge(?x, ?y).
    dist(?y, ?n) :- dist(?x, ?m), edge(?x, ?y), ?n = ?m + 1, ?n <= 10.
    far(?x) :- dist(?x, ?d), ?d * 2 > 10 - ?x % 3.
    """
    result = evaluate(load(text), use_prelude=False)
    assert result.facts("reach") == {(1,), (2,)}
    assert result.facts("sink") == result.facts("lonely") == {(2,), (3,)}
    assert result.facts("dist") == {(0, 0), (1, 1), (2, 2)}
    assert result.facts("far") == set()
    assert len(evaluate(load(text.replace("10 - ?x % 3", "1 - ?x % 3")), use_prelude=False).facts("far")) == 2


@settings(max_examples=60, deadline=None)
@given(st.lists(st.one_of(st.integers(-3, 3), st.sampled_from([0.5, -1.0, 2.0])), max_size=8),
       st.lists(st.one_of(st.integers(-3, 3), st.sampled_from([1.5, 3.0, -0.5, "a", "b"])), max_size=8),
       st.booleans())
def test_orderings_answered_from_sorted_columns_match_brute_force(left, right, derived):
    """?x < ?y with ?x bound and ?y bound by the next atom: a range of a sorted
    column when the relation is complete and all numbers, a filter otherwise."""
    facts = [("a", (v,)) for v in left] + [("b0", (v,)) for v in right]
    rules = ["b(?y) :- b0(?y)." if derived else "", ""]
    source = "b" if derived else "b0"
    rules[1] = " ".join(
        f"r{k}(?x, ?y) :- a(?x), {source}(?y), {cond}." for k, cond in enumerate(
            ["?x < ?y", "?x <= ?y", "?x > ?y", "?x >= ?y", "?y < ?x", "?y >= ?x", "?y > 1", "?y <= 0.5",
             "-1 < ?y", "?x < ?y, ?y < 2"]))
    expected, result = run_both(facts, [r for r in rules if r])
    for k in range(10):
        assert result.facts(f"r{k}") == expected.get(f"r{k}", set()), k


# ---- arithmetic in heads and aggregates ------------------------------------------

FUNCTIONS = st.sampled_from(["sum", "min", "max"])
WEIGHTS = st.lists(st.tuples(st.integers(0, 7), st.one_of(st.integers(-3, 5), st.sampled_from([0.5, -1.5, "a", "b"]))),
                   max_size=12)


@st.composite
def aggregate_programs(draw):
    """Three strata: head arithmetic (recursive, bounded), then aggregates over
    the first (grouped by bound variables, global, with '_', negation and
    comparisons inside, result compared), then an aggregate over aggregates."""
    op1, op2, k, bound = draw(OPS), draw(OPS), draw(SMALL), draw(st.integers(1, 6))
    f1, f2, f3, cmp = draw(FUNCTIONS), draw(FUNCTIONS), draw(FUNCTIONS), draw(CMPS)
    first = (
        f"hop(?x {op1} {k}, ?y - ?x - 1) :- edge(?x, ?y). "
        f"cnt(?n + 1) :- cnt(?n), ?n < {bound}. "
        f"scaled(?x, ?k * 2 {op2} ?x) :- w(?x, ?k). "
        "back(?y, ?x) :- edge(?x, ?y)."
    )
    second = (
        "outdeg(?x, ?n) :- node(?x), ?n = count : edge(?x, _). "
        "insum(?y, ?s) :- node(?y), ?s = sum ?x : edge(?x, ?y). "
        f"best(?x, ?m) :- edge(?x, _), ?m = {f1} ?k : {{ w(?x, ?k), ?k {cmp} {k} }}. "
        f"total(?n) :- ?n = {f2} (?x {op1} ?y) : edge(?x, ?y). "
        "oneway(?n) :- ?n = count : { edge(?x, ?y), not back(?x, ?y) }. "
        "same(?x, ?n) :- node(?x), ?n = count : edge(?x, _), ?n = count : edge(_, ?x). "
        f"busy(?x) :- node(?x), ?n = count : hop(?x, _), ?n >= {bound % 3}. "
        f"top(?v) :- ?v = {f3} ?k : w(_, ?k). "
        "counted(?n) :- ?n = count : cnt(?c)."
    )
    third = "spread(?n) :- ?n = sum ?d : outdeg(_, ?d). nodes(?n) :- ?n = count : { node(?x), not outdeg(?x, 0) }."
    return [first, second, third]


AGGREGATED = ("hop", "cnt", "scaled", "outdeg", "insum", "best", "total", "oneway", "same", "busy", "top",
              "counted", "spread", "nodes")


@settings(max_examples=60, deadline=None)
@given(edges, WEIGHTS, aggregate_programs())
def test_random_programs_with_head_arithmetic_and_aggregates_match_brute_force(graph, weights, strata):
    facts = [("edge", e) for e in graph] + [("node", (i,)) for i in range(8)] + [("w", t) for t in weights]
    facts.append(("cnt", (0,)))
    expected, result = run_both(facts, strata)
    for predicate in AGGREGATED:
        assert result.facts(predicate) == expected.get(predicate, set()), predicate


def test_head_arithmetic_as_in_the_conformance_cases():
    model = load("a(5, 1, 1). r(?x - ?y - ?z) :- a(?x, ?y, ?z). p(0). p(?x + 1) :- p(?x), ?x < 10. "
                 "q(-(?x * 2), ?x % 3) :- p(?x), ?x > 7. c(1 + 2 * 3).")
    result = evaluate(model)
    assert result.facts("r") == {(3,)}
    assert result.facts("p") == {(i,) for i in range(11)}
    assert result.facts("q") == {(-16, 2), (-18, 0), (-20, 1)}
    assert result.facts("c") == {(7,)}
    assert str(model.rules[1]) == "p(?x + 1) :- p(?x), ?x < 10."


def test_head_arithmetic_on_a_name_derives_nothing_and_division_by_zero_warns():
    result = evaluate(load("v(a). v(2). v(0). h(?x + 1) :- v(?x). d(6 / ?x) :- v(?x)."))
    assert result.facts("h") == {(3,), (1,)}
    assert result.facts("d") == {(3,)}
    assert [w.code for w in result.warnings] == ["division-by-zero"]


VISITS = """
visits(typeA, s1, up, 3). visits(typeA, s1, down, 4). visits(typeA, s2, up, 5). visits(typeB, s1, up, 9).
value(s1, up, 0.5). value(s1, down, 0.25). value(s2, up, -1.0). value(s2, down, 2.0).
state(s1). state(s2). state(s3).
visits_of(?s, ?n) :- visits(typeA, ?s, _, _), ?n = sum ?k : visits(typeA, ?s, _, ?k).
tried(?s, ?n) :- state(?s), ?n = count : visits(typeA, ?s, _, _).
best(?s, ?v) :- state(?s), ?v = max ?q : value(?s, _, ?q).
greedy(?s, ?a) :- value(?s, ?a, ?q), best(?s, ?q).
greedy_in(?a, ?n) :- action(?a, _, _), ?n = count : greedy(_, ?a).
first(?a) :- ?a = min ?x : value(_, ?x, _).
"""


def test_aggregates_over_experience_facts():
    result = evaluate(load(VISITS))
    assert result.facts("visits_of") == {("s1", 7), ("s2", 5)}
    assert result.facts("tried") == {("s1", 2), ("s2", 1), ("s3", 0)}  # an empty count is 0
    assert result.facts("best") == {("s1", 0.5), ("s2", 2.0)}  # an empty max is no fact
    assert result.facts("greedy_in") >= {("up", 1), ("down", 1), ("left", 0)}
    assert result.facts("first") == {("down",)}  # min over identifiers


def test_count_counts_distinct_matches_of_the_aggregate_body():
    # Two actions with the same count of visits are two matches ('_' is a variable of the body).
    result = evaluate(load("v(s, up, 3). v(s, down, 3). n(?k) :- ?k = count : v(s, _, _). "
                           "m(?k) :- ?k = count : v(s, _, 3). t(?k) :- ?k = sum ?x : v(s, _, ?x)."))
    assert result.facts("n") == {(2,)} and result.facts("m") == {(2,)} and result.facts("t") == {(6,)}


def test_sum_and_min_of_mixed_kinds_give_no_value():
    result = evaluate(load('w(1, 2). w(1, a). w(2, 0.5). w(2, 2). w(3, "x"). w(3, "y"). k(1). k(2). k(3). '
                           "s(?g, ?n) :- k(?g), ?n = sum ?x : w(?g, ?x). "
                           "lo(?g, ?n) :- k(?g), ?n = min ?x : w(?g, ?x)."))
    assert result.facts("s") == {(2, 2.5)}
    assert result.facts("lo") == {(2, 0.5), (3, Text("x"))}


def test_explain_shows_the_aggregate_value_and_the_facts_it_counted():
    proof = evaluate(load(VISITS)).explain("visits_of(s1, 7)").render()
    assert "?n = sum ?k : visits(typeA, s1, _, ?k) = 7  over 2 matches" in proof
    assert "visits(typeA, s1, up, 3)  counted" in proof and "visits(typeA, s1, down, 4)  counted" in proof
    assert "visits(typeB" not in proof
    empty = evaluate(load(VISITS)).explain("tried(s3, 0)").render()
    assert "= 0  over 0 matches" in empty
    why = evaluate(load(VISITS)).whynot("tried(s3, 1)").render()
    assert "the aggregate's value is not 1" in why


def test_explain_of_head_arithmetic_names_the_head_expression():
    proof = evaluate(load("p(0). p(?x + 1) :- p(?x), ?x < 3.")).explain("p(2)").render()
    assert "head ?x + 1 = 1 + 1 = 2  computed" in proof


def _error(text):
    with pytest.raises(SemioticsError) as info:
        evaluate(load(text))
    return info.value


def test_aggregate_through_recursion_is_refused_with_the_cycle():
    error = _error("e(1, 2). p(?x) :- e(?x, _). p(?n) :- ?n = count : p(_).")
    assert error.code == "cyclic-aggregate"
    assert "aggregate through recursion: 'p' depends on an aggregate over 'p' (itself)" in str(error)
    assert str(error).startswith("<string>:1:38:")  # at the aggregate
    longer = _error("e(1, 2). a(?x) :- e(?x, _). a(?x) :- b(?x, _). b(1, ?n) :- ?n = sum ?x : a(?x).")
    assert longer.code == "cyclic-aggregate" and "cycle" in str(longer)


@pytest.mark.parametrize("text, code, message", [
    ("p(1). q(?s, ?n) :- ?n = count : p(?s).", "unbound-head-variable", "occurs only inside an aggregate"),
    ("p(1). q(?n) :- p(?x), ?n = count : { ?x > 0 }.", "unsafe-aggregate", "is not bound by a positive atom of its body"),
    ("p(1). q(?n) :- ?n = sum ?y : p(?x).", "unsafe-aggregate", "?y in the aggregate"),
    ("p(1). q(?n) :- ?n = count : p(?n).", "unsafe-aggregate", "uses its own result"),
    ("p(1). q(?n) :- not r(?x), ?n = count : p(?x). r(2).", "unsafe-aggregate", "groups by ?x"),
    ("p(1). q(?n) :- ?n = avg ?x : p(?x).", "bad-aggregate", "unknown aggregate 'avg'"),
    ("p(1). q(?n) :- ?n < count : p(?x).", "bad-aggregate", "an aggregate gives a value to a variable"),
    ("p(1). q(?n) :- ?n = count ?x : p(?x).", "bad-aggregate", "'count' takes no value"),
    ("p(1). q(?n) :- ?n = max : p(?x).", "bad-aggregate", "'max' needs the value"),
    ("p(1). q(?n) :- ?n = count : { ?m = count : p(?x) }.", "bad-aggregate", "an aggregate inside an aggregate"),
    ("p(1). q(?y + 1) :- p(?x).", "unbound-head-variable", "of the head's expression ?y + 1"),
])
def test_aggregate_and_head_arithmetic_errors_are_positioned_with_codes(text, code, message):
    error = _error(text)
    assert error.code == code, str(error)
    assert message in str(error)
    assert str(error).startswith("<string>:1:")


def test_aggregates_are_refused_in_meaning_rules_positioned():
    text = open("examples/paper.sign").read().replace(
        "sign typeB {", "sign typeB { meaning { many(?n) :- ?n = count : vocabulary(_, _). }", 1)
    from semiotics.network.meaning import agent_meaning

    with pytest.raises(LogicError) as info:
        agent_meaning(evaluate(load(text)), "typeB")
    assert info.value.code == "lifted-aggregate" and "cannot use an aggregate" in str(info.value)


def test_head_arithmetic_works_in_meaning_rules():
    text = open("examples/paper.sign").read().replace(
        "sign typeB {", "sign typeB { meaning { shifted(?x + 1) :- paper_action(?a, ?x, _), observes(S2, food). }", 1)
    from semiotics.network.meaning import agent_meaning

    meaning = agent_meaning(evaluate(load(text)), "typeB")
    assert set(meaning.relations["shifted"]) == {(0,), (1,), (2,)}


# ---- the signs' structure: one truth ---------------------------------------------

PAPER = open("examples/paper.sign").read()


@pytest.mark.parametrize("extra, what", [
    ("percept(typeB, S6).", "a fact"),
    ("percept(?a, S1) :- agent_sign(?a).", "a rule"),
    ("slot(typeB, S6, 5) :- sign(S6).", "a rule"),
    ("cell(S9, 0, 0).", "a fact"),
])
def test_structural_predicates_come_only_from_sign_declarations(extra, what):
    lines = PAPER.count("\n") + 1
    with pytest.raises(LogicError) as info:
        load(PAPER + "\n" + extra)
    error = info.value
    assert error.code == "structural-predicate"
    assert f"comes only from sign declarations: {what} cannot add to it" in str(error)
    assert "declare the sign instead" in str(error)
    assert error.position is not None and error.position.line == lines + 1 and error.position.column == 1


def test_relations_the_prelude_leaves_open_stay_open():
    model = load(PAPER + "\nreads(S2, typeA).\nis_a(rock, obstacle).\nvocabulary(S3, food).\n")
    result = evaluate(model)
    assert result.holds("reads", ("S2", "typeA"))
    assert result.holds("is_a", ("rock", "obstacle"))


@pytest.mark.parametrize("n", [30, 3000])
def test_the_fact_budget_is_exact_on_batched_linear_recursion(n):
    # 3000 nodes: more first-atom rows than one batch of the batched join.
    text = "".join(f"e({i}, {i + 1}). " for i in range(n)) + "r(?x, ?y) :- e(?x, ?y). r(?x, ?z) :- r(?x, ?y), e(?y, ?z)."
    if n > 100:
        text = "".join(f"e({i}, {i + 1}). e({i}, {i + 2}). " for i in range(n)) + \
            "r(?x, ?y) :- e(?x, ?y). s(?x, ?z) :- e(?x, ?y), r(?y, ?z)."
    model = load(text)
    total = sum(len(r.rows) for r in evaluate(model, use_prelude=False).db.relations.values())
    assert evaluate(model, use_prelude=False, max_facts=total).facts("r")
    with pytest.raises(LogicError) as info:
        evaluate(model, use_prelude=False, max_facts=total - 1)
    assert info.value.code == "fact-budget" and f"{total} facts" in str(info.value)


# ---- rounds of one new fact: the chain loop against round-by-round evaluation ------

@st.composite
def chain_programs(draw):
    """A recursive rule whose only atom is its head's predicate (the chain loop
    takes over once a round has one new fact), from one to three given facts."""
    a, b = draw(st.integers(1, 3)), draw(st.integers(0, 4))
    m, bound = draw(st.integers(2, 40)), draw(st.integers(0, 45))
    starts = draw(st.lists(st.integers(0, 12), min_size=1, max_size=3))
    modular = draw(st.booleans())  # a head that wraps around may stop at a known fact
    tests = ["?x < {k}", "?x * 2 < {k} + 10"] + ["?x != {k}"] * modular
    test = draw(st.sampled_from(tests)).format(k=bound)
    head = f"c((?x * {a} + {b}) % {m})" if modular else f"c(?x + {a})"
    return "".join(f"c({s}). " for s in starts) + f"{head} :- c(?x), {test}."


def _rounds_one_by_one(monkeypatch):
    import semiotics.logic.datalog as datalog

    monkeypatch.setattr(datalog, "_delta_only", lambda plans, warnings: {})


def _outcome(model, **options):
    try:
        result = evaluate(model, use_prelude=False, **options)
    except LogicError as error:
        return ("error", error.code, str(error))
    rows = result.db.relations["c"].rows
    last = result.explain(f"c({rows[-1][0]})").render()
    return ("ok", list(rows), [result.db.rank_of("c", r) for r in rows], last)


@settings(max_examples=60, deadline=None)
@given(chain_programs())
def test_the_chain_loop_derives_ranks_and_budgets_exactly_as_rounds_do(text):
    from semiotics.limits import Limits, use_limits

    model = load(text)
    fast = evaluate(model, use_prelude=False)
    size = len(fast.db.relations["c"].rows)
    derived = sum(1 for _ in fast.derived_facts())
    cases = [{}, {"max_facts": size}, {"max_facts": max(1, size - 1)}]
    few_rounds = Limits(max_rounds=max(1, derived - 1))

    def outcomes():
        found = [_outcome(model, **case) for case in cases]
        with use_limits(few_rounds):
            found.append(_outcome(model))
        return found

    chained = outcomes()
    with pytest.MonkeyPatch.context() as monkeypatch:
        _rounds_one_by_one(monkeypatch)
        assert chained == outcomes()
    assert chained[1][0] == "ok"
    if derived:
        assert chained[2][:2] == ("error", "fact-budget")
    facts = [("c", (int(t[2:-1]),)) for t in text.split(". ")[:-1]]
    expected, _ = run_both(facts, [text.split(". ")[-1]])
    assert set(chained[0][1]) == expected.get("c", set())


def test_a_long_chain_keeps_every_proof_and_the_exact_budgets():
    from semiotics.limits import Limits, use_limits

    model = load("num(0).\nnum(?x + 1) :- num(?x), ?x < 2999.", name="n.sign")
    result = evaluate(model, use_prelude=False)
    assert len(result.facts("num")) == 3000 and result.db.rank_of("num", (2999,)) == 2999
    assert result.explain("num(2999)").depth() == 2999
    assert len(evaluate(model, use_prelude=False, max_facts=3000).facts("num")) == 3000
    with pytest.raises(LogicError, match="3000 facts") as info:
        evaluate(model, use_prelude=False, max_facts=2999)
    assert info.value.code == "fact-budget"
    with use_limits(Limits(max_rounds=2999)):
        assert len(evaluate(model, use_prelude=False).facts("num")) == 3000
    with use_limits(Limits(max_rounds=2998)), pytest.raises(LogicError) as info:
        evaluate(model, use_prelude=False)
    assert info.value.code == "round-budget" and str(info.value.position) == "n.sign:2:1"


@pytest.mark.parametrize("rule, fact, premise", [
    ("n(?y) :- n(?x), ?x < 9, ?y = 20 - ?x.", "n(19)", "n(1)"),
    ("n(?y) :- n(?x), ?x > 0, ?y = ?x - 3.", "n(-2)", "n(1)"),
    ("n(?y) :- n(?x), ?x < 9, ?y = 4 + ?x.", "n(5)", "n(1)"),
    ("n(?x + 7) :- n(?x), ?x < 9.", "n(8)", "n(1)"),
])
def test_a_proof_through_integer_arithmetic_cites_the_fact_it_was_derived_from(rule, fact, premise):
    result = evaluate(load(f"n(1).\n{rule}", name="n.sign"), use_prelude=False)
    proof = result.explain(fact)
    assert [str(c.fact) for c in proof.children if c.note is None] == [premise]
    assert proof.children[0].rule is None and str(proof.children[0].position) == "n.sign:1:1"
