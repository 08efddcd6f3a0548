"""The world of M >= 1 agents, compiled: the random stream, the observation, the step.

These are the numba twins of the plain-Python reference
(:class:`~semiotics.worlds.foraging.world.World`,
:meth:`~semiotics.worlds.sensing.Observer.index`, :class:`~semiotics.worlds.rng.PyStream`)
and draw the same numbers in the same order; the tests hold them bit for bit
equal. A learner's loop (:mod:`semiotics.learning.engine`) calls them through
:mod:`semiotics.worlds.core`; they know nothing of policies or tables.

The grid of a compiled world holds the agents: each agent's cell holds the
code ``AGENT``, so a sensor reads a teammate through its lookup column for
``AGENT`` and a food item is never re-created under an agent (its cell is
not ``EMPTY``). The arrays of R independent worlds travel together as a
:class:`~semiotics.worlds.core.Worlds`; the M agents' ways of reading their
states off the grid are packed into arrays of the widest agent, a
:class:`~semiotics.worlds.core.Sensing` (numba accepts both named tuples as
arguments), so agents of different signs share one loop.

The kernels allocate nothing, so they are compiled without numba's reference
counting (``_nrt=False``): a call from the learners' loop then passes its
arrays without the atomic increments and decrements that would otherwise
halve the speed of the loop (measured; see ``benchmarks/engine.py``). They
are inlined into their callers (``forceinline``): a call would otherwise pass
the named tuples of arrays on the stack at every step.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import njit

from semiotics.worlds.foraging.objects import AGENT, BORDER, EMPTY, FOOD, INTERIOR

__all__ = ["draw", "observe", "shuffle", "step", "step_one"]

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_S30 = np.uint64(30)
_S27 = np.uint64(27)
_S31 = np.uint64(31)
_S11 = np.uint64(11)
_TO_UNIT = 1.0 / 9007199254740992.0  # 2**-53


@njit(cache=True, _nrt=False, forceinline=True)  # type: ignore[call-overload]
def draw(streams: np.ndarray, r: int) -> float:
    """The next number in [0, 1) of run ``r``'s splitmix64 stream (53 bits)."""
    s = streams[r] + _GOLDEN
    streams[r] = s
    z = (s ^ (s >> _S30)) * _M1
    z = (z ^ (z >> _S27)) * _M2
    z = z ^ (z >> _S31)
    return float(z >> _S11) * _TO_UNIT


@njit(cache=True, _nrt=False, forceinline=True)  # type: ignore[call-overload]
def observe(grid: np.ndarray, cell: int, sensing: Any, i: int) -> int:
    """The state index of agent ``i`` at ``cell`` (its arrival bonus excluded)."""
    if sensing.coordinates[i]:
        pw = sensing.padded_width
        return (cell % pw - sensing.margin) * sensing.height + (cell // pw - sensing.margin)
    s = sensing.constant[i]
    for k in range(sensing.n_sensors[i]):
        # Unsigned indexes (never negative here): numba then emits no wraparound
        # fix for negative ones, which made this loop a third slower (measured).
        s += sensing.values[i, k, np.uint64(grid[np.uint64(cell + sensing.offsets[i, k])])]
    return s


@njit(cache=True, _nrt=False)  # type: ignore[call-overload]
def shuffle(order: np.ndarray, streams: np.ndarray, r: int) -> None:
    """Fill ``order`` with this step's order of moves (Fisher-Yates, as
    :func:`~semiotics.worlds.foraging.world.permutation`; no draw for one agent)."""
    n = order.shape[0]
    for i in range(n):
        order[i] = i
    for i in range(n - 1, 0, -1):
        j = int(draw(streams, r) * (i + 1))
        t = order[i]
        order[i] = order[j]
        order[j] = t


@njit(cache=True, _nrt=False)  # type: ignore[call-overload]
def step(grid: np.ndarray, free: np.ndarray, n_free: int, agents: np.ndarray, moves: np.ndarray,
         order: np.ndarray, rewards: np.ndarray, streams: np.ndarray, r: int) -> None:
    """Move every agent once, in place: ``agents[i]`` by the flat offset ``moves[i]``, reward in ``rewards[i]``.

    ``grid`` is the run's grid, ``free[:n_free]`` its cells that are not
    obstacles, ``streams[r]`` its random stream. The order of the moves is
    drawn first (:func:`shuffle`, into ``order``). A move into an obstacle or
    a teammate leaves the mover in place; arriving on food gives reward 1 and
    the item is at once re-created on a uniform free cell that holds neither
    food nor an agent (drawn until one fits).
    """
    shuffle(order, streams, r)
    for n in range(order.shape[0]):
        i = order[n]
        here = agents[i]
        target = here + moves[i]
        code = grid[target]
        rewards[i] = 0
        if code == BORDER or code == INTERIOR or code == AGENT:
            continue  # (a move of (0, 0) lands here too: the agent's own cell)
        grid[here] = EMPTY
        grid[target] = AGENT
        agents[i] = target
        if code == FOOD:
            rewards[i] = 1
            while True:
                cell = free[int(draw(streams, r) * n_free)]
                if grid[cell] == EMPTY:
                    grid[cell] = FOOD
                    break


@njit(cache=True, _nrt=False, forceinline=True)  # type: ignore[call-overload]
def step_one(grid: np.ndarray, free: np.ndarray, n_free: int, agent: int, move: int, streams: np.ndarray,
             r: int) -> tuple[int, int]:
    """:func:`step` for a world of one agent (no order to draw): move the agent
    from cell ``agent`` by ``move``; return its new cell and the reward.

    The fast path of the learners' loop for one agent; the tests hold it bit
    for bit equal to :func:`step` and to the reference.
    """
    target = agent + move
    code = grid[target]
    if code == BORDER or code == INTERIOR or code == AGENT:
        return agent, 0
    grid[agent] = EMPTY
    grid[target] = AGENT
    if code != FOOD:
        return target, 0
    while True:
        cell = free[int(draw(streams, r) * n_free)]
        if grid[cell] == EMPTY:
            grid[cell] = FOOD
            return target, 1
