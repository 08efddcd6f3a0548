"""Plain facts read column by column (grammar/facts.py) against the clause-by-clause reading."""

from __future__ import annotations

import random
import time

import pytest

from semiotics import load
from semiotics.errors import ErrorGroup, LogicError, SemioticsError, SignSyntaxError
from semiotics.grammar.facts import FactRun, scan_facts
from semiotics.grammar.parser import fact_clauses, parse
from semiotics.logic.inference import evaluate
from semiotics.positions import Source


def _flat(program):
    """The statements with every run turned into its clauses."""
    out = []
    for statement in program.statements:
        out.extend(fact_clauses(statement) if isinstance(statement, FactRun) else [statement])
    return out


def _places(statements):
    """Each statement with its head's place and every term's place (positions are not in equality)."""
    found = []
    for s in statements:
        head = getattr(s, "head", None)
        terms = [str(a.position) for a in head.args] if head is not None else []
        found.append((s, str(getattr(head, "position", None)), terms))
    return found


_TERMS = ["a", "n12", "_x", "B_2", "0", "-3", "+4", "1.5", "-2.5e3", "1e5", "inf"]
_ODD_TERMS = ['"txt"', "?v", "9223372036854775807", " 7 "]  # read by lark, or not a fact's
_BAD_TERMS = ["12345678901234567890", "1e999", "", "a b", "0x1", "_"]  # errors
_LINES = ["", "   ", "# a comment", "\t", "p(?x) :- q(?x).", "q(a). q(b).", "e(a,\n b).", "query p(?x).",
          "s(x) .  # c"]
_BAD_LINES = ["r(a) # no dot", "sign(a).", "e(a) :-"]


def _random_text(rng: random.Random) -> str:
    lines = []
    for _ in range(rng.randrange(1, 25)):
        luck = rng.random()
        if luck < 0.02:
            lines.append(rng.choice(_BAD_LINES))
            continue
        if luck < 0.15:
            lines.append(rng.choice(_LINES))
            continue
        predicate = rng.choice(["e", "w", "node", "_p", "A1"])
        terms = [rng.choice(_TERMS) for _ in range(rng.randrange(1, 4))]
        if rng.random() < 0.1:
            terms[0] = rng.choice(_ODD_TERMS)
        if rng.random() < 0.02:
            terms[-1] = rng.choice(_BAD_TERMS)
        indent = rng.choice(["", " ", "  \t"])
        tail = rng.choice(["", " ", "  # c", "\r"])
        lines.append(f"{indent}{predicate}({', '.join(terms)}){rng.choice(['', ' '])}.{tail}")
    return "\n".join(lines) + rng.choice(["", "\n"])


@pytest.mark.parametrize("seed", range(300))
def test_columns_read_what_the_clauses_say(seed):
    """Random lines of facts (and of other things): the same statements, the
    same places of heads and terms, or the same error, either way."""
    text = _random_text(random.Random(seed))
    try:
        exact = parse(text)
    except SemioticsError as error:
        with pytest.raises(type(error)) as columnar_error:
            parse(text, columnar=True)
        assert str(columnar_error.value) == str(error)
        return
    assert _places(_flat(parse(text, columnar=True))) == _places(exact.statements)


def test_a_run_holds_rows_and_places_only():
    run = scan_facts(Source("f.sign", "\n# data\n  w(n1, n2, 3).\nw(n2,n3,-1). # note\nnode(n1).\n"), 0)
    assert run.count == 3
    assert run.columns["w"].rows == [("n1", "n2", 3), ("n2", "n3", -1)]
    assert list(run.columns["w"].lines) == [3, 4] and list(run.columns["w"].columns) == [3, 1]
    assert [str(p) for p in run.positions("w")] == ["f.sign:3:3", "f.sign:4:1"]


def test_a_run_stops_at_the_first_line_it_does_not_read():
    text = "e(a).\ne(b). e(c).\ne(d).\n"
    run = scan_facts(Source("f", text), 0)
    assert run.count == 1 and text[run.end:].startswith("e(b)")
    assert [str(c) for c in _flat(parse(text, columnar=True))] == ["e(a).", "e(b).", "e(c).", "e(d)."]


def test_a_predicate_with_two_arities_ends_a_run_and_is_reported_where_it_is():
    with pytest.raises(LogicError) as found:
        evaluate(load("w(a, b).\nw(b, c).\nw(a, b, c).\n"), use_prelude=False)
    assert str(found.value).startswith("<string>:3:1: error: predicate 'w' is used with 3 arguments here "
                                       "and 2 at <string>:1:1")


def test_a_structural_predicate_in_a_run_is_refused_at_each_fact():
    with pytest.raises(ErrorGroup) as found:
        load("e(a).\nslot(b, s, 0).\npercept(b, s).\n  slot(c, s, 1).\n")
    assert [str(e.position) for e in found.value.errors] == ["<string>:2:1", "<string>:3:1", "<string>:4:3"]
    assert all(e.code == "structural-predicate" for e in found.value.errors)


def test_an_integer_out_of_range_in_the_middle_of_facts_is_a_positioned_syntax_error():
    with pytest.raises(SignSyntaxError) as found:
        load("e(1).\ne(2).\ne(99999999999999999999).\ne(3).\n")
    assert str(found.value).splitlines()[0].startswith("<string>:3:3: error:")


def test_explain_of_a_given_fact_cites_its_line_and_the_first_place_a_repeat_was_written():
    text = "w(a, b, 1).\n  w(a, b, 1).\nw(b, c, 2).\np(?x, ?z) :- w(?x, ?y, _), w(?y, ?z, _).\n"
    interpretation = evaluate(load(text))
    assert interpretation.explain("w(b, c, 2)").render() == "w(b, c, 2)  fact  [<string>:3:1]"
    assert interpretation.explain("p(a, c)").render().splitlines()[1:] == [
        "  w(a, b, 1)  fact  [<string>:1:1]", "  w(b, c, 2)  fact  [<string>:3:1]"]


@pytest.mark.parametrize("budget", [3, 4])
def test_the_fact_budget_counts_given_facts_exactly(budget):
    """Four distinct given facts (one written twice): a budget of 4 holds, 3 does not."""
    model = load("e(a).\ne(b).\ne(a).\nf(1, 2).\nf(2, 3).\n")
    if budget >= 4:
        assert evaluate(model, use_prelude=False, max_facts=budget).db.size() == 4
    else:
        with pytest.raises(LogicError, match="fact budget exceeded: 4 given facts"):
            evaluate(model, use_prelude=False, max_facts=budget)


def test_the_model_shows_the_facts_and_clauses_as_before():
    text = "sign S1 { percept cell(0, 0) }\ne(a, 1).\ne(b, 2.5).\np(?x) :- e(?x, _).\nq(c).\n"
    model = load(text)
    assert [str(f) for f in model.facts if f.predicate in "eq"] == ["e(a, 1)", "e(b, 2.5)", "q(c)"]
    assert [str(f.position) for f in model.facts if f.predicate == "e"] == ["<string>:2:1", "<string>:3:1"]
    assert [str(c) for c in model.clauses] == ["e(a, 1).", "e(b, 2.5).", "p(?x) :- e(?x, _).", "q(c)."]
    assert len(model.facts) == len(tuple(model.facts)) and model.summary()["facts"] == len(model.facts)
    assert model == load(text.replace("e(a, 1)", "e(a,1)")) and hash(model) == hash(load(text))
    assert model != load(text.replace("e(a, 1)", "e(a, 2)"))


def test_blank_lines_without_facts_are_read_in_linear_time():
    text = "\n" * 200_000 + "p(?x) :- q(?x).\n"
    start = time.process_time()
    assert len(parse(text, columnar=True).statements) == 1
    assert time.process_time() - start < 5.0
