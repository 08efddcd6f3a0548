"""The cost of recording transitions, and the speed of inducing transition rules.

Prints, with the machine's load, medians of repeats measured side by side in one run:
- the compiled engine's env-steps/s for typeA without and with ``record_transitions``
  (alternating, so a change of load hits both), the cost from the two medians, the
  median, lowest and highest cost of the pairs (each pair measured back to back), and
  the cost in CPU time (the process's own, without the waits for a core of a loaded
  machine);
- the time to induce transition rules from a 300,000-step typeA run's transitions.

    python benchmarks/transitions.py [--repeats 9] [--steps 300000] [--runs 4]
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def main() -> None:
    from semiotics import load
    from semiotics.learning.train import Budget, train
    from semiotics.learning.transition_rules import induce_transition_rules
    from semiotics.logic import evaluate
    from semiotics.worlds.sensing import build_observer

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=9)
    parser.add_argument("--steps", type=int, default=300_000)
    parser.add_argument("--runs", type=int, default=4)
    args = parser.parse_args()
    model = load(ROOT / "examples" / "paper.sign")
    observer = build_observer(evaluate(model), "typeA", model.world("paper"))
    learner = model.learner("greedy")
    budget = Budget(steps=args.steps, runs=args.runs)
    train(observer, learner, Budget(steps=1000), seed=0, record_transitions=True)  # compile both paths
    train(observer, learner, Budget(steps=1000), seed=0)
    plain, recorded, plain_cpu, recorded_cpu = [], [], [], []
    result = None
    for k in range(args.repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        train(observer, learner, budget, seed=k)
        plain.append(time.perf_counter() - t0)
        plain_cpu.append(time.process_time() - c0)
        t0, c0 = time.perf_counter(), time.process_time()
        result = train(observer, learner, budget, seed=k, record_transitions=True)
        recorded.append(time.perf_counter() - t0)
        recorded_cpu.append(time.process_time() - c0)
    env_steps = args.steps * args.runs
    fast, slow = env_steps / statistics.median(plain), env_steps / statistics.median(recorded)
    print(f"load (1, 5, 15 min): {' '.join(f'{x:.2f}' for x in os.getloadavg())}, cores {os.cpu_count()}")
    print(f"typeA, {args.runs} runs x {args.steps} steps, medians of {args.repeats} (alternating):")
    print(f"  engine             {fast / 1e6:7.2f} M env-steps/s")
    print(f"  recording          {slow / 1e6:7.2f} M env-steps/s")
    print(f"  recording costs    {100 * (1 - slow / fast):6.1f} % of the env-steps/s (goal: at most 25 %)")
    pairs = sorted(100 * (1 - p / r) for p, r in zip(plain, recorded, strict=True))
    print(f"  per pair           {statistics.median(pairs):6.1f} % median, {pairs[0]:.1f} .. {pairs[-1]:.1f} % "
          f"over {len(pairs)} back-to-back pairs")
    # CPU time: the time this process ran, not the time it waited for a core (a loaded machine's wall
    # clock counts the waits of both arms alike only on average).
    cpu = 100 * (1 - statistics.median(plain_cpu) / statistics.median(recorded_cpu))
    print(f"  in CPU time        {cpu:6.1f} % ({env_steps / statistics.median(plain_cpu) / 1e6:.2f} and "
          f"{env_steps / statistics.median(recorded_cpu) / 1e6:.2f} M env-steps per CPU second)")
    assert result is not None and result.transitions is not None
    one = result.transitions.of_run(0)
    times = []
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        learned = induce_transition_rules(one)
        times.append(time.perf_counter() - t0)
    rules = sum(len(x.rules) for x in learned.lists)
    print(f"induce rules from one {one.steps}-step run ({len(one.count)} distinct transitions): "
          f"{statistics.median(times):.3f} s median of {args.repeats} (goal: under 2 s), {rules} rules")


if __name__ == "__main__":
    main()
