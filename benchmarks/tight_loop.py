"""A hand-written numba loop of the paper's task: the yardstick of the engine's speed.

Nothing of the project is imported here, on purpose: this is what a careful
person would write for exactly this one task, with no generality, and so an
honest estimate of what the hardware allows for this work.

The task (``examples/paper.sign``, agent typeA, learner greedy):

- a 15 x 15 field of free cells inside a border of obstacles (a 17 x 17
  grid), no interior obstacles, 100 food items;
- at the start the agent goes on a uniform cell, then each food item on a
  uniform cell that holds neither food nor the agent (redrawn until one fits);
- typeA reads its 8 neighbours (N, E, S, W, NW, NE, SE, SW), each as one of
  food / obstacle / empty (its centre sensor always reads the agent, so it
  adds nothing): 3^8 = 6,561 states, 5 actions (left, right, up, down, stay);
- a move into the border leaves the agent in place, ``stay`` too; arriving on
  food gives reward 1 and a new item is put at once on a uniform cell that
  holds neither food nor the agent (rejection sampling);
- epsilon-greedy (epsilon 0.05; greedy ties broken uniformly at random),
  Q-learning with the max backup, alpha 0.1, gamma 0.9, Q initialised
  uniform(0, 1);
- the random numbers come from xorshift64* (one 64-bit state per run), 53
  bits to a float in [0, 1);
- the output is the food gathered per episode of 1000 steps, per run.

What it leaves out, and the engine does: visit counts, several agents,
masks, general sensors, actions and vocabularies, SARSA and softmax,
recording, chunking for Ctrl-C, bit-identity with a reference.

    python benchmarks/tight_loop.py [--runs 5] [--steps 2000000] [--repeats 3]
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import numpy as np
from numba import njit

WIDTH = 15  # free cells per side
PADDED = WIDTH + 2  # with the border
FOOD_ITEMS = 100
N_ACTIONS = 5
EPSILON, ALPHA, GAMMA = 0.05, 0.1, 0.9
EMPTY, WALL, FOOD = 0, 1, 2  # cell contents (the agent is not stored in the grid)


@njit(cache=True, inline="always")
def _next(state: np.ndarray) -> float:
    """xorshift64*: advance ``state[0]`` and return 53 bits of it as a float in [0, 1)."""
    x = state[0]
    x ^= x >> np.uint64(12)
    x ^= x << np.uint64(25)
    x ^= x >> np.uint64(27)
    state[0] = x
    return float((x * np.uint64(2685821657736338717)) >> np.uint64(11)) * (1.0 / 9007199254740992.0)


@njit(cache=True)
def _run(seed: int, steps: int, food: np.ndarray) -> None:
    """One run of ``steps`` steps; food per episode of 1000 steps into ``food``."""
    state = np.empty(1, dtype=np.uint64)
    state[0] = np.uint64(seed) * np.uint64(0x9E3779B97F4A7C15) | np.uint64(1)
    grid = np.full(PADDED * PADDED, WALL, dtype=np.int8)
    cells = np.empty(WIDTH * WIDTH, dtype=np.int64)
    n = 0
    for y in range(1, PADDED - 1):
        for x in range(1, PADDED - 1):
            grid[y * PADDED + x] = EMPTY
            cells[n] = y * PADDED + x
            n += 1
    agent = cells[int(_next(state) * n)]
    for _ in range(FOOD_ITEMS):
        while True:
            c = cells[int(_next(state) * n)]
            if grid[c] == EMPTY and c != agent:
                grid[c] = FOOD
                break
    # the neighbours in reading order, and the moves
    around = np.array([-PADDED, 1, PADDED, -1, -PADDED - 1, -PADDED + 1, PADDED + 1, PADDED - 1], dtype=np.int64)
    moves = np.array([-1, 1, -PADDED, PADDED, 0], dtype=np.int64)
    q = np.empty((3 ** 8, N_ACTIONS))
    for s in range(3 ** 8):
        for a in range(N_ACTIONS):
            q[s, a] = _next(state)
    s = 0
    for k in range(8):
        s = s * 3 + grid[agent + around[k]]
    episode_food = 0
    bin_left = 1000
    b = 0
    for _ in range(steps):
        # epsilon-greedy
        if _next(state) < EPSILON:
            a = int(_next(state) * N_ACTIONS)
        else:
            a = 0
            top = q[s, 0]
            ties = 1
            for x in range(1, N_ACTIONS):
                v = q[s, x]
                if v > top:
                    top, a, ties = v, x, 1
                elif v == top:
                    ties += 1
            if ties > 1:
                k = int(_next(state) * ties)
                for x in range(N_ACTIONS):
                    if q[s, x] == top:
                        if k == 0:
                            a = x
                            break
                        k -= 1
        # the world's step
        target = agent + moves[a]
        reward = 0
        code = grid[target]
        if code != WALL:
            agent = target
            if code == FOOD:
                reward = 1
                grid[target] = EMPTY
                while True:
                    c = cells[int(_next(state) * n)]
                    if grid[c] == EMPTY and c != agent:
                        grid[c] = FOOD
                        break
        # observe, and the Q-learning update
        s2 = 0
        for k in range(8):
            s2 = s2 * 3 + grid[agent + around[k]]
        best = q[s2, 0]
        for x in range(1, N_ACTIONS):
            if q[s2, x] > best:
                best = q[s2, x]
        q[s, a] += ALPHA * (reward + GAMMA * best - q[s, a])
        s = s2
        episode_food += reward
        bin_left -= 1
        if bin_left == 0:
            food[b] = episode_food
            b += 1
            episode_food = 0
            bin_left = 1000
    if bin_left < 1000:
        food[b] = episode_food


@njit(cache=True)
def run(runs: int, steps: int) -> np.ndarray:
    """``runs`` independent runs (seeds 1..runs); food per episode, (runs, episodes)."""
    food = np.zeros((runs, (steps + 999) // 1000), dtype=np.int64)
    for r in range(runs):
        _run(r + 1, steps, food[r])
    return food


def speed(runs: int, steps: int, repeats: int) -> tuple[float, np.ndarray]:
    """Median env-steps/s of ``repeats`` calls (after one call that compiles), and the last food curve."""
    run(1, 1000)
    times = []
    food = np.zeros((0, 0), dtype=np.int64)
    for _ in range(repeats):
        t0 = time.perf_counter()
        food = run(runs, steps)
        times.append(time.perf_counter() - t0)
    return runs * steps / statistics.median(times), food


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--steps", type=int, default=2_000_000)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    value, food = speed(args.runs, args.steps, args.repeats)
    print(f"tight loop: {value / 1e6:.2f} M env-steps/s (median of {args.repeats}, {args.runs} runs x "
          f"{args.steps:,} steps); food per 1000 steps over the last tenth: "
          f"{food[:, -max(1, food.shape[1] // 10):].mean():.1f}; load average {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
