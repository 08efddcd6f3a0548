"""semiotics.model.loader: validation errors, includes and the facts signs stand for."""

import pytest

from semiotics import ErrorGroup, SemioticsError, load
from tests.conftest import DATA

BASE = f'include "{DATA / "base.sign"}"\n'
EXP = BASE + "sign t { percept S1 }\nworld w { size 5 x 5; food 3 }\nlearner g { }\n"

# (text, the first line of the first error)
VALIDATION_CASES = [
    ('sign a { name "x" name "y" }', "f.sign:1:19: error: sign 'a' has two names"),
    ("sign a { }\nsign a { }", "f.sign:2:1: error: sign 'a' is defined twice (first at f.sign:1:1)"),
    ("sign a { percept cell(0, 0) percept cell(1, 0) }", "f.sign:1:37: error: sensor 'a' has two cells"),
    (BASE + "sign t { percept S1, S9 }", "f.sign:2:22: error: unknown sign 'S9' in the percept of 't'"),
    (BASE + "sign t { percept S1, food }",
     "f.sign:2:22: error: 'food' in the percept of 't' is not a sensor (it is an object sign)"),
    (BASE + "sign t { percept S1 percept position }",
     "f.sign:2:29: error: agent 't' mixes sensors and 'position' in its percept"),
    (BASE + "sign t { percept S1, S1 }", "f.sign:2:22: error: sensor 'S1' appears twice in the percept of 't'"),
    (BASE + "world w { size 3 x 3\n food 9 }",
     "f.sign:2:1: error: world 'w' is too small for its food: 9 items, but only 8 cells are free besides the agent's"),
    (BASE + "world w { size 5 x 5; border wall; food 1 }",
     "f.sign:2:1: error: world 'w': the border sign 'wall' is not declared"),
    (BASE + "world w { size 0 x 3 }", "f.sign:2:16: error: the world size must be positive, not 0"),
    (BASE + "world w { size 15 by 15 }", "f.sign:2:11: error: 'size' is written WIDTH x HEIGHT, e.g. 'size 15 x 15'"),
    ('sign obstacle { }\nsign empty { }\nworld w { size 5 x 5; food 1 }',
     "f.sign:3:1: error: world 'w': 'food_sign' names 'food', which is not an object sign"),
    ("learner g { alpha 1.5 }", "f.sign:1:19: error: 'alpha' must be in [0, 1], not 1.5"),
    ("learner g { gamma -0.1 }", "f.sign:1:19: error: 'gamma' must be in [0, 1], not -0.1"),
    ("learner g { epsilon 2 }", "f.sign:1:21: error: 'epsilon' must be in [0, 1], not 2"),
    ("learner g { epsilom 0.1 }", "f.sign:1:13: error: unknown learner setting 'epsilom'"),
    ("learner g { temperature 0 }", "f.sign:1:25: error: 'temperature' must be > 0, not 0"),
    ("learner g { policy greedy }", "f.sign:1:20: error: 'policy' must be one of argmax, softmax, not 'greedy'"),
    ("learner g { init uniform(1, 0) }", "f.sign:1:18: error: 'uniform' needs LOW < HIGH, not uniform(1, 0)"),
    ("learner g { init normal(0, 1) }",
     "f.sign:1:18: error: 'init' must be uniform(LOW, HIGH), zeros or constant(VALUE), not normal(0, 1)"),
    ("learner g { alpha 0.1 0.2 }", "f.sign:1:23: error: 'alpha' takes 1 value: a number"),
    ("learner g { policy argmax\n  epsilon }", "f.sign:2:3: error: 'epsilon' takes 1 value: a number"),
    ("learner g { alpha 0.1; alpha 0.2 }", "f.sign:1:24: error: 'alpha' is set twice in learner 'g' (first at line 1)"),
    ("learner g { }\nlearner g { }", "f.sign:2:9: error: learner 'g' is defined twice (first at f.sign:1:1)"),
    (EXP + "experiment e { world v; source t with g; target t with g }",
     "f.sign:5:1: error: experiment 'e' names unknown world 'v'"),
    (EXP + "experiment e { world w; source t with h; target t with g }",
     "f.sign:5:25: error: experiment 'e' names unknown learner 'h'"),
    (EXP + "experiment e { world w; source t with g; target food with g }",
     "f.sign:5:42: error: experiment 'e': 'food' is not an agent (it is an object sign)"),
    (EXP + "experiment e { world w; source q with g; target t with g }",
     "f.sign:5:25: error: experiment 'e' names unknown agent 'q'"),
    (EXP + "experiment e { world w; source t with g; target t with g; steps 0 }",
     "f.sign:5:65: error: 'steps' must be positive, not 0"),
    (EXP + "experiment e { world w; source t with g; target t with g; runs -2 }",
     "f.sign:5:64: error: 'runs' must be positive, not -2"),
    (EXP + "experiment e { world w; source t with g; target t with g; episode 0 }",
     "f.sign:5:67: error: 'episode' must be positive, not 0"),
    (EXP + "experiment e { world w; source t with g; target t with g; sources everyone }",
     "f.sign:5:67: error: 'sources' must be per-run, shared or aggregate K, not 'everyone'"),
    ("experiment e { steps 10 }", "f.sign:1:12: error: experiment 'e' needs 'world' and 'source' and 'target'"),
    ('include "tests/data/nope.sign"', "f.sign:1:1: error: cannot include 'tests/data/nope.sign': no such file"),
    ("p(?x).", "f.sign:1:1: error: a fact cannot have variables: '?x' in p(?x)"),
    ("sign a { action jump(1, 0) }", "f.sign:1:17: error: unknown action kind 'jump'"),
]


@pytest.mark.parametrize("text, first_line", VALIDATION_CASES)
def test_bad_input_gives_a_positioned_error(text, first_line, monkeypatch):
    monkeypatch.chdir(DATA.parent.parent)
    with pytest.raises(SemioticsError) as info:
        load(text, name="f.sign")
    first = info.value.errors[0] if isinstance(info.value, ErrorGroup) else info.value
    assert first.render().splitlines()[0].startswith(first_line)
    assert first.position is not None and first.position.source_line() is not None


def test_unknown_setting_suggests_the_closest_name():
    with pytest.raises(SemioticsError) as info:
        load("learner g { epsilom 0.1 }")
    assert info.value.hint == "did you mean 'epsilon'?"


def test_every_error_is_reported_not_just_the_first():
    with pytest.raises(ErrorGroup) as info:
        load("learner g { alpha 2; gamma 3 }\nlearner h { policy x }", name="f.sign")
    lines = [e.render().splitlines()[0] for e in info.value.errors]
    assert len(lines) == 3
    assert [line.split(":")[1] for line in lines] == ["1", "1", "2"]


def test_include_cycle_is_reported_where_it_closes():
    with pytest.raises(SemioticsError) as info:
        load(DATA / "cycle_a.sign")
    assert "include cycle: cycle_a.sign -> cycle_b.sign -> cycle_a.sign" in info.value.message
    assert info.value.position.file.endswith("cycle_b.sign")


def test_includes_resolve_relative_to_the_including_file(monkeypatch, tmp_path):
    monkeypatch.chdir(tmp_path)
    model = load(DATA / "uses_base.sign")
    assert [s.name for s in model.signs] == ["agent", "food", "obstacle", "empty", "S1", "S2", "typeB"]
    assert len(model.files) == 2


def test_paper_sample_produces_exactly_the_documented_facts(paper_model):
    from semiotics.grammar.syntax import Text

    facts = {(f.predicate, f.args) for f in paper_model.facts}
    expected = set()
    for obj, label in [("agent", "@"), ("food", "F"), ("obstacle", "#"), ("empty", "0")]:
        expected |= {("sign", (obj,)), ("name", (obj, Text(label))), ("object_sign", (obj,))}
    cells = {"S1": (0, 0), "S2": (0, -1), "S3": (1, 0), "S4": (0, 1), "S5": (-1, 0),
             "S6": (-1, -1), "S7": (1, -1), "S8": (1, 1), "S9": (-1, 1)}
    for sensor, (dx, dy) in cells.items():
        expected |= {("sign", (sensor,)), ("sensor", (sensor,)), ("cell", (sensor, dx, dy))}
    for agent, sensors in [("typeA", list(cells)), ("typeB", list(cells)[:5])]:
        expected |= {("sign", (agent,)), ("agent_sign", (agent,))}
        for i, sensor in enumerate(sensors):
            expected |= {("percept", (agent, sensor)), ("slot", (agent, sensor, i))}
    expected |= {("sign", ("xy",)), ("agent_sign", ("xy",)), ("coordinates", ("xy",))}
    expected |= {("is_a", ("food", "object")), ("is_a", ("obstacle", "object"))}
    assert facts == expected
    assert len(paper_model.facts) == len(expected)


def test_sign_parent_gives_is_a():
    model = load("sign wall : obstacle { }")
    assert [(f.predicate, f.args) for f in model.facts if f.predicate == "is_a"] == [("is_a", ("wall", "obstacle"))]


def test_meaning_rules_are_stored_with_their_sign(paper_model):
    (rule,) = paper_model.sign("typeA").meaning
    assert str(rule) == "avoid(up) :- observes(S2, obstacle)."
    assert rule.position.line == 26


def test_paper_blocks_read_with_the_paper_defaults(paper_model):
    greedy, boltz = paper_model.learners
    assert (greedy.policy, greedy.epsilon, greedy.alpha, greedy.gamma) == ("argmax", 0.05, 0.1, 0.9)
    assert (boltz.policy, boltz.temperature, boltz.epsilon) == ("softmax", 1.0, 0.0)
    world = paper_model.world("paper")
    assert (world.width, world.height, world.food, world.border) == (15, 15, 100, "obstacle")
    fig4 = paper_model.experiment("fig4")
    assert (fig4.source.agent, fig4.target.agent, fig4.steps, fig4.runs, fig4.seed) == ("typeA", "typeB", 300000, 30, 4)
