"""Acting: how a learner picks its action from its row of Q, in plain Python and compiled.

With probability epsilon a uniform action; otherwise the argmax of Q(s, .)
(ties broken uniformly at random) or a softmax draw, P(a) ~ exp(Q(s, a) / T).
All of them, and the max of the Q-learning backup, range over the actions the
agent's meaning permits in the state (every action when it has no can/cannot
rules): the mask is part of acting, not a separate policy.

:func:`choose_action` is the reference; :func:`choose` its numba twin, which
draws the same numbers and picks the same action (the tests hold them bit for
bit equal). The compiled loop (:mod:`semiotics.learning.engine`) reads the
settings of its M agents as the arrays of a :class:`Policy` and an
:class:`Acting`, row i for agent i.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
from numba import njit

from semiotics.model.specs import LearnerSpec
from semiotics.worlds.core import draw

if TYPE_CHECKING:
    from semiotics.worlds.core import Observer

__all__ = ["POLICY_ARGMAX", "POLICY_SOFTMAX", "Policy", "Acting", "policy_arrays", "acting_arrays",
           "choose_action", "choose", "best", "unsigned"]

POLICY_ARGMAX = 0
POLICY_SOFTMAX = 1


class Policy(NamedTuple):
    """Each agent's learner settings, (M,) each."""

    kind: np.ndarray  # POLICY_ARGMAX or POLICY_SOFTMAX
    epsilon: np.ndarray
    temperature: np.ndarray
    alpha: np.ndarray
    gamma: np.ndarray
    sarsa: np.ndarray


class Acting(NamedTuple):
    """Each agent's actions: flat moves (M, A) (the first ``n_actions[i]``
    valid) and its mask, flat: ``allowed[mask_base[i] + s * n_actions[i] + a]``
    and the count ``n_allowed[count_base[i] + s]``, read only where ``masked[i]``."""

    moves: np.ndarray
    n_actions: np.ndarray
    allowed: np.ndarray
    mask_base: np.ndarray
    n_allowed: np.ndarray
    count_base: np.ndarray
    masked: np.ndarray


def policy_arrays(learners: Sequence[LearnerSpec]) -> Policy:
    """The learners' settings as the compiled loop reads them."""
    return Policy(
        np.array([POLICY_ARGMAX if x.policy == "argmax" else POLICY_SOFTMAX for x in learners], dtype=np.int64),
        np.array([x.epsilon for x in learners], dtype=np.float64),
        np.array([x.temperature for x in learners], dtype=np.float64),
        np.array([x.alpha for x in learners], dtype=np.float64),
        np.array([x.gamma for x in learners], dtype=np.float64),
        np.array([x.update == "sarsa" for x in learners], dtype=np.bool_))


def acting_arrays(observers: Sequence[Observer]) -> Acting:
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
    return Acting(moves, np.array([len(o.actions) for o in observers], dtype=np.int64), allowed, mask_base,
                  n_allowed, count_base, np.array([o.allowed is not None for o in observers], dtype=np.bool_))


def choose_action(row: np.ndarray, learner: LearnerSpec, stream: Any, permitted: Any = None) -> int:
    """Pick an action from one row of Q among the ``permitted`` action indexes
    (default: every action), drawing from ``stream`` (a :class:`~semiotics.worlds.rng.PyStream`).

    Examples
    --------
    >>> from semiotics.model.specs import LearnerSpec
    >>> from semiotics.worlds.rng import PyStream
    >>> choose_action(np.array([0.0, 2.0, 1.0]), LearnerSpec("g", epsilon=0.0), PyStream(1))
    1
    >>> choose_action(np.array([0.0, 2.0, 1.0]), LearnerSpec("g", epsilon=0.0), PyStream(1), [0, 2])
    2
    """
    actions = list(range(len(row))) if permitted is None else [int(a) for a in permitted]
    if learner.epsilon > 0.0 and stream.random() < learner.epsilon:
        return actions[stream.integer(len(actions))]
    if learner.policy == "argmax":
        top = max(float(row[a]) for a in actions)
        ties = [a for a in actions if float(row[a]) == top]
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


@njit(cache=True, _nrt=False, forceinline=True)  # type: ignore[call-overload]
def unsigned(index: int) -> Any:
    """An index known not to be negative, as unsigned: numba then adds no wraparound fix for
    negative indexes (which costs the loop's table reads a third of their speed, measured)."""
    return np.uint64(index)


_u = unsigned


@njit(cache=True, _nrt=False, forceinline=True)  # type: ignore[call-overload]
def _permitted(acting: Acting, masked: bool, i: int, s: int, a: int) -> bool:
    return not masked or acting.allowed[acting.mask_base[i] + s * acting.n_actions[i] + a]


@njit(cache=True, _nrt=False, forceinline=True)  # type: ignore[call-overload]
def _argmax(q: np.ndarray, r: int, row: int, n: int, i: int, s: int, acting: Acting, masked: bool,
            streams: np.ndarray) -> int:
    best_value = -math.inf
    arg = -1
    ties = 0
    for a in range(n):
        if not _permitted(acting, masked, i, s, a):
            continue
        v = q[_u(r), _u(row + a)]
        if arg < 0 or v > best_value:
            best_value = v
            arg = a
            ties = 1
        elif v == best_value:
            ties += 1
    if ties == 1:
        return arg
    k = int(draw(streams, r) * ties)
    for a in range(n):
        if _permitted(acting, masked, i, s, a) and q[_u(r), _u(row + a)] == best_value:
            if k == 0:
                return a
            k -= 1
    return n - 1


@njit(cache=True, _nrt=False, forceinline=True)  # type: ignore[call-overload]
def _softmax(q: np.ndarray, r: int, row: int, n: int, i: int, s: int, temperature: float, acting: Acting,
             masked: bool, streams: np.ndarray, weights: np.ndarray) -> int:
    top = -math.inf
    for a in range(n):
        if _permitted(acting, masked, i, s, a) and q[_u(r), _u(row + a)] > top:
            top = q[_u(r), _u(row + a)]
    total = 0.0
    for a in range(n):
        if not _permitted(acting, masked, i, s, a):
            weights[a] = 0.0
        elif q[_u(r), _u(row + a)] == top:
            weights[a] = 1.0  # (exp(0.0), exactly: one exp fewer per step)
        else:
            weights[a] = math.exp((q[_u(r), _u(row + a)] - top) / temperature)
        total += weights[a]
    u = draw(streams, r) * total
    acc = 0.0
    last = n - 1
    for a in range(n):
        if _permitted(acting, masked, i, s, a):
            acc += weights[a]
            last = a
            if u < acc:
                return a
    return last


@njit(cache=True, _nrt=False, forceinline=True)  # type: ignore[call-overload]
def choose(q: np.ndarray, r: int, row: int, i: int, s: int, policy: Policy, acting: Acting,
           streams: np.ndarray, weights: np.ndarray) -> int:
    """Agent i's action in its state s, whose row of Q starts at ``q[r, row]``,
    drawing from run r's stream: :func:`choose_action` among its permitted actions."""
    n = acting.n_actions[i]
    epsilon = policy.epsilon[i]
    masked = acting.masked[i]
    if epsilon > 0.0 and draw(streams, r) < epsilon:
        if not masked:
            return int(draw(streams, r) * n)
        k = int(draw(streams, r) * acting.n_allowed[acting.count_base[i] + s])
        for a in range(n):
            if _permitted(acting, masked, i, s, a):
                if k == 0:
                    return a
                k -= 1
        return n - 1
    # Each case with its constants (the paper's five actions, no mask), so the
    # compiler unrolls the loops and drops the mask's checks.
    if policy.kind[i] == POLICY_ARGMAX:
        if masked:
            return _argmax(q, r, row, n, i, s, acting, True, streams)
        if n == 5:
            return _argmax(q, r, row, 5, i, s, acting, False, streams)
        return _argmax(q, r, row, n, i, s, acting, False, streams)
    temperature = policy.temperature[i]
    if masked:
        return _softmax(q, r, row, n, i, s, temperature, acting, True, streams, weights)
    if n == 5:
        return _softmax(q, r, row, 5, i, s, temperature, acting, False, streams, weights)
    return _softmax(q, r, row, n, i, s, temperature, acting, False, streams, weights)


@njit(cache=True, _nrt=False, forceinline=True)  # type: ignore[call-overload]
def _best(q: np.ndarray, r: int, row: int, n: int, i: int, s: int, acting: Acting, masked: bool) -> float:
    value = -math.inf
    for b in range(n):
        if _permitted(acting, masked, i, s, b) and q[_u(r), _u(row + b)] > value:
            value = q[_u(r), _u(row + b)]
    return value


@njit(cache=True, _nrt=False, forceinline=True)  # type: ignore[call-overload]
def best(q: np.ndarray, r: int, row: int, i: int, s: int, acting: Acting) -> float:
    """The max of agent i's Q(s, .) over its permitted actions: the Q-learning backup."""
    n = acting.n_actions[i]
    if acting.masked[i]:
        return _best(q, r, row, n, i, s, acting, True)
    if n == 5:
        return _best(q, r, row, 5, i, s, acting, False)
    return _best(q, r, row, n, i, s, acting, False)
