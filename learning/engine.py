"""The compiled learners' loop: policy and Q update around the world's step.

One call advances R independent runs, each with its own world, table and
counter-based random stream, in the same order of draws as the reference
(:mod:`semiotics.learning.reference`). The world's step, observation and
stream are the kernels of :mod:`semiotics.worlds.kernels`; this module adds
only what a learner does: choose an action (epsilon-greedy argmax or softmax),
and update Q (max backup or SARSA).

The runs are interleaved step by step (for each step, every run), so the
processor overlaps their independent chains of dependent loads; each run
still draws its own numbers in its own order, so results do not depend on
the interleaving, the chunking of steps (:func:`advance` is called for one
chunk of steps at a time) or the number of runs in a batch. The loop is
compiled by numba with an on-disk cache (``cache=True``).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from semiotics.worlds.kernels import Sensing, Worlds, draw, observe, step

__all__ = ["Policy", "Acting", "Tables", "Carry", "Traces", "begin", "advance", "POLICY_ARGMAX", "POLICY_SOFTMAX"]

POLICY_ARGMAX = 0
POLICY_SOFTMAX = 1


class Policy(NamedTuple):
    """A learner's settings, as the loop reads them."""

    kind: int  # POLICY_ARGMAX or POLICY_SOFTMAX
    epsilon: float
    temperature: float
    alpha: float
    gamma: float
    sarsa: bool


class Acting(NamedTuple):
    """What the agent can do: each action's flat grid offset (A,), and the
    permitted actions of each state (S, A) with their count (S,) when
    ``masked`` (the agent's meaning; :mod:`semiotics.network.meaning`)."""

    moves: np.ndarray
    allowed: np.ndarray
    n_allowed: np.ndarray
    masked: bool


class Tables(NamedTuple):
    """Q and visit counts of R runs, (R, n_states, n_actions), updated in place."""

    q: np.ndarray
    counts: np.ndarray


class Carry(NamedTuple):
    """What one chunk of steps hands to the next: each run's state index and
    (for SARSA) its next action, (R,) each."""

    states: np.ndarray
    actions: np.ndarray


class Traces(NamedTuple):
    """Outputs: food per episode (R, n_episodes); positions and rewards per
    step (R, steps), or (R, 0) not to record them."""

    food: np.ndarray
    positions: np.ndarray
    rewards: np.ndarray


@njit(cache=True, _nrt=False)  # type: ignore[call-overload]
def _choose(q: np.ndarray, r: int, s: int, kind: int, epsilon: float, temperature: float,
            streams: np.ndarray, weights: np.ndarray) -> int:
    n = q.shape[2]
    if epsilon > 0.0:
        if draw(streams, r) < epsilon:
            return int(draw(streams, r) * n)
    if kind == POLICY_ARGMAX:
        best = q[r, s, 0]
        arg = 0
        ties = 1
        for a in range(1, n):
            v = q[r, s, a]
            if v > best:
                best = v
                arg = a
                ties = 1
            elif v == best:
                ties += 1
        if ties == 1:
            return arg
        k = int(draw(streams, r) * ties)
        for a in range(n):
            if q[r, s, a] == best:
                if k == 0:
                    return a
                k -= 1
        return n - 1
    if n == 5:  # the paper's actions: a constant count lets the compiler unroll the loops
        return _softmax(q, r, s, 5, temperature, streams, weights)
    return _softmax(q, r, s, n, temperature, streams, weights)


@njit(cache=True, _nrt=False, forceinline=True)  # type: ignore[call-overload]
def _softmax(q: np.ndarray, r: int, s: int, n: int, temperature: float, streams: np.ndarray,
             weights: np.ndarray) -> int:
    top = q[r, s, 0]
    for a in range(1, n):
        if q[r, s, a] > top:
            top = q[r, s, a]
    for a in range(n):
        weights[a] = math.exp((q[r, s, a] - top) / temperature)
    total = 0.0
    for a in range(n):
        total += weights[a]
    u = draw(streams, r) * total
    acc = 0.0
    for a in range(n):
        acc += weights[a]
        if u < acc:
            return a
    return n - 1


@njit(cache=True, _nrt=False)  # type: ignore[call-overload]
def _choose_masked(q: np.ndarray, r: int, s: int, kind: int, epsilon: float, temperature: float,
                   streams: np.ndarray, weights: np.ndarray, allowed: np.ndarray, n_allowed: np.ndarray) -> int:
    """:func:`_choose` among the permitted actions of state ``s`` only. With
    every action permitted it draws the same numbers and picks the same action."""
    n = q.shape[2]
    if epsilon > 0.0:
        if draw(streams, r) < epsilon:
            k = int(draw(streams, r) * n_allowed[s])
            for a in range(n):
                if allowed[s, a]:
                    if k == 0:
                        return a
                    k -= 1
            return n - 1
    if kind == POLICY_ARGMAX:
        best = -math.inf
        arg = -1
        ties = 0
        for a in range(n):
            if not allowed[s, a]:
                continue
            v = q[r, s, a]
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
            if allowed[s, a] and q[r, s, a] == best:
                if k == 0:
                    return a
                k -= 1
        return n - 1
    top = -math.inf
    for a in range(n):
        if allowed[s, a] and q[r, s, a] > top:
            top = q[r, s, a]
    for a in range(n):
        weights[a] = math.exp((q[r, s, a] - top) / temperature) if allowed[s, a] else 0.0
    total = 0.0
    for a in range(n):
        total += weights[a]
    u = draw(streams, r) * total
    acc = 0.0
    last = n - 1
    for a in range(n):
        if allowed[s, a]:
            acc += weights[a]
            last = a
            if u < acc:
                return a
    return last


@njit(cache=True, _nrt=False)  # type: ignore[call-overload]
def _pick(q: np.ndarray, r: int, s: int, policy: Policy, acting: Acting, streams: np.ndarray,
          weights: np.ndarray) -> int:
    if acting.masked:
        return _choose_masked(q, r, s, policy.kind, policy.epsilon, policy.temperature, streams, weights,
                              acting.allowed, acting.n_allowed)
    return _choose(q, r, s, policy.kind, policy.epsilon, policy.temperature, streams, weights)


@njit(cache=True, _nrt=False)  # type: ignore[call-overload]
def _best(q: np.ndarray, r: int, s: int, acting: Acting) -> float:
    """max over the permitted actions of Q(s, .): the Q-learning backup."""
    n = q.shape[2]
    if not acting.masked:
        value = q[r, s, 0]
        for b in range(1, n):
            if q[r, s, b] > value:
                value = q[r, s, b]
        return value
    value = -math.inf
    for b in range(n):
        if acting.allowed[s, b] and q[r, s, b] > value:
            value = q[r, s, b]
    return value


@njit(cache=True)
def begin(tables: Tables, worlds: Worlds, sensing: Sensing, policy: Policy, acting: Acting, carry: Carry) -> None:
    """Observe each run's first state (and, for SARSA, choose its first action)."""
    weights = np.empty(tables.q.shape[2])
    for r in range(tables.q.shape[0]):
        s = observe(worlds.grids[r], worlds.agents[r], sensing)
        carry.states[r] = s
        carry.actions[r] = _pick(tables.q, r, s, policy, acting, worlds.streams, weights) if policy.sarsa else 0


@njit(cache=True)
def advance(tables: Tables, worlds: Worlds, sensing: Sensing, acting: Acting, policy: Policy,
            carry: Carry, first: int, last: int, episode: int, traces: Traces) -> None:
    """Run steps ``first`` .. ``last - 1`` of every run, in place.

    Call :func:`begin` once before the first chunk.
    """
    q, counts = tables.q, tables.counts
    runs, n = q.shape[0], q.shape[2]
    record = traces.positions.shape[1] > 0
    weights = np.empty(n)  # softmax scratch, allocated once
    streams = worlds.streams
    sarsa, alpha, gamma = policy.sarsa, policy.alpha, policy.gamma
    moves = acting.moves
    arrival = sensing.arrival
    for r in range(runs):
        grid, free, n_free = worlds.grids[r], worlds.free[r], worlds.n_free[r]
        agent = worlds.agents[r]
        s = carry.states[r]
        a = carry.actions[r]
        food = traces.food[r]
        for t in range(first, last):
            if not sarsa:
                a = _pick(q, r, s, policy, acting, streams, weights)
            agent, reward = step(grid, free, n_free, agent, moves[a], streams, r)
            s2 = observe(grid, agent, sensing) + reward * arrival
            if sarsa:
                a2 = _pick(q, r, s2, policy, acting, streams, weights)
                value = q[r, s2, a2]
            else:
                a2 = 0
                value = _best(q, r, s2, acting)
            q[r, s, a] += alpha * ((reward + gamma * value) - q[r, s, a])
            counts[r, s, a] += 1
            food[t // episode] += reward
            if record:
                traces.positions[r, t] = agent
                traces.rewards[r, t] = reward
            s = s2
            if sarsa:
                a = a2
        worlds.agents[r] = agent
        carry.states[r] = s
        carry.actions[r] = a
