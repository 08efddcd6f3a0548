"""``train``: run R independent learners of one agent in fresh semiotics.worlds.

Each run gets its own child of ``numpy.random.SeedSequence(seed)``: one stream
initialises its table, another seeds the run's counter-based generator, which
generates the world and then drives the dynamics and the policy. A run's
result depends only on the seed and its run index, so any ``jobs`` value gives
bit-identical results.
"""

from __future__ import annotations

import multiprocessing
import sys
from collections.abc import Callable
from concurrent.futures import Executor, ProcessPoolExecutor
from dataclasses import dataclass
from typing import Any

import numpy as np

from semiotics.errors import ConfigurationError, DataError
from semiotics.learning.engine import (
    POLICY_ARGMAX,
    POLICY_SOFTMAX,
    Acting,
    Carry,
    Policy,
    Tables,
    Traces,
    advance,
    begin,
)
from semiotics.learning.workers import worker_pool
from semiotics.model.settings import check_episodes, check_limit
from semiotics.model.specs import InitSpec, LearnerSpec, WorldSpec
from semiotics.worlds.grid import Generated, generate
from semiotics.worlds.kernels import Worlds
from semiotics.worlds.observe import Observer
from semiotics.worlds.rng import PyStream, child, run_seeds

__all__ = ["train", "Budget", "Result", "initial_tables", "prepare_runs", "run_engine", "Setup", "process_pool"]


@dataclass(frozen=True, eq=False)
class Result:
    """What ``train`` produced.

    Attributes
    ----------
    food
        Food gathered per episode (step bin), shape (runs, episodes).
    q, counts
        Final tables and visit counts, shape (runs, *state_axes, n_actions).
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

    @property
    def runs(self) -> int:
        return int(self.food.shape[0])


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
    """The learner's initial table for each run, shape (runs, n_states, n_actions)."""
    if not seeds:
        return np.zeros((0, n_states, n_actions))
    # child(), not spawn(): the same seeds must always give the same tables.
    return np.stack([_init_table(learner.init, n_states, n_actions, np.random.default_rng(child(s, 0)))
                     for s in seeds])


def _stream_seed(seed: np.random.SeedSequence) -> int:
    return int(seed.generate_state(1, np.uint64)[0])


@dataclass(frozen=True, eq=False)
class Setup:
    """Everything the engine needs for a batch of runs."""

    observer: Observer
    learner: LearnerSpec
    worlds: list[Generated]
    states: np.ndarray  # uint64 stream state of each run after world generation


def prepare_runs(observer: Observer, learner: LearnerSpec, seeds: list[np.random.SeedSequence]) -> Setup:
    """Generate each run's world from its stream, in the run's order of draws."""
    worlds, states = [], []
    for seed in seeds:
        stream = PyStream(_stream_seed(seed))
        worlds.append(generate(observer.layout, stream))
        states.append(stream.state)
    return Setup(observer, learner, worlds, np.array(states, dtype=np.uint64))


def _world_arrays(setup: Setup) -> Worlds:
    runs = len(setup.worlds)
    grids = np.stack([w.grid for w in setup.worlds]) if runs else np.zeros((0, 1), np.int8)
    width = max((len(w.free) for w in setup.worlds), default=1)
    free = np.zeros((runs, width), dtype=np.int64)
    for i, w in enumerate(setup.worlds):
        free[i, : len(w.free)] = w.free
    n_free = np.array([len(w.free) for w in setup.worlds], dtype=np.int64)
    agents = np.array([w.agent for w in setup.worlds], dtype=np.int64)
    return Worlds(grids, free, n_free, agents, setup.states.copy())


def _policy(learner: LearnerSpec) -> Policy:
    kind = POLICY_ARGMAX if learner.policy == "argmax" else POLICY_SOFTMAX
    return Policy(kind, float(learner.epsilon), float(learner.temperature), float(learner.alpha),
                  float(learner.gamma), learner.update == "sarsa")


def _acting(obs: Observer) -> Acting:
    if obs.allowed is None:
        empty = np.ones((1, 1), dtype=np.bool_)
        return Acting(obs.flat_moves(), empty, np.ones(1, dtype=np.int64), False)
    allowed = np.ascontiguousarray(obs.allowed, dtype=np.bool_)
    return Acting(obs.flat_moves(), allowed, allowed.sum(axis=1).astype(np.int64), True)


#: Env-steps per chunk of the compiled loop (all runs together): small enough
#: that Ctrl-C and progress are answered within a fraction of a second.
CHUNK_ENV_STEPS = 4_000_000


def run_engine(setup: Setup, q: np.ndarray, counts: np.ndarray, steps: int, episode: int,
               record: bool = False, on_chunk: Callable[[int], None] | None = None) -> dict[str, np.ndarray]:
    """Run the compiled engine on a prepared batch (``q`` and ``counts`` updated in place).

    The loop runs in chunks of steps; between chunks Python answers signals
    (Ctrl-C) and ``on_chunk`` is called with the steps done so far. Returns,
    by name, the arrays the engine filled: ``food`` (runs, episodes), and with
    ``record`` the ``positions`` and ``rewards`` of every step, and the final
    ``agents`` and stream ``states``.
    """
    runs = len(setup.worlds)
    worlds = _world_arrays(setup)
    obs = setup.observer
    trace_len = steps if record else 0
    traces = Traces(np.zeros((runs, -(-steps // episode)), dtype=np.int64),
                    np.zeros((runs, trace_len), dtype=np.int64), np.zeros((runs, trace_len), dtype=np.int64))
    tables = Tables(q, counts)
    policy = _policy(setup.learner)
    carry = Carry(np.zeros(runs, dtype=np.int64), np.zeros(runs, dtype=np.int64))
    sensing, acting = obs.sensing(), _acting(obs)
    begin(tables, worlds, sensing, policy, acting, carry)
    chunk = max(1, CHUNK_ENV_STEPS // max(runs, 1))
    for first in range(0, steps, chunk):
        last = min(steps, first + chunk)
        advance(tables, worlds, sensing, acting, policy, carry, first, last, episode, traces)
        if on_chunk is not None:
            on_chunk(last)
    return {"food": traces.food, "positions": traces.positions, "rewards": traces.rewards,
            "agents": worlds.agents, "states": worlds.streams}


def _worker(payload: tuple[Setup, np.ndarray, int, int]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    setup, q, steps, episode = payload
    counts = np.zeros(q.shape, dtype=np.int64)
    out = run_engine(setup, q, counts, steps, episode)
    return q, counts, out["food"]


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
) -> Result:
    """Train ``budget.runs`` independent learners of one agent for ``budget.steps`` steps each.

    Parameters
    ----------
    observer
        The agent in its world (:func:`semiotics.worlds.observe.build_observer`):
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

    Returns
    -------
    Result

    Examples
    --------
    >>> from semiotics import load
    >>> from semiotics.logic import evaluate
    >>> from semiotics.worlds.observe import build_observer
    >>> model = load("examples/paper.sign")
    >>> observer = build_observer(evaluate(model), "typeB", model.world("paper"))
    >>> result = train(observer, model.learner("greedy"), Budget(steps=2000, runs=2), seed=1)
    >>> result.food.shape, result.q.shape
    ((2, 2), (2, 1, 3, 3, 3, 3, 5))
    >>> int(result.counts.sum())
    4000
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
    counts = np.zeros(q.shape, dtype=np.int64)
    food = np.zeros((runs, budget.episodes), dtype=np.int64)
    chunks = _chunks(runs, jobs)
    if len(chunks) == 1:
        out = run_engine(setup, q, counts, steps, episode)
        food[:] = out["food"]
        if progress:
            progress(runs)
    else:
        payloads = [(Setup(observer, learner, setup.worlds[a:b], setup.states[a:b]), q[a:b].copy(), steps, episode)
                    for a, b in chunks]
        done = 0
        pool = executor or worker_pool(len(chunks), _context())
        try:
            for (a, b), (q_part, c_part, f_part) in zip(chunks, pool.map(_worker, payloads), strict=True):
                q[a:b], counts[a:b], food[a:b] = q_part, c_part, f_part
                done += b - a
                if progress:
                    progress(done)
        finally:
            if executor is None:
                pool.shutdown()
    shape = (runs, *observer.shape, n_actions)
    return Result(observer.agent, learner, observer.world, steps, episode,
                  int(seed) if isinstance(seed, (int, np.integer)) else -1,
                  food, q.reshape(shape), counts.reshape(shape), observer.sensors,
                  tuple(a for _, a in observer.axes), observer.actions.names)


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
