"""One step of a world of several agents, compiled: the numba twin of :class:`~semiotics.worlds.team.TeamWorld`.

The grid of a compiled team world holds the agents: each agent's cell holds
the code ``AGENT``, so a sensor reads a teammate through its lookup column for
``AGENT`` and a food item is never re-created under an agent (its cell is not
``EMPTY``). The draws are those of the reference, in the same order (see
:mod:`semiotics.worlds.team`); the tests hold them bit for bit equal.

The M agents' ways of sensing are packed into arrays of the widest agent (a
:class:`TeamSensing`), so agents of different signs share one compiled loop.
Like :mod:`semiotics.worlds.kernels`, these kernels allocate nothing and are
compiled without numba's reference counting.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from numba import njit

from semiotics.worlds.kernels import draw
from semiotics.worlds.objects import AGENT, BORDER, EMPTY, FOOD, INTERIOR, N_CODES
from semiotics.worlds.observe import Observer

__all__ = ["TeamWorlds", "TeamSensing", "team_sensing", "observe_agent", "shuffle", "team_step"]


class TeamWorlds(NamedTuple):
    """R worlds of M agents each, stepped in place: grids (R, G) with the
    agents in them, free (R, F) and n_free (R,) as for one agent, agents (R, M)
    each agent's cell, streams (R,) each run's stream state."""

    grids: np.ndarray
    free: np.ndarray
    n_free: np.ndarray
    agents: np.ndarray
    streams: np.ndarray


class TeamSensing(NamedTuple):
    """Each agent's :class:`~semiotics.worlds.kernels.Sensing`, packed: row i is agent i's
    (sensors beyond ``n_sensors[i]`` unused)."""

    offsets: np.ndarray  # (M, K)
    lookup: np.ndarray  # (M, K, codes)
    strides: np.ndarray  # (M, K)
    n_sensors: np.ndarray  # (M,)
    coordinates: np.ndarray  # (M,) bool
    arrival: np.ndarray  # (M,)
    padded_width: int
    margin: int
    height: int


def team_sensing(observers: Sequence[Observer]) -> TeamSensing:
    """Pack the observers of a team (on one layout: :func:`~semiotics.worlds.team.common_layout`)."""
    m = len(observers)
    k = max(1, max(len(o.offsets) for o in observers))
    offsets = np.zeros((m, k), dtype=np.int64)
    lookup = np.zeros((m, k, N_CODES), dtype=np.int64)
    strides = np.zeros((m, k), dtype=np.int64)
    for i, o in enumerate(observers):
        n = len(o.offsets)
        offsets[i, :n] = o.offsets
        lookup[i, :n] = np.maximum(o.lookup, 0)  # -1 only for codes the world never shows (checked)
        strides[i, :n] = o.strides[:n]  # (a problem-space agent has no sensors: its index is x * height + y)
    layout = observers[0].layout
    return TeamSensing(offsets, lookup, strides, np.array([len(o.offsets) for o in observers], dtype=np.int64),
                       np.array([o.coordinates for o in observers], dtype=np.bool_),
                       np.array([o.arrival_bonus for o in observers], dtype=np.int64),
                       layout.padded_width, layout.margin, layout.height)


@njit(cache=True, _nrt=False)  # type: ignore[call-overload]
def observe_agent(grid: np.ndarray, cell: int, sensing: TeamSensing, i: int) -> int:
    """The state index of agent ``i`` at ``cell`` (its arrival bonus excluded)."""
    if sensing.coordinates[i]:
        pw = sensing.padded_width
        return (cell % pw - sensing.margin) * sensing.height + (cell // pw - sensing.margin)
    s = 0
    for k in range(sensing.n_sensors[i]):
        s += sensing.lookup[i, k, grid[cell + sensing.offsets[i, k]]] * sensing.strides[i, k]
    return s


@njit(cache=True, _nrt=False)  # type: ignore[call-overload]
def shuffle(order: np.ndarray, streams: np.ndarray, r: int) -> None:
    """Fill ``order`` with this step's order of moves (Fisher-Yates, as :func:`~semiotics.worlds.team.permutation`)."""
    n = order.shape[0]
    for i in range(n):
        order[i] = i
    for i in range(n - 1, 0, -1):
        j = int(draw(streams, r) * (i + 1))
        t = order[i]
        order[i] = order[j]
        order[j] = t


@njit(cache=True, _nrt=False)  # type: ignore[call-overload]
def team_step(grid: np.ndarray, free: np.ndarray, n_free: int, agents: np.ndarray, moves: np.ndarray,
              order: np.ndarray, rewards: np.ndarray, streams: np.ndarray, r: int) -> None:
    """Move every agent once, in place: ``agents[i]`` by the flat offset ``moves[i]``, reward in ``rewards[i]``.

    The order of the moves is drawn first (:func:`shuffle`, into ``order``).
    A move into an obstacle or a teammate leaves the mover in place; arriving
    on food gives reward 1 and the item is at once re-created on a uniform
    free cell that holds neither food nor an agent.
    """
    shuffle(order, streams, r)
    for n in range(order.shape[0]):
        i = order[n]
        here = agents[i]
        target = here + moves[i]
        code = grid[target]
        reward = 0
        if code == BORDER or code == INTERIOR or code == AGENT:
            target = here  # (a move of (0, 0) lands here too: the agent's own cell)
        elif code == FOOD:
            reward = 1
        grid[here] = EMPTY
        grid[target] = AGENT
        agents[i] = target
        rewards[i] = reward
        if reward:
            while True:
                cell = free[int(draw(streams, r) * n_free)]
                if grid[cell] == EMPTY:
                    grid[cell] = FOOD
                    break
