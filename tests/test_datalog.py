"""semiotics.logic.datalog: semantics against a brute-force evaluator, and the checks."""

import itertools

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from semiotics import LogicError, SignReferenceError, load
from semiotics.grammar import parse
from semiotics.grammar.syntax import Atom, Comparison, Const, Negation, Var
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
                atoms = [b for b in rule.body if isinstance(b, Atom)]
                others = [b for b in rule.body if not isinstance(b, Atom)]
                pools = [sorted(db.get(a.predicate, set()), key=repr) for a in atoms]
                for combo in itertools.product(*pools):
                    binding = {}
                    for atom, fact in zip(atoms, combo, strict=True):
                        binding = _match(atom, fact, binding)
                        if binding is None:
                            break
                    if binding is None:
                        continue
                    ok = True
                    for lit in others:
                        if isinstance(lit, Negation):
                            args = tuple(_value(t, binding) for t in lit.atom.args)
                            ok = args not in db.get(lit.atom.predicate, set())
                        else:
                            ok = compare(lit.op, _value(lit.left, binding), _value(lit.right, binding))
                        if not ok:
                            break
                    if not ok:
                        continue
                    head = tuple(_value(t, binding) for t in rule.head.args)
                    bucket = db.setdefault(rule.head.predicate, set())
                    if head not in bucket:
                        bucket.add(head)
                        changed = True
    return db


def rules_of(text):
    return [s for s in parse(text).statements if s.body]


def run_both(facts, strata_texts):
    strata = [rules_of(t) for t in strata_texts]
    expected = naive(facts, strata)
    clauses = tuple(r for stratum in strata for r in stratum)
    from semiotics.model.specs import Fact

    result = evaluate(None, clauses=clauses, facts=tuple(Fact(p, a) for p, a in facts), use_prelude=False)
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
    ("p(?x) :- q(?x), not r(?y).", "f.sign:1:23: error: unsafe rule: variable '?y' is used only under 'not'"),
    ("p(?x) :- q(?x), ?y > 1.", "f.sign:1:17: error: unsafe rule: variable '?y' is used only in a comparison"),
    ("q(a, b).\np(?x) :- q(?x).", "f.sign:2:10: error: predicate 'q' is used with 1 argument here and 2 at f.sign:1:1"),
])
def test_unsafe_or_inconsistent_rules_give_positioned_errors(text, message):
    with pytest.raises(LogicError) as info:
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
