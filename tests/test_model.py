"""semiotics.model: load(), look-ups, the round trip through text, fuzzing."""

import string

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from semiotics import Model, SemioticsError, SignReferenceError, load
from semiotics.model.formatting import format_model
from tests.conftest import PAPER


def test_load_accepts_a_path_a_path_string_or_text(paper_model):
    assert load(str(PAPER)) == paper_model
    assert load(PAPER.read_text()) == paper_model


def test_missing_file_is_a_clear_error():
    with pytest.raises(SignReferenceError, match="nope.sign: no such file"):
        load("nope.sign")


def test_lookups_suggest_the_closest_name(paper_model):
    assert paper_model.sign("typeA").kind == "agent"
    with pytest.raises(SignReferenceError) as info:
        paper_model.sign("typeAA")
    assert info.value.hint == "did you mean 'typeA'?"
    with pytest.raises(SignReferenceError, match="not an agent"):
        paper_model.agent("S1")
    with pytest.raises(SignReferenceError, match="unknown world 'papr'"):
        paper_model.world("papr")


def test_summary_counts(paper_model):
    assert paper_model.summary() == {
        "signs": 16, "sensors": 9, "agents": 3, "facts": 76, "rules": 1, "queries": 2,
        "worlds": 1, "learners": 2, "experiments": 5,
    }


def test_round_trip_through_text_gives_an_equal_model(paper_model):
    text = format_model(paper_model)
    again = load(text)
    assert again == paper_model
    assert format_model(again) == text


def test_models_with_different_content_differ(paper_model):
    other = load(PAPER.read_text().replace("food 100", "food 99"))
    assert other != paper_model


names = st.sampled_from(["a", "b", "food", "S1", "typeA", "x_1"])
values = st.one_of(names, st.integers(-5, 5), st.sampled_from(['"@"', '"F"', '"q\\"x"']))


@st.composite
def programs(draw):
    lines = []
    for _ in range(draw(st.integers(0, 6))):
        pred = draw(st.sampled_from(["p", "q", "edge", "is_a"]))
        args = draw(st.lists(values, min_size=1, max_size=3))
        lines.append(f"{pred}{len(args)}({', '.join(str(a) for a in args)}).")
    if draw(st.booleans()):
        lines.append("r(?x) :- p1(?x), not q1(?x), ?x != 3.")
    if draw(st.booleans()):
        alpha = draw(st.floats(0, 1, allow_nan=False))
        lines.append(f"learner g {{ alpha {alpha!r}; policy softmax }}")
    return "\n".join(lines)


@settings(max_examples=60, deadline=None)
@given(programs())
def test_round_trip_holds_for_generated_programs(text):
    model = load(text)
    assert load(format_model(model)) == model


SAMPLE = PAPER.read_text()
pieces = st.sampled_from(list(string.printable) + ["é", "\u00a0", "?x", "{", "}", "(", ")", ";", ":-", "sign", "not"])


def snippets(max_size):
    return st.lists(pieces, max_size=max_size).map("".join)


@st.composite
def mutations(draw):
    text = SAMPLE
    for _ in range(draw(st.integers(1, 4))):
        i = draw(st.integers(0, len(text)))
        op = draw(st.sampled_from(["insert", "delete", "replace"]))
        piece = draw(snippets(4).filter(bool))
        if op == "insert":
            text = text[:i] + piece + text[i:]
        elif op == "delete":
            text = text[:i] + text[i + draw(st.integers(1, 20)):]
        else:
            text = text[:i] + piece + text[i + len(piece):]
    return text


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.one_of(snippets(40), mutations()))
def test_random_and_mutated_text_raises_only_project_errors(text):
    try:
        model = load(text, name="fuzz.sign")
    except SemioticsError as err:
        rendered = err.render()
        assert rendered
        assert "Traceback" not in rendered
    else:
        assert isinstance(model, Model)
