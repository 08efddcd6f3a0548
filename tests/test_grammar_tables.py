"""The generated LALR tables: up to date, strictly checked, loaded without pickle."""

import pickle

import lark
import pytest
from lark import Lark

from semiotics.grammar import parser as sign_parser
from semiotics.grammar import tables
from semiotics.grammar.build import TABLES, canonical, generate_data, generate_tables
from semiotics.grammar.parser import PARSER_OPTIONS, Separators, grammar_sha256, grammar_text, parse
from tests.conftest import ROOT


def test_the_committed_tables_are_what_the_grammar_generates():
    # Regenerating runs lark's strict check (terminal collisions, through interegular).
    # lark numbers the LALR states differently in each process, so the parsers are
    # compared with their states renumbered canonically.
    assert canonical(*generate_data()) == canonical(tables.DATA, tables.MEMO), \
        "grammar/tables.py is stale: run python -m semiotics.grammar.build"
    assert tables.LARK_VERSION == lark.__version__ and tables.GRAMMAR_SHA256 == grammar_sha256()
    assert generate_tables().splitlines()[:8] == TABLES.read_text(encoding="utf-8").splitlines()[:8]


def test_the_strict_check_is_live():
    pytest.importorskip("interegular")
    Lark(grammar_text(), strict=True, postlex=Separators(), **PARSER_OPTIONS)
    with pytest.raises(lark.exceptions.LexError, match="[Cc]ollision"):
        Lark('start: A | B\nA: /a+/\nB: /a/\n', parser="lalr", lexer="contextual", strict=True)


@pytest.mark.parametrize("example", ["paper.sign", "beyond.sign"])
def test_tables_and_a_freshly_built_parser_agree(example, monkeypatch):
    text = (ROOT / "examples" / example).read_text(encoding="utf-8")
    fast = parse(text, example)
    monkeypatch.setattr(tables, "GRAMMAR_SHA256", "stale")  # forces the slow path
    sign_parser._parser.cache_clear()
    try:
        slow = parse(text, example)
        with pytest.raises(Exception) as slow_error:
            parse("sign {", "x.sign")
    finally:
        monkeypatch.undo()
        sign_parser._parser.cache_clear()
    assert fast == slow
    with pytest.raises(Exception) as fast_error:
        parse("sign {", "x.sign")
    assert str(fast_error.value) == str(slow_error.value)


def test_loading_the_tables_never_unpickles(monkeypatch):
    def refuse(*args, **kwargs):
        raise AssertionError("pickle used")

    monkeypatch.setattr(pickle, "load", refuse)
    monkeypatch.setattr(pickle, "loads", refuse)
    sign_parser._parser.cache_clear()
    try:
        assert parse("is_a(food, object).").statements
    finally:
        sign_parser._parser.cache_clear()
    assert "import pickle" not in TABLES.read_text(encoding="utf-8")
