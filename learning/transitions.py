"""Recorded experience: the counted transitions (state, action, next state, reward) of training runs.

Training records them when asked (``train(..., record_transitions=True)``,
``train_team``): the compiled loop counts
each agent's steps in a hash table (:class:`~semiotics.learning.engine.Record`),
the reference in a dict, and both give the same :class:`Transitions`, rows
sorted by (run, state, action, next state, reward). The reward of a step is
part of its row, so the observed rewards per (state, action) are sums over
rows (:meth:`Transitions.rewards`).

Saved files: :mod:`semiotics.learning.transition_files`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from semiotics.errors import ConfigurationError
from semiotics.learning.engine import Record, regrow
from semiotics.limits import current_limits, how_to_raise

__all__ = ["Transitions", "COLUMNS", "empty_record", "ensure_room", "from_record", "from_counts",
           "check_key_range", "room", "describe", "run_rows", "from_run_rows", "ROW_COLUMNS"]

COLUMNS = ("run", "state", "action", "next", "reward", "count")

#: The columns of one run's rows (:func:`run_rows`): :data:`COLUMNS` without ``run``.
ROW_COLUMNS = COLUMNS[1:]


@dataclass(frozen=True, eq=False)
class Transitions:
    """One agent's counted transitions over ``runs`` runs, one row per distinct
    (run, state, action, next state, reward), sorted; ``count`` >= 1.

    States are the flat indexes of the agent's table (C order over its sensors'
    alphabets); ``sensors``, ``alphabets`` and ``actions`` name them.
    """

    agent: str
    sensors: tuple[str, ...]
    alphabets: tuple[tuple[str, ...], ...]
    actions: tuple[str, ...]
    runs: int
    run: np.ndarray
    state: np.ndarray
    action: np.ndarray
    next: np.ndarray
    reward: np.ndarray
    count: np.ndarray

    @property
    def n_states(self) -> int:
        return math.prod(len(a) for a in self.alphabets)

    @property
    def steps(self) -> int:
        """Steps recorded, all runs together."""
        return int(self.count.sum())

    def of_run(self, k: int) -> Transitions:
        """The rows of run k alone (as a one-run :class:`Transitions`)."""
        if not 0 <= k < self.runs:
            raise ConfigurationError(f"run {k} is out of range: the transitions hold {self.runs} runs")
        keep = self.run == k
        return Transitions(self.agent, self.sensors, self.alphabets, self.actions, 1, np.zeros(int(keep.sum()), np.int64),
                           self.state[keep], self.action[keep], self.next[keep], self.reward[keep], self.count[keep])

    def rewards(self) -> tuple[np.ndarray, np.ndarray]:
        """Per (state, action), over every run: the steps taken and the reward gathered,
        two int64 arrays (n_states, n_actions)."""
        shape = (self.n_states, len(self.actions))
        taken = np.zeros(shape, dtype=np.int64)
        gathered = np.zeros(shape, dtype=np.int64)
        np.add.at(taken, (self.state, self.action), self.count)
        np.add.at(gathered, (self.state, self.action), self.count * self.reward)
        return taken, gathered

    def readings(self, states: np.ndarray) -> np.ndarray:
        """The sensors' reading indexes of flat ``states``, shape (len(states), sensors)."""
        shape = tuple(len(a) for a in self.alphabets)
        return np.stack(np.unravel_index(np.asarray(states, dtype=np.int64), shape), axis=1) if shape else \
            np.zeros((len(states), 0), dtype=np.int64)


def check_key_range(agent: str, n_states: int, n_actions: int) -> None:
    """Refuse an agent whose packed transition keys would overflow int64."""
    if n_states * n_actions * n_states * 2 >= 2**62:
        raise ConfigurationError(f"the transitions of '{agent}' cannot be recorded: {n_states} states x "
                                 f"{n_actions} actions x {n_states} next states overflow the packed keys")


def empty_record(runs: int, n_states: Sequence[int], capacity: int = 1024) -> Record:
    """An empty :class:`Record` for ``runs`` runs of agents with ``n_states`` states."""
    m = len(n_states)
    slots = np.zeros((runs, m, capacity, 2), dtype=np.int64)
    slots[..., 0] = -1
    return Record(slots, np.zeros((runs, m), dtype=np.int64), np.array(n_states, dtype=np.int64))


def room(record: Record) -> int:
    """How many steps every table of ``record`` takes before it is more than three quarters full."""
    return record.slots.shape[2] * 3 // 4 - int(record.used.max(initial=0))


def ensure_room(record: Record, steps: int) -> Record:
    """``record``, or a copy twice or more as large, with room for ``steps`` more steps or at
    least an eighth of its capacity (tables stay small, so they stay in the caches).

    Raises
    ------
    ConfigurationError
        When the tables would pass the limit ``max_table_entries``.
    """
    capacity = record.slots.shape[2]
    used = int(record.used.max(initial=0))
    grown = capacity
    while grown * 3 // 4 - used < min(steps, grown // 8):
        grown *= 2
    if grown == capacity:
        return record
    runs, m = record.used.shape
    bound = current_limits().max_table_entries
    if runs * m * grown > bound:
        raise ConfigurationError(f"recording transitions needs {runs * m * grown} hash entries, above the limit "
                                 f"max_table_entries = {bound}", None, how_to_raise("max_table_entries"))
    new = empty_record(runs, record.n_states.tolist(), grown)
    regrow(record, new)
    return new


def _rows(keys: np.ndarray, counts: np.ndarray, n_states: int, n_actions: int, run: int) -> list[np.ndarray]:
    order = np.argsort(keys, kind="stable")
    keys, counts = keys[order], counts[order]
    reward = keys % 2
    rest = keys // 2
    nxt = rest % n_states
    rest //= n_states
    return [np.full(len(keys), run, dtype=np.int64), rest // n_actions, rest % n_actions, nxt, reward,
            counts.astype(np.int64)]


def _build(columns: list[list[np.ndarray]], describe: Mapping[str, Any], runs: int) -> Transitions:
    joined = [np.concatenate(c) if c else np.zeros(0, dtype=np.int64) for c in columns]
    return Transitions(describe["agent"], tuple(describe["sensors"]), tuple(tuple(a) for a in describe["alphabets"]),
                       tuple(describe["actions"]), runs, *joined)


def describe(observer: Any) -> dict[str, Any]:
    """The agent, sensors, alphabets and actions of an observer, as a :class:`Transitions` names them."""
    return {"agent": observer.agent, "sensors": tuple(observer.sensors),
            "alphabets": tuple(a for _, a in observer.axes), "actions": tuple(observer.actions.names)}


def from_record(record: Record, i: int, observer: Any) -> Transitions:
    """Agent i's transitions out of the compiled loop's record (every run)."""
    columns: list[list[np.ndarray]] = [[] for _ in COLUMNS]
    n_states, n_actions = int(record.n_states[i]), len(observer.actions)
    for r in range(record.slots.shape[0]):
        keys, counts = record.slots[r, i, :, 0], record.slots[r, i, :, 1]
        used = keys != -1
        for c, part in zip(columns, _rows(keys[used], counts[used], n_states, n_actions, r), strict=True):
            c.append(part)
    return _build(columns, describe(observer), record.slots.shape[0])


def from_counts(counted: Sequence[Mapping[tuple[int, int, int, int], int]], observer: Any) -> Transitions:
    """The transitions of the reference's dicts, one per run: (state, action, next, reward) -> count."""
    columns: list[list[np.ndarray]] = [[] for _ in COLUMNS]
    n_states, n_actions = observer.n_states, len(observer.actions)
    for r, per_run in enumerate(counted):
        keys = np.array([((s * n_actions + a) * n_states + s2) * 2 + w for (s, a, s2, w) in per_run], dtype=np.int64)
        counts = np.array(list(per_run.values()), dtype=np.int64)
        for c, part in zip(columns, _rows(keys, counts, n_states, n_actions, r), strict=True):
            c.append(part)
    return _build(columns, describe(observer), len(counted))


def run_rows(transitions: Transitions, k: int) -> np.ndarray:
    """Run k's rows as one int64 array (rows, 5) of :data:`ROW_COLUMNS` (an experiment's run file keeps them).

    Examples
    --------
    >>> t = Transitions("a", ("s",), (("x", "y"),), ("go",), 2, np.array([0, 1]), np.array([0, 1]),
    ...                 np.array([0, 0]), np.array([1, 0]), np.array([0, 1]), np.array([4, 2]))
    >>> run_rows(t, 1).tolist()
    [[1, 0, 0, 1, 2]]
    >>> info = {"agent": "a", "sensors": ("s",), "alphabets": (("x", "y"),), "actions": ("go",)}
    >>> from_run_rows([run_rows(t, 0), run_rows(t, 1)], info).count.tolist()
    [4, 2]
    """
    one = transitions.of_run(k)
    return np.stack([getattr(one, name) for name in ROW_COLUMNS], axis=1).astype(np.int64)


def from_run_rows(parts: Sequence[np.ndarray], info: Mapping[str, Any]) -> Transitions:
    """The :class:`Transitions` of runs 0 .. len(parts) - 1 from their :func:`run_rows`; ``info`` names the
    agent, sensors, alphabets and actions (:func:`describe`)."""
    columns: list[list[np.ndarray]] = [[] for _ in COLUMNS]
    for r, rows in enumerate(parts):
        rows = np.asarray(rows, dtype=np.int64).reshape(-1, len(ROW_COLUMNS))
        columns[0].append(np.full(len(rows), r, dtype=np.int64))
        for c, j in zip(columns[1:], range(len(ROW_COLUMNS)), strict=True):
            c.append(rows[:, j])
    return _build(columns, info, len(parts))
