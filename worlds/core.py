"""The world interface the learners are written against: M >= 1 agents in R independent worlds.

The learners (:mod:`semiotics.learning.engine`, :mod:`semiotics.learning.reference`,
:mod:`semiotics.learning.train`) and the compiled vector env import this module
only, never a world's implementation. numba compiles a call to a module-level
function into the caller, so the interface is not a Python protocol (numba
cannot dispatch on one) but a fixed set of arrays and functions:

- :class:`Worlds`: the state of R worlds as arrays (grids, free cells, each
  agent's cell, each run's random stream), stepped in place;
- :class:`Sensing`: how each agent's state index is read off a grid, packed
  from the agents' observers by :func:`pack_sensing`;
- ``reset(layout, stream, n_agents)``: a fresh world drawn from a stream
  (plain Python, once per run), and :func:`world_arrays` packs the worlds of
  a batch into a :class:`Worlds`;
- ``step(grid, free, n_free, agents, moves, order, rewards, streams, r)``
  (compiled): one joint action of run r, each agent's reward in ``rewards``;
  ``step_one(grid, free, n_free, agent, move, streams, r)`` the same for one
  agent (the fast path of the loop of one agent), returning (cell, reward);
- ``observe(grid, cell, sensing, i)`` (compiled): agent i's state index at
  ``cell`` (its arrival bonus excluded);
- ``draw(streams, r)`` (compiled): the next number in [0, 1) of run r's
  stream, the same numbers as :class:`PyStream` (the policies draw from it
  too);
- :class:`World`: the plain-Python reference of ``reset`` and ``step``,
  which the compiled functions match bit for bit.

The one implementation today is the foraging grid (:mod:`semiotics.worlds.foraging`).
A new world plugs in as a new package beside it (``worlds/<name>/``) that
provides the same functions over the same arrays (a world with other state
widens :class:`Worlds`, read by its own ``step``), its reference world, and
a layout its sensing can be built on; this module then re-exports that
package's functions instead. Nothing in ``learning/`` changes: the loop calls
``step``, ``observe`` and ``draw`` by these names.

Examples
--------
>>> from semiotics.model.specs import WorldSpec
>>> layout = make_layout(WorldSpec("w", 5, 5, food=3))
>>> generated = reset(layout, PyStream(7), 2)
>>> worlds = world_arrays([generated], np.array([7], dtype=np.uint64))
>>> worlds.grids.shape, worlds.agents.tolist() == [list(generated.agents)]
((1, 49), True)
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from semiotics.worlds.foraging.grid import Generated, Layout, make_layout
from semiotics.worlds.foraging.grid import generate as reset
from semiotics.worlds.foraging.kernels import draw, observe, step, step_one
from semiotics.worlds.foraging.objects import AGENT, N_CODES
from semiotics.worlds.foraging.world import World
from semiotics.worlds.rng import PyStream, child, run_seeds
from semiotics.worlds.sensing import Observer, build_observer, common_layout

__all__ = ["Worlds", "Sensing", "reset", "step", "step_one", "observe", "draw", "world_arrays", "pack_sensing",
           "World", "Generated", "Layout", "make_layout", "Observer", "build_observer", "common_layout",
           "PyStream", "child", "run_seeds"]


class Worlds(NamedTuple):
    """R worlds of M agents each, stepped in place.

    grids (R, G) int8 cell codes of the padded, flat grids, the agents in
    them; free (R, F) the cells that are not obstacles, the first
    ``n_free[r]`` of row r valid; agents (R, M) each agent's cell; streams
    (R,) uint64 each run's random stream state.
    """

    grids: np.ndarray
    free: np.ndarray
    n_free: np.ndarray
    agents: np.ndarray
    streams: np.ndarray


class Sensing(NamedTuple):
    """How each agent's state index is read off the grid
    (:class:`~semiotics.worlds.sensing.Observer`), packed by
    :func:`pack_sensing` for the compiled loop: agent i's index is
    ``constant[i] + sum_k values[i, k, grid[cell + offsets[i, k]]]`` over its
    first ``n_sensors[i]`` sensors.

    Each sensor's reading comes already multiplied by its stride (``values``),
    and a sensor that reads the same whatever the cell holds (the centre,
    which shows the agent) is folded into ``constant``: the observation of
    typeA is then 8 table reads and adds, not 9 reads, 9 lookups and 9
    multiplications (see the performance page).
    """

    offsets: np.ndarray  # (M, K) flat offset of each varying sensor's cell
    values: np.ndarray  # (M, K, codes) reading index of a code times the sensor's stride
    n_sensors: np.ndarray  # (M,) varying sensors
    constant: np.ndarray  # (M,) the constant sensors' part of the index
    coordinates: np.ndarray  # (M,) bool: a problem-space agent, whose index is x * height + y
    arrival: np.ndarray  # (M,) added to the index at a step that arrives on food
    padded_width: int
    margin: int
    height: int


def world_arrays(worlds: Sequence[Generated], states: np.ndarray) -> Worlds:
    """The generated worlds of a batch as the compiled loop's arrays (the agents
    written into the grids), each run's stream starting at ``states[r]``."""
    runs = len(worlds)
    if not runs:
        empty = np.zeros((0, 1), dtype=np.int64)
        return Worlds(np.zeros((0, 1), np.int8), empty, np.zeros(0, np.int64), empty, states.copy())
    grids = np.stack([w.grid for w in worlds])
    for r, w in enumerate(worlds):
        grids[r, list(w.agents)] = AGENT  # the compiled grid holds the agents
    width = max(len(w.free) for w in worlds)
    free = np.zeros((runs, width), dtype=np.int64)
    for r, w in enumerate(worlds):
        free[r, :len(w.free)] = w.free
    n_free = np.array([len(w.free) for w in worlds], dtype=np.int64)
    agents = np.array([w.agents for w in worlds], dtype=np.int64)
    return Worlds(grids, free, n_free, agents, states.copy())


def pack_sensing(observers: Sequence[Observer]) -> Sensing:
    """Pack the observers of the agents of one world (on one layout:
    :func:`~semiotics.worlds.sensing.common_layout`).

    Examples
    --------
    >>> from semiotics import load
    >>> from semiotics.logic import evaluate
    >>> model = load("examples/paper.sign")
    >>> typeA = build_observer(evaluate(model), "typeA", model.world("paper"))
    >>> sensing = pack_sensing([typeA])
    >>> int(sensing.n_sensors[0]), len(typeA.offsets)  # the centre always reads the agent
    (8, 9)
    """
    m = len(observers)
    varying: list[list[int]] = []
    for o in observers:
        rows = np.maximum(o.lookup, 0)  # -1 only for codes the world never shows (checked)
        varying.append([k for k in range(len(o.offsets)) if (rows[k] != rows[k, 0]).any()])
    width = max(1, max(len(v) for v in varying))
    offsets = np.zeros((m, width), dtype=np.int64)
    values = np.zeros((m, width, N_CODES), dtype=np.int64)
    constant = np.zeros(m, dtype=np.int64)
    for i, (o, ks) in enumerate(zip(observers, varying, strict=True)):
        rows = np.maximum(o.lookup, 0) * o.strides[:len(o.offsets), None]
        # (a problem-space agent has no sensors: its index is x * height + y)
        constant[i] = sum(int(rows[k, 0]) for k in range(len(o.offsets)) if k not in ks)
        offsets[i, :len(ks)] = o.offsets[ks]
        values[i, :len(ks)] = rows[ks]
    layout = observers[0].layout
    return Sensing(offsets, values, np.array([len(v) for v in varying], dtype=np.int64), constant,
                   np.array([o.coordinates for o in observers], dtype=np.bool_),
                   np.array([o.arrival_bonus for o in observers], dtype=np.int64),
                   layout.padded_width, layout.margin, layout.height)
