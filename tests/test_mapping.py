"""semiotics.network.mapping: correspondences, generates, and the tensor form."""

import itertools

import numpy as np
import pytest

from semiotics import LogicError, load
from semiotics.logic.inference import evaluate
from semiotics.network.mapping import build_mapping

PAPER_SENSORS_B = ["S1", "S2", "S3", "S4", "S5"]


def test_typeB_sensors_correspond_to_themselves_in_typeA(paper_model):
    answers = evaluate(paper_model).query("corresponds(typeB, ?t, typeA, ?s)")
    assert [(a["t"], a["s"]) for a in answers] == [(s, s) for s in PAPER_SENSORS_B]


def test_alphabets_follow_the_prelude(paper_model):
    m = build_mapping(evaluate(paper_model), "typeA", "typeB")
    assert m.source_axes[0].alphabet == ("agent",)
    assert all(a.alphabet == ("food", "obstacle", "empty") for a in m.source_axes[1:])
    assert m.source_axes[1].labels == ("F", "#", "0")
    assert m.target_shape == (1, 3, 3, 3, 3) and m.source_shape == (1,) + (3,) * 8
    assert m.free_source_axes == (5, 6, 7, 8)


def test_every_typeB_state_generates_81_agreeing_typeA_states_covering_all_once(paper_model):
    m = build_mapping(evaluate(paper_model), "typeA", "typeB")
    seen = []
    for target in m.target_states():
        generated = list(m.generates(target))
        assert len(generated) == 81 == len(set(generated)) == m.count(target)
        assert all(state[:5] == target for state in generated)
        seen.extend(generated)
    assert len(seen) == len(set(seen)) == m.source_size == 6561


def test_tensor_form_agrees_with_the_enumeration_for_every_target_state(paper_model):
    m = build_mapping(evaluate(paper_model), "typeA", "typeB")
    source_index = {s: i for i, s in enumerate(itertools.product(*(a.alphabet for a in m.source_axes)))}
    ids = np.arange(m.source_size).reshape(m.source_shape)
    moved = np.transpose(ids, m.source_permutation())
    free = len(m.free_source_axes)
    flat = moved.reshape(m.target_shape + (-1,)) if free else moved[..., None]
    for t_index, target in zip(np.ndindex(*m.target_shape), m.target_states(), strict=True):
        from_tensor = set(flat[t_index].tolist())
        from_enumeration = {source_index[s] for s in m.generates(target)}
        assert from_tensor == from_enumeration


def test_states_accept_labels_or_sign_names(paper_model):
    m = build_mapping(evaluate(paper_model), "typeA", "typeB")
    assert m.target_index("@,F,#,0,0") == m.target_index(("agent", "food", "obstacle", "empty", "empty")) == (0, 0, 1, 2, 2)


def test_a_target_sensor_without_partner_is_a_positioned_error(paper_model):
    with pytest.raises(LogicError) as info:
        build_mapping(evaluate(paper_model), "typeB", "typeA")
    # Every missing sensor is named, with its place; the error points at the first.
    f = paper_model.files[0]
    assert info.value.message == (
        f"target sensors 'S6' ({f}:23:33), 'S7' ({f}:23:37), 'S8' ({f}:23:41), 'S9' ({f}:23:45) of 'typeA' "
        "have no corresponding sensor in 'typeB'")
    assert info.value.position.line == 23 and info.value.position.column == 33


def test_two_target_sensors_onto_one_source_sensor_are_named(paper_model):
    text = open("examples/paper.sign").read() + (
        "\nsign L { percept cell(0, 0) }\nsign M { percept cell(1, 0) }\nsign two { percept L, M }\n"
        "onto(two, L, typeA, S1). onto(two, M, typeA, S1).\n")
    with pytest.raises(LogicError) as info:
        build_mapping(evaluate(load(text)), "typeA", "two", mapping="onto")
    assert info.value.message == "target sensors 'L' and 'M' of 'two' both correspond to sensor 'S1' of 'typeA'"
    assert "one-to-one" in info.value.hint
    assert (info.value.position.line, info.value.position.column) == (len(text.splitlines()) - 1, 23)


def test_problem_space_agent_has_no_sensors_to_match(paper_model):
    with pytest.raises(LogicError, match="problem-space agent"):
        build_mapping(evaluate(paper_model), "typeA", "xy")


def test_a_file_can_add_correspondence_rules():
    text = open("examples/paper.sign").read() + "\nsign C { percept cell(0, 0) }\nsign tiny { percept C }\ncorresponds(tiny, C, typeA, S1).\n"
    m = build_mapping(evaluate(load(text)), "typeA", "tiny")
    assert m.target_to_source == (0,) and m.count(("agent",)) == 3 ** 8
