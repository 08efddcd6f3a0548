"""The reference learners: M >= 1 tabular Q-learners / SARSA learners in one world, in plain Python.

Short, and meant to be read; the compiled engine (:mod:`semiotics.learning.engine`
around the world of :mod:`semiotics.worlds.core`) must produce the same trajectories from
the same random numbers. Each agent has its own observer, learner settings,
table and mask; the world's one stream drives the dynamics and every policy
(:func:`~semiotics.learning.policy.choose_action`)::

    Q(s, a) <- Q(s, a) + alpha * (r + gamma * max_a' Q(s', a') - Q(s, a))    (qlearning)
    Q(s, a) <- Q(s, a) + alpha * (r + gamma * Q(s', a') - Q(s, a))           (sarsa: a' is the next action)

the max over the actions the agent's meaning permits in s'. One step, in this
order of draws:

1. each Q-learning agent, in agent order 0..M-1, chooses its action from its
   state (a SARSA agent's action was chosen at the end of the previous step);
2. the world draws the order of the moves and moves the agents
   (:meth:`~semiotics.worlds.foraging.world.World.step`);
3. each agent, in agent order, observes its next state (plus its arrival bonus
   when it arrived on food), a SARSA agent chooses its next action there, and
   updates Q(s, a) and its visit count.

So every agent acts on the observation of the start of the step. With one
agent there is no draw for the order, and this is the classic one-agent loop.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from semiotics.learning.engine import Sharing
from semiotics.learning.models import WorldModel
from semiotics.learning.planning import py_after_step, py_row
from semiotics.learning.policy import choose_action
from semiotics.model.specs import LearnerSpec
from semiotics.worlds.core import Observer, World

__all__ = ["Trace", "TeamTrace", "run_reference", "run_team_reference", "share"]


@dataclass
class Trace:
    """What one reference run did: per agent, its cells and rewards at every
    step (a list each) and its food per episode (a row of ``food``).

    :func:`run_team_reference` gives every agent's (``food`` (M, episodes));
    :func:`run_reference`, of one agent, that agent's own lists and row.
    """

    positions: list
    rewards: list
    food: np.ndarray


#: The name of a team's trace in earlier releases: the same class.
TeamTrace = Trace


def run_team_reference(world: World, observers: Sequence[Observer], learners: Sequence[LearnerSpec],
                       q: Sequence[np.ndarray], counts: Sequence[np.ndarray], steps: int, episode: int,
                       transitions: Sequence[dict[tuple[int, int, int, int], int]] | None = None,
                       model: WorldModel | None = None) -> Trace:
    """Learn for ``steps`` steps, updating each agent's ``q[i]`` and ``counts[i]``
    ((n_states_i, n_actions_i)) in place; with ``transitions`` (a dict per
    agent), also count each agent's (state, action, next state, reward) there.
    ``model``: a planning learner's world model (one agent alone, one run;
    :mod:`semiotics.learning.planning`)."""
    stream = world.stream
    m = len(observers)
    if model is not None and m > 1:
        raise ValueError("a world model plans for an agent alone in its world")
    sarsa = [learner.update == "sarsa" for learner in learners]
    food = np.zeros((m, -(-steps // episode)), dtype=np.int64)
    positions: list[list[int]] = [[] for _ in range(m)]
    rewards: list[list[int]] = [[] for _ in range(m)]
    view = world.view()
    s = [observers[i].index(view, world.agents[i]) for i in range(m)]
    a = [choose_action(q[i][s[i]], learners[i], stream, observers[i].permitted(s[i])) if sarsa[i] else 0
         for i in range(m)]
    for t in range(steps):
        for i in range(m):
            if not sarsa[i]:
                row = py_row(model, q[i], s[i], observers[i].allowed, learners[i].gamma)
                a[i] = choose_action(row, learners[i], stream, observers[i].permitted(s[i]))
        got = world.step(a)
        view = world.view()
        for i in range(m):
            obs, learner = observers[i], learners[i]
            s2 = obs.index(view, world.agents[i]) + got[i] * obs.arrival_bonus
            if sarsa[i]:
                a2 = choose_action(py_row(model, q[i], s2, obs.allowed, learner.gamma), learner, stream,
                                   obs.permitted(s2))
                target = got[i] + learner.gamma * float(q[i][s2, a2])
            else:
                target = got[i] + learner.gamma * max(float(q[i][s2, b]) for b in obs.permitted(s2))
            q[i][s[i], a[i]] = q[i][s[i], a[i]] + learner.alpha * (target - q[i][s[i], a[i]])
            counts[i][s[i], a[i]] += 1
            py_after_step(model, q[i], s[i] * len(obs.actions) + a[i], int(counts[i][s[i], a[i]]), s2, got[i],
                          obs.allowed, learner.alpha, learner.gamma, stream)
            if transitions is not None:
                seen = (s[i], a[i], s2, got[i])
                transitions[i][seen] = transitions[i].get(seen, 0) + 1
            food[i, t // episode] += got[i]
            positions[i].append(world.agents[i])
            rewards[i].append(got[i])
            s[i] = s2
            if sarsa[i]:
                a[i] = a2
    return Trace(positions, rewards, food)


def run_reference(world: World, observer: Observer, learner: LearnerSpec, q: np.ndarray, counts: np.ndarray,
                  steps: int, episode: int, transitions: dict[tuple[int, int, int, int], int] | None = None,
                  model: WorldModel | None = None) -> Trace:
    """:func:`run_team_reference` for a world of one agent (``q`` and ``counts`` (n_states, n_actions)),
    its trace that agent's (the name kept for one agent's callers)."""
    trace = run_team_reference(world, [observer], [learner], [q], [counts], steps, episode,
                               None if transitions is None else [transitions], model)
    return Trace(trace.positions[0], trace.rewards[0], trace.food[0])


def share(q: Sequence[np.ndarray], counts: Sequence[np.ndarray], observers: Sequence[Observer],
          sharing: Sharing) -> list[np.ndarray]:
    """One share point of one run, in plain Python, in the order of sums of
    :func:`semiotics.learning.engine.merge`: each agent's table merged with every
    other's experience (``sharing`` from :func:`~semiotics.learning.train.sharing_arrays`).

    ``q[i]`` and ``counts[i]`` are agent i's table and visits, (n_states_i, n_actions_i).
    """
    pooled: dict[tuple[int, int, int], tuple[float, float]] = {}  # (pair, group, target action) -> sums
    for j, target in enumerate(observers):
        for p in range(int(sharing.first[j]), int(sharing.first[j + 1])):
            i = int(sharing.source[p])
            mask = observers[i].allowed
            for g in range(int(sharing.n_groups[p])):
                lo, hi = int(sharing.ptr[sharing.ptr_base[p] + g]), int(sharing.ptr[sharing.ptr_base[p] + g + 1])
                for a in range(len(target.actions)):
                    at = int(sharing.act_base[p]) + a
                    summed = total = 0.0
                    for ss in sharing.states[lo:hi].tolist():
                        for b in sharing.actions[sharing.act_ptr[at]:sharing.act_ptr[at + 1]].tolist():
                            w = float(counts[i][ss, b])
                            if w == 0.0 or (mask is not None and not mask[ss, b]):
                                continue
                            summed += w * float(q[i][ss, b])
                            total += w
                    pooled[(p, g, a)] = (summed, total)
    merged = []
    for j, target in enumerate(observers):
        out = q[j].copy()
        for s in range(target.n_states):
            for a in range(len(target.actions)):
                own = float(counts[j][s, a])
                summed, total = own * float(q[j][s, a]), own
                for p in range(int(sharing.first[j]), int(sharing.first[j + 1])):
                    more, weight = pooled[(p, int(sharing.group[sharing.group_base[p] + s]), a)]
                    summed += more
                    total += weight
                if total > 0.0 and (target.allowed is None or target.allowed[s, a]):
                    out[s, a] = summed / total
        merged.append(out)
    return merged
