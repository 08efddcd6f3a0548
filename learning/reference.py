"""The reference learner: tabular Q-learning / SARSA in plain Python.

Short and meant to be read against PAPER-NOTES.md; the compiled engine
(:mod:`semiotics.learning.engine` around :mod:`semiotics.worlds.kernels`) must
produce the same trajectories from the same random numbers.

    Q(s, a) <- Q(s, a) + alpha * (r + gamma * max_a' Q(s', a') - Q(s, a))    (qlearning)
    Q(s, a) <- Q(s, a) + alpha * (r + gamma * Q(s', a') - Q(s, a))           (sarsa: a' is the next action)

Actions: with probability epsilon a uniform action; otherwise argmax of Q(s, .)
(ties broken uniformly at random) or a softmax draw, P(a) ~ exp(Q(s, a) / T);
all of them, and the max of the backup, among the actions the agent's meaning
permits in the state (every action when it has no can/cannot rules).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from semiotics.model.specs import LearnerSpec
from semiotics.worlds.foraging import ForagingWorld
from semiotics.worlds.observe import Observer

__all__ = ["choose_action", "run_reference", "Trace"]


def choose_action(row: np.ndarray, learner: LearnerSpec, stream, permitted=None) -> int:  # type: ignore[no-untyped-def]
    """Pick an action from one row of Q (the policy of eq. 8 or 9), among the
    ``permitted`` action indexes (default: every action)."""
    actions = list(range(len(row))) if permitted is None else [int(a) for a in permitted]
    if learner.epsilon > 0.0 and stream.random() < learner.epsilon:
        return actions[stream.integer(len(actions))]
    if learner.policy == "argmax":
        best = max(float(row[a]) for a in actions)
        ties = [a for a in actions if float(row[a]) == best]
        if len(ties) == 1:
            return ties[0]
        return ties[stream.integer(len(ties))]
    top = max(float(row[a]) for a in actions)
    weights = [math.exp((float(row[a]) - top) / learner.temperature) for a in actions]
    total = 0.0
    for w in weights:
        total += w
    u = stream.random() * total
    acc = 0.0
    for a, w in zip(actions, weights, strict=True):
        acc += w
        if u < acc:
            return a
    return actions[-1]


@dataclass
class Trace:
    """What one reference run did, step by step."""

    positions: list[int]
    rewards: list[int]
    food: np.ndarray  # food per episode


def run_reference(
    world: ForagingWorld,
    observer: Observer,
    learner: LearnerSpec,
    q: np.ndarray,
    counts: np.ndarray,
    steps: int,
    episode: int,
) -> Trace:
    """Learn for ``steps`` steps in ``world``, updating ``q`` and ``counts`` in place.

    ``q`` and ``counts`` have shape (n_states, n_actions). The world's random
    stream drives both the dynamics and the policy.
    """
    stream = world.stream
    sarsa = learner.update == "sarsa"
    food = np.zeros(-(-steps // episode), dtype=np.int64)
    positions: list[int] = []
    rewards: list[int] = []
    s = observer.index(world.grid, world.agent)
    a = choose_action(q[s], learner, stream, observer.permitted(s)) if sarsa else 0
    for t in range(steps):
        if not sarsa:
            a = choose_action(q[s], learner, stream, observer.permitted(s))
        r = world.step(a)
        s2 = observer.index(world.grid, world.agent) + r * observer.arrival_bonus
        if sarsa:
            a2 = choose_action(q[s2], learner, stream, observer.permitted(s2))
            target = r + learner.gamma * float(q[s2, a2])
        else:
            best = max(float(q[s2, b]) for b in observer.permitted(s2))  # the backup over permitted actions
            target = r + learner.gamma * best
        q[s, a] = q[s, a] + learner.alpha * (target - q[s, a])
        counts[s, a] += 1
        food[t // episode] += r
        positions.append(world.agent)
        rewards.append(r)
        s = s2
        if sarsa:
            a = a2
    return Trace(positions, rewards, food)
