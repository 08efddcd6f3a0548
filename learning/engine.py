"""The compiled engine: world step, observation, policy and update in one loop.

One call runs R independent runs, each with its own world, table and
counter-based random stream (:mod:`semiotics.worlds.rng`), in the same order of draws
as the reference implementation (:mod:`semiotics.learning.reference`). The loop is
compiled by numba with an on-disk cache (``cache=True``), so the compile cost
is paid once per machine.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from semiotics.worlds.objects import BORDER, EMPTY, FOOD, INTERIOR, N_ACTIONS

__all__ = ["run_batch", "POLICY_ARGMAX", "POLICY_SOFTMAX"]

POLICY_ARGMAX = 0
POLICY_SOFTMAX = 1

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_S30 = np.uint64(30)
_S27 = np.uint64(27)
_S31 = np.uint64(31)
_S11 = np.uint64(11)
_TO_UNIT = 1.0 / 9007199254740992.0


@njit(cache=True, inline="always")
def _draw(state: np.ndarray, r: int) -> float:
    s = state[r] + _GOLDEN
    state[r] = s
    z = (s ^ (s >> _S30)) * _M1
    z = (z ^ (z >> _S27)) * _M2
    z = z ^ (z >> _S31)
    return float(z >> _S11) * _TO_UNIT


@njit(cache=True, inline="always")
def _observe(grid: np.ndarray, agent: int, offsets: np.ndarray, lookup: np.ndarray, strides: np.ndarray,
             coordinates: bool, pw: int, margin: int, height: int) -> int:
    if coordinates:
        y = agent // pw - margin
        x = agent % pw - margin
        return x * height + y
    s = 0
    for k in range(offsets.shape[0]):
        s += lookup[k, grid[agent + offsets[k]]] * strides[k]
    return s


@njit(cache=True, inline="always")
def _choose(q: np.ndarray, r: int, s: int, policy: int, epsilon: float, temperature: float,
            state: np.ndarray, weights: np.ndarray) -> int:
    if epsilon > 0.0:
        if _draw(state, r) < epsilon:
            return int(_draw(state, r) * N_ACTIONS)
    if policy == POLICY_ARGMAX:
        best = q[r, s, 0]
        ties = 1
        for a in range(1, N_ACTIONS):
            v = q[r, s, a]
            if v > best:
                best = v
                ties = 1
            elif v == best:
                ties += 1
        if ties == 1:
            for a in range(N_ACTIONS):
                if q[r, s, a] == best:
                    return a
        k = int(_draw(state, r) * ties)
        for a in range(N_ACTIONS):
            if q[r, s, a] == best:
                if k == 0:
                    return a
                k -= 1
        return N_ACTIONS - 1
    top = q[r, s, 0]
    for a in range(1, N_ACTIONS):
        if q[r, s, a] > top:
            top = q[r, s, a]
    total = 0.0
    for a in range(N_ACTIONS):
        weights[a] = math.exp((q[r, s, a] - top) / temperature)
    for a in range(N_ACTIONS):
        total += weights[a]
    u = _draw(state, r) * total
    acc = 0.0
    for a in range(N_ACTIONS):
        acc += weights[a]
        if u < acc:
            return a
    return N_ACTIONS - 1


@njit(cache=True)
def run_batch(q: np.ndarray, counts: np.ndarray, grids: np.ndarray, free: np.ndarray, n_free: np.ndarray,
              agents: np.ndarray, state: np.ndarray, offsets: np.ndarray, lookup: np.ndarray,
              strides: np.ndarray, coordinates: bool, pw: int, margin: int, height: int,
              moves: np.ndarray, policy: int, epsilon: float, temperature: float, alpha: float,
              gamma: float, sarsa: bool, steps: int, episode: int, food: np.ndarray,
              trace_positions: np.ndarray, trace_rewards: np.ndarray, arrival: int) -> None:
    """Run every run for ``steps`` steps, in place.

    Shapes: q, counts (R, S, A); grids (R, G) int8; free (R, F) with n_free (R,);
    agents, state (R,); food (R, n_episodes). trace arrays are (R, steps) to
    record positions and rewards, or (R, 0) not to. ``arrival`` is added to the
    state index at a step that arrives on food (Observer.arrival_bonus).
    """
    runs = q.shape[0]
    record = trace_positions.shape[1] > 0
    weights = np.empty(N_ACTIONS)  # softmax scratch, allocated once
    for r in range(runs):
        grid = grids[r]
        agent = agents[r]
        nf = n_free[r]
        s = _observe(grid, agent, offsets, lookup, strides, coordinates, pw, margin, height)
        a = 0
        if sarsa:
            a = _choose(q, r, s, policy, epsilon, temperature, state, weights)
        for t in range(steps):
            if not sarsa:
                a = _choose(q, r, s, policy, epsilon, temperature, state, weights)
            target = agent + moves[a]
            code = grid[target]
            if code == BORDER or code == INTERIOR:
                target = agent
            agent = target
            reward = 0
            if grid[agent] == FOOD:
                reward = 1
                grid[agent] = EMPTY
                while True:
                    cell = free[r, int(_draw(state, r) * nf)]
                    if grid[cell] == EMPTY and cell != agent:
                        grid[cell] = FOOD
                        break
            s2 = _observe(grid, agent, offsets, lookup, strides, coordinates, pw, margin, height) + reward * arrival
            if sarsa:
                a2 = _choose(q, r, s2, policy, epsilon, temperature, state, weights)
                value = q[r, s2, a2]
            else:
                a2 = 0
                value = q[r, s2, 0]
                for b in range(1, N_ACTIONS):
                    if q[r, s2, b] > value:
                        value = q[r, s2, b]
            q[r, s, a] = q[r, s, a] + alpha * ((reward + gamma * value) - q[r, s, a])
            counts[r, s, a] += 1
            food[r, t // episode] += reward
            if record:
                trace_positions[r, t] = agent
                trace_rewards[r, t] = reward
            s = s2
            if sarsa:
                a = a2
        agents[r] = agent
