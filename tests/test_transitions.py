"""Recorded transitions: the compiled loop and the reference count the same steps, saved files are checked."""

from dataclasses import replace

import numpy as np
import pytest

from semiotics import load
from semiotics.errors import DataError
from semiotics.learning.engine import Record
from semiotics.learning.reference import run_reference, run_team_reference
from semiotics.learning.train import (
    Budget,
    initial_tables,
    initial_team_tables,
    prepare_runs,
    prepare_team,
    run_engine,
    run_team_engine,
    train,
    train_team,
    unpack,
    world_arrays,
)
from semiotics.learning.transition_files import load_transitions, save_transitions
from semiotics.learning.transitions import COLUMNS, from_counts, from_record
from semiotics.logic.inference import evaluate
from semiotics.worlds.core import World
from semiotics.worlds.rng import PyStream, run_seeds
from semiotics.worlds.sensing import build_observer, common_layout
from tests.conftest import PAPER, ROOT

TeamWorld = World  # one world class serves one agent or many
MODEL = load(PAPER)
INTERP = evaluate(MODEL)


def _same(a, b):
    assert a.runs == b.runs and a.agent == b.agent
    for name in COLUMNS:
        assert np.array_equal(getattr(a, name), getattr(b, name)), name


@pytest.mark.parametrize("agent", ["typeA", "typeB", "xy"])
@pytest.mark.parametrize("update", ["qlearning", "sarsa"])
def test_one_agent_engine_and_reference_count_the_same_transitions(agent, update):
    learner = replace(MODEL.learner("greedy"), update=update)
    observer = build_observer(INTERP, agent, replace(MODEL.world("paper"), food=40))
    seeds = run_seeds(7, 2)
    setup = prepare_runs(observer, learner, seeds)
    q0 = initial_tables(learner, observer.n_states, len(observer.actions), seeds)
    q, counts = q0.copy(), np.zeros(q0.shape, dtype=np.int64)
    records: list[Record] = []
    steps = 3000
    run_engine(setup, q, counts, steps, 500, transitions=records)
    engine = from_record(records[0], 0, observer)
    counted = []
    for r in range(2):
        world = World(observer.layout, PyStream(int(setup.states[r])), [observer.actions.moves], setup.worlds[r])
        q_ref, c_ref = q0[r].copy(), np.zeros(q0[r].shape, dtype=np.int64)
        seen: dict = {}
        run_reference(world, observer, learner, q_ref, c_ref, steps, 500, transitions=seen)
        assert np.array_equal(q_ref, q[r])
        counted.append(seen)
    _same(engine, from_counts(counted, observer))
    assert engine.steps == 2 * steps
    taken, gathered = engine.rewards()
    assert np.array_equal(taken, counts.sum(axis=0))  # the steps per (state, action) are the visit counts
    assert gathered.sum() > 0


def test_recording_changes_nothing_else_and_any_jobs_value_gives_the_same_transitions():
    observer = build_observer(INTERP, "typeA", MODEL.world("paper"))
    learner = MODEL.learner("greedy")
    plain = train(observer, learner, Budget(steps=5000, runs=3), seed=11)
    one = train(observer, learner, Budget(steps=5000, runs=3), seed=11, record_transitions=True)
    two = train(observer, learner, Budget(steps=5000, runs=3), seed=11, record_transitions=True, jobs=2)
    assert plain.transitions is None
    assert np.array_equal(plain.q, one.q) and np.array_equal(plain.food, one.food)
    _same(one.transitions, two.transitions)
    for k in range(3):
        run = one.transitions.of_run(k)
        assert run.steps == 5000
        taken, _ = run.rewards()
        assert np.array_equal(taken, one.counts[k].reshape(taken.shape))


def test_hash_tables_grow_across_chunks(monkeypatch):
    """Small chunks force the tables to grow many times; the counts stay those of one long chunk."""
    import semiotics.learning.train as train_module

    observer = build_observer(INTERP, "typeA", MODEL.world("paper"))
    learner = MODEL.learner("greedy")
    whole = train(observer, learner, Budget(steps=20000), seed=4, record_transitions=True)
    monkeypatch.setattr(train_module, "CHUNK_ENV_STEPS", 257)
    pieces = train(observer, learner, Budget(steps=20000), seed=4, record_transitions=True)
    _same(whole.transitions, pieces.transitions)
    assert len(whole.transitions.count) > 1024  # more distinct rows than the first capacity holds


def test_team_engine_and_reference_count_the_same_transitions():
    model = load(ROOT / "tests" / "data" / "team_mixed.sign")
    interp = evaluate(model)
    observers = common_layout([build_observer(interp, a, model.world("small"))
                               for a in ("king", "rook4", "careful", "xy")])
    learners = [model.learner(n) for n in ("greedy", "boltz", "steady", "greedy")]
    seeds = run_seeds(3, 2)
    q = initial_team_tables(observers, learners, seeds)
    q_ref = q.copy()
    counts = np.zeros(q.shape, dtype=np.int64)
    generated, states = prepare_team(observers, seeds)
    records: list[Record] = []
    run_team_engine(observers, learners, world_arrays(generated, states), q, counts, 2500, 500, transitions=records)
    counted: list[list[dict]] = [[] for _ in observers]
    for r in range(2):
        world = TeamWorld(observers[0].layout, PyStream(int(states[r])), [o.actions.moves for o in observers],
                          generated[r])
        tables = [t.reshape(o.n_states, -1) for t, o in zip(unpack(q_ref[r], observers), observers, strict=True)]
        cts = [np.zeros(t.shape, dtype=np.int64) for t in tables]
        seen: list[dict] = [{} for _ in observers]
        run_team_reference(world, observers, learners, tables, cts, 2500, 500, transitions=seen)
        for i in range(len(observers)):
            counted[i].append(seen[i])
    for i, o in enumerate(observers):
        _same(from_record(records[0], i, o), from_counts(counted[i], o))


def test_train_team_records_each_agents_transitions():
    model = load(ROOT / "examples" / "team.sign")
    interp = evaluate(model)
    obs = [build_observer(interp, a, model.world("paper")) for a in ("typeA", "typeB")]
    result = train_team(interp, obs, [model.learner("greedy")] * 2, Budget(steps=2000, runs=2), seed=1,
                        share_every=500, record_transitions=True)
    assert [t.agent for t in result.transitions] == ["typeA", "typeB"]
    for t, c in zip(result.transitions, result.counts, strict=True):
        assert t.steps == 4000
        taken, _ = t.rewards()
        assert np.array_equal(taken, c.sum(axis=0).reshape(taken.shape))


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    observer = build_observer(INTERP, "typeB", MODEL.world("paper"))
    result = train(observer, MODEL.learner("greedy"), Budget(steps=3000, runs=2), seed=2, record_transitions=True)
    path = tmp_path_factory.mktemp("t") / "typeB.transitions.npz"
    save_transitions(path, result.transitions)
    return path, result.transitions, observer


def test_saved_transitions_load_back_equal(saved):
    path, transitions, observer = saved
    _same(load_transitions(path, observer), transitions)


def _rewrite(path, out, **changes):
    with np.load(path, allow_pickle=False) as data:
        arrays = {k: data[k] for k in data.files}
    arrays.update(changes)
    np.savez(out, **arrays)
    return out


@pytest.mark.parametrize("change, message", [
    ({"count": "zero"}, "count holds values below 1"),
    ({"state": "big"}, "state holds values outside"),
    ({"reward": "two"}, "reward holds values outside"),
    ({"run": "float"}, "must be a one-dimensional integer array"),
    ({"next": "short"}, "must be a one-dimensional integer array"),
    ({"action": "unsorted"}, "not sorted"),
])
def test_damaged_transitions_are_refused_with_their_cause(saved, tmp_path, change, message):
    path, transitions, _ = saved
    (name, how), = change.items()
    values = getattr(transitions, name).copy()
    if how == "zero":
        values[0] = 0
    elif how == "big":
        values[0] = transitions.n_states
    elif how == "two":
        values[0] = 2
    elif how == "float":
        values = values.astype(np.float64)
    elif how == "short":
        values = values[:-1]
    else:
        values = values[::-1].copy()
    bad = _rewrite(path, tmp_path / "bad.npz", **{name: values})
    with pytest.raises(DataError, match=message):
        load_transitions(bad)


def test_transitions_of_another_agent_or_with_objects_are_refused(saved, tmp_path):
    path, _, _ = saved
    typeA = build_observer(INTERP, "typeA", MODEL.world("paper"))
    with pytest.raises(DataError, match="differ from typeA"):
        load_transitions(path, typeA)
    bad = _rewrite(path, tmp_path / "obj.npz", count=np.array([object()] * 3, dtype=object))
    with pytest.raises(DataError, match="allow_pickle|Python objects"):
        load_transitions(bad)
    with pytest.raises(DataError, match="no such"):
        load_transitions(tmp_path / "none.npz")
    (tmp_path / "text.npz").write_text("hello")
    with pytest.raises(DataError, match="not a zip"):
        load_transitions(tmp_path / "text.npz")


# ---- semiotics experience --transitions ---------------------------------------------------------

def _cli_setup(tmp_path):
    from semiotics.cli.main import main

    observer = build_observer(INTERP, "typeB", MODEL.world("paper"))
    result = train(observer, MODEL.learner("greedy"), Budget(steps=20000, runs=2), seed=1, record_transitions=True)
    path = tmp_path / "typeB.transitions.npz"
    save_transitions(path, result.transitions)
    return main, path, result.transitions


def test_transition_facts_round_trip(tmp_path):
    from semiotics.network.meaning import agent_meaning

    main, path, transitions = _cli_setup(tmp_path)
    out = tmp_path / "facts.sign"
    assert main(["experience", str(PAPER), "--agent", "typeB", "--transitions", str(path), "--run", "1",
                 "facts", "-o", str(out)]) == 0
    wrapper = tmp_path / "with_facts.sign"
    wrapper.write_text(f'include "{PAPER}"\ninclude "{out.name}"\n')
    interpretation = evaluate(load(wrapper))
    meaning = agent_meaning(interpretation, "typeB")
    names = meaning.actions.names
    got = {(meaning.state_index(row["s"].value), names.index(row["a"]), meaning.state_index(row["n"].value)): row["k"]
           for row in interpretation.query("transition(typeB, ?s, ?a, ?n, ?k)")}
    run = transitions.of_run(1)
    expected: dict = {}
    for s, a, s2, k in zip(run.state.tolist(), run.action.tolist(), run.next.tolist(), run.count.tolist(), strict=True):
        expected[(s, a, s2)] = expected.get((s, a, s2), 0) + k  # (rows with either reward pooled)
    assert got == expected
    taken, gathered = run.rewards()
    rewards = {(meaning.state_index(row["s"].value), names.index(row["a"])): (row["n"], row["w"])
               for row in interpretation.query("observed_reward(typeB, ?s, ?a, ?n, ?w)")}
    assert rewards == {(int(s), int(a)): (int(taken[s, a]), int(gathered[s, a])) for s, a in np.argwhere(taken > 0)}


def test_transition_rules_load_beside_the_signs_and_predict_what_they_claim(tmp_path, capsys):
    from semiotics.learning.transition_rules import induce_transition_rules, reconcile
    from semiotics.network.dynamics import agent_dynamics

    main, path, transitions = _cli_setup(tmp_path)
    out = tmp_path / "rules.sign"
    paper = tmp_path / "paper.sign"
    paper.write_text(PAPER.read_text())
    assert main(["experience", str(paper), "--agent", "typeB", "--transitions", str(path), "rules",
                 "-o", str(out)]) == 0
    summary = capsys.readouterr().out
    assert "derived/extends/dropped" in summary and "signs confirmed" in summary
    text = out.read_text()
    assert "next(S1, agent) :- does(left)." in text and "next_chance(typeB," in text
    model = load(out)
    learned = agent_dynamics(evaluate(model), "typeB_transitions")
    signs = agent_dynamics(INTERP, "typeB")
    known = signs.next >= 0
    assert np.array_equal(learned.next[known], signs.next[known])  # the rules never contradict the signs
    assert (learned.next >= 0).sum() > known.sum()  # and they predict more
    # every kept rule's support and precision are those of the recorded steps
    kept, agreements = reconcile(induce_transition_rules(transitions), transitions, signs)
    before, after = transitions.readings(transitions.state), transitions.readings(transitions.next)
    for lst in kept.lists:
        rows = transitions.action == lst.action
        todo = np.ones(int(rows.sum()), dtype=bool)
        outcome = after[rows, lst.sensor] if lst.sensor >= 0 else transitions.reward[rows]
        weight = transitions.count[rows]
        for rule in lst.rules:
            hit = todo.copy()
            for j, v in rule.conditions:
                hit &= before[rows][:, j] == v
            todo &= ~hit
            assert rule.support == weight[hit].sum() > 0
            assert rule.precision == weight[hit & (outcome == rule.value)].sum() / rule.support
    confirmed = sum(g.confirmed for g in agreements)
    determined = sum(g.determined for g in agreements)
    assert 0.99 < confirmed / determined < 1.0  # misses only where eaten food re-appeared in view


def test_transitions_options_are_checked(tmp_path, capsys):
    main, path, _ = _cli_setup(tmp_path)
    table_and_transitions = ["experience", str(PAPER), "--agent", "typeB", "--transitions", str(path),
                             "--table", str(path), "facts"]
    assert main(table_and_transitions) in (1, 2)
    assert main(["experience", str(PAPER), "--agent", "typeB", "facts"]) in (1, 2)
    assert main(["experience", str(PAPER), "--agent", "typeB", "--transitions", str(path), "facts",
                 "--max-rules", "3"]) in (1, 2)
    assert main(["experience", str(PAPER), "--agent", "typeA", "--transitions", str(path), "facts"]) == 1
    assert main(["experience", str(PAPER), "--agent", "typeB", "--transitions", str(path), "--run", "5",
                 "facts"]) in (1, 2)
    err = capsys.readouterr().err
    assert "error:" in err and "Traceback" not in err


def test_the_world_model_report_runs_and_the_learned_prior_never_loses_to_the_uniform_one(capsys, monkeypatch):
    import runpy
    import sys

    monkeypatch.setattr(sys, "argv", ["world_model_report.py", "--replicates", "1", "--held-out", "3000"])
    runpy.run_path(str(ROOT / "examples" / "world_model_report.py"), run_name="__main__")
    rows = [line.split("|")[1:-1] for line in capsys.readouterr().out.splitlines()[2:]]
    assert len(rows) == 2 * 4 * 4
    score = {(r[0].strip(), r[1].strip(), r[2].strip()): float(r[3].split("±")[0]) for r in rows}
    for agent in ("typeA", "typeB"):
        for steps in ("10,000", "300,000"):
            assert score[(agent, steps, "signs, learned prior")] > score[(agent, steps, "signs, uniform prior")]


def test_long_calls_count_full_blocks_as_short_calls_do(monkeypatch):
    """With a large first capacity one call of the loop takes thousands of steps, so full blocks of
    keys (engine.BLOCK) are counted inside it; the counts equal those of calls too short to fill a
    block (every key counted at the end of its call), for one agent and for a team."""
    import semiotics.learning.train as train_module
    from semiotics.learning.engine import BLOCK
    from semiotics.learning.transitions import empty_record

    observer = build_observer(INTERP, "typeB", MODEL.world("paper"))
    learner = MODEL.learner("greedy")
    model = load(ROOT / "examples" / "team.sign")
    interp = evaluate(model)
    team = [build_observer(interp, a, model.world("paper")) for a in ("typeA", "typeB")]
    chunk = train_module.CHUNK_ENV_STEPS
    monkeypatch.setattr(train_module, "CHUNK_ENV_STEPS", BLOCK)  # 2 runs: calls of at most BLOCK // 2 steps
    short = train(observer, learner, Budget(steps=6 * BLOCK, runs=2), seed=5, record_transitions=True)
    short_team = train_team(interp, team, [learner] * 2, Budget(steps=6 * BLOCK, runs=2), seed=5,
                            record_transitions=True)
    monkeypatch.setattr(train_module, "CHUNK_ENV_STEPS", chunk)
    calls = []
    real_advance = train_module.advance

    def counted_advance(*args):
        calls.append(args[7] - args[6])
        real_advance(*args)

    monkeypatch.setattr(train_module, "empty_record", lambda runs, n, capacity=1024: empty_record(runs, n, 1 << 16))
    monkeypatch.setattr(train_module, "advance", counted_advance)
    long = train(observer, learner, Budget(steps=6 * BLOCK, runs=2), seed=5, record_transitions=True)
    long_team = train_team(interp, team, [learner] * 2, Budget(steps=6 * BLOCK, runs=2), seed=5,
                           record_transitions=True)
    assert max(calls) > 2 * BLOCK  # (full blocks, and a part block at the end of a call)
    _same(short.transitions, long.transitions)
    for a, b in zip(short_team.transitions, long_team.transitions, strict=True):
        _same(a, b)
