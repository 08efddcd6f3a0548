"""A Q-learner written against the Gymnasium API reproduces the engine's tables bit for bit.

The learner is plain Python and draws its random numbers from the env's own
counter-based stream, before each ``step``: epsilon draw, random action or
tie-break (or softmax) draw, then the step's respawn draws; the engine draws
from one stream per run in that order. The env's stream starts where the
engine's run starts it (``reset(options={"stream_seed": ...})``), so the world,
every draw, and so the table agree exactly.
"""

import dataclasses
import math

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")

from semiotics import load  # noqa: E402
from semiotics.learning.train import Budget, initial_tables, prepare_runs, train  # noqa: E402
from semiotics.worlds.env import ENV_ID  # noqa: E402
from semiotics.worlds.rng import run_seeds  # noqa: E402
from tests.conftest import PAPER, ROOT  # noqa: E402

KING = ROOT / "examples" / "king.sign"


def choose(row, learner, stream, n):
    """Epsilon-greedy argmax (ties broken at random) or softmax, as eq. 8 and 9."""
    if learner.epsilon > 0.0 and stream.random() < learner.epsilon:
        return stream.integer(n)
    values = [float(v) for v in row]
    if learner.policy == "argmax":
        best = max(values)
        ties = [a for a in range(n) if values[a] == best]
        return ties[0] if len(ties) == 1 else ties[stream.integer(len(ties))]
    top = max(values)
    weights = [math.exp((v - top) / learner.temperature) for v in values]
    total = 0.0
    for w in weights:  # in order, as the engine adds them (sum() may compensate)
        total += w
    u, acc = stream.random() * total, 0.0
    for a, w in enumerate(weights):
        acc += w
        if u < acc:
            return a
    return n - 1


def learn(env, learner, q, steps, stream_seed):
    """Tabular Q-learning (or SARSA) through reset/step only; returns counts and food."""
    n = env.action_space.n
    counts = np.zeros(q.shape, dtype=np.int64)
    obs, info = env.reset(options={"stream_seed": stream_seed})
    stream = env.unwrapped.stream
    s = info["state"]
    assert s == int(np.ravel_multi_index(tuple(obs), env.observation_space.nvec))
    sarsa = learner.update == "sarsa"
    a = choose(q[s], learner, stream, n) if sarsa else 0
    food = 0
    for _ in range(steps):
        if not sarsa:
            a = choose(q[s], learner, stream, n)
        obs, reward, terminated, truncated, info = env.step(a)
        assert not terminated  # the task is continuing; truncation still bootstraps
        s2 = info["state"]
        if sarsa:
            a2 = choose(q[s2], learner, stream, n)
            value = float(q[s2, a2])
        else:
            value = max(float(v) for v in q[s2])
        q[s, a] = q[s, a] + learner.alpha * ((reward + learner.gamma * value) - q[s, a])
        counts[s, a] += 1
        food += int(reward)
        s = s2
        if sarsa:
            a = a2
    return counts, food


@pytest.mark.parametrize("path, world, agent, learner_name, update", [
    (PAPER, "paper", "typeB", "greedy", "qlearning"),
    (PAPER, "paper", "typeA", "greedy", "qlearning"),
    (PAPER, "paper", "xy", "greedy", "qlearning"),
    (PAPER, "paper", "typeB", "boltz", "qlearning"),
    (PAPER, "paper", "typeA", "greedy", "sarsa"),
    (KING, "field", "king", "greedy", "qlearning"),  # nine king moves
    (KING, "field", "rook4", "greedy", "qlearning"),  # four moves, no stay
])
def test_gymnasium_q_learner_reproduces_the_engine_bit_for_bit(path, world, agent, learner_name, update):
    steps, seed = 3000, 8
    model = load(path)
    learner = dataclasses.replace(model.learner(learner_name), update=update)
    env = gymnasium.make(ENV_ID, model=model, world=world, agent=agent, max_episode_steps=steps)
    observer = env.unwrapped.observer
    engine = train(observer, learner, Budget(steps, 1, steps), seed=seed)

    seeds = run_seeds(seed, 1)
    n_actions = env.action_space.n
    assert n_actions == len(observer.actions) == engine.q.shape[-1]
    q = initial_tables(learner, observer.n_states, n_actions, seeds)[0]
    start = int(seeds[0].generate_state(1, np.uint64)[0])  # the run's stream seed
    env.reset(options={"stream_seed": start})
    setup = prepare_runs(observer, learner, seeds)
    assert np.array_equal(env.unwrapped.world.grid, setup.worlds[0].grid)  # the same world, from the same draws
    assert env.unwrapped.stream.state == setup.states[0]

    counts, food = learn(env, learner, q, steps, start)
    assert food == int(engine.food.sum()) > 0
    assert np.array_equal(counts, engine.counts.reshape(counts.shape))
    assert np.array_equal(q, engine.q.reshape(q.shape))  # bit for bit
