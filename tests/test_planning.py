"""Planning learners (semiotics.learning.planning): the compiled loop reproduces the reference bit for bit,
the models are what they say, and the settings are validated."""

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from semiotics import load
from semiotics.errors import ConfigurationError, SemioticsError
from semiotics.learning.models import (
    CAPACITY,
    food_prior,
    learned_part,
    sign_model,
    translated_model,
    world_model,
)
from semiotics.learning.planning import SignPlanner, learner_model
from semiotics.learning.reference import run_reference
from semiotics.learning.train import Budget, initial_tables, prepare_runs, run_engine, train
from semiotics.logic.inference import evaluate
from semiotics.network.dynamics import agent_dynamics
from semiotics.network.mapping import build_mapping
from semiotics.worlds.foraging.world import World
from semiotics.worlds.rng import PyStream, run_seeds
from semiotics.worlds.sensing import build_observer
from tests.conftest import PAPER

MODEL = load(PAPER)
INTERP = evaluate(MODEL)
WORLD = MODEL.world("paper")
MEANING = load(Path(PAPER).parent / "meaning.sign")
CONTENTS = load(PAPER.read_text() + "\ncentre_shows_contents.\n")


def _both_engines(model, agent, learner, steps, runs=2, seed=7, source=None):
    """Run the engine and the reference from the same worlds, tables and streams; assert them equal."""
    interp = evaluate(model)
    world = model.worlds[0]
    observer = build_observer(interp, agent, world)
    fixed = learner_model(interp, learner, observer, source)
    seeds = run_seeds(seed, runs)
    setup = prepare_runs(observer, learner, seeds)
    setup = replace(setup, fixed=fixed)
    q0 = initial_tables(learner, observer.n_states, len(observer.actions), seeds)
    q_engine, counts_engine = q0.copy(), np.zeros(q0.shape, dtype=np.int64)
    out = run_engine(setup, q_engine, counts_engine, steps, 100, record=True)
    pairs = observer.n_states * len(observer.actions)
    foods = []
    for r in range(runs):
        stream = PyStream(int(setup.states[r]))
        ref_world = World(observer.layout, stream, [observer.actions.moves], setup.worlds[r])
        q_ref, counts_ref = q0[r].copy(), np.zeros(q0[r].shape, dtype=np.int64)
        plan = world_model(learner.lookahead, learner.dyna, learner.model, fixed, 1, pairs, agent,
                           len(observer.actions))
        trace = run_reference(ref_world, observer, learner, q_ref, counts_ref, steps, 100, model=plan)
        assert trace.positions == out["positions"][r].tolist()
        assert trace.rewards == out["rewards"][r].tolist()
        assert np.array_equal(q_ref, q_engine[r])  # bit for bit
        assert np.array_equal(counts_ref, counts_engine[r])
        assert stream.state == int(out["states"][r])  # the same draws
        foods.append(sum(trace.rewards))
    return foods


@pytest.mark.parametrize("plan", [dict(lookahead=1), dict(lookahead=2), dict(dyna=5, model="experience"),
                                  dict(dyna=3), dict(lookahead=1, model="experience"),
                                  dict(lookahead=1, dyna=2, model="both")])
@pytest.mark.parametrize("policy", ["argmax", "softmax"])
def test_planning_is_identical_in_both_engines(plan, policy):
    learner = replace(MODEL.learner("greedy" if policy == "argmax" else "boltz"), **plan)
    steps = 300 if plan.get("lookahead") == 2 else 800
    foods = _both_engines(MODEL, "typeB", learner, steps)
    assert sum(foods) > 0


@pytest.mark.parametrize("update", ["qlearning", "sarsa"])
def test_planning_honours_masks_and_sarsa_in_both_engines(update):
    learner = replace(MEANING.learner("greedy"), update=update, lookahead=1, dyna=2, model="both")
    _both_engines(MEANING, "carefulB", learner, 600)


def test_planning_with_an_arrival_offset_is_identical_in_both_engines():
    learner = replace(CONTENTS.learner("greedy"), lookahead=1, dyna=3, model="both")
    _both_engines(CONTENTS, "typeB", learner, 600)


def test_a_translated_model_plans_identically_in_both_engines():
    source = MODEL.learner("greedy")
    src_obs = build_observer(INTERP, "typeA", WORLD)
    recorded = train(src_obs, source, Budget(steps=3000, runs=1), seed=3, record_transitions=True).transitions
    learner = replace(source, lookahead=1, model="from", model_source="typeA")
    _both_engines(MODEL, "typeB", learner, 500, source=recorded)


def test_lookahead_one_from_the_signs_alone_gathers_more_than_plain_q_learning_early():
    """The sign model's one-step lookahead over a zero table that does not learn (alpha 0: inference
    alone) eats the food it sees: more food in the first 1000 steps than plain Q-learning, paired by
    seed (same worlds), on each of 4 runs."""
    observer = build_observer(INTERP, "typeB", WORLD)
    plain = MODEL.learner("greedy")
    looking = replace(plain, lookahead=1, alpha=0.0, init=replace(plain.init, kind="zeros"))
    fixed = learner_model(INTERP, looking, observer)
    base = train(observer, plain, Budget(steps=1000, runs=4, episode=1000), seed=11)
    planned = train(observer, looking, Budget(steps=1000, runs=4, episode=1000), seed=11, world_model=fixed)
    assert (planned.food[:, 0] > base.food[:, 0]).all(), (planned.food[:, 0], base.food[:, 0])


def test_no_plan_leaves_training_unchanged():
    observer = build_observer(INTERP, "typeB", WORLD)
    learner = MODEL.learner("greedy")
    a = train(observer, learner, Budget(steps=2000, runs=2), seed=5)
    b = train(observer, replace(learner, model="experience"), Budget(steps=2000, runs=2), seed=5)
    assert np.array_equal(a.q, b.q) and np.array_equal(a.food, b.food)


def test_jobs_do_not_change_planning_results():
    observer = build_observer(INTERP, "typeB", WORLD)
    learner = replace(MODEL.learner("greedy"), lookahead=1, dyna=2, model="both")
    fixed = learner_model(INTERP, learner, observer)
    one = train(observer, learner, Budget(steps=600, runs=3), seed=2, world_model=fixed)
    two = train(observer, learner, Budget(steps=600, runs=3), seed=2, world_model=fixed, jobs=2)
    assert np.array_equal(one.q, two.q) and np.array_equal(one.food, two.food)


# ---- the models ---------------------------------------------------------------------

def test_the_sign_model_is_the_dynamics_successors():
    dynamics = agent_dynamics(INTERP, "typeB")
    prior = food_prior(dynamics, WORLD)
    fixed = sign_model(dynamics, WORLD)
    n = len(dynamics.actions)
    rng = np.random.default_rng(0)
    for s in rng.integers(dynamics.n_states, size=20).tolist():
        for a in range(n):
            p = s * n + a
            expected = dynamics.successors(s, a, prior)
            got = dict(zip(fixed.next[fixed.ptr[p]:fixed.ptr[p + 1]].tolist(),
                           fixed.prob[fixed.ptr[p]:fixed.ptr[p + 1]].tolist(), strict=True))
            assert got.keys() == expected.keys()
            assert all(abs(got[k] - expected[k]) < 1e-12 for k in got)
            assert fixed.exact[p] == (len(got) == 1)
    # the food density of the paper world: 100 items over 225 free cells
    assert prior["S2"]["food"] == pytest.approx(100 / 225)
    assert prior["S2"]["empty"] == pytest.approx((1 - 100 / 225) / 2)


def test_the_prior_is_uniform_without_stated_food():
    dynamics = agent_dynamics(INTERP, "typeB")
    assert food_prior(dynamics, replace(WORLD, food=0)) is None
    fixed = sign_model(dynamics)
    s = dynamics.state_index("@,0,0,0,0")
    p = s * 5 + 2  # up: S2, S3, S5 come into view
    assert fixed.ptr[p + 1] - fixed.ptr[p] == 27
    assert np.allclose(fixed.prob[fixed.ptr[p]:fixed.ptr[p + 1]], 1 / 27)


def test_the_learned_part_keeps_counts_and_overflow():
    from semiotics.learning.planning import py_learn

    model = world_model(1, 0, "experience", None, 1, 4)
    for k in range(CAPACITY + 3):
        py_learn(model, 0, 2, k, k % 2)
    py_learn(model, 0, 2, 0, 0)
    assert int(model.learned.total[0, 2]) == CAPACITY + 1
    assert int(model.learned.overflow[0]) == 3
    assert int(model.learned.counts[0, 2, 0]) == 2


def test_a_translated_model_carries_the_source_outcomes():
    mapping = build_mapping(INTERP, "typeA", "typeB")
    src = agent_dynamics(INTERP, "typeA")
    s = src.state_index("@,F,0,0,0,0,0,0,0")
    s2 = src.state_index("@,0,0,0,0,0,0,0,0")
    fixed = translated_model(np.array([s, s]), np.array([2, 2]), np.array([s2, s]), np.array([1, 0]),
                             np.array([3, 1]), mapping)
    tgt = agent_dynamics(INTERP, "typeB")
    p = tgt.state_index("@,F,0,0,0") * 5 + 2
    assert fixed.reward[p] == pytest.approx(0.75)
    got = dict(zip(fixed.next[fixed.ptr[p]:fixed.ptr[p + 1]].tolist(),
                   fixed.prob[fixed.ptr[p]:fixed.ptr[p + 1]].tolist(), strict=True))
    assert got == {tgt.state_index("@,0,0,0,0"): 0.75, tgt.state_index("@,F,0,0,0"): 0.25}
    assert fixed.ptr[p] == fixed.ptr[p - 1]  # the pair before was never taken: unknown


def test_a_learned_model_too_large_is_refused(monkeypatch):
    monkeypatch.setenv("SEMIOTICS_MAX_TABLE_ENTRIES", "1000")
    with pytest.raises(ConfigurationError, match="learned model"):
        learned_part(10, 1000)


def test_model_from_needs_the_source_transitions():
    observer = build_observer(INTERP, "typeB", WORLD)
    learner = replace(MODEL.learner("greedy"), lookahead=1, model="from", model_source="typeA")
    with pytest.raises(ConfigurationError, match="recorded transitions"):
        learner_model(INTERP, learner, observer)
    with pytest.raises(ConfigurationError, match="fixed part"):
        train(observer, learner, Budget(steps=10), seed=0)


def test_a_team_of_planners_is_refused():
    from semiotics.learning.train import _world_model

    observer = build_observer(INTERP, "typeB", WORLD)
    learner = replace(MODEL.learner("greedy"), dyna=1, model="experience")
    with pytest.raises(ConfigurationError, match="alone"):
        _world_model([observer, observer], [learner, learner], 1, None)


# ---- settings -------------------------------------------------------------------

@pytest.mark.parametrize("text, message", [
    ("plan lookahead 4", "must be in 1..3"),
    ("plan lookahead 0", "must be in 1..3"),
    ("plan dyna 101", "must be in 0..100"),
    ("plan dyna -1", "must be in 0..100"),
    ("plan walk 2", "takes lookahead or dyna"),
    ("plan lookahead", "is written"),
    ("plan lookahead 1 lookahead 2", "twice"),
    ("plan lookahead x", "takes an integer"),
    ("model sins", "must be signs, experience, both or from AGENT"),
    ("model from", "takes 2 values"),
])
def test_bad_plan_settings_are_positioned_errors(text, message):
    with pytest.raises(SemioticsError, match=message) as err:
        load(f"learner g {{ {text} }}\n")
    assert err.value.position is not None and err.value.position.line == 1


def test_plan_settings_parse_and_format():
    from semiotics.model.formatting import _learner

    model = load("sign C { percept cell(0, 0) }\nsign typeA { percept C }\n"
                 "learner g { plan lookahead 2 dyna 5; model both }\nlearner h { model from typeA; plan dyna 3 }")
    g, h = model.learner("g"), model.learner("h")
    assert (g.lookahead, g.dyna, g.model, g.plans) == (2, 5, "both", True)
    assert (h.lookahead, h.dyna, h.model, h.model_source) == (0, 3, "from", "typeA")
    assert _learner(g)[-2:] == ["plan lookahead 2 dyna 5", "model both"]
    plain = load("learner p { policy argmax }").learner("p")
    assert not plain.plans and not any(line.startswith("plan") for line in _learner(plain))


# ---- the Gymnasium policy -----------------------------------------------------------

def test_the_sign_planner_gathers_more_than_random_in_the_gym_env():
    gymnasium = pytest.importorskip("gymnasium")
    import semiotics.worlds.envs.gym  # noqa: F401  (registers the env)

    planner = SignPlanner(str(PAPER), "paper", "typeB", lookahead=1, seed=0)
    totals = {}
    for name in ("planner", "random"):
        env = gymnasium.make("semiotics/Foraging-v0", model=str(PAPER), agent="typeB", max_episode_steps=300)
        env.action_space.seed(0)
        obs, info = env.reset(seed=4)
        total = 0.0
        for _ in range(300):
            action = planner(obs, info.get("action_mask")) if name == "planner" else env.action_space.sample()
            obs, reward, terminated, truncated, info = env.step(action)
            total += reward
        totals[name] = total
        env.close()
    assert totals["planner"] > 2 * totals["random"], totals


def test_the_sign_planner_validates_its_inputs():
    with pytest.raises(ConfigurationError, match="lookahead"):
        SignPlanner(str(PAPER), "paper", "typeB", lookahead=0)
    planner = SignPlanner(str(PAPER), "paper", "typeB")
    with pytest.raises(ConfigurationError, match="observation"):
        planner([0, 5, 0, 0, 0])
    with pytest.raises(ConfigurationError, match="mask"):
        planner([0, 0, 0, 0, 0], np.zeros(5, dtype=np.int8))
    assert planner([0, 2, 2, 2, 2], np.array([0, 0, 0, 1, 0])) == 3


# ---- the measurement and the benchmark run -------------------------------------------

def test_the_planning_report_runs_and_pairs_its_arms(tmp_path, capsys, monkeypatch):
    import json
    import runpy
    import sys

    from tests.conftest import ROOT

    monkeypatch.setattr(sys, "argv", ["planning_report.py", "--runs", "2", "--steps", "2000", "--look2-steps", "1000",
                                      "--cycle-runs", "1", "--cycle-steps", "1000", "--out", str(tmp_path)])
    runpy.run_path(str(ROOT / "examples" / "planning_report.py"), run_name="__main__")
    out = capsys.readouterr().out
    data = json.loads((tmp_path / "planning.json").read_text())
    assert set(data["cases"]) == {"typeB argmax", "typeB softmax", "typeA argmax", "typeA softmax"}
    arms = data["cases"]["typeB argmax"]["arms"]
    assert set(arms) == {"baseline", "transfer", "look1", "look2", "signs_only", "dyna5", "dyna20", "from_typeA"}
    assert arms["look2"]["episodes"] == 1 and arms["look1"]["episodes"] == 2
    # inference alone eats what it sees: far more in episode 1 than the learner, run by run
    assert min(arms["signs_only"]["jumpstart"]["runs"]) > max(arms["baseline"]["jumpstart"]["runs"])
    assert "vs_transfer" in arms["from_typeA"]["total"] and "from_typeA - transfer" in out
    assert (tmp_path / "planning_typeB_argmax.png").is_file()
    assert set(data["back_and_forth"]) == {"greedy", "look1", "look2", "signs_only"}


def test_the_planning_benchmark_runs(capsys, monkeypatch):
    import runpy
    import sys

    from tests.conftest import ROOT

    monkeypatch.setattr(sys, "argv", ["planning.py", "--steps", "2000", "--runs", "1", "--repeat", "1",
                                      "--agents", "typeB", "--profile"])
    runpy.run_path(str(ROOT / "benchmarks" / "planning.py"), run_name="__main__")
    out = capsys.readouterr().out
    for arm in ("plain", "lookahead 1", "lookahead 2", "dyna 5", "dyna 20"):
        assert f"  {arm} " in out
    assert "load average before" in out and "of plain" in out


def test_an_experiment_with_a_model_from_another_agent_is_refused_before_it_runs(tmp_path):
    from semiotics.learning.experiment import run_experiment
    from tests.conftest import ROOT

    text = (f'include "{ROOT / "examples" / "planning.sign"}"\n'
            "experiment bad { world paper; source typeA with greedy; target typeB with from_typeA; steps 1000; runs 1 }\n")
    model = load(text)
    with pytest.raises(ConfigurationError, match="recorded transitions") as err:
        run_experiment(model, "bad", runs=1, steps=100, episode=100)
    assert err.value.position is not None and err.value.position.line == 25


def test_model_from_an_unknown_agent_is_refused_at_the_learner(tmp_path):
    from semiotics.errors import SemioticsError

    text = PAPER.read_text().replace("learner greedy {", "learner pl { plan lookahead 1; model from typeX }\nlearner greedy {", 1)
    with pytest.raises(SemioticsError, match="unknown agent 'typeX'") as info:
        load(text, name="pl.sign")
    assert str(info.value).startswith("pl.sign:") and "did you mean 'type" in str(info.value)
