"""``semiotics query --json``: compact, complete, one answer a line, in derivation order."""

import json

from semiotics import load
from semiotics.cli import main
from semiotics.logic import evaluate
from tests.conftest import PAPER

CHAIN = "".join(f"edge(n{i}, n{i + 1}).\n" for i in range(30)) + (
    "path(?x, ?y) :- edge(?x, ?y).\npath(?x, ?z) :- edge(?x, ?y), path(?y, ?z).\n")


def test_json_is_compact_and_complete(tmp_path, capsys):
    path = tmp_path / "chain.sign"
    path.write_text(CHAIN)
    assert main(["query", str(path), "path(?x, ?y)", "--json"]) == 0
    out = capsys.readouterr().out
    data = json.loads(out)
    answers = data[0]["answers"]
    assert data[0]["query"] == "path(?x, ?y)" and len(answers) == 30 * 31 // 2
    expected = evaluate(load(CHAIN)).query("path(?x, ?y)")
    assert sorted((a["x"], a["y"]) for a in answers) == sorted((e["x"], e["y"]) for e in expected)
    lines = out.splitlines()
    assert len(lines) == len(answers) + 1  # one answer a line, no indentation
    assert lines[1] == '{"x":"n0","y":"n1"},'


def test_json_keeps_types_and_several_queries(capsys):
    assert main(["query", str(PAPER), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert [d["query"] for d in data] == ["shares(typeB, typeA, ?x)", "corresponds(typeB, ?t, typeA, ?s)"]
    assert {"t": "S1", "s": "S1"} in data[1]["answers"]


def test_json_with_explain_and_whynot(capsys):
    assert main(["query", str(PAPER), "corresponds(typeB, S2, typeA, S2)", "--json", "--explain"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data[0]["answers"] == [{}] and "by rule" in data[0]["proofs"][0]
    assert main(["query", str(PAPER), "corresponds(typeB, S6, typeA, S6)", "--json", "--whynot"]) == 0
    assert json.loads(capsys.readouterr().out)[0]["holds"] is False


def test_rows_agree_with_query_for_constants_repeats_and_plain_variables():
    interpretation = evaluate(load(CHAIN + "loop(a, a). loop(a, b).\n"))
    for atom in ("path(?x, ?y)", "path(n3, ?y)", "loop(?x, ?x)", "path(?y, ?x)"):
        names, rows = interpretation.rows(atom)
        assert sorted(rows) == sorted(tuple(a[n] for n in names) for a in interpretation.query(atom))
        assert len(rows) == len(set(rows))
