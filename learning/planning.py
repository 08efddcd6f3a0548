"""Planning over signs: learners that act on a world model, compiled and in plain Python.

A learner with ``plan lookahead D`` chooses, in each step, over the values

    V_0(s) = max_b Q(s, b)
    Q_d(s, a) = R(s, a) + gamma * sum_s' P(s' | s, a) * V_(d-1)(s')       (d = 1 .. D)
    V_d(s) = max_b Q_d(s, b)

with the model's reward R and distribution P (:mod:`semiotics.learning.models`),
the leaves valued by the agent's own table, every max over the actions its
meaning permits. Its policy (epsilon-greedy or softmax, masks honoured) then
chooses over Q_D(s, .) instead of Q(s, .); the Q-learning or SARSA update from
the real step is unchanged. A pair the model does not know (no successors:
a pair never seen, for a learned model) is valued by the table, Q(s, a).

A learner with ``plan dyna K`` (Sutton's Dyna-Q) makes, after each real step
and its update, K simulated backups: a pair drawn uniformly from the pairs the
run has taken so far (in the order first taken), its next state and reward
drawn from the model (two draws of the run's stream, the second skipped when
the model does not know the pair), and ``Q(s, a) += alpha * (r + gamma *
max_b Q(s', b) - Q(s, a))``. The visit counts stay those of the real steps.

The learned part of the model (``model experience`` or ``both``) counts the
real step (s, a) -> (s', r) after the update and before the backups.

The kernels here are what the compiled loop (:mod:`semiotics.learning.engine`)
calls; the ``py_`` functions are their plain-Python twins that the reference
(:mod:`semiotics.learning.reference`) calls, in the same order of sums and
draws (the tests hold them bit for bit equal). :class:`SignPlanner` is the
same lookahead as a policy for the Gymnasium env.
"""

from __future__ import annotations

import math
import os
from typing import TYPE_CHECKING, Any

import numpy as np
from numba import njit

from semiotics.errors import ConfigurationError
from semiotics.learning.models import (
    CAPACITY,
    KIND_FIXED,
    KIND_LEARNED,
    Fixed,
    WorldModel,
    sign_model,
    translated_model,
    world_model,
)
from semiotics.learning.policy import Acting, acting_arrays
from semiotics.model.specs import LearnerSpec
from semiotics.worlds.core import draw

if TYPE_CHECKING:
    from semiotics.worlds.core import Observer

__all__ = ["plan_values", "learn", "backups", "py_plan_values", "py_learn", "py_backups", "after_step",
           "py_row", "py_after_step",
           "learner_model", "SignPlanner", "refresh", "refresh_all"]


# ---- compiled ----------------------------------------------------------------------

@njit(cache=True, _nrt=False, inline="always")  # type: ignore[call-overload]
def _permitted(acting: Acting, i: int, s: int, n: int, b: int) -> bool:
    return not acting.masked[i] or acting.allowed[acting.mask_base[i] + s * n + b]


@njit(cache=True, _nrt=False, inline="always")  # type: ignore[call-overload]
def _learned_here(model: WorldModel, r: int, p: int) -> bool:
    """Whether pair p's outcomes come from the learned part (else from the fixed part)."""
    if model.kind == KIND_LEARNED:
        return True
    if model.kind == KIND_FIXED:
        return False
    return not model.fixed.exact[p] and model.learned.total[r, p] > 0


@njit(cache=True, _nrt=False, inline="always")  # type: ignore[call-overload]
def _leaf(q: np.ndarray, r: int, s: int, n: int, acting: Acting, i: int) -> float:
    value = -math.inf
    for b in range(n):
        if _permitted(acting, i, s, n, b) and q[r, s * n + b] > value:
            value = q[r, s * n + b]
    return value


@njit(cache=True, _nrt=False, inline="always")  # type: ignore[call-overload]
def _span(model: WorldModel, r: int, p: int) -> tuple[bool, int, int, float, float]:
    """Pair p's outcomes: (from the learned part, first, end, stored steps, expected reward);
    first == end where the model does not know the pair."""
    if _learned_here(model, r, p):
        total = model.learned.total[r, p]
        gained = 0
        end = 0
        for c in range(CAPACITY):
            key = model.learned.keys[r, p, c]
            if key < 0:
                break
            gained += model.learned.counts[r, p, c] * (key & 1)
            end = c + 1
        if total == 0:
            return True, 0, 0, 0.0, 0.0
        return True, 0, end, float(total), gained / total
    return False, model.fixed.ptr[p], model.fixed.ptr[p + 1], 1.0, model.fixed.reward[p]


@njit(cache=True, _nrt=False, inline="always")  # type: ignore[call-overload]
def _outcome(model: WorldModel, r: int, p: int, learned: bool, j: int, total: float) -> tuple[int, float]:
    """Outcome j of pair p: (next state, probability)."""
    if learned:
        return model.learned.keys[r, p, j] >> 1, model.learned.counts[r, p, j] / total
    return model.fixed.next[j], model.fixed.prob[j]


# Q_d and V_d by depth (no recursion: numba's cache does not keep recursive functions).

@njit(cache=True, _nrt=False)  # type: ignore[call-overload]
def _pair1(model: WorldModel, q: np.ndarray, r: int, p: int, n: int, acting: Acting, i: int, gamma: float) -> float:
    learned, lo, hi, total, reward = _span(model, r, p)
    if lo == hi:
        return q[r, p]
    acc = 0.0
    for j in range(lo, hi):
        s2, prob = _outcome(model, r, p, learned, j, total)
        acc += prob * model.leaves[r, s2]  # (max_b Q(s2, b), kept by the loop: see refresh)
    return reward + gamma * acc


@njit(cache=True, _nrt=False)  # type: ignore[call-overload]
def _state1(model: WorldModel, q: np.ndarray, r: int, s: int, n: int, acting: Acting, i: int, gamma: float) -> float:
    value = -math.inf
    for b in range(n):
        if _permitted(acting, i, s, n, b):
            value = max(value, _pair1(model, q, r, s * n + b, n, acting, i, gamma))
    return value


@njit(cache=True, _nrt=False)  # type: ignore[call-overload]
def _pair2(model: WorldModel, q: np.ndarray, r: int, p: int, n: int, acting: Acting, i: int, gamma: float) -> float:
    learned, lo, hi, total, reward = _span(model, r, p)
    if lo == hi:
        return q[r, p]
    acc = 0.0
    for j in range(lo, hi):
        s2, prob = _outcome(model, r, p, learned, j, total)
        acc += prob * _state1(model, q, r, s2, n, acting, i, gamma)
    return reward + gamma * acc


@njit(cache=True, _nrt=False)  # type: ignore[call-overload]
def _state2(model: WorldModel, q: np.ndarray, r: int, s: int, n: int, acting: Acting, i: int, gamma: float) -> float:
    value = -math.inf
    for b in range(n):
        if _permitted(acting, i, s, n, b):
            value = max(value, _pair2(model, q, r, s * n + b, n, acting, i, gamma))
    return value


@njit(cache=True, _nrt=False)  # type: ignore[call-overload]
def _pair3(model: WorldModel, q: np.ndarray, r: int, p: int, n: int, acting: Acting, i: int, gamma: float) -> float:
    learned, lo, hi, total, reward = _span(model, r, p)
    if lo == hi:
        return q[r, p]
    acc = 0.0
    for j in range(lo, hi):
        s2, prob = _outcome(model, r, p, learned, j, total)
        acc += prob * _state2(model, q, r, s2, n, acting, i, gamma)
    return reward + gamma * acc


@njit(cache=True, _nrt=False, inline="always")  # type: ignore[call-overload]
def refresh(model: WorldModel, q: np.ndarray, r: int, s: int, n: int, acting: Acting, i: int) -> None:
    """Keep ``model.leaves[r, s]`` = max_b Q(s, b) after a change of Q(s, .) (a learner that looks ahead)."""
    if model.leaves.shape[1] > 0:
        model.leaves[r, s] = _leaf(q, r, s, n, acting, i)


@njit(cache=True, _nrt=False)  # type: ignore[call-overload]
def refresh_all(model: WorldModel, q: np.ndarray, r: int, n: int, acting: Acting, i: int) -> None:
    """``model.leaves[r]`` from run r's whole table (at the start of each chunk of steps)."""
    for s in range(model.leaves.shape[1]):
        model.leaves[r, s] = _leaf(q, r, s, n, acting, i)


@njit(cache=True, _nrt=False)  # type: ignore[call-overload]
def plan_values(model: WorldModel, q: np.ndarray, r: int, s: int, n: int, acting: Acting, i: int, gamma: float,
                values: np.ndarray) -> None:
    """Write Q_D(s, .) of run r into ``values[r, :n]`` (D = ``model.lookahead``; agent i's table from q[r, 0])."""
    for a in range(n):
        if not _permitted(acting, i, s, n, a):
            values[r, a] = 0.0
        elif model.lookahead == 1:
            values[r, a] = _pair1(model, q, r, s * n + a, n, acting, i, gamma)
        elif model.lookahead == 2:
            values[r, a] = _pair2(model, q, r, s * n + a, n, acting, i, gamma)
        else:
            values[r, a] = _pair3(model, q, r, s * n + a, n, acting, i, gamma)


@njit(cache=True, _nrt=False)  # type: ignore[call-overload]
def learn(model: WorldModel, r: int, p: int, s2: int, reward: int) -> None:
    """Count the real step of pair p to (s2, reward) in run r's learned part."""
    key = s2 * 2 + reward
    keys, counts = model.learned.keys[r, p], model.learned.counts[r, p]
    for c in range(CAPACITY):
        if keys[c] == key:
            counts[c] += 1
            model.learned.total[r, p] += 1
            return
        if keys[c] < 0:
            keys[c] = key
            counts[c] = 1
            model.learned.total[r, p] += 1
            return
    model.learned.overflow[r] += 1


@njit(cache=True, _nrt=False)  # type: ignore[call-overload]
def backups(model: WorldModel, q: np.ndarray, r: int, n: int, acting: Acting, i: int, alpha: float, gamma: float,
            streams: np.ndarray) -> None:
    """``model.dyna`` simulated backups of run r (see the module doc)."""
    for _ in range(model.dyna):
        if model.n_seen[r] == 0:
            return
        p = model.seen[r, int(draw(streams, r) * model.n_seen[r])]
        if _learned_here(model, r, p):
            total = model.learned.total[r, p]
            if total == 0:
                continue
            u = draw(streams, r) * total
            acc = 0
            key = -1
            for c in range(CAPACITY):
                k = model.learned.keys[r, p, c]
                if k < 0:
                    break
                key = k
                acc += model.learned.counts[r, p, c]
                if u < acc:
                    break
            s2, w = key >> 1, float(key & 1)
        else:
            lo, hi = model.fixed.ptr[p], model.fixed.ptr[p + 1]
            if lo == hi:
                continue
            u = draw(streams, r)
            acc_p = 0.0
            s2 = model.fixed.next[hi - 1]
            for e in range(lo, hi):
                acc_p += model.fixed.prob[e]
                if u < acc_p:
                    s2 = model.fixed.next[e]
                    break
            w = model.fixed.reward[p]
        q[r, p] += alpha * ((w + gamma * _leaf(q, r, s2, n, acting, i)) - q[r, p])
        refresh(model, q, r, p // n, n, acting, i)


# ---- plain Python (the reference's) -----------------------------------------------

def _py_permitted(allowed: np.ndarray | None, s: int, n: int) -> list[int]:
    return list(range(n)) if allowed is None else [int(b) for b in np.flatnonzero(allowed[s])]


def _py_learned_here(model: WorldModel, r: int, p: int) -> bool:
    if model.kind == KIND_LEARNED:
        return True
    if model.kind == KIND_FIXED:
        return False
    return not bool(model.fixed.exact[p]) and int(model.learned.total[r, p]) > 0


def _py_pair_value(model: WorldModel, q: np.ndarray, r: int, p: int, allowed: np.ndarray | None, gamma: float,
                   depth: int) -> float:
    n = q.shape[1]
    flat = q.reshape(-1)

    def value(s2: int) -> float:
        if depth == 1:
            return max(float(q[s2, b]) for b in _py_permitted(allowed, s2, n))
        return max(_py_pair_value(model, q, r, s2 * n + b, allowed, gamma, depth - 1)
                   for b in _py_permitted(allowed, s2, n))

    if _py_learned_here(model, r, p):
        total = int(model.learned.total[r, p])
        if total == 0:
            return float(flat[p])
        outcomes = [(int(k), int(c)) for k, c in zip(model.learned.keys[r, p], model.learned.counts[r, p],
                                                     strict=True) if k >= 0]
        gained = sum(c * (k & 1) for k, c in outcomes)
        acc = 0.0
        for k, c in outcomes:
            acc += (c / total) * value(k >> 1)
        return gained / total + gamma * acc
    lo, hi = int(model.fixed.ptr[p]), int(model.fixed.ptr[p + 1])
    if lo == hi:
        return float(flat[p])
    acc = 0.0
    for e in range(lo, hi):
        acc += float(model.fixed.prob[e]) * value(int(model.fixed.next[e]))
    return float(model.fixed.reward[p]) + gamma * acc


def py_plan_values(model: WorldModel, q: np.ndarray, r: int, s: int, allowed: np.ndarray | None,
                   gamma: float) -> np.ndarray:
    """:func:`plan_values` in plain Python: Q_D(s, .) from one agent's table ``q`` (n_states, n_actions)."""
    n = q.shape[1]
    values = np.zeros(n)
    for a in _py_permitted(allowed, s, n):
        values[a] = _py_pair_value(model, q, r, s * n + a, allowed, gamma, model.lookahead)
    return values


def py_learn(model: WorldModel, r: int, p: int, s2: int, reward: int) -> None:
    """:func:`learn` in plain Python."""
    key = s2 * 2 + reward
    keys, counts = model.learned.keys[r, p], model.learned.counts[r, p]
    for c in range(CAPACITY):
        if keys[c] == key or keys[c] < 0:
            if keys[c] < 0:
                keys[c] = key
            counts[c] += 1
            model.learned.total[r, p] += 1
            return
    model.learned.overflow[r] += 1


def py_backups(model: WorldModel, q: np.ndarray, r: int, allowed: np.ndarray | None, alpha: float, gamma: float,
               stream: Any) -> None:
    """:func:`backups` in plain Python (``q`` (n_states, n_actions), ``stream`` a PyStream)."""
    n = q.shape[1]
    flat = q.reshape(-1)
    for _ in range(model.dyna):
        if int(model.n_seen[r]) == 0:
            return
        p = int(model.seen[r, int(stream.random() * int(model.n_seen[r]))])
        if _py_learned_here(model, r, p):
            total = int(model.learned.total[r, p])
            if total == 0:
                continue
            u = stream.random() * total
            acc = 0
            key = -1
            for k, c in zip(model.learned.keys[r, p].tolist(), model.learned.counts[r, p].tolist(), strict=True):
                if k < 0:
                    break
                key = k
                acc += c
                if u < acc:
                    break
            s2, w = key >> 1, float(key & 1)
        else:
            lo, hi = int(model.fixed.ptr[p]), int(model.fixed.ptr[p + 1])
            if lo == hi:
                continue
            u = stream.random()
            acc_p = 0.0
            s2 = int(model.fixed.next[hi - 1])
            for e in range(lo, hi):
                acc_p += float(model.fixed.prob[e])
                if u < acc_p:
                    s2 = int(model.fixed.next[e])
                    break
            w = float(model.fixed.reward[p])
        leaf = max(float(q[s2, b]) for b in _py_permitted(allowed, s2, n))
        flat[p] = flat[p] + alpha * ((w + gamma * leaf) - flat[p])


def py_row(model: WorldModel | None, q: np.ndarray, s: int, allowed: np.ndarray | None, gamma: float) -> np.ndarray:
    """What the reference's policy chooses over in state s: Q_D(s, .) or, without lookahead, the table's row."""
    if model is None or model.lookahead == 0:
        return q[s]
    return py_plan_values(model, q, 0, s, allowed, gamma)


def py_after_step(model: WorldModel | None, q: np.ndarray, p: int, visits: int, s2: int, reward: int,
                  allowed: np.ndarray | None, alpha: float, gamma: float, stream: Any) -> None:
    """:func:`after_step` in plain Python (run 0 of ``model``)."""
    if model is None:
        return
    if model.learned.keys.shape[1] > 0:
        py_learn(model, 0, p, s2, reward)
    if model.dyna > 0:
        if visits == 1:
            model.seen[0, model.n_seen[0]] = p
            model.n_seen[0] += 1
        py_backups(model, q, 0, allowed, alpha, gamma, stream)


# ---- the loop's two calls -----------------------------------------------------------

@njit(cache=True, _nrt=False, inline="always")  # type: ignore[call-overload]
def after_step(model: WorldModel, q: np.ndarray, r: int, p: int, visits: int, s2: int, reward: int, n: int,
               acting: Acting, i: int, alpha: float, gamma: float, streams: np.ndarray) -> None:
    """After the real step's update of pair p (taken ``visits`` times now): count it in the learned
    part, list it among the pairs taken, and make the Dyna backups."""
    refresh(model, q, r, p // n, n, acting, i)
    if model.learned.keys.shape[1] > 0:
        learn(model, r, p, s2, reward)
    if model.dyna > 0:
        if visits == 1:
            model.seen[r, model.n_seen[r]] = p
            model.n_seen[r] += 1
        backups(model, q, r, n, acting, i, alpha, gamma, streams)


# ---- building a learner's model ------------------------------------------------------

def learner_model(interpretation: Any, learner: LearnerSpec, observer: Observer,
                  source: Any = None, mapping: Any = None) -> Fixed | None:
    """The fixed part of a planning learner's model for ``observer``'s agent in its world.

    ``model signs`` and ``both``: the sign-derived dynamics
    (:func:`~semiotics.learning.models.sign_model`, the world's food density as
    the prior of unknown readings). ``model from AGENT``: ``source``, AGENT's
    recorded :class:`~semiotics.learning.transitions.Transitions`, translated through ``mapping`` (default: the
    correspondence from AGENT to this agent, ``build_mapping``).
    ``model experience``: None (it learns everything).

    Raises
    ------
    ConfigurationError
        For ``model from AGENT`` without AGENT's transitions, or transitions of another agent.
    """
    from semiotics.network.dynamics import agent_dynamics

    if not learner.plans or learner.model == "experience":
        return None
    if learner.model == "from":
        if source is None:
            raise ConfigurationError(f"learner '{learner.name}' plans with the model of '{learner.model_source}', "
                                     f"which needs {learner.model_source}'s recorded transitions: an experiment "
                                     "block cannot give them yet", learner.position,
                                     "in Python: semiotics.learning.planning.learner_model(..., source=transitions) "
                                     "with train(..., record_transitions=True)")
        if source.agent != learner.model_source:
            raise ConfigurationError(f"learner '{learner.name}' plans with the model of '{learner.model_source}', "
                                     f"not of '{source.agent}'", learner.position)
        if mapping is None:
            from semiotics.network.mapping import build_mapping
            mapping = build_mapping(interpretation, source.agent, observer.agent)
        return translated_model(source.state, source.action, source.next, source.reward, source.count, mapping)
    team = False
    return sign_model(agent_dynamics(interpretation, observer.agent, observer.world, team=team), observer.world)


class SignPlanner:
    """A policy for the Gymnasium env that plans over the agent's signs.

    ``planner(observation, mask=None)`` returns the action whose ``lookahead``-step
    expected return under the sign-derived model is highest (the leaves valued
    by ``table``, default all zeros: the model alone), ties broken at random,
    among the actions ``mask`` permits (``info["action_mask"]``; default: those
    the agent's meaning permits). No learning: train a table with ``train`` and
    pass it to combine both.

    Parameters
    ----------
    model_file
        A ``.sign`` path, its text or a loaded model.
    world, agent
        The world block and the agent sign (as for ``semiotics/Foraging-v0``).
    lookahead
        Steps of lookahead, 1 .. 3.
    gamma
        The discount of the lookahead.
    table
        Q values (n_states, n_actions) or the table's shape (*state_axes, n_actions), for the leaves.
    seed
        Seeds the tie-breaking.

    Examples
    --------
    >>> planner = SignPlanner("examples/paper.sign", "paper", "typeB")
    >>> planner.observer.readings(planner.state([0, 0, 2, 2, 2]))
    ('agent', 'food', 'empty', 'empty', 'empty')
    >>> planner.action_values([0, 0, 2, 2, 2]).tolist()   # left, right, up, down, stay
    [0.0, 0.0, 1.0, 0.0, 0.0]
    >>> planner([0, 0, 2, 2, 2])   # the food is up: go up
    2
    """

    def __init__(self, model_file: Any, world: str = "paper", agent: str = "typeB", lookahead: int = 1,
                 gamma: float = 0.9, table: np.ndarray | None = None, seed: int = 0) -> None:
        from semiotics.logic.inference import evaluate
        from semiotics.model import Model, load
        from semiotics.model.settings import MAX_LOOKAHEAD
        from semiotics.worlds.sensing import build_observer

        if isinstance(lookahead, bool) or not isinstance(lookahead, (int, np.integer)) or \
                not 1 <= lookahead <= MAX_LOOKAHEAD:
            raise ConfigurationError(f"lookahead must be an integer in 1..{MAX_LOOKAHEAD}, not {lookahead!r}")
        if isinstance(gamma, bool) or not isinstance(gamma, (int, float)) or not 0.0 <= gamma <= 1.0:
            raise ConfigurationError(f"gamma must be a number in [0, 1], not {gamma!r}")
        if isinstance(model_file, Model):
            loaded = model_file
        elif isinstance(model_file, (str, os.PathLike)):
            loaded = load(model_file)
        else:
            raise ConfigurationError(f"model_file must be a Model, a path or source text, not {type(model_file).__name__}")
        interpretation = evaluate(loaded)
        self.observer = build_observer(interpretation, agent, loaded.world(world))
        learner = LearnerSpec("planner", lookahead=int(lookahead), model="signs")
        fixed = learner_model(interpretation, learner, self.observer)
        n_states, n_actions = self.observer.n_states, len(self.observer.actions)
        self.model = world_model(int(lookahead), 0, "signs", fixed, 1, n_states * n_actions, agent, n_actions)
        self.acting = acting_arrays([self.observer])
        q = np.zeros((n_states, n_actions)) if table is None else np.asarray(table, dtype=np.float64)
        if q.size != n_states * n_actions or not np.isfinite(q).all():
            raise ConfigurationError(f"the table must hold {n_states} x {n_actions} finite values "
                                     f"(the states and actions of '{agent}'), not shape {q.shape}")
        self.q = np.ascontiguousarray(q.reshape(1, -1))
        refresh_all(self.model, self.q, 0, n_actions, self.acting, 0)
        self.gamma = float(gamma)
        self.values = np.zeros((1, n_actions))
        self.rng = np.random.default_rng(seed)

    def state(self, observation: Any) -> int:
        """The table index of an observation (readings in percept order)."""
        readings = np.asarray(observation, dtype=np.int64).reshape(-1)
        shape = self.observer.shape
        if readings.shape != (len(shape),) or (readings < 0).any() or (readings >= np.array(shape)).any():
            raise ConfigurationError(f"an observation of '{self.observer.agent}' is {len(shape)} readings below "
                                     f"{list(shape)}, not {readings.tolist()}")
        return int(np.ravel_multi_index(tuple(readings), shape)) if shape else 0

    def action_values(self, observation: Any) -> np.ndarray:
        """The planned value of every action in an observation (0 where the meaning forbids it)."""
        s = self.state(observation)
        n = self.values.shape[1]
        plan_values(self.model, self.q, 0, s, n, self.acting, 0, self.gamma, self.values)
        return self.values[0].copy()

    def __call__(self, observation: Any, mask: Any = None) -> int:
        values = self.action_values(observation)
        n = values.shape[0]
        s = self.state(observation)
        permitted = self.observer.permitted(s) if mask is None else np.flatnonzero(np.asarray(mask).reshape(-1))
        if mask is not None and (np.asarray(mask).reshape(-1).shape != (n,) or not len(permitted)):
            raise ConfigurationError(f"the mask must give {n} actions with at least one permitted, not {mask!r}")
        top = values[permitted].max()
        ties = permitted[values[permitted] == top]
        return int(ties[0] if len(ties) == 1 else ties[self.rng.integers(len(ties))])
