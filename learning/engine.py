"""The compiled learners' loop: M >= 1 learners, of possibly different signs, in each of R worlds.

One call advances R independent runs, each with its own world, tables and
counter-based random stream, in the same order of draws as the reference
(:mod:`semiotics.learning.reference`; the tests hold them bit for bit equal).
The world's step, observation and stream are the kernels of
:mod:`semiotics.worlds.core`, the action choice that of
:mod:`semiotics.learning.policy`; this module adds the Q update (max backup
or SARSA) and, optionally, the online sharing of experience between the
agents of a run. One agent is a team of one: its loop is this one.

Agents differ in sensors, table sizes, actions, masks and settings, so their
tables are packed side by side in one flat row per run: agent i's entry
(s, a) is ``q[r, base[i] + s * n_actions[i] + a]`` (:class:`Tables`).

Sharing (:class:`Sharing`): after every ``every`` steps but the last, each
agent j's table is merged, count-weighted, with the experience of every other
agent i through the mapping from i to j (see :mod:`semiotics.learning.train`
for the formula). The merge runs inside the loop over index arrays built once
from the mappings: for each ordered pair, the source states each target state
generates and the source actions each target action corresponds to.

Results do not depend on the chunking of steps (:func:`advance` is called for
one chunk at a time) or the number of runs in a batch. The loop is compiled by
numba with an on-disk cache (``cache=True``).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from semiotics.learning.models import WorldModel
from semiotics.learning.planning import after_step, plan_values, refresh_all
from semiotics.learning.policy import Acting, Policy, best, choose
from semiotics.learning.policy import unsigned as _u
from semiotics.worlds.core import Sensing, Worlds, observe, step, step_one

__all__ = ["Tables", "Carry", "Traces", "Sharing", "Record", "no_record", "begin", "advance", "merge", "share",
           "note", "flush", "regrow", "BLOCK"]


class Tables(NamedTuple):
    """Every agent's Q and visit counts, packed: (R, total), agent i from ``base[i]``."""

    q: np.ndarray
    counts: np.ndarray
    base: np.ndarray


class Carry(NamedTuple):
    """What one chunk of steps hands to the next: each run's agents' state
    indexes and (for SARSA) next actions, (R, M)."""

    states: np.ndarray
    actions: np.ndarray


class Traces(NamedTuple):
    """Food per episode (R, M, episodes); cells and rewards per step (R, M, steps), or (R, M, 0)."""

    food: np.ndarray
    positions: np.ndarray
    rewards: np.ndarray


class Sharing(NamedTuple):
    """When and how the agents of a run pool their experience (``every`` = 0: never).

    The ordered pairs p = (target j, source i) are grouped by target: pairs
    ``first[j]`` .. ``first[j + 1] - 1`` have target j, ``source[p]`` is
    pair p's source. The target states that generate the same source states
    (they differ only in sensors the source lacks) form a group: target state
    s of pair p is in group ``group[group_base[p] + s]``, group g generates
    the source states ``states[ptr[ptr_base[p] + g] : ptr[ptr_base[p] + g + 1]]``,
    and target action a corresponds to the source actions
    ``actions[act_ptr[act_base[p] + a] : act_ptr[act_base[p] + a + 1]]``.
    ``sums`` and ``totals`` hold each group's experience per target action,
    pair p's from ``sum_base[p]``. ``n_states[j]`` is agent j's number of states.
    """

    every: int
    steps: int
    first: np.ndarray
    source: np.ndarray
    n_groups: np.ndarray
    group_base: np.ndarray
    group: np.ndarray
    ptr_base: np.ndarray
    ptr: np.ndarray
    states: np.ndarray
    act_base: np.ndarray
    act_ptr: np.ndarray
    actions: np.ndarray
    sum_base: np.ndarray
    sums: np.ndarray
    totals: np.ndarray
    n_states: np.ndarray


class Record(NamedTuple):
    """The transitions each agent of each run saw, counted in open-addressed hash tables.

    A step of agent i from state s by action a to state s2 with reward w (0 or 1)
    is the key ``((s * n_actions[i] + a) * n_states[i] + s2) * 2 + w``; run r's
    agent i counts it in ``slots[r, i]`` (capacity x 2: each slot's key, -1
    when empty, and count; a power-of-two capacity, linear probing) and
    ``used[r, i]`` is its number of distinct keys. Capacity 0: nothing is recorded. The caller keeps every
    table at most three quarters full (:func:`regrow` between chunks of steps), so an
    insert never fails. The loop holds each step's key in a block of :data:`BLOCK` keys and counts a
    full block at once (:func:`flush`), and what is left at the end of its chunk, so the tables are
    complete between chunks.
    """

    slots: np.ndarray
    used: np.ndarray
    n_states: np.ndarray


def no_record(runs: int, m: int) -> Record:
    """The :class:`Record` of a loop that records nothing."""
    return Record(np.zeros((runs, m, 0, 2), dtype=np.int64), np.zeros((runs, m), dtype=np.int64),
                  np.zeros(m, dtype=np.int64))


@njit(cache=True, inline="always")
def _slot(key: int, mask: int) -> int:
    return ((key * -7046029254386353131) >> 29) & mask  # (Fibonacci hashing, the high bits)


@njit(cache=True, _nrt=False, inline="always")  # type: ignore[call-overload]
def note(slots: np.ndarray, key: int) -> int:
    """Count one transition key in one hash table (``slots``: (capacity, 2), key then count,
    side by side so that one cache line holds both); return 1 when the key is new."""
    mask = slots.shape[0] - 1
    at = _slot(key, mask)
    new = 0
    while slots[at, 0] != key:
        if slots[at, 0] == -1:
            slots[at, 0] = key
            new = 1
            break
        at = (at + 1) & mask
    slots[at, 1] += 1
    return new


#: Keys the loop holds before it counts them (:func:`flush`): a block that stays in the first-level cache.
#: Counting a block in a loop of its own, apart from the step's work, costs a fraction of counting each key
#: as it comes (measured in ``benchmarks/transitions.py``).
BLOCK = 1024


@njit(cache=True, _nrt=False)  # type: ignore[call-overload]
def flush(slots: np.ndarray, keys: np.ndarray, n: int) -> int:
    """Count the first ``n`` keys of a block in one hash table (:func:`note`); return how many were new."""
    new = 0
    for x in range(n):
        new += note(slots, keys[x])
    return new


@njit(cache=True, _nrt=False)  # type: ignore[call-overload]
def regrow(old: Record, new: Record) -> None:
    """Insert every counted key of ``old`` into the empty, larger ``new`` (same runs and agents)."""
    for r in range(old.slots.shape[0]):
        for i in range(old.slots.shape[1]):
            slots = new.slots[r, i]
            mask = slots.shape[0] - 1
            for x in range(old.slots.shape[2]):
                key = old.slots[r, i, x, 0]
                if key == -1:
                    continue
                at = _slot(key, mask)
                while slots[at, 0] != -1:
                    at = (at + 1) & mask
                slots[at, 0] = key
                slots[at, 1] = old.slots[r, i, x, 1]
            new.used[r, i] = old.used[r, i]


def no_sharing(m: int) -> Sharing:
    """The :class:`Sharing` of agents that never share."""
    zero = np.zeros(1, dtype=np.int64)
    return Sharing(0, 0, np.zeros(m + 1, dtype=np.int64), zero, zero, zero, zero, zero, zero, zero, zero, zero,
                   zero, zero, np.zeros(1), np.zeros(1), np.zeros(m, dtype=np.int64))


@njit(cache=True, _nrt=False)  # type: ignore[call-overload]
def merge(tables: Tables, acting: Acting, sharing: Sharing, r: int) -> None:
    """One share point of run r: every agent's table merged with the others' experience, in place.

    First each pair's experience is summed per group of target states (every
    table is read before any is changed, so the order of the agents does not
    matter), then each target entry is its own count-weighted entry pooled
    with its groups' sums, pair by pair in order. Within a group the sums run
    over source states, then source actions, in ascending order.
    """
    q, counts, base = tables.q[r], tables.counts[r], tables.base
    sums, totals = sharing.sums, sharing.totals
    allowed, mask_base, masked, n_actions = acting.allowed, acting.mask_base, acting.masked, acting.n_actions
    m = n_actions.shape[0]
    for j in range(m):
        nj = n_actions[j]
        for p in range(sharing.first[j], sharing.first[j + 1]):
            i = sharing.source[p]
            ni = n_actions[i]
            masked_i = masked[i]
            for g in range(sharing.n_groups[p]):
                lo, hi = sharing.ptr[sharing.ptr_base[p] + g], sharing.ptr[sharing.ptr_base[p] + g + 1]
                for a in range(nj):
                    first_b, last_b = sharing.act_ptr[sharing.act_base[p] + a], sharing.act_ptr[sharing.act_base[p] + a + 1]
                    summed = 0.0  # (in registers: the sums of one entry, in the order of the module doc)
                    total = 0.0
                    for x in range(lo, hi):
                        ss = sharing.states[x]
                        source_row = base[i] + ss * ni
                        mask_row = mask_base[i] + ss * ni
                        for y in range(first_b, last_b):
                            b = sharing.actions[y]
                            w = float(counts[source_row + b])
                            if w == 0.0 or (masked_i and not allowed[mask_row + b]):
                                continue
                            summed += w * q[source_row + b]
                            total += w
                    at = sharing.sum_base[p] + g * nj + a
                    sums[at] = summed
                    totals[at] = total
    for j in range(m):
        nj = n_actions[j]
        for s in range(sharing.n_states[j]):
            row = base[j] + s * nj
            for a in range(nj):
                own = float(counts[row + a])
                summed = own * q[row + a]
                total = own
                for p in range(sharing.first[j], sharing.first[j + 1]):
                    at = sharing.sum_base[p] + sharing.group[sharing.group_base[p] + s] * nj + a
                    summed += sums[at]
                    total += totals[at]
                if total > 0.0 and (not masked[j] or allowed[mask_base[j] + row - base[j] + a]):
                    q[row + a] = summed / total


@njit(cache=True)
def begin(tables: Tables, worlds: Worlds, sensing: Sensing, policy: Policy, acting: Acting, carry: Carry) -> None:
    """Observe each agent's first state (and, for SARSA, choose its first action), run by run."""
    weights = np.empty(acting.moves.shape[1])
    m = acting.n_actions.shape[0]
    for r in range(tables.q.shape[0]):
        for i in range(m):
            s = observe(worlds.grids[r], worlds.agents[r, i], sensing, i)
            carry.states[r, i] = s
            row = tables.base[i] + s * acting.n_actions[i]
            carry.actions[r, i] = choose(tables.q, r, row, i, s, policy, acting, worlds.streams,
                                         weights) if policy.sarsa[i] else 0


@njit(cache=True)
def advance(tables: Tables, worlds: Worlds, sensing: Sensing, acting: Acting, policy: Policy,
            carry: Carry, first: int, last: int, episode: int, traces: Traces, record: Record,
            model: WorldModel) -> None:
    """Run steps ``first`` .. ``last - 1`` of every run, in place (call :func:`begin` once before).

    ``model``: the world model of a planning learner (one agent alone,
    :mod:`semiotics.learning.planning`), or one with lookahead and dyna 0.

    A share point falls between two calls (:func:`share`). This function
    only allocates the loop's scratch arrays: the loop itself
    (:func:`_advance_many`) is compiled without numba's reference counting,
    which would otherwise cost atomic increments and decrements at every call
    of a kernel. One agent takes the same loop without the order of moves
    (:func:`_advance_one`, the benchmark's fast path; the same kernels and
    draws).
    """
    m = acting.n_actions.shape[0]
    weights = np.empty(acting.moves.shape[1])  # softmax scratch
    block = np.empty((m, BLOCK if record.slots.shape[2] > 0 else 0), dtype=np.int64)  # keys not yet counted
    if m == 1:
        values = np.zeros((tables.q.shape[0], acting.moves.shape[1]))  # a planning learner's action values
        _advance_one(tables, worlds, sensing, acting, policy, carry, first, last, episode, traces, record, weights,
                     block, model, values)
    else:
        _advance_many(tables, worlds, sensing, acting, policy, carry, first, last, episode, traces, record, weights,
                      np.empty(m, dtype=np.int64), np.empty(m, dtype=np.int64), np.empty(m, dtype=np.int64),
                      block, np.zeros(m, dtype=np.int64))


@njit(cache=True, _nrt=False)  # type: ignore[call-overload]
def _advance_many(tables: Tables, worlds: Worlds, sensing: Sensing, acting: Acting, policy: Policy,
                  carry: Carry, first: int, last: int, episode: int, traces: Traces, record: Record,
                  weights: np.ndarray, moves: np.ndarray, order: np.ndarray, rewards: np.ndarray,
                  block: np.ndarray, held: np.ndarray) -> None:
    """:func:`advance` for M >= 2 agents (scratch: ``moves``, ``order``, ``rewards`` (M,); each
    agent's transition keys not yet counted, ``block`` (M, BLOCK or 0), ``held`` (M,) of them)."""
    q, counts, base = tables.q, tables.counts, tables.base
    m = acting.n_actions.shape[0]
    trace = traces.positions.shape[2] > 0
    counting = record.slots.shape[2] > 0
    streams = worlds.streams
    n_actions = acting.n_actions
    for r in range(q.shape[0]):
        grid, free, n_free = worlds.grids[r], worlds.free[r], worlds.n_free[r]
        agents = worlds.agents[r]
        states, actions = carry.states[r], carry.actions[r]
        episode_at, left = first // episode, episode - first % episode  # (no division per step)
        for t in range(first, last):
            for i in range(m):
                if not policy.sarsa[i]:
                    s = states[i]
                    actions[i] = choose(q, r, base[i] + s * n_actions[i], i, s, policy, acting, streams, weights)
                moves[i] = acting.moves[i, actions[i]]
            step(grid, free, n_free, agents, moves, order, rewards, streams, r)
            for i in range(m):
                s, a, reward = states[i], actions[i], rewards[i]
                s2 = observe(grid, agents[i], sensing, i) + reward * sensing.arrival[i]
                row2 = base[i] + s2 * n_actions[i]
                if policy.sarsa[i]:
                    a2 = choose(q, r, row2, i, s2, policy, acting, streams, weights)
                    value = q[r, row2 + a2]
                else:
                    a2 = 0
                    value = best(q, r, row2, i, s2, acting)
                k = base[i] + s * n_actions[i] + a
                q[_u(r), _u(k)] += policy.alpha[i] * ((reward + policy.gamma[i] * value) - q[_u(r), _u(k)])
                counts[_u(r), _u(k)] += 1
                traces.food[r, i, episode_at] += reward
                if counting:
                    block[i, held[i]] = ((s * n_actions[i] + a) * record.n_states[i] + s2) * 2 + reward
                    held[i] += 1
                    if held[i] == BLOCK:
                        record.used[r, i] += flush(record.slots[r, i], block[i], BLOCK)
                        held[i] = 0
                if trace:
                    traces.positions[r, i, t] = agents[i]
                    traces.rewards[r, i, t] = reward
                states[i] = s2
                if policy.sarsa[i]:
                    actions[i] = a2
            left -= 1
            if left == 0:
                episode_at += 1
                left = episode
        if counting:
            for i in range(m):
                record.used[r, i] += flush(record.slots[r, i], block[i], held[i])
                held[i] = 0


@njit(cache=True, _nrt=False)  # type: ignore[call-overload]
def share(tables: Tables, acting: Acting, sharing: Sharing) -> None:
    """A share point of every run (:func:`merge`)."""
    for r in range(tables.q.shape[0]):
        merge(tables, acting, sharing, r)


@njit(cache=True, _nrt=False)  # type: ignore[call-overload]
def _advance_one(tables: Tables, worlds: Worlds, sensing: Sensing, acting: Acting, policy: Policy,
                 carry: Carry, first: int, last: int, episode: int, traces: Traces, record: Record,
                 weights: np.ndarray, blocks: np.ndarray, model: WorldModel, values: np.ndarray) -> None:
    """:func:`advance` for a world of one agent: the settings read once, the step of one agent."""
    q, counts = tables.q, tables.counts
    trace = traces.positions.shape[2] > 0
    counting = record.slots.shape[2] > 0
    n_states = record.n_states[0]
    streams = worlds.streams
    n = acting.n_actions[0]
    moves = acting.moves[0]
    sarsa, alpha, gamma, arrival = policy.sarsa[0], policy.alpha[0], policy.gamma[0], sensing.arrival[0]
    block = blocks[0]  # the keys not yet counted
    planning = model.lookahead > 0
    modelling = planning or model.dyna > 0 or model.learned.keys.shape[1] > 0
    for r in range(q.shape[0]):
        grid, free, n_free = worlds.grids[r], worlds.free[r], worlds.n_free[r]
        agent = worlds.agents[r, 0]
        s = carry.states[r, 0]
        a = carry.actions[r, 0]
        food = traces.food[r, 0]
        slots = record.slots[r, 0]
        new = 0
        held = 0
        episode_at, left = first // episode, episode - first % episode  # (no division per step)
        if planning:
            refresh_all(model, q, r, n, acting, 0)  # (the lookahead's leaves)
        for t in range(first, last):
            if not sarsa:
                if planning:  # (choose over the lookahead's values: planning.plan_values)
                    plan_values(model, q, r, s, n, acting, 0, gamma, values)
                    a = choose(values, r, 0, 0, s, policy, acting, streams, weights)
                else:
                    a = choose(q, r, s * n, 0, s, policy, acting, streams, weights)
            agent, reward = step_one(grid, free, n_free, agent, moves[a], streams, r)
            s2 = observe(grid, agent, sensing, 0) + reward * arrival
            if sarsa:
                if planning:
                    plan_values(model, q, r, s2, n, acting, 0, gamma, values)
                    a2 = choose(values, r, 0, 0, s2, policy, acting, streams, weights)
                else:
                    a2 = choose(q, r, s2 * n, 0, s2, policy, acting, streams, weights)
                value = q[r, s2 * n + a2]
            else:
                a2 = 0
                value = best(q, r, s2 * n, 0, s2, acting)
            k = s * n + a
            q[_u(r), _u(k)] += alpha * ((reward + gamma * value) - q[_u(r), _u(k)])
            counts[_u(r), _u(k)] += 1
            if modelling:  # (a planning learner: its model and Dyna backups, planning.after_step)
                after_step(model, q, r, k, counts[r, k], s2, reward, n, acting, 0, alpha, gamma, streams)
            food[episode_at] += reward
            left -= 1
            if left == 0:
                episode_at += 1
                left = episode
            if counting:
                block[held] = (k * n_states + s2) * 2 + reward
                held += 1
                if held == BLOCK:
                    new += flush(slots, block, BLOCK)
                    held = 0
            if trace:
                traces.positions[r, 0, t] = agent
                traces.rewards[r, 0, t] = reward
            s = s2
            if sarsa:
                a = a2
        if counting:
            new += flush(slots, block, held)
        record.used[r, 0] += new
        worlds.agents[r, 0] = agent
        carry.states[r, 0] = s
        carry.actions[r, 0] = a
