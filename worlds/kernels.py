"""One step of the world, compiled: the random stream, the observation, the move.

These are the numba twins of the plain-Python reference
(:class:`~semiotics.worlds.foraging.ForagingWorld`,
:meth:`~semiotics.worlds.observe.Observer.index`, :class:`~semiotics.worlds.rng.PyStream`)
and draw the same numbers in the same order; the tests hold them bit for bit
equal. A learner's loop (:mod:`semiotics.learning.engine`) calls them; they
know nothing of policies or tables.

The arrays of R independent worlds travel together as a :class:`Worlds`, an
agent's way of reading its state off the grid as a :class:`Sensing` (numba
accepts both named tuples as arguments).

The kernels allocate nothing, so they are compiled without numba's reference
counting (``forceinline=True``): a call from the learners' loop then passes its
arrays without the atomic increments and decrements that would otherwise
halve the speed of the loop (measured; see ``benchmarks/engine.py``).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from semiotics.worlds.objects import BORDER, EMPTY, FOOD, INTERIOR

__all__ = ["Worlds", "Sensing", "draw", "observe", "step", "respawn"]

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_S30 = np.uint64(30)
_S27 = np.uint64(27)
_S31 = np.uint64(31)
_S11 = np.uint64(11)
_TO_UNIT = 1.0 / 9007199254740992.0  # 2**-53


class Worlds(NamedTuple):
    """R foraging worlds, one per run, stepped in place.

    grids (R, G) int8 cell codes of the padded, flat grids; free (R, F) the
    cells that are not obstacles, the first ``n_free[r]`` of row r valid;
    agents (R,) each agent's cell; streams (R,) uint64 each run's random
    stream state.
    """

    grids: np.ndarray
    free: np.ndarray
    n_free: np.ndarray
    agents: np.ndarray
    streams: np.ndarray


class Sensing(NamedTuple):
    """How an agent's state index is read off the grid (see :class:`~semiotics.worlds.observe.Observer`)."""

    offsets: np.ndarray  # (K,) flat offset of each sensor's cell
    lookup: np.ndarray  # (K, codes) reading index of a code, per sensor
    strides: np.ndarray  # (K,) C-order strides of the state index
    coordinates: bool  # a problem-space agent: the index is x * height + y
    padded_width: int
    margin: int
    height: int
    arrival: int  # added to the index at a step that arrives on food


@njit(cache=True, _nrt=False)  # type: ignore[call-overload]
def draw(streams: np.ndarray, r: int) -> float:
    """The next number in [0, 1) of run ``r``'s splitmix64 stream (53 bits)."""
    s = streams[r] + _GOLDEN
    streams[r] = s
    z = (s ^ (s >> _S30)) * _M1
    z = (z ^ (z >> _S27)) * _M2
    z = z ^ (z >> _S31)
    return float(z >> _S11) * _TO_UNIT


@njit(cache=True, _nrt=False)  # type: ignore[call-overload]
def observe(grid: np.ndarray, cell: int, sensing: Sensing) -> int:
    """The state index of an agent at ``cell`` (the arrival bonus excluded)."""
    if sensing.coordinates:
        pw = sensing.padded_width
        return (cell % pw - sensing.margin) * sensing.height + (cell // pw - sensing.margin)
    s = 0
    offsets, lookup, strides = sensing.offsets, sensing.lookup, sensing.strides
    for k in range(offsets.shape[0]):
        s += lookup[k, grid[cell + offsets[k]]] * strides[k]
    return s


@njit(cache=True, _nrt=False)  # type: ignore[call-overload]
def respawn(grid: np.ndarray, free: np.ndarray, n_free: int, agent: int, streams: np.ndarray, r: int) -> None:
    """Put a food item on a uniform free cell that holds neither food nor the
    agent, drawing from run ``r``'s stream until one fits."""
    while True:
        cell = free[int(draw(streams, r) * n_free)]
        if grid[cell] == EMPTY and cell != agent:
            grid[cell] = FOOD
            return


@njit(cache=True, _nrt=False)  # type: ignore[call-overload]
def step(grid: np.ndarray, free: np.ndarray, n_free: int, agent: int, move: int, streams: np.ndarray,
         r: int) -> tuple[int, int]:
    """Move an agent from cell ``agent`` by the flat offset ``move``; return its new cell and the reward.

    ``grid`` is the run's grid, ``free[:n_free]`` its cells that are not
    obstacles, ``streams[r]`` its random stream. Moving into an obstacle
    leaves the agent in place. Arriving on food gives reward 1; the item is at
    once re-created on a uniform free cell that holds neither food nor the
    agent (drawn from the stream until one fits; :func:`respawn` is the same on its own).
    """
    target = agent + move
    code = grid[target]
    if code == BORDER or code == INTERIOR:
        target = agent
    reward = 0
    if grid[target] == FOOD:
        reward = 1
        grid[target] = EMPTY
        while True:
            cell = free[int(draw(streams, r) * n_free)]
            if grid[cell] == EMPTY and cell != target:
                grid[cell] = FOOD
                break
    return target, reward
