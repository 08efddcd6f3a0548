"""World models as arrays: what a planning learner predicts each action does.

A planning learner (``plan lookahead D`` or ``plan dyna K`` in its
``learner { }`` block; :mod:`semiotics.learning.planning` runs it) needs, for
each (state, action) pair ``p = s * n_actions + a`` of its agent, the expected
reward and a distribution over next states. :class:`WorldModel` holds them in
two parts, both plain numpy arrays the compiled loop reads:

* a **fixed** part, built before training and never changed: pair p's
  successors are ``next[ptr[p]:ptr[p + 1]]`` with probabilities
  ``prob[ptr[p]:ptr[p + 1]]`` (summing to 1) and expected reward
  ``reward[p]``; a pair with no successors is unknown to it. ``exact[p]``
  is True where the fixed part determines the outcome (one successor, reward
  known). ``model signs`` fills it from the sign-derived dynamics
  (:func:`sign_model`), ``model from AGENT`` from another agent's recorded
  transitions translated through a correspondence (:func:`translated_model`);
* a **learned** part, per run, filled online from the run's own steps
  (``model experience``; :func:`learned_part`): for each pair, a fixed-capacity
  list of up to :data:`CAPACITY` distinct outcomes, each the key
  ``next_state * 2 + reward`` and its count. A fixed list per pair, rather
  than the transition :class:`~semiotics.learning.engine.Record` hash, because
  the planner must enumerate one pair's outcomes in each step: the hash keys
  (state, action, next, reward) together and cannot list a pair's outcomes
  without a scan of the whole table. The memory is bounded in advance
  (pairs x CAPACITY x 2 int32 per run, checked against ``max_table_entries``);
  an outcome that arrives when its pair's list is full is not stored (the
  distribution is that of the stored outcomes; ``overflow`` counts them).

``model both`` reads the fixed sign part where it is exact and the learned
part elsewhere (the sign part where the pair was never seen). Rewards a
model does not know count 0 (a problem-space agent observes no food).

Examples
--------
>>> from semiotics import load
>>> from semiotics.logic import evaluate
>>> model = load("examples/paper.sign")
>>> interp = evaluate(model)
>>> from semiotics.network.dynamics import agent_dynamics
>>> fixed = sign_model(agent_dynamics(interp, "typeB"), model.world("paper"))
>>> s = agent_dynamics(interp, "typeB").state_index("@,F,0,0,0")
>>> float(fixed.reward[s * 5 + 2])      # up, onto the food: reward 1
1.0
>>> round(float(fixed.prob[fixed.ptr[s * 5 + 2]:fixed.ptr[s * 5 + 3]].sum()), 12)
1.0
"""

from __future__ import annotations

import math
from collections.abc import Mapping as MappingType
from typing import NamedTuple

import numpy as np

from semiotics.errors import ConfigurationError
from semiotics.limits import check_table_entries
from semiotics.model.specs import WorldSpec
from semiotics.network.dynamics import Dynamics
from semiotics.network.mapping import Mapping

__all__ = ["WorldModel", "Fixed", "Learned", "CAPACITY", "KIND_FIXED", "KIND_LEARNED", "KIND_BOTH",
           "sign_model", "food_prior", "translated_model", "learned_part", "no_fixed", "no_learned", "world_model",
           "MODEL_KINDS"]

#: Distinct outcomes the learned part keeps per (state, action) pair.
CAPACITY = 16
#: Which parts a planner reads: the fixed part alone, the learned part alone, or both.
KIND_FIXED, KIND_LEARNED, KIND_BOTH = 0, 1, 2
#: The ``model`` setting's words and the kind each reads.
MODEL_KINDS = {"signs": KIND_FIXED, "from": KIND_FIXED, "experience": KIND_LEARNED, "both": KIND_BOTH}


class Fixed(NamedTuple):
    """The fixed part of a model (see the module doc): CSR over pairs."""

    reward: np.ndarray  # (pairs,) float64, 0 where unknown
    ptr: np.ndarray  # (pairs + 1,) int64
    next: np.ndarray  # (entries,) int64
    prob: np.ndarray  # (entries,) float64
    exact: np.ndarray  # (pairs,) bool


class Learned(NamedTuple):
    """The learned part, per run: outcome keys (-1 empty) and counts (R, pairs, CAPACITY),
    the stored steps per pair (R, pairs), outcomes not stored (R,)."""

    keys: np.ndarray
    counts: np.ndarray
    total: np.ndarray
    overflow: np.ndarray


class WorldModel(NamedTuple):
    """What the compiled loop plans with (one agent): the settings and both parts.

    ``lookahead`` (0: act on the table), ``dyna`` (backups per real step),
    ``kind`` (:data:`KIND_FIXED` ...). ``seen`` (R, pairs) lists each run's
    pairs in the order they were first taken, ``n_seen`` (R,) how many (Dyna
    samples among them). ``leaves`` (R, n_states) holds max_b Q(s, b) over the
    permitted actions of every state, kept up to date by the loop for a
    learner that looks ahead (the leaves of its lookahead; (R, 0) otherwise).
    """

    lookahead: int
    dyna: int
    kind: int
    fixed: Fixed
    learned: Learned
    seen: np.ndarray
    n_seen: np.ndarray
    leaves: np.ndarray


def no_fixed() -> Fixed:
    """An empty fixed part (a model that learns everything)."""
    return Fixed(np.zeros(0), np.zeros(1, dtype=np.int64), np.zeros(0, dtype=np.int64), np.zeros(0),
                 np.zeros(0, dtype=np.bool_))


def no_learned(runs: int) -> Learned:
    """An empty learned part (a model that learns nothing)."""
    return Learned(np.zeros((runs, 0, CAPACITY), dtype=np.int32), np.zeros((runs, 0, CAPACITY), dtype=np.int32),
                   np.zeros((runs, 0), dtype=np.int64), np.zeros(runs, dtype=np.int64))


def learned_part(runs: int, pairs: int, agent: str = "agent") -> Learned:
    """An empty learned part for ``runs`` runs of an agent with ``pairs`` (state, action) pairs.

    Raises
    ------
    ConfigurationError
        When runs x pairs x :data:`CAPACITY` passes the limit ``max_table_entries``.
    """
    check_table_entries(f"{agent}'s learned model", (runs, pairs, CAPACITY), None)
    keys = np.full((runs, pairs, CAPACITY), -1, dtype=np.int32)
    if pairs * 2 >= 2**31:
        raise ConfigurationError(f"the learned model of '{agent}' cannot key {pairs:,} pairs' outcomes in int32")
    return Learned(keys, np.zeros((runs, pairs, CAPACITY), dtype=np.int32), np.zeros((runs, pairs), dtype=np.int64),
                   np.zeros(runs, dtype=np.int64))


def world_model(lookahead: int, dyna: int, model: str, fixed: Fixed | None, runs: int, pairs: int,
                agent: str = "agent", n_actions: int = 1) -> WorldModel:
    """The :class:`WorldModel` of one agent's batch of ``runs`` runs
    (``pairs`` = its states x its ``n_actions`` actions).

    ``model`` is the learner's ``model`` setting; ``fixed`` is required for
    every model but ``experience``.
    """
    if model not in MODEL_KINDS:
        raise ConfigurationError(f"unknown model '{model}'", None, "models: " + ", ".join(MODEL_KINDS))
    kind = MODEL_KINDS[model]
    if kind != KIND_LEARNED and (lookahead or dyna):
        if fixed is None:
            raise ConfigurationError(f"'model {model}' needs the fixed part of the model (sign_model or "
                                     "translated_model)")
        if fixed.reward.shape[0] != pairs:
            raise ConfigurationError(f"the model holds {fixed.reward.shape[0]} (state, action) pairs; "
                                     f"'{agent}' has {pairs}")
    learned = learned_part(runs, pairs, agent) if kind != KIND_FIXED and (lookahead or dyna) else no_learned(runs)
    n_states = pairs // n_actions if lookahead else 0
    return WorldModel(int(lookahead), int(dyna), kind, fixed if fixed is not None else no_fixed(), learned,
                      np.zeros((runs, pairs if dyna else 0), dtype=np.int64), np.zeros(runs, dtype=np.int64),
                      np.zeros((runs, n_states)))


def food_prior(dynamics: Dynamics, world: WorldSpec) -> dict[str, dict[str, float]] | None:
    """The prior of an unknown reading from the world's stated food density.

    ``food N`` over the free cells (``N / (width * height - obstacles)``) is
    the weight of the food reading; the rest is split evenly over the sensor's
    other readings. None (a uniform prior) when the world states no food.
    Sensors that cannot read the world's food sign keep a uniform prior.
    """
    cells = world.width * world.height - world.obstacles
    if not world.food or cells <= 0:
        return None
    density = min(1.0, world.food / cells)
    prior: dict[str, dict[str, float]] = {}
    for axis in dynamics.axes:
        if world.food_sign not in axis.alphabet or axis.size < 2:
            continue
        rest = (1.0 - density) / (axis.size - 1)
        prior[axis.sensor] = {v: (density if v == world.food_sign else rest) for v in axis.alphabet}
    return prior


def sign_model(dynamics: Dynamics, world: WorldSpec | None = None,
               prior: MappingType[str, MappingType[str, float]] | None = None) -> Fixed:
    """The fixed part from the sign-derived dynamics (``model signs``).

    Each pair's successors are :meth:`Dynamics.successors` (unknown readings
    drawn from ``prior``; default: :func:`food_prior` of ``world`` when given,
    else uniform over each sensor's alphabet), in ascending next-state order.
    The state index is the table's: a centre sensor that shows the cell's
    contents already reads food in the predicted next state of a step that
    eats (the arrival offset of the observer).
    """
    if prior is None and world is not None:
        prior = food_prior(dynamics, world)
    n_actions = len(dynamics.actions)
    pairs = dynamics.n_states * n_actions
    ptr = np.zeros(pairs + 1, dtype=np.int64)
    nexts: list[np.ndarray] = []
    probs: list[np.ndarray] = []
    reward = np.nan_to_num(dynamics.reward.reshape(-1), nan=0.0).astype(np.float64)
    exact = np.zeros(pairs, dtype=np.bool_)
    known_reward = ~np.isnan(dynamics.reward.reshape(-1))
    cache: dict[tuple[int, ...], tuple[np.ndarray, np.ndarray]] = {}
    strides = np.array([math.prod(dynamics.shape[k + 1:]) for k in range(len(dynamics.shape))], dtype=np.int64)
    total = 0
    for s in range(dynamics.n_states):
        for a in range(n_actions):
            p = s * n_actions + a
            row = dynamics.next[s, a]
            unknown = tuple(int(k) for k in np.flatnonzero(row < 0))
            if unknown not in cache:
                # The distribution depends on the pair only through its known readings
                # (a shift of the index) and which sensors are unknown.
                out = dynamics.successors(s, a, prior)
                known_part = int((np.maximum(row, 0).astype(np.int64) * strides).sum())
                keys = np.array(sorted(out), dtype=np.int64)
                cache[unknown] = (keys - known_part, np.array([out[int(k)] for k in keys], dtype=np.float64))
            offsets, weights = cache[unknown]
            known_part = int((np.maximum(row, 0).astype(np.int64) * strides).sum())
            nexts.append(offsets + known_part)
            probs.append(weights)
            total += len(offsets)
            ptr[p + 1] = total
            exact[p] = len(offsets) == 1 and bool(known_reward[p])
    return Fixed(reward, ptr, np.concatenate(nexts) if nexts else np.zeros(0, np.int64),
                 np.concatenate(probs) if probs else np.zeros(0), exact)


def translated_model(state: np.ndarray, action: np.ndarray, next_state: np.ndarray, reward: np.ndarray,
                     count: np.ndarray, mapping: Mapping) -> Fixed:
    """The fixed part from another agent's counted transitions (``model from AGENT``).

    The source's rows (``state, action, next_state, reward, count``, as in
    :class:`~semiotics.learning.transitions.Transitions`) are translated into
    the target's states and actions through ``mapping`` (source ``mapping.source``,
    target ``mapping.target``): each source state to the target state whose
    readings generate it, each source action to every target action that
    corresponds to it. A target pair no source row reaches is unknown (no
    successors). Needs a mapping where every target sensor has a source
    partner and each source reading generates at most one target reading.
    """
    if mapping.unmatched_target_axes:
        raise ConfigurationError(f"the model of '{mapping.source}' cannot be translated into '{mapping.target}': "
                                 "a target sensor has no source partner")
    # each source reading of each matched source axis -> the target reading (-1: none)
    source_shape, target_shape = mapping.source_shape, mapping.target_shape
    readings = np.stack(np.unravel_index(np.concatenate([state, next_state]).astype(np.int64), source_shape), axis=1) \
        if source_shape else np.zeros((2 * len(state), 0), dtype=np.int64)
    target_readings = np.zeros((readings.shape[0], len(target_shape)), dtype=np.int64)
    valid = np.ones(readings.shape[0], dtype=bool)
    for k, j in enumerate(mapping.target_to_source):
        assert j is not None
        matrix = mapping.value_map(k)  # (target readings, source readings)
        if (matrix.sum(axis=0) > 1).any():
            raise ConfigurationError(f"the model of '{mapping.source}' cannot be translated into '{mapping.target}': "
                                     f"a reading of {mapping.source_axes[j].sensor} generates several readings of "
                                     f"{mapping.target_axes[k].sensor}")
        lookup = np.where(matrix.any(axis=0), matrix.argmax(axis=0), -1)
        column = lookup[readings[:, j]]
        valid &= column >= 0
        target_readings[:, k] = np.maximum(column, 0)
    flat = np.ravel_multi_index(tuple(target_readings.T), target_shape) if target_shape else \
        np.zeros(readings.shape[0], dtype=np.int64)
    n = len(state)
    s_t, s2_t, ok = flat[:n], flat[n:], valid[:n] & valid[n:]
    n_actions = len(mapping.target_actions)
    pairs = mapping.target_size * n_actions
    check_table_entries(f"the model of '{mapping.source}' for '{mapping.target}'", (pairs,), None)
    rows_t, rows_b = np.nonzero(mapping.action_map)  # target action, source action
    weight: dict[tuple[int, int, int], float] = {}
    for a_t, b in zip(rows_t.tolist(), rows_b.tolist(), strict=True):
        pick = ok & (action == b)
        for s, s2, w, c in zip(s_t[pick].tolist(), s2_t[pick].tolist(), reward[pick].tolist(),
                               count[pick].tolist(), strict=True):
            key = (s * n_actions + a_t, s2, int(w))
            weight[key] = weight.get(key, 0.0) + float(c)
    per_pair: dict[int, dict[int, float]] = {}
    gained = np.zeros(pairs)
    taken = np.zeros(pairs)
    for (p, s2, w), c in weight.items():
        per_pair.setdefault(p, {})
        per_pair[p][s2] = per_pair[p].get(s2, 0.0) + c
        taken[p] += c
        gained[p] += c * w
    ptr = np.zeros(pairs + 1, dtype=np.int64)
    nexts: list[int] = []
    probs: list[float] = []
    for p in range(pairs):
        outcomes = per_pair.get(p)
        if outcomes:
            for s2 in sorted(outcomes):
                nexts.append(s2)
                probs.append(outcomes[s2] / taken[p])
        ptr[p + 1] = len(nexts)
    reward_mean = np.divide(gained, taken, out=np.zeros(pairs), where=taken > 0)
    return Fixed(reward_mean, ptr, np.array(nexts, dtype=np.int64), np.array(probs, dtype=np.float64),
                 np.zeros(pairs, dtype=np.bool_))
