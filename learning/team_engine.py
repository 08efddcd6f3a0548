"""The compiled learners' loop of a team: M learners of possibly different signs in one world.

The numba twin of :mod:`semiotics.learning.team_reference` (same draws, same
order; the tests hold them bit for bit equal) around the team step of
:mod:`semiotics.worlds.team_kernels`. Agents differ in sensors, table sizes,
actions, masks and learner settings, so their tables are packed side by side
in one flat row per run: agent i's entry (s, a) is ``q[r, base[i] + s *
n_actions[i] + a]`` (:class:`TeamTables`), and its settings are row i of
small arrays (:class:`TeamPolicy`, :class:`TeamActing`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from numba import njit

from semiotics.model.specs import LearnerSpec
from semiotics.worlds.kernels import draw
from semiotics.worlds.observe import Observer
from semiotics.worlds.team_kernels import TeamSensing, TeamWorlds, observe_agent, team_step

__all__ = ["TeamPolicy", "TeamActing", "TeamTables", "TeamCarry", "TeamTraces", "team_policy", "team_acting",
           "table_bases", "team_begin", "team_advance", "POLICY_ARGMAX", "POLICY_SOFTMAX"]

POLICY_ARGMAX = 0
POLICY_SOFTMAX = 1


class TeamPolicy(NamedTuple):
    """Each agent's learner settings, (M,) each."""

    kind: np.ndarray
    epsilon: np.ndarray
    temperature: np.ndarray
    alpha: np.ndarray
    gamma: np.ndarray
    sarsa: np.ndarray


class TeamActing(NamedTuple):
    """Each agent's actions: flat moves (M, A) (first ``n_actions[i]`` valid);
    its mask, flat: ``allowed[mask_base[i] + s * n_actions[i] + a]`` and
    ``n_allowed[count_base[i] + s]``, read only where ``masked[i]``."""

    moves: np.ndarray
    n_actions: np.ndarray
    allowed: np.ndarray
    mask_base: np.ndarray
    n_allowed: np.ndarray
    count_base: np.ndarray
    masked: np.ndarray


class TeamTables(NamedTuple):
    """Every agent's Q and visit counts, packed: (R, total), agent i from ``base[i]``."""

    q: np.ndarray
    counts: np.ndarray
    base: np.ndarray


class TeamCarry(NamedTuple):
    """Each run's agents' state indexes and (for SARSA) next actions, (R, M)."""

    states: np.ndarray
    actions: np.ndarray


class TeamTraces(NamedTuple):
    """Food per episode (R, M, episodes); cells and rewards per step (R, M, steps), or (R, M, 0)."""

    food: np.ndarray
    positions: np.ndarray
    rewards: np.ndarray


def team_policy(learners: Sequence[LearnerSpec]) -> TeamPolicy:
    """The learners' settings as the loop reads them."""
    return TeamPolicy(
        np.array([POLICY_ARGMAX if x.policy == "argmax" else POLICY_SOFTMAX for x in learners], dtype=np.int64),
        np.array([x.epsilon for x in learners], dtype=np.float64),
        np.array([x.temperature for x in learners], dtype=np.float64),
        np.array([x.alpha for x in learners], dtype=np.float64),
        np.array([x.gamma for x in learners], dtype=np.float64),
        np.array([x.update == "sarsa" for x in learners], dtype=np.bool_))


def team_acting(observers: Sequence[Observer]) -> TeamActing:
    """The observers' actions and masks, packed."""
    m = len(observers)
    width = max(len(o.actions) for o in observers)
    moves = np.zeros((m, width), dtype=np.int64)
    masks: list[np.ndarray] = []
    counts: list[np.ndarray] = []
    mask_base, count_base = np.zeros(m, dtype=np.int64), np.zeros(m, dtype=np.int64)
    at_mask = at_count = 0
    for i, o in enumerate(observers):
        flat = o.flat_moves()
        moves[i, :len(flat)] = flat
        mask_base[i], count_base[i] = at_mask, at_count
        if o.allowed is not None:
            allowed = np.ascontiguousarray(o.allowed, dtype=np.bool_)
            masks.append(allowed.ravel())
            counts.append(allowed.sum(axis=1).astype(np.int64))
            at_mask += allowed.size
            at_count += allowed.shape[0]
    allowed = np.concatenate(masks) if masks else np.ones(1, dtype=np.bool_)
    n_allowed = np.concatenate(counts) if counts else np.ones(1, dtype=np.int64)
    return TeamActing(moves, np.array([len(o.actions) for o in observers], dtype=np.int64), allowed, mask_base,
                      n_allowed, count_base, np.array([o.allowed is not None for o in observers], dtype=np.bool_))


def table_bases(observers: Sequence[Observer]) -> tuple[np.ndarray, int]:
    """Where each agent's table starts in a packed row, and the row's length."""
    sizes = [o.n_states * len(o.actions) for o in observers]
    return np.array([sum(sizes[:i]) for i in range(len(sizes))], dtype=np.int64), sum(sizes)


@njit(cache=True, _nrt=False)  # type: ignore[call-overload]
def _allowed(acting: TeamActing, i: int, s: int, a: int) -> bool:
    return not acting.masked[i] or acting.allowed[acting.mask_base[i] + s * acting.n_actions[i] + a]


@njit(cache=True, _nrt=False)  # type: ignore[call-overload]
def _choose(q: np.ndarray, r: int, row: int, i: int, s: int, policy: TeamPolicy, acting: TeamActing,
            streams: np.ndarray, weights: np.ndarray) -> int:
    """Agent i's action in state s (row ``row`` of its packed table), as
    :func:`~semiotics.learning.reference.choose_action` among its permitted actions."""
    n = acting.n_actions[i]
    masked = acting.masked[i]
    if policy.epsilon[i] > 0.0:
        if draw(streams, r) < policy.epsilon[i]:
            if not masked:
                return int(draw(streams, r) * n)
            k = int(draw(streams, r) * acting.n_allowed[acting.count_base[i] + s])
            for a in range(n):
                if _allowed(acting, i, s, a):
                    if k == 0:
                        return a
                    k -= 1
            return n - 1
    if policy.kind[i] == POLICY_ARGMAX:
        best = -math.inf
        arg = -1
        ties = 0
        for a in range(n):
            if not _allowed(acting, i, s, a):
                continue
            v = q[r, row + a]
            if arg < 0 or v > best:
                best = v
                arg = a
                ties = 1
            elif v == best:
                ties += 1
        if ties == 1:
            return arg
        k = int(draw(streams, r) * ties)
        for a in range(n):
            if _allowed(acting, i, s, a) and q[r, row + a] == best:
                if k == 0:
                    return a
                k -= 1
        return n - 1
    top = -math.inf
    for a in range(n):
        if _allowed(acting, i, s, a) and q[r, row + a] > top:
            top = q[r, row + a]
    total = 0.0
    for a in range(n):
        weights[a] = math.exp((q[r, row + a] - top) / policy.temperature[i]) if _allowed(acting, i, s, a) else 0.0
        total += weights[a]
    u = draw(streams, r) * total
    acc = 0.0
    last = n - 1
    for a in range(n):
        if _allowed(acting, i, s, a):
            acc += weights[a]
            last = a
            if u < acc:
                return a
    return last


@njit(cache=True, _nrt=False)  # type: ignore[call-overload]
def _best(q: np.ndarray, r: int, row: int, i: int, s: int, acting: TeamActing) -> float:
    value = -math.inf
    for b in range(acting.n_actions[i]):
        if _allowed(acting, i, s, b) and q[r, row + b] > value:
            value = q[r, row + b]
    return value


@njit(cache=True)
def team_begin(tables: TeamTables, worlds: TeamWorlds, sensing: TeamSensing, policy: TeamPolicy,
               acting: TeamActing, carry: TeamCarry) -> None:
    """Observe each agent's first state (and, for SARSA, choose its first action), run by run."""
    weights = np.empty(acting.moves.shape[1])
    m = acting.n_actions.shape[0]
    for r in range(tables.q.shape[0]):
        for i in range(m):
            s = observe_agent(worlds.grids[r], worlds.agents[r, i], sensing, i)
            carry.states[r, i] = s
            row = tables.base[i] + s * acting.n_actions[i]
            carry.actions[r, i] = _choose(tables.q, r, row, i, s, policy, acting, worlds.streams,
                                          weights) if policy.sarsa[i] else 0


@njit(cache=True)
def team_advance(tables: TeamTables, worlds: TeamWorlds, sensing: TeamSensing, acting: TeamActing,
                 policy: TeamPolicy, carry: TeamCarry, first: int, last: int, episode: int,
                 traces: TeamTraces) -> None:
    """Run steps ``first`` .. ``last - 1`` of every run, in place (call :func:`team_begin` once before)."""
    q, counts, base = tables.q, tables.counts, tables.base
    m = acting.n_actions.shape[0]
    record = traces.positions.shape[2] > 0
    weights = np.empty(acting.moves.shape[1])
    moves = np.empty(m, dtype=np.int64)
    order = np.empty(m, dtype=np.int64)
    rewards = np.empty(m, dtype=np.int64)
    streams = worlds.streams
    n_actions = acting.n_actions
    for r in range(q.shape[0]):
        grid, free, n_free = worlds.grids[r], worlds.free[r], worlds.n_free[r]
        agents = worlds.agents[r]
        states, actions = carry.states[r], carry.actions[r]
        for t in range(first, last):
            for i in range(m):
                if not policy.sarsa[i]:
                    s = states[i]
                    actions[i] = _choose(q, r, base[i] + s * n_actions[i], i, s, policy, acting, streams, weights)
                moves[i] = acting.moves[i, actions[i]]
            team_step(grid, free, n_free, agents, moves, order, rewards, streams, r)
            for i in range(m):
                s, a, reward = states[i], actions[i], rewards[i]
                s2 = observe_agent(grid, agents[i], sensing, i) + reward * sensing.arrival[i]
                row2 = base[i] + s2 * n_actions[i]
                if policy.sarsa[i]:
                    a2 = _choose(q, r, row2, i, s2, policy, acting, streams, weights)
                    value = q[r, row2 + a2]
                else:
                    a2 = 0
                    value = _best(q, r, row2, i, s2, acting)
                k = base[i] + s * n_actions[i] + a
                q[r, k] += policy.alpha[i] * ((reward + policy.gamma[i] * value) - q[r, k])
                counts[r, k] += 1
                traces.food[r, i, t // episode] += reward
                if record:
                    traces.positions[r, i, t] = agents[i]
                    traces.rewards[r, i, t] = reward
                states[i] = s2
                if policy.sarsa[i]:
                    actions[i] = a2
