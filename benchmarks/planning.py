"""Env-steps/s of the planning learners beside the plain engine, in one run.

For typeB and typeA of ``examples/paper.sign`` (argmax), each arm runs the
compiled loop (``run_engine``: the worlds and tables are made before the
clock starts) for ``--runs`` runs of ``--steps`` steps (lookahead 2 a tenth
of that: it is slow), ``--repeat`` times after one warm-up call that
compiles; the median env-steps/s of each arm and its ratio to the plain
engine's are printed with the machine's load. The aims: lookahead 1 at least 25% of plain, lookahead 2
at least 10%.

    python benchmarks/planning.py [--steps 20000] [--runs 4] [--repeat 5]

``--profile`` adds where lookahead 1's time goes: the mean number of
successors a pair has in the sign model and the leaf reads per step.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import statistics
import time
from dataclasses import replace

import numpy as np

from semiotics import load
from semiotics.learning.planning import learner_model
from semiotics.learning.train import initial_tables, prepare_runs, run_engine
from semiotics.logic.inference import evaluate
from semiotics.worlds.rng import run_seeds
from semiotics.worlds.sensing import build_observer

ARMS = {
    "plain": {},
    "lookahead 1": {"lookahead": 1},
    "lookahead 2": {"lookahead": 2},
    "dyna 5": {"dyna": 5, "model": "experience"},
    "dyna 20": {"dyna": 20, "model": "experience"},
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20_000)
    parser.add_argument("--runs", type=int, default=4)
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--agents", default="typeB,typeA")
    parser.add_argument("--profile", action="store_true")
    args = parser.parse_args()
    model = load("examples/paper.sign")
    interp = evaluate(model)
    world = model.world("paper")
    print(f"load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())} ({os.cpu_count()} cores)")
    for agent in args.agents.split(","):
        observer = build_observer(interp, agent, world)
        rates: dict[str, float] = {}
        for name, settings in ARMS.items():
            learner = replace(model.learner("greedy"), **settings)
            fixed = learner_model(interp, learner, observer)
            steps = args.steps // 10 if name == "lookahead 2" else args.steps
            times = []
            for k in range(args.repeat + 1):  # the first call compiles: not timed
                seeds = run_seeds(k, args.runs)
                setup = prepare_runs(observer, learner, seeds)
                setup = dataclasses.replace(setup, fixed=fixed)
                q = initial_tables(learner, observer.n_states, len(observer.actions), seeds)
                counts = np.zeros(q.shape, dtype=np.int64)
                start = time.perf_counter()  # the loop alone: worlds and tables are made before
                run_engine(setup, q, counts, steps if k else min(steps, 1000), 1000)
                if k:
                    times.append(time.perf_counter() - start)
            rates[name] = steps * args.runs / statistics.median(times)
            if args.profile and name == "lookahead 1" and fixed is not None:
                sizes = np.diff(fixed.ptr)
                n = len(observer.actions)
                print(f"  {agent}: {sizes.mean():.1f} successors per pair on average (max {sizes.max()}); "
                      f"per step lookahead 1 reads about {n * sizes.mean():.0f} leaf values, lookahead 2 about "
                      f"{(n * sizes.mean()) ** 2:.0f}; plain reads {n} table entries")
        plain = rates["plain"]
        print(f"{agent} ({observer.n_states} states), {args.runs} runs x {args.steps:,} steps "
              f"(lookahead 2: {args.steps // 10:,}), median of {args.repeat}:")
        for name, rate in rates.items():
            print(f"  {name:12s} {rate:14,.0f} env-steps/s  {rate / plain:7.1%} of plain")
    print(f"load average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
