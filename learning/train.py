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
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from semiotics.worlds.grid import Generated, generate
from semiotics.worlds.objects import MOVES, N_ACTIONS
from semiotics.worlds.observe import Observer, build_observer
from semiotics.worlds.rng import PyStream, child

from semiotics.errors import ConfigurationError, DataError
from semiotics.model.specs import InitSpec, LearnerSpec, WorldSpec

if TYPE_CHECKING:
    from semiotics.model import Model

__all__ = ["train", "Result", "initial_tables", "prepare_runs", "Setup", "process_pool"]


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

    @property
    def runs(self) -> int:
        return int(self.food.shape[0])


def _init_table(init: InitSpec, n_states: int, rng: np.random.Generator) -> np.ndarray:
    if init.kind == "uniform":
        return rng.uniform(init.low, init.high, size=(n_states, N_ACTIONS))
    if init.kind == "constant":
        return np.full((n_states, N_ACTIONS), init.low, dtype=np.float64)
    return np.zeros((n_states, N_ACTIONS), dtype=np.float64)


def initial_tables(learner: LearnerSpec, n_states: int, seeds: list[np.random.SeedSequence]) -> np.ndarray:
    """The learner's initial table for each run, shape (runs, n_states, n_actions)."""
    if not seeds:
        return np.zeros((0, n_states, N_ACTIONS))
    # child(), not spawn(): the same seeds must always give the same tables.
    return np.stack([_init_table(learner.init, n_states, np.random.default_rng(child(s, 0))) for s in seeds])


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


def _engine_args(setup: Setup, q: np.ndarray, counts: np.ndarray, steps: int, episode: int,
                 record: bool) -> tuple[tuple[Any, ...], dict[str, np.ndarray]]:
    """The engine's arguments, and by name the arrays it fills in place."""
    from semiotics.learning.engine import POLICY_ARGMAX, POLICY_SOFTMAX

    obs, learner = setup.observer, setup.learner
    runs = len(setup.worlds)
    grids = np.stack([w.grid for w in setup.worlds]) if runs else np.zeros((0, 1), np.int8)
    width = max((len(w.free) for w in setup.worlds), default=1)
    free = np.zeros((runs, width), dtype=np.int64)
    for i, w in enumerate(setup.worlds):
        free[i, : len(w.free)] = w.free
    n_free = np.array([len(w.free) for w in setup.worlds], dtype=np.int64)
    agents = np.array([w.agent for w in setup.worlds], dtype=np.int64)
    layout = obs.layout
    moves = np.array([dy * layout.padded_width + dx for dx, dy in MOVES], dtype=np.int64)
    food = np.zeros((runs, -(-steps // episode)), dtype=np.int64)
    trace_len = steps if record else 0
    positions = np.zeros((runs, trace_len), dtype=np.int64)
    rewards = np.zeros((runs, trace_len), dtype=np.int64)
    policy = POLICY_ARGMAX if learner.policy == "argmax" else POLICY_SOFTMAX
    states = setup.states.copy()
    args = (q, counts, grids, free, n_free, agents, states, obs.offsets, obs.lookup, obs.strides,
            obs.coordinates, layout.padded_width, layout.margin, layout.height, moves, policy,
            float(learner.epsilon), float(learner.temperature), float(learner.alpha), float(learner.gamma),
            learner.update == "sarsa", steps, episode, food, positions, rewards, int(obs.arrival_bonus))
    outputs = {"food": food, "positions": positions, "rewards": rewards, "agents": agents, "states": states}
    return args, outputs


def run_engine(setup: Setup, q: np.ndarray, counts: np.ndarray, steps: int, episode: int,
               record: bool = False) -> dict[str, np.ndarray]:
    """Run the compiled engine on a prepared batch (``q`` and ``counts`` updated in place)."""
    from semiotics.learning.engine import run_batch

    args, outputs = _engine_args(setup, q, counts, steps, episode, record)
    run_batch(*args)
    return outputs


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
    return ProcessPoolExecutor(max_workers=jobs, mp_context=_context())


def _chunks(n: int, jobs: int) -> list[tuple[int, int]]:
    jobs = max(1, min(jobs, n))
    bounds = np.linspace(0, n, jobs + 1).astype(int)
    return [(int(a), int(b)) for a, b in zip(bounds[:-1], bounds[1:], strict=True) if b > a]


def _resolve(model: Model | None, agent: Any, learner: Any, world: Any) -> tuple[str, LearnerSpec, WorldSpec]:
    if isinstance(learner, str):
        if model is None:
            raise ConfigurationError("a learner given by name needs the model")
        learner = model.learner(learner)
    if isinstance(world, str):
        if model is None:
            raise ConfigurationError("a world given by name needs the model")
        world = model.world(world)
    agent_name = agent if isinstance(agent, str) else agent.name
    return agent_name, learner, world


def train(
    model: Model,
    agent: Any,
    learner: LearnerSpec | str,
    world: WorldSpec | str,
    steps: int,
    runs: int = 1,
    seed: int | np.random.SeedSequence | list[np.random.SeedSequence] = 0,
    initial_table: np.ndarray | None = None,
    *,
    episode: int = 1000,
    jobs: int = 1,
    observer: Observer | None = None,
    progress: Callable[[int], None] | None = None,
    executor: ProcessPoolExecutor | None = None,
) -> Result:
    """Train ``runs`` independent learners of ``agent`` for ``steps`` steps each.

    Parameters
    ----------
    model
        The model the agent, learner and world come from.
    agent, learner, world
        Names in the model, or the objects (a Sign, LearnerSpec, WorldSpec).
    steps, runs, episode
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
        A process pool to use instead of starting one (for repeated calls).

    Returns
    -------
    Result

    Examples
    --------
    >>> from semiotics import load
    >>> model = load("examples/paper.sign")
    >>> result = train(model, "typeB", "greedy", "paper", steps=2000, runs=2, seed=1)
    >>> result.food.shape, result.q.shape
    ((2, 2), (2, 1, 3, 3, 3, 3, 5))
    >>> int(result.counts.sum())
    4000
    """
    for name, value in (("steps", steps), ("runs", runs), ("episode", episode), ("jobs", jobs)):
        if not isinstance(value, (int, np.integer)) or value <= 0:
            raise ConfigurationError(f"{name} must be a positive integer, not {value!r}")
    agent_name, learner_spec, world_spec = _resolve(model, agent, learner, world)
    if observer is None:
        from semiotics.logic.inference import evaluate

        observer = build_observer(evaluate(model), agent_name, world_spec)
    obs = observer
    from semiotics.worlds.rng import run_seeds

    if isinstance(seed, (list, tuple)):
        if len(seed) != runs:
            raise ConfigurationError(f"{len(seed)} seeds given for {runs} runs")
        seeds = list(seed)
    else:
        seeds = run_seeds(seed, runs)
    if initial_table is None:
        q = initial_tables(learner_spec, obs.n_states, seeds)
    else:
        q = _check_initial(np.asarray(initial_table), obs, runs)
    setup = prepare_runs(obs, learner_spec, seeds)
    counts = np.zeros(q.shape, dtype=np.int64)
    food = np.zeros((runs, -(-steps // episode)), dtype=np.int64)
    chunks = _chunks(runs, jobs)
    if len(chunks) == 1:
        out = run_engine(setup, q, counts, steps, episode)
        food[:] = out["food"]
        if progress:
            progress(runs)
    else:
        payloads = [(Setup(obs, learner_spec, setup.worlds[a:b], setup.states[a:b]), q[a:b].copy(), steps, episode)
                    for a, b in chunks]
        done = 0
        pool = executor or ProcessPoolExecutor(max_workers=len(chunks), mp_context=_context())
        try:
            for (a, b), (q_part, c_part, f_part) in zip(chunks, pool.map(_worker, payloads), strict=True):
                q[a:b], counts[a:b], food[a:b] = q_part, c_part, f_part
                done += b - a
                if progress:
                    progress(done)
        finally:
            if executor is None:
                pool.shutdown()
    shape = (runs, *obs.shape, N_ACTIONS)
    return Result(agent_name, learner_spec, world_spec, steps, episode, int(seed) if isinstance(seed, (int, np.integer)) else -1,
                  food, q.reshape(shape), counts.reshape(shape), obs.sensors, tuple(a for _, a in obs.axes))


def _check_initial(table: np.ndarray, obs: Observer, runs: int) -> np.ndarray:
    per_run = (*obs.shape, N_ACTIONS)
    if table.dtype == object or not np.issubdtype(table.dtype, np.number):
        raise DataError(f"an initial table must hold numbers, not {table.dtype}")
    if table.shape == per_run:
        out = np.broadcast_to(table.reshape(1, obs.n_states, N_ACTIONS), (runs, obs.n_states, N_ACTIONS))
        return np.ascontiguousarray(out, dtype=np.float64)
    if table.shape == (runs, *per_run):
        return np.ascontiguousarray(table.reshape(runs, obs.n_states, N_ACTIONS), dtype=np.float64)
    raise DataError(f"initial table for {obs.agent} must have shape {per_run} (or {(runs, *per_run)}), not {table.shape}")
