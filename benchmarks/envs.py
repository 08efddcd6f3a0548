"""Speed of the Gymnasium environments, side by side with Level-Based Foraging's, in one run.

Prints env-steps/s (median of repeats) for
- ``semiotics/Foraging-v0`` through ``gymnasium.make`` (its checker and
  order wrappers included), typeB and typeA, random actions;
- its vector form, ``make_vec(..., num_envs=N, vectorization_mode="vector_entry_point")``
  (one numba kernel; steps counted as N per call), and Gymnasium's
  ``SyncVectorEnv`` over N single envs for comparison;
- Level-Based Foraging (``lbforaging``, a benchmark-only dependency:
  ``pip install lbforaging``) through ``gymnasium.make``: its registered
  15x15 two-player env, and the same field with one player seeing the 3x3
  square (``players=1, sight=1``), the closest to the paper's world; the
  column is skipped with a message when lbforaging cannot be imported.

Every env resets when its episode ends (truncation at 1000 steps for ours;
LBF ends an episode when its food is gone or at its step limit).

    python benchmarks/envs.py [--steps 20000] [--vector-steps 2000] [--num-envs 64] [--repeats 5]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
PAPER = str(ROOT / "examples" / "paper.sign")


def single_speed(env, steps: int, actions: Callable[[np.random.Generator], object]) -> float:
    rng = np.random.default_rng(0)
    drawn = [actions(rng) for _ in range(steps)]
    env.reset(seed=0)
    start = time.perf_counter()
    for a in drawn:
        _, _, terminated, truncated, _ = env.step(a)
        if terminated is True or truncated is True or (not isinstance(terminated, bool) and (terminated or truncated)):
            env.reset()
    return steps / (time.perf_counter() - start)


def vector_speed(envs, calls: int) -> float:
    rng = np.random.default_rng(0)
    n = envs.num_envs
    drawn = rng.integers(0, envs.single_action_space.n, size=(calls, n))
    envs.reset(seed=0)
    envs.step(drawn[0])  # compile / warm up outside the clock
    start = time.perf_counter()
    for t in range(calls):
        envs.step(drawn[t])
    return calls * n / (time.perf_counter() - start)


def median(fn: Callable[[], float], repeats: int) -> float:
    return statistics.median(fn() for _ in range(repeats))


def ours(args: argparse.Namespace) -> dict[str, float]:
    import gymnasium
    import semiotics.worlds.env  # noqa: F401  (registers semiotics/Foraging-v0)

    out = {}
    for agent in ("typeB", "typeA"):
        env = gymnasium.make("semiotics/Foraging-v0", model=PAPER, agent=agent)
        out[f"semiotics {agent}, single env"] = median(
            lambda env=env: single_speed(env, args.steps, lambda r: int(r.integers(5))), args.repeats)
    for agent in ("typeB", "typeA"):
        envs = gymnasium.make_vec("semiotics/Foraging-v0", num_envs=args.num_envs,
                                  vectorization_mode="vector_entry_point", model=PAPER, agent=agent)
        out[f"semiotics {agent}, vector env N={args.num_envs}"] = median(
            lambda envs=envs: vector_speed(envs, args.vector_steps), args.repeats)
    sync = gymnasium.make_vec("semiotics/Foraging-v0", num_envs=args.num_envs, vectorization_mode="sync",
                              model=PAPER, agent="typeB")
    out[f"semiotics typeB, SyncVectorEnv N={args.num_envs} (N Python envs)"] = median(
        lambda: vector_speed(sync, max(1, args.steps // args.num_envs)), args.repeats)
    return out


def lbf(args: argparse.Namespace) -> dict[str, float] | str:
    try:
        import gymnasium
        import lbforaging  # noqa: F401  (registers the Foraging-* ids)
    except Exception as err:  # any import failure only skips the column
        return f"skipped: lbforaging cannot be imported ({err}); pip install lbforaging"
    out = {}
    two = gymnasium.make("Foraging-15x15-2p-4f-v3")
    out["LBF Foraging-15x15-2p-4f-v3 (2 players)"] = median(
        lambda: single_speed(two, args.steps, lambda r: tuple(int(x) for x in r.integers(6, size=2))), args.repeats)
    one = gymnasium.make("Foraging-15x15-2p-4f-v3", players=1, sight=1, max_episode_steps=1000)
    out["LBF 15x15, players=1, sight=1 (3x3 view)"] = median(
        lambda: single_speed(one, args.steps, lambda r: (int(r.integers(6)),)), args.repeats)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20000, help="steps per single-env measurement")
    parser.add_argument("--vector-steps", type=int, default=2000, help="vector step calls per measurement")
    parser.add_argument("--num-envs", type=int, default=64)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    mine = ours(args)
    theirs = lbf(args)
    width = max(len(k) for k in [*mine, *(theirs if isinstance(theirs, dict) else {})]) + 2
    print(f"{'environment':<{width}}{'steps/s':>14}")
    for name, speed in mine.items():
        print(f"{name:<{width}}{speed:>14,.0f}")
    if isinstance(theirs, str):
        print(f"{'Level-Based Foraging':<{width}}{theirs}")
        return
    for name, speed in theirs.items():
        print(f"{name:<{width}}{speed:>14,.0f}")
    base = max(theirs.values())
    single = mine["semiotics typeB, single env"]
    vector = mine[f"semiotics typeB, vector env N={args.num_envs}"]
    print(f"\nsingle env (typeB) / fastest LBF: {single / base:.1f}x (aim >= 10x)")
    print(f"vector env (typeB, N={args.num_envs}): {vector / 1e6:.2f}M steps/s (aim >= 1M); "
          f"/ fastest LBF: {vector / base:.0f}x")


if __name__ == "__main__":
    main()
