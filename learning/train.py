"""``train`` and ``train_team``: R independent runs of one agent, or of a team of M agents, in fresh worlds.

One agent is a team of one: both run the one compiled loop of
:mod:`semiotics.learning.engine`. Each run gets its own child of
``numpy.random.SeedSequence(seed)``: the generator of its child 0 draws the
agents' initial tables one after another in agent order (each its learner's
``init``), and the run's counter-based stream, seeded from the run's seed,
generates the world (:func:`~semiotics.worlds.foraging.grid.generate`) and then drives
the dynamics and every agent's policy. A run's result depends only on the
seed and its run index, so any ``jobs`` value gives bit-identical results.

Online transfer (``share_every=N``): after every N steps (not after the last
step) each agent j receives the experience of every other agent i through the
mapping from i to j (:func:`~semiotics.network.mapping.build_mapping`, by
sensor name; a target sensor the source lacks is broadcast), merged
count-weighted with its own:

    Q_j(s, a) <- (c_j(s, a) Q_j(s, a) + sum_i sum_{s_i, a_i} c_i(s_i, a_i) Q_i(s_i, a_i))
                 / (c_j(s, a) + sum_i sum_{s_i, a_i} c_i(s_i, a_i))

the sums over the source states ``s_i`` that target state ``s`` generates and
the source actions ``a_i`` that correspond to ``a`` (Eq. 6,
:func:`~semiotics.learning.transfer.transfer` ``weighted``, with the target's
own entry as one more source); a source's forbidden actions (its meaning's
mask) never count and a target's forbidden entries keep their values; an
entry no source experienced keeps its value. Every agent's table is read
before any is changed, so the order of agents does not matter. Visit counts
stay each agent's own visits: received experience is not counted again and so
never echoes back at the next share. The merge runs inside the compiled loop
(:func:`~semiotics.learning.engine.merge`) over index arrays built once
(:func:`sharing_arrays`); its sums run in a fixed order (target entry, then
source agent, source state, source action), so a run is reproducible bit for
bit, and equal to :func:`~semiotics.learning.transfer.experience`'s sums up to
floating-point rounding.
"""

from __future__ import annotations

import itertools
import math
import multiprocessing
import sys
from collections.abc import Callable, Sequence
from concurrent.futures import Executor, ProcessPoolExecutor
from dataclasses import dataclass
from typing import Any

import numpy as np

from semiotics.errors import ConfigurationError, DataError
from semiotics.learning.engine import Carry, Record, Sharing, Tables, Traces, advance, begin, no_record, share
from semiotics.learning.models import Fixed, WorldModel, no_fixed
from semiotics.learning.models import world_model as model_arrays
from semiotics.learning.policy import acting_arrays, policy_arrays
from semiotics.learning.transitions import (
    Transitions,
    check_key_range,
    empty_record,
    ensure_room,
    from_record,
    room,
)
from semiotics.learning.workers import worker_pool
from semiotics.limits import current_limits, how_to_raise
from semiotics.model.settings import check_episodes, check_limit
from semiotics.model.specs import InitSpec, LearnerSpec, WorldSpec
from semiotics.network.mapping import Mapping, build_mapping
from semiotics.worlds.core import (
    Generated,
    Observer,
    PyStream,
    Worlds,
    child,
    common_layout,
    pack_sensing,
    reset,
    run_seeds,
    world_arrays,
)

__all__ = ["train", "train_team", "Budget", "Result", "TeamResult", "initial_tables", "initial_team_tables",
           "prepare_runs", "prepare_team", "run_engine", "run_team_engine", "Setup", "process_pool",
           "sharing_mappings", "sharing_arrays", "table_bases", "unpack"]


@dataclass(frozen=True, eq=False)
class Result:
    """What ``train`` produced.

    Attributes
    ----------
    food
        Food gathered per episode (step bin), shape (runs, episodes).
    q, counts
        Final tables and visit counts, shape (runs, *state_axes, n_actions).
    transitions
        With ``record_transitions``, every run's counted transitions
        (:class:`~semiotics.learning.transitions.Transitions`), else None.
    """

    agent: str
    learner: LearnerSpec
    world: WorldSpec
    steps: int
    episode: int
    seed: int
    food: np.ndarray
    q: np.ndarray
    counts: np.ndarray
    sensors: tuple[str, ...]
    alphabets: tuple[tuple[str, ...], ...]
    actions: tuple[str, ...]
    transitions: Transitions | None = None

    @property
    def runs(self) -> int:
        return int(self.food.shape[0])


@dataclass(frozen=True, eq=False)
class TeamResult:
    """What ``train_team`` produced: per agent, food per episode (runs, M, episodes)
    and each agent's final tables and counts (runs, *its state axes, its actions)."""

    agents: tuple[str, ...]
    learners: tuple[LearnerSpec, ...]
    steps: int
    episode: int
    share_every: int | None
    food: np.ndarray
    q: tuple[np.ndarray, ...]
    counts: tuple[np.ndarray, ...]
    transitions: tuple[Transitions, ...] | None = None


@dataclass(frozen=True)
class Budget:
    """How long to learn: ``runs`` independent runs of ``steps`` steps, food
    counted per ``episode`` steps."""

    steps: int
    runs: int = 1
    episode: int = 1000

    def check(self) -> None:
        """Raise :class:`ConfigurationError` unless every number is a positive integer within the limits."""
        for name in ("steps", "runs", "episode"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value <= 0:
                raise ConfigurationError(f"{name} must be a positive integer, not {value!r}")
        check_limit("steps", int(self.steps), "max_steps")
        check_limit("runs", int(self.runs), "max_runs")
        check_episodes(int(self.steps), int(self.episode))

    @property
    def episodes(self) -> int:
        """Bins of the food curve (the last one shorter when steps is not a multiple of episode)."""
        return -(-self.steps // self.episode)


def _init_table(init: InitSpec, n_states: int, n_actions: int, rng: np.random.Generator) -> np.ndarray:
    if init.kind == "uniform":
        return rng.uniform(init.low, init.high, size=(n_states, n_actions))
    if init.kind == "constant":
        return np.full((n_states, n_actions), init.low, dtype=np.float64)
    return np.zeros((n_states, n_actions), dtype=np.float64)


def initial_tables(learner: LearnerSpec, n_states: int, n_actions: int,
                   seeds: list[np.random.SeedSequence]) -> np.ndarray:
    """One agent's initial table for each run, shape (runs, n_states, n_actions):
    :func:`initial_team_tables` for a team of one (the name kept for one agent's callers)."""
    return _initial([(n_states, n_actions)], [learner], seeds).reshape(len(seeds), n_states, n_actions)


def table_bases(observers: Sequence[Observer]) -> tuple[np.ndarray, int]:
    """Where each agent's table starts in a packed row, and the row's length."""
    sizes = [o.n_states * len(o.actions) for o in observers]
    return np.array([sum(sizes[:i]) for i in range(len(sizes))], dtype=np.int64), sum(sizes)


def unpack(row: np.ndarray, observers: Sequence[Observer]) -> list[np.ndarray]:
    """Agent by agent, the tables in one packed row, shaped (*state axes, actions) (views)."""
    bases, _ = table_bases(observers)
    return [row[b:b + o.n_states * len(o.actions)].reshape(*o.shape, len(o.actions))
            for b, o in zip(bases.tolist(), observers, strict=True)]


def initial_team_tables(observers: Sequence[Observer], learners: Sequence[LearnerSpec],
                        seeds: Sequence[np.random.SeedSequence]) -> np.ndarray:
    """Each run's packed initial tables (runs, total): run r's generator, from
    child 0 of its seed, draws agent 0's table, then agent 1's, ... (one agent: :func:`initial_tables`)."""
    return _initial([(o.n_states, len(o.actions)) for o in observers], learners, seeds)


def _initial(sizes: Sequence[tuple[int, int]], learners: Sequence[LearnerSpec],
             seeds: Sequence[np.random.SeedSequence]) -> np.ndarray:
    """The packed initial tables of agents of ``sizes`` (states, actions), (runs, total)."""
    q = np.zeros((len(seeds), sum(n * a for n, a in sizes)))
    for r, seed in enumerate(seeds):
        # child(), not spawn(): the same seeds must always give the same tables.
        rng = np.random.default_rng(child(seed, 0))
        at = 0
        for (n_states, n_actions), learner in zip(sizes, learners, strict=True):
            q[r, at:at + n_states * n_actions] = _init_table(learner.init, n_states, n_actions, rng).ravel()
            at += n_states * n_actions
    return q


def _stream_seed(seed: np.random.SeedSequence) -> int:
    return int(seed.generate_state(1, np.uint64)[0])


@dataclass(frozen=True, eq=False)
class Setup:
    """A prepared batch of runs of M >= 1 agents (one agent is a team of one):
    each run's generated world and its stream state after the generation."""

    observers: tuple[Observer, ...]
    learners: tuple[LearnerSpec, ...]
    worlds: list[Generated]
    states: np.ndarray  # uint64 stream state of each run after world generation
    fixed: Fixed | None = None  # a planning learner's fixed world model (semiotics.learning.models)

    @property
    def observer(self) -> Observer:
        """The first agent's observer (the only one of a batch of one agent)."""
        return self.observers[0]

    @property
    def learner(self) -> LearnerSpec:
        """The first agent's learner."""
        return self.learners[0]

    def part(self, a: int, b: int) -> Setup:
        """Runs ``a`` .. ``b - 1`` of the batch."""
        return Setup(self.observers, self.learners, self.worlds[a:b], self.states[a:b], self.fixed)


def prepare_runs(observer: Observer | Sequence[Observer], learner: LearnerSpec | Sequence[LearnerSpec],
                 seeds: Sequence[np.random.SeedSequence]) -> Setup:
    """Generate each run's world from its stream, in the run's order of draws
    (one agent, or sequences of the agents' observers and learners)."""
    observers = (observer,) if isinstance(observer, Observer) else tuple(observer)
    learners = (learner,) if isinstance(learner, LearnerSpec) else tuple(learner)
    worlds, states = [], []
    for seed in seeds:
        stream = PyStream(_stream_seed(seed))
        worlds.append(reset(observers[0].layout, stream, len(observers)))
        states.append(stream.state)
    return Setup(observers, learners, worlds, np.array(states, dtype=np.uint64))


def prepare_team(observers: Sequence[Observer], seeds: Sequence[np.random.SeedSequence]
                 ) -> tuple[list[Generated], np.ndarray]:
    """:func:`prepare_runs`'s worlds and stream states (the name kept for the team's callers)."""
    setup = prepare_runs(observers, (), seeds)
    return setup.worlds, setup.states


#: Agent-steps per chunk of the compiled loop (all runs together): small enough
#: that Ctrl-C and progress are answered within a fraction of a second.
CHUNK_ENV_STEPS = 4_000_000


def run_team_engine(observers: Sequence[Observer], learners: Sequence[LearnerSpec], worlds: Worlds,
                    q: np.ndarray, counts: np.ndarray, steps: int, episode: int, record: bool = False,
                    sharing: Sharing | None = None, on_chunk: Callable[[int], None] | None = None,
                    transitions: list[Record] | None = None, fixed: Fixed | None = None) -> Traces:
    """Run the compiled loop on packed tables ``q``/``counts`` (R, total), in place.

    A planning learner (``plan ...``, one agent alone) plans with ``fixed``
    (:mod:`semiotics.learning.models`) and what it learns in the loop.

    The loop runs in chunks of steps; between chunks Python answers signals
    (Ctrl-C) and ``on_chunk`` is called with the steps done so far. With
    ``transitions`` (a list), the steps are also counted as transitions
    (:class:`~semiotics.learning.engine.Record`), which is appended to it.
    """
    runs, m = worlds.agents.shape[0], len(observers)
    bases, _ = table_bases(observers)
    tables = Tables(q, counts, bases)
    seeing, acting, policy = pack_sensing(observers), acting_arrays(observers), policy_arrays(learners)
    carry = Carry(np.zeros((runs, m), dtype=np.int64), np.zeros((runs, m), dtype=np.int64))
    trace = steps if record else 0
    traces = Traces(np.zeros((runs, m, -(-steps // episode)), dtype=np.int64),
                    np.zeros((runs, m, trace), dtype=np.int64), np.zeros((runs, m, trace), dtype=np.int64))
    planner = _world_model(observers, learners, runs, fixed)
    begin(tables, worlds, seeing, policy, acting, carry)
    chunk = max(1, CHUNK_ENV_STEPS // max(1, runs * m))
    if transitions is not None:
        for o in observers:
            check_key_range(o.agent, o.n_states, len(o.actions))
        counted = empty_record(runs, [o.n_states for o in observers])
    else:
        counted = no_record(runs, m)
    every = sharing.every if sharing is not None else 0
    bounds = sorted({*range(0, steps, chunk), *(range(every, steps, every) if every else ()), steps})
    for first, last in itertools.pairwise(bounds):
        at = first
        while at < last:  # (recording: each call takes as many steps as its hash tables have room for)
            stop = last
            if transitions is not None:
                counted = ensure_room(counted, last - at)
                stop = min(last, at + room(counted))
            advance(tables, worlds, seeing, acting, policy, carry, at, stop, episode, traces, counted, planner)
            at = stop
        if sharing is not None and every and last % every == 0 and last < steps:
            share(tables, acting, sharing)
        if on_chunk is not None and (last % chunk == 0 or last == steps):
            on_chunk(last)
    if transitions is not None:
        transitions.append(counted)
    return traces


def _world_model(observers: Sequence[Observer], learners: Sequence[LearnerSpec], runs: int,
                 fixed: Fixed | None) -> WorldModel:
    """The loop's world model: a planning learner's, or one that plans nothing."""
    planning = [x for x in learners if x.plans]
    if planning and len(learners) > 1:
        raise ConfigurationError(f"learner '{planning[0].name}' plans with a world model, which only an agent "
                                 "alone in its world can do for now", planning[0].position)
    if not planning:
        return model_arrays(0, 0, "signs", no_fixed(), runs, 0)
    learner, o = planning[0], observers[0]
    return model_arrays(learner.lookahead, learner.dyna, learner.model, fixed, runs, o.n_states * len(o.actions),
                        o.agent, len(o.actions))


def run_engine(setup: Setup, q: np.ndarray, counts: np.ndarray, steps: int, episode: int,
               record: bool = False, on_chunk: Callable[[int], None] | None = None,
               transitions: list[Record] | None = None) -> dict[str, np.ndarray]:
    """Run the compiled loop on a prepared batch of one agent (``q`` and
    ``counts``, (runs, n_states, n_actions), updated in place): :func:`run_team_engine`
    for a team of one, its arrays reshaped (the name kept for one agent's callers).

    Returns, by name, the arrays the engine filled: ``food`` (runs, episodes),
    and with ``record`` the ``positions`` and ``rewards`` of every step, and the
    final ``agents`` and stream ``states``.
    """
    runs = len(setup.worlds)
    worlds = world_arrays(setup.worlds, setup.states)
    flat_q, flat_counts = q.reshape(runs, -1), counts.reshape(runs, -1)
    traces = run_team_engine(setup.observers, setup.learners, worlds, flat_q, flat_counts, steps, episode,
                             record, on_chunk=on_chunk, transitions=transitions, fixed=setup.fixed)
    if not np.shares_memory(flat_q, q):  # (a table that was not contiguous)
        q[...] = flat_q.reshape(q.shape)
        counts[...] = flat_counts.reshape(counts.shape)
    return {"food": traces.food[:, 0], "positions": traces.positions[:, 0], "rewards": traces.rewards[:, 0],
            "agents": worlds.agents[:, 0], "states": worlds.streams}


def _worker(payload: tuple[Setup, np.ndarray, int, int, bool]
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray, Transitions | None]:
    setup, q, steps, episode, recording = payload
    counts = np.zeros(q.shape, dtype=np.int64)
    records: list[Record] | None = [] if recording else None
    out = run_engine(setup, q, counts, steps, episode, transitions=records)
    return q, counts, out["food"], from_record(records[0], 0, setup.observer) if records else None


def _joined(parts: Sequence[Transitions]) -> Transitions:
    """The transitions of consecutive batches of runs as one (run indexes shifted)."""
    first, offset = parts[0], 0
    columns: list[list[np.ndarray]] = [[] for _ in range(6)]
    for part in parts:
        for c, name in zip(columns, ("run", "state", "action", "next", "reward", "count"), strict=True):
            c.append(getattr(part, name) + (offset if name == "run" else 0))
        offset += part.runs
    return Transitions(first.agent, first.sensors, first.alphabets, first.actions, offset,
                       *(np.concatenate(c) for c in columns))


def _context() -> Any:
    # fork keeps the workers' start cheap (no re-import, compiled code shared);
    # elsewhere spawn is the safe choice.
    if sys.platform.startswith("linux"):
        return multiprocessing.get_context("fork")
    return multiprocessing.get_context("spawn")  # pragma: no cover


def process_pool(jobs: int) -> ProcessPoolExecutor:
    """A pool of ``jobs`` worker processes for repeated ``train`` calls."""
    return worker_pool(jobs, _context())


def _chunks(n: int, jobs: int) -> list[tuple[int, int]]:
    jobs = max(1, min(jobs, n))
    bounds = np.linspace(0, n, jobs + 1).astype(int)
    return [(int(a), int(b)) for a, b in zip(bounds[:-1], bounds[1:], strict=True) if b > a]


def _seeds(seed: int | np.random.SeedSequence | list[np.random.SeedSequence], runs: int) -> list[np.random.SeedSequence]:
    if isinstance(seed, (list, tuple)):
        if len(seed) != runs:
            raise ConfigurationError(f"{len(seed)} seeds given for {runs} runs")
        return list(seed)
    return run_seeds(seed, runs)


def train(
    observer: Observer,
    learner: LearnerSpec,
    budget: Budget,
    seed: int | np.random.SeedSequence | list[np.random.SeedSequence] = 0,
    initial_table: np.ndarray | None = None,
    *,
    jobs: int = 1,
    progress: Callable[[int], None] | None = None,
    executor: Executor | None = None,
    record_transitions: bool = False,
    world_model: Fixed | None = None,
) -> Result:
    """Train ``budget.runs`` independent learners of one agent for ``budget.steps`` steps each.

    Parameters
    ----------
    observer
        The agent in its world (:func:`semiotics.worlds.sensing.build_observer`):
        sensors, actions and the world's layout.
    learner
        The learner's settings (``model.learner(NAME)``).
    budget
        Steps per run, number of runs, and the bin size of the food curve.
    seed
        An integer or a SeedSequence (run i uses its i-th spawned child), or
        a list of one SeedSequence per run.
    initial_table
        A table of shape (*state_axes, n_actions) for every run, or
        (runs, *state_axes, n_actions); default: the learner's ``init``.
    jobs
        Worker processes; any value gives bit-identical results.
    progress
        Called with the number of runs finished so far.
    executor
        An executor to use instead of starting a process pool (for repeated
        calls, or a Dask client's ``get_executor()``).
    record_transitions
        Also count every run's transitions (``Result.transitions``); the
        tables and food are the same either way.
    world_model
        For a learner that plans with ``model signs``, ``both`` or ``from
        AGENT``, the fixed part of its model
        (:func:`semiotics.learning.planning.learner_model` builds it).

    Returns
    -------
    Result

    Examples
    --------
    >>> from semiotics import load
    >>> from semiotics.logic import evaluate
    >>> from semiotics.worlds.sensing import build_observer
    >>> model = load("examples/paper.sign")
    >>> observer = build_observer(evaluate(model), "typeB", model.world("paper"))
    >>> result = train(observer, model.learner("greedy"), Budget(steps=2000, runs=2), seed=1)
    >>> result.food.shape, result.q.shape
    ((2, 2), (2, 1, 3, 3, 3, 3, 5))
    >>> int(result.counts.sum())
    4000
    >>> recorded = train(observer, model.learner("greedy"), Budget(steps=2000, runs=2), seed=1,
    ...                  record_transitions=True)
    >>> bool((recorded.q == result.q).all()), recorded.transitions.steps
    (True, 4000)
    """
    budget.check()
    if isinstance(jobs, bool) or not isinstance(jobs, (int, np.integer)) or jobs <= 0:
        raise ConfigurationError(f"jobs must be a positive integer, not {jobs!r}")
    steps, runs, episode = budget.steps, budget.runs, budget.episode
    seeds = _seeds(seed, runs)
    n_actions = len(observer.actions)
    if initial_table is None:
        q = initial_tables(learner, observer.n_states, n_actions, seeds)
    else:
        q = _check_initial(np.asarray(initial_table), observer, runs)
    setup = prepare_runs(observer, learner, seeds)
    if learner.plans:
        _world_model([observer], [learner], 1, world_model)  # (checked before the pool starts)
        setup = Setup(setup.observers, setup.learners, setup.worlds, setup.states, world_model)
    counts = np.zeros(q.shape, dtype=np.int64)
    food = np.zeros((runs, budget.episodes), dtype=np.int64)
    chunks = _chunks(runs, jobs)
    recorded: Transitions | None = None
    if len(chunks) == 1:
        records: list[Record] | None = [] if record_transitions else None
        out = run_engine(setup, q, counts, steps, episode, transitions=records)
        food[:] = out["food"]
        if records:
            recorded = from_record(records[0], 0, observer)
        if progress:
            progress(runs)
    else:
        payloads = [(setup.part(a, b), q[a:b].copy(), steps, episode, bool(record_transitions)) for a, b in chunks]
        done = 0
        parts: list[Transitions] = []
        pool = executor or worker_pool(len(chunks), _context())
        try:
            for (a, b), (q_part, c_part, f_part, t_part) in zip(chunks, pool.map(_worker, payloads), strict=True):
                q[a:b], counts[a:b], food[a:b] = q_part, c_part, f_part
                if t_part is not None:
                    parts.append(t_part)
                done += b - a
                if progress:
                    progress(done)
        finally:
            if executor is None:
                pool.shutdown()
        recorded = _joined(parts) if parts else None
    shape = (runs, *observer.shape, n_actions)
    return Result(observer.agent, learner, observer.world, steps, episode,
                  int(seed) if isinstance(seed, (int, np.integer)) else -1,
                  food, q.reshape(shape), counts.reshape(shape), observer.sensors,
                  tuple(a for _, a in observer.axes), observer.actions.names, recorded)


def _check_initial(table: np.ndarray, obs: Observer, runs: int) -> np.ndarray:
    n_actions = len(obs.actions)
    per_run = (*obs.shape, n_actions)
    if table.dtype == object or not np.issubdtype(table.dtype, np.number):
        raise DataError(f"an initial table must hold numbers, not {table.dtype}")
    if table.shape == per_run:
        out = np.broadcast_to(table.reshape(1, obs.n_states, n_actions), (runs, obs.n_states, n_actions))
        return np.ascontiguousarray(out, dtype=np.float64)
    if table.shape == (runs, *per_run):
        return np.ascontiguousarray(table.reshape(runs, obs.n_states, n_actions), dtype=np.float64)
    raise DataError(f"initial table for {obs.agent} must have shape {per_run} (or {(runs, *per_run)}), not {table.shape}")


def sharing_mappings(interpretation, observers: Sequence[Observer]) -> dict[tuple[int, int], Mapping]:  # type: ignore[no-untyped-def]
    """The mapping from agent i to agent j for every ordered pair of a team (i != j).

    Raises
    ------
    ConfigurationError
        When an agent is a problem-space agent (it has no sensors to match).
    """
    for o in observers:
        if o.coordinates:
            raise ConfigurationError(f"'{o.agent}' is a problem-space agent: it cannot share experience")
    cache: dict[tuple[str, str], Mapping] = {}
    out = {}
    for i, source in enumerate(observers):
        for j, target in enumerate(observers):
            if i != j:
                key = (source.agent, target.agent)
                if key not in cache:
                    cache[key] = build_mapping(interpretation, source.agent, target.agent, unmatched="broadcast")
                out[(i, j)] = cache[key]
    return out


def _groups(mapping: Mapping) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The target states grouped by the source states they generate: each target
    state's group, and the CSR (pointers, source states in C order) of the groups."""
    sizes = [axis.size for axis in mapping.source_axes]
    strides = [int(np.prod(sizes[k + 1:], dtype=np.int64)) for k in range(len(sizes))]
    matched = [t for t, k in enumerate(mapping.target_to_source) if k is not None]
    target_shape = tuple(axis.size for axis in mapping.target_axes)
    group_shape = tuple(target_shape[t] for t in matched)
    # per source axis and per reading of its target partner: the source readings, times the stride
    choices: list[list[np.ndarray]] = []
    for k, partner in enumerate(mapping.source_to_target):
        if partner is None:
            choices.append([np.arange(sizes[k], dtype=np.int64) * strides[k]])
        else:
            choices.append([np.flatnonzero(row).astype(np.int64) * strides[k] for row in mapping.value_map(partner)])
    entries = 1
    for t in matched:
        partner_axis = mapping.target_to_source[t]
        assert partner_axis is not None
        entries *= sum(len(c) for c in choices[partner_axis])
    for k, partner in enumerate(mapping.source_to_target):
        entries *= sizes[k] if partner is None else 1
    bound = current_limits().max_table_entries
    if entries > bound:
        raise ConfigurationError(f"sharing from {mapping.source} to {mapping.target} needs {entries} index entries, "
                                 f"above the limit max_table_entries = {bound}", None,
                                 how_to_raise("max_table_entries"))
    readings = np.unravel_index(np.arange(math.prod(target_shape), dtype=np.int64), target_shape)
    group = (np.ravel_multi_index(tuple(readings[t] for t in matched), group_shape) if matched
             else np.zeros(len(readings[0]) if readings else 1, dtype=np.int64))
    pieces = []
    for key in np.ndindex(*group_shape):
        at = dict(zip(matched, key, strict=True))
        acc = np.zeros(1, dtype=np.int64)
        for k, partner in enumerate(mapping.source_to_target):
            acc = np.add.outer(acc, choices[k][0 if partner is None else at[partner]]).ravel()
        pieces.append(acc)
    ptr = np.zeros(len(pieces) + 1, dtype=np.int64)
    np.cumsum([len(x) for x in pieces], out=ptr[1:])
    return group.astype(np.int64), ptr, np.concatenate(pieces)


def sharing_arrays(observers: Sequence[Observer], mappings: dict[tuple[int, int], Mapping], every: int,
                   steps: int) -> Sharing:
    """The index arrays of the compiled merge (:class:`~semiotics.learning.engine.Sharing`), built once."""
    m = len(observers)
    first = np.zeros(m + 1, dtype=np.int64)
    source: list[int] = []
    n_groups, group_base, ptr_base, act_base, sum_base = [], [], [], [], []
    groups: list[np.ndarray] = []
    ptrs: list[np.ndarray] = []
    states: list[np.ndarray] = []
    act_ptrs: list[np.ndarray] = []
    acts: list[np.ndarray] = []
    at = {"group": 0, "ptr": 0, "states": 0, "act": 0, "acts": 0, "sums": 0}
    for j, target in enumerate(observers):
        for i in range(m):
            if i == j:
                continue
            mapping = mappings[(i, j)]
            group, ptr, generated = _groups(mapping)
            source.append(i)
            n_groups.append(len(ptr) - 1)
            group_base.append(at["group"])
            groups.append(group)
            ptr_base.append(at["ptr"])
            ptrs.append(ptr + at["states"])
            states.append(generated)
            rows = [np.flatnonzero(row).astype(np.int64) for row in mapping.action_map]
            act_ptr = np.zeros(len(rows) + 1, dtype=np.int64)
            np.cumsum([len(x) for x in rows], out=act_ptr[1:])
            act_base.append(at["act"])
            act_ptrs.append(act_ptr + at["acts"])
            acts.append(np.concatenate(rows))
            sum_base.append(at["sums"])
            at["group"] += len(group)
            at["ptr"] += len(ptr)
            at["states"] += len(generated)
            at["act"] += len(act_ptr)
            at["acts"] += int(act_ptr[-1])
            at["sums"] += (len(ptr) - 1) * len(target.actions)
        first[j + 1] = len(source)

    def flat(parts: list[np.ndarray]) -> np.ndarray:
        return np.concatenate(parts) if parts else np.zeros(1, dtype=np.int64)

    def ints(values: list[int]) -> np.ndarray:
        return np.array(values or [0], dtype=np.int64)

    return Sharing(int(every), int(steps), first, ints(source), ints(n_groups), ints(group_base), flat(groups),
                   ints(ptr_base), flat(ptrs), flat(states), ints(act_base), flat(act_ptrs), flat(acts),
                   ints(sum_base), np.zeros(max(1, at["sums"])), np.zeros(max(1, at["sums"])),
                   np.array([o.n_states for o in observers], dtype=np.int64))


def train_team(interpretation, observers: Sequence[Observer], learners: Sequence[LearnerSpec],  # type: ignore[no-untyped-def]
               budget: Budget, seed: int | np.random.SeedSequence = 0,
               share_every: int | None = None, *,
               seeds: Sequence[np.random.SeedSequence] | None = None,
               record_transitions: bool = False) -> TeamResult:
    """Train ``budget.runs`` independent teams (agent i: ``observers[i]`` with ``learners[i]``).

    With ``record_transitions``, ``TeamResult.transitions`` holds each agent's
    counted transitions (every run).

    Examples
    --------
    >>> from semiotics import load
    >>> from semiotics.logic import evaluate
    >>> from semiotics.worlds.sensing import build_observer
    >>> model = load("examples/team.sign"); interp = evaluate(model)
    >>> obs = [build_observer(interp, a, model.world("paper")) for a in ("typeA", "typeB")]
    >>> greedy = model.learner("greedy")
    >>> result = train_team(interp, obs, [greedy, greedy], Budget(steps=2000, runs=2), seed=1, share_every=500)
    >>> result.food.shape, result.q[1].shape
    ((2, 2, 2), (2, 1, 4, 4, 4, 4, 5))
    >>> [int(c.sum()) for c in result.counts]
    [4000, 4000]
    """
    budget.check()
    if share_every is not None and (isinstance(share_every, bool) or not isinstance(share_every, (int, np.integer))
                                    or share_every <= 0):
        raise ConfigurationError(f"share every must be a positive number of steps, not {share_every!r}")
    if len(learners) != len(observers):
        raise ConfigurationError(f"{len(observers)} agents but {len(learners)} learners")
    team = common_layout(observers)
    sharing = None
    if share_every and len(team) > 1:
        sharing = sharing_arrays(team, sharing_mappings(interpretation, team), share_every, budget.steps)
    elif share_every:
        sharing_mappings(interpretation, team)  # (the same refusals for a team of one)
    # ``seeds``: the runs' own seeds (runs a..b of an experiment computed apart equal those of one call).
    seeds = run_seeds(seed, budget.runs) if seeds is None else list(seeds)
    if len(seeds) != budget.runs:
        raise ConfigurationError(f"{len(seeds)} seeds for {budget.runs} runs")
    q = initial_team_tables(team, learners, seeds)
    counts = np.zeros(q.shape, dtype=np.int64)
    setup = prepare_runs(team, learners, seeds)
    records: list[Record] | None = [] if record_transitions else None
    traces = run_team_engine(team, learners, world_arrays(setup.worlds, setup.states), q, counts, budget.steps,
                             budget.episode, sharing=sharing, transitions=records)
    qs = tuple(np.stack([unpack(q[r], team)[i] for r in range(budget.runs)]) for i in range(len(team)))
    cs = tuple(np.stack([unpack(counts[r], team)[i] for r in range(budget.runs)]) for i in range(len(team)))
    recorded = tuple(from_record(records[0], i, o) for i, o in enumerate(team)) if records else None
    return TeamResult(tuple(o.agent for o in team), tuple(learners), budget.steps, budget.episode, share_every,
                      traces.food, qs, cs, recorded)
