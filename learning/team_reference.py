"""The reference learners of a team: M tabular learners in one world, in plain Python.

Read it against :mod:`semiotics.learning.reference` (one agent): the same
policy (:func:`~semiotics.learning.reference.choose_action`) and update, for
M agents each with its own observer, learner settings, table and mask, in one
:class:`~semiotics.worlds.team.TeamWorld` whose one stream drives the
dynamics and every policy. One step, in this order of draws:

1. each Q-learning agent, in agent order 0..M-1, chooses its action from its
   state (a SARSA agent's action was chosen at the end of the previous step);
2. the world draws the order of the moves and moves the agents
   (:meth:`~semiotics.worlds.team.TeamWorld.step`);
3. each agent, in agent order, observes its next state (plus its arrival bonus
   when it arrived on food), a SARSA agent chooses its next action there, and
   updates Q(s, a) and its visit count.

So every agent acts on the observation of the start of the step; with one
agent this is :func:`~semiotics.learning.reference.run_reference` exactly.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from semiotics.learning.reference import choose_action
from semiotics.model.specs import LearnerSpec
from semiotics.worlds.observe import Observer
from semiotics.worlds.team import TeamWorld

__all__ = ["TeamTrace", "run_team_reference"]


@dataclass
class TeamTrace:
    """What one reference run of a team did: per agent, cells and rewards per step, food per episode."""

    positions: list[list[int]]
    rewards: list[list[int]]
    food: np.ndarray  # (M, episodes)


def run_team_reference(world: TeamWorld, observers: Sequence[Observer], learners: Sequence[LearnerSpec],
                       q: Sequence[np.ndarray], counts: Sequence[np.ndarray], steps: int, episode: int) -> TeamTrace:
    """Learn for ``steps`` steps, updating each agent's ``q[i]`` and ``counts[i]``
    ((n_states_i, n_actions_i)) in place."""
    stream = world.stream
    m = len(observers)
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
                a[i] = choose_action(q[i][s[i]], learners[i], stream, observers[i].permitted(s[i]))
        got = world.step(a)
        view = world.view()
        for i in range(m):
            obs, learner = observers[i], learners[i]
            s2 = obs.index(view, world.agents[i]) + got[i] * obs.arrival_bonus
            if sarsa[i]:
                a2 = choose_action(q[i][s2], learner, stream, obs.permitted(s2))
                target = got[i] + learner.gamma * float(q[i][s2, a2])
            else:
                target = got[i] + learner.gamma * max(float(q[i][s2, b]) for b in obs.permitted(s2))
            q[i][s[i], a[i]] = q[i][s[i], a[i]] + learner.alpha * (target - q[i][s[i], a[i]])
            counts[i][s[i], a[i]] += 1
            food[i, t // episode] += got[i]
            positions[i].append(world.agents[i])
            rewards[i].append(got[i])
            s[i] = s2
            if sarsa[i]:
                a[i] = a2
    return TeamTrace(positions, rewards, food)
