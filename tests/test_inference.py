"""semiotics.logic.inference: queries, proofs (explain) and failures (whynot)."""

import pytest

from semiotics import SemioticsError, load
from semiotics.grammar.syntax import Atom, Const
from semiotics.logic.inference import Proof, evaluate, parse_atom
from tests.conftest import ROOT

CHAIN = "\n".join(f"edge(n{i}, n{i + 1})." for i in range(30)) + """
path(?x, ?y) :- edge(?x, ?y).
path(?x, ?z) :- edge(?x, ?y), path(?y, ?z).
blocked(n3).
open_path(?x, ?y) :- path(?x, ?y), not blocked(?y), ?x != ?y.
"""


def _holds(result, proof):
    return result.holds(proof.fact.predicate, proof.fact.args)


def check_proof(result, proof, seen=()):
    """A proof is valid when each step is an instance of its rule whose body holds."""
    assert proof.fact not in seen, "a proof must not cycle"
    if proof.note is not None:
        return
    assert _holds(result, proof)
    assert proof.position is not None and proof.position.line >= 1
    if proof.rule is None:
        assert proof.children == ()
        return
    rule = proof.rule
    assert rule.head.predicate == proof.fact.predicate
    binding = {}
    atoms = [c for c in proof.children if c.note is None]
    body_atoms = [b for b in rule.body if isinstance(b, Atom)]
    assert len(atoms) == len(body_atoms)
    for literal, child in zip(body_atoms, atoms, strict=True):
        assert literal.predicate == child.fact.predicate
        for term, value in zip(literal.args, child.fact.args, strict=True):
            if isinstance(term, Const):
                assert term.value == value
            else:
                assert binding.setdefault(term.name, value) == value
    for term, value in zip(rule.head.args, proof.fact.args, strict=True):
        assert (term.value if isinstance(term, Const) else binding[term.name]) == value
    for child in proof.children:
        check_proof(result, child, (*seen, proof.fact))


def test_proofs_are_valid_instances_of_their_rules():
    result = evaluate(load(CHAIN, name="chain.sign"))
    for args in sorted(result.facts("open_path"))[:40]:
        proof = result.explain(Atom("open_path", tuple(Const(a) for a in args)))
        check_proof(result, proof)


def test_proof_cites_rule_and_fact_positions():
    result = evaluate(load(CHAIN, name="chain.sign"))
    proof = result.explain("open_path(n0, n2)")
    text = proof.render()
    assert text.splitlines()[0] == (
        "open_path(n0, n2)  by rule open_path(?x, ?y) :- path(?x, ?y), not blocked(?y), ?x != ?y.  [chain.sign:34:1]")
    assert "edge(n0, n1)  fact  [chain.sign:1:1]" in text
    assert "not blocked(n2)  holds: no such fact" in text
    assert "n0 != n2  holds" in text


def test_deep_proofs_do_not_hit_the_recursion_limit():
    text = "\n".join(f"edge(n{i}, n{i + 1})." for i in range(1500)) + "\npath(?x, ?y) :- edge(?x, ?y).\npath(?x, ?z) :- edge(?x, ?y), path(?y, ?z)."
    result = evaluate(load(text))
    proof = result.explain("path(n0, n1500)")
    assert isinstance(proof, Proof) and proof.depth() == 1500
    assert len(proof.render().splitlines()) == 3000  # 1500 path steps, 1500 edge facts


def test_explain_refuses_facts_that_do_not_hold_and_non_ground_atoms():
    result = evaluate(load(CHAIN))
    with pytest.raises(SemioticsError, match="does not hold"):
        result.explain("path(n5, n1)")
    with pytest.raises(SemioticsError, match="has variables"):
        result.explain("path(n5, ?x)")


def test_whynot_names_the_first_failing_literal_of_each_rule():
    result = evaluate(load(CHAIN, name="chain.sign"))
    report = result.whynot("open_path(n0, n3)")
    assert not report.holds
    (reason,) = report.reasons
    assert reason.literal == "not blocked(n3)"
    assert reason.explanation == "blocked(n3) holds"
    reasons = result.whynot("path(n5, n1)").reasons
    assert [r.literal for r in reasons] == ["edge(n5, n1)", "path(n6, n1)"]
    assert "path(n5, n1) does not hold" in result.whynot("path(n5, n1)").render()
    assert result.whynot("open_path(n0, n0)").reasons[0].literal == "path(n0, n0)"


def test_whynot_on_a_fact_that_holds_says_so():
    report = evaluate(load(CHAIN)).whynot("path(n0, n4)")
    assert report.holds and "holds" in report.render()


def test_query_answers_are_sorted_and_distinct():
    result = evaluate(load("p(b, 1). p(a, 2). p(a, 1). p(a, 1)."))
    assert result.query("p(?x, ?n)") == [{"x": "a", "n": 1}, {"x": "a", "n": 2}, {"x": "b", "n": 1}]
    assert result.query("p(?x, 2)") == [{"x": "a"}]
    assert result.query("p(c, ?n)") == []


def test_derived_facts_are_only_the_new_ones():
    result = evaluate(load("edge(a, b). edge(b, c). path(?x, ?y) :- edge(?x, ?y). path(?x, ?z) :- edge(?x, ?y), path(?y, ?z)."),
                      use_prelude=False)
    derived = {(f.predicate, f.args) for f in result.derived_facts()}
    assert derived == {("path", ("a", "b")), ("path", ("b", "c")), ("path", ("a", "c"))}


def test_parse_atom_reads_one_atom_only():
    assert str(parse_atom("query p(a, ?x).")) == "p(a, ?x)"
    with pytest.raises(SemioticsError):
        parse_atom("p(a) :- q(a)")


def test_provenance_off_gives_the_same_facts():
    model = load(CHAIN)
    assert evaluate(model).facts("open_path") == evaluate(model, provenance=False).facts("open_path")


def test_paper_correspondence_proof_cites_the_prelude_and_the_file(paper_model):
    proof = evaluate(paper_model).explain("corresponds(typeB, S2, typeA, S2)")
    lines = proof.render().splitlines()
    prelude = (ROOT / "semiotics" / "logic" / "prelude.sign").read_text().splitlines()
    rule_line = next(i for i, line in enumerate(prelude, 1) if line.startswith("corresponds(?ta, ?x, ?sa, ?x)"))
    assert lines[0].endswith(f"[prelude.sign:{rule_line}:1]")
    assert lines[1].strip().startswith("percept(typeB, S2)  fact  [") and lines[1].endswith("paper.sign:29:26]")


def test_prelude_symmetry_images_cover_sensors_at_any_distance():
    text = ('sign agent { name "@" }  sign empty { name "0" }\n'
            "sign C { percept cell(0, 0) }  sign U { percept cell(0, -5) }  sign R { percept cell(5, 0) }\n"
            "sign D { percept cell(0, 5) }  sign L { percept cell(-5, 0) }  sign K { percept cell(4, -7) }\n"
            "sign far { percept C, U, R, D, L }\n")
    result = evaluate(load(text))
    images = {(g, s): t for g, s, t in result.facts("sensor_image")}
    assert images[("rot90", "U")] == "R" and images[("rot180", "R")] == "L"
    assert images[("flip_x", "R")] == "L" and images[("transpose", "U")] == "L"
    assert result.holds("image", ("rot90", 4, -7, 7, 4)) and result.holds("image", ("antitranspose", 4, -7, 7, -4))
    assert sorted(v for (v,) in result.facts("offset")) == [-7, -5, -4, -1, 0, 1, 4, 5, 7]
