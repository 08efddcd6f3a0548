"""Each dynamics rule's precision on experience (``rule_records``, ``semiotics experience ... confirm``):
attributed in bulk, agreeing with the proofs, and with one agent missing only where food re-appeared."""

import numpy as np
import pytest

from semiotics import load
from semiotics.learning.train import Budget, train
from semiotics.learning.transition_files import save_transitions
from semiotics.logic.inference import evaluate
from semiotics.network.dynamics import agent_dynamics, rule_records
from semiotics.worlds.sensing import build_observer
from tests.conftest import PAPER, ROOT

DYNAMICS = ROOT / "examples" / "dynamics.sign"


def experience(path, agent, world, steps=20000, seed=3):
    model = load(path)
    interpretation = evaluate(model)
    observer = build_observer(interpretation, agent, model.world(world))
    learner = model.learner(model.learners[0].name) if model.learners else None
    if learner is None:
        from semiotics.model.specs import LearnerSpec

        learner = LearnerSpec("greedy")
    run = train(observer, learner, Budget(steps=steps), seed=seed, record_transitions=True)
    return interpretation, agent_dynamics(interpretation, agent, model.world(world)), run.transitions


def records_of(dynamics, t):
    return rule_records(dynamics, t.state, t.action, t.next, t.reward, t.count)


@pytest.mark.parametrize("agent", ["typeA", "typeB", "xy"])
def test_one_agents_rules_miss_only_in_steps_that_paid(agent):
    _, dynamics, t = experience(PAPER, agent, "paper")
    records = records_of(dynamics, t)
    fired = [r for r in records if r.steps]
    assert fired and all(r.framework for r in records)
    for r in fired:
        # The world draws only after a reward (re-created food): every other step agrees exactly.
        assert r.steps - r.agreed == r.missed_on_food, r
        assert 0 <= r.right <= r.readings and r.agreed <= r.steps <= t.steps
    # A sensing agent's signs know the reward of every step (one reward rule fires in each, never wrong);
    # the problem-space agent sees no food: only staying has a known reward, and its position is never missed.
    rewards = [r for r in records if r.rule.head.predicate == "reward"]
    assert all(r.agreed == r.steps for r in rewards)
    if agent == "xy":
        stays = int(t.count[t.action == dynamics.action_index("stay")].sum())
        assert sum(r.steps for r in rewards) == stays
        assert all(r.agreed == r.steps for r in fired) and max(r.steps for r in fired) == t.steps
    else:
        assert sum(r.steps for r in rewards) == t.steps


def test_the_counts_cover_the_aggregate_predictions():
    """Every reading the model predicts is derived by some rule (a reading two rules derive counts for both):
    the rules' readings, right ones and wrong ones, are at least the aggregate's."""
    _, dynamics, t = experience(PAPER, "typeB", "paper", steps=5000)
    records = records_of(dynamics, t)
    predicted = dynamics.next[t.state, t.action]  # (rows, sensors)
    rewarded = dynamics.reward[t.state, t.action]
    after = t.readings(t.next)
    weight = t.count[:, None]
    known = int((weight * (predicted >= 0)).sum()) + int(t.count[~np.isnan(rewarded)].sum())
    right = int((weight * ((predicted >= 0) & (predicted == after))).sum()) + int(t.count[rewarded == t.reward].sum())
    assert known > 0 and right > 0
    assert sum(r.readings for r in records) >= known and sum(r.right for r in records) >= right
    assert sum(r.readings - r.right for r in records) >= known - right


def test_each_firing_agrees_with_the_proof_of_one_pair():
    _, dynamics, t = experience(PAPER, "typeB", "paper", steps=3000)
    rng = np.random.default_rng(0)
    for row in rng.choice(len(t.count), size=8, replace=False):
        s, a = int(t.state[row]), int(t.action[row])
        one = [np.array([int(x[row])]) for x in (t.state, t.action, t.next, t.reward)] + [np.array([1])]
        fired = {r.where for r in rule_records(dynamics, *one) if r.steps}
        readings, reward = dynamics.predict(s, a)
        for axis, value in zip(dynamics.axes, readings, strict=True):
            if value is not None:
                proof = dynamics.explain(s, a, f"next({axis.sensor}, {value})")
                assert str(proof.rule.head.position or proof.rule.position) in fired
        if reward is not None:
            proof = dynamics.explain(s, a, f"reward({int(reward)})")
            assert str(proof.rule.head.position or proof.rule.position) in fired


def test_a_rule_of_the_file_is_counted_as_the_files():
    _, dynamics, t = experience(DYNAMICS, "forager", "walled", steps=20000)
    own = [r for r in records_of(dynamics, t) if not r.framework]
    assert len(own) == 2 and all(r.where.startswith(str(DYNAMICS)) or "dynamics.sign" in r.where for r in own)
    assert sum(r.steps for r in own) > 0
    # Walls run straight: the rule never misses (only the border is wall).
    assert all(r.agreed == r.steps for r in own)


def test_confirm_prints_every_rule_with_its_counts(tmp_path, capsys):
    from semiotics.cli.main import main

    _, dynamics, t = experience(PAPER, "typeB", "paper", steps=4000)
    path = tmp_path / "typeB.transitions.npz"
    save_transitions(path, t)
    assert main(["experience", str(PAPER), "--agent", "typeB", "--transitions", str(path), "confirm"]) == 0
    text = capsys.readouterr().out
    records = records_of(dynamics, t)
    for r in records:
        line = next(x for x in text.splitlines() if x.startswith(r.where + " "))
        assert f" {r.steps} " in line and f" {r.right}/{r.readings} " in line
    assert "on the 4000 steps of" in text
    out = tmp_path / "confirm.txt"
    assert main(["experience", str(PAPER), "--agent", "typeB", "--transitions", str(path), "confirm", "--team",
                 "-o", str(out)]) == 0
    assert "with teammates" in out.read_text()
    assert main(["experience", str(PAPER), "--agent", "typeB", "--transitions", str(path), "confirm",
                 "--sign", "x"]) == 2
    assert main(["experience", str(PAPER), "--agent", "typeB", "--table", str(path), "confirm"]) == 2
    assert main(["experience", str(PAPER), "--agent", "typeB", "--transitions", str(path), "facts", "--team"]) == 2
    err = capsys.readouterr().err
    assert err.count("error:") == 3 and "Traceback" not in err
