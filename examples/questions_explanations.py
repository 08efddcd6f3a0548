"""Measure two explanations of the results pages: how many target states rule transfer covers, and how many
moves into walls the epsilon draws make.

Usage: python examples/questions_explanations.py [--runs N] [--steps N]

Runs ``fig4_rules_20`` of ``examples/experience.sign`` (argmax, epsilon 0.05, typeA -> typeB through at most
20 induced rules; 30 runs x 300,000 steps, seed 21, unless told) with its final tables kept, then prints:

1. Rule coverage, per run: the rules kept after translation into typeB's sensors, the typeB states a kept rule
   covers (of the table's states, and of the states the baseline visited), and the share of the baseline's and
   of the target's visits that fall in covered states.
2. Moves into walls, per arm: the share of all steps that are a move into a cell its sensor reads as an
   obstacle (counted from the final visit counts, which count every action taken), and how many of them the
   epsilon draws account for: epsilon times the share of uniform actions that point into a wall, summed over
   the visits (an expectation, exact for the policy's uniform draw); the rest are greedy moves.

Means over runs with the range (min-max) across runs.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from semiotics import load
from semiotics.learning.experience import experience, induce_rules, translate_rules
from semiotics.learning.experiments.plan import make_plan
from semiotics.learning.experiments.run import interpretation_of, resolve_experiment, run_experiment

FILE = Path(__file__).with_name("experience.sign")
NAME = "fig4_rules_20"


def covered(rules, shape: tuple[int, ...]) -> np.ndarray:
    """The states (flat) some rule's conditions match."""
    readings = np.indices(shape).reshape(len(shape), -1).T
    hit = np.zeros(len(readings), dtype=bool)
    for rule in rules:
        match = np.ones(len(readings), dtype=bool)
        for axis, values in rule.conditions:
            match &= np.isin(readings[:, axis], values)
        hit |= match
    return hit


def walls(observer) -> np.ndarray:
    """(n_states, n_actions) bool: the action moves into a cell its sensor reads as an obstacle."""
    shape = observer.shape
    readings = np.indices(shape).reshape(len(shape), -1).T
    moves = observer.flat_moves()
    out = np.zeros((len(readings), len(moves)), dtype=bool)
    for a, move in enumerate(moves):
        sensors = np.flatnonzero(observer.offsets == move)
        if move == 0 or not sensors.size:
            continue
        k = int(sensors[0])
        alphabet = observer.axes[k][1]
        if "obstacle" in alphabet:
            out[:, a] = readings[:, k] == alphabet.index("obstacle")
    return out


def span(values: list[float], fmt: str = "{:.1%}") -> str:
    v = np.asarray(values, dtype=np.float64)
    return f"{fmt.format(v.mean())} (runs {fmt.format(v.min())}-{fmt.format(v.max())})"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=None)
    parser.add_argument("--steps", type=int, default=None)
    args = parser.parse_args()
    model = load(FILE)
    settings = {"runs": args.runs, "steps": args.steps}
    spec = resolve_experiment(model, NAME, **settings)
    result = run_experiment(model, NAME, save_tables=True, **settings)
    plan = make_plan(model, spec, 1, interpretation_of(model))
    mapping, source_obs, target_obs = plan.mapping, plan.source_obs, plan.target_obs
    q_src, c_src = result.tables["source"]
    learner = model.learner(spec.target.learner)
    print(f"{NAME}: {spec.runs} runs x {spec.steps:,} steps, seed {spec.seed}, epsilon {learner.epsilon}, "
          f"at most {spec.rules} rules\n")
    n_states = target_obs.n_states
    kept_n, cover_all, cover_seen, visits_base, visits_target = [], [], [], [], []
    for i in range(spec.runs):
        rules = induce_rules(experience(mapping.source, mapping.source_axes, mapping.source_actions.names,
                                        q_src[i], c_src[i], source_obs.allowed), spec.rules, spec.rule_support)
        kept, _ = translate_rules(rules, mapping)
        hit = covered(kept, target_obs.shape)
        base = result.tables["baseline"][1][i].reshape(n_states, -1).sum(axis=1)
        target = result.tables["target"][1][i].reshape(n_states, -1).sum(axis=1)
        kept_n.append(len(kept))
        cover_all.append(hit.mean())
        cover_seen.append(hit[base > 0].mean())
        visits_base.append(base[hit].sum() / base.sum())
        visits_target.append(target[hit].sum() / target.sum())
    print("1. Rule coverage of typeB's states (a state is covered when a kept rule's conditions match it)")
    print(f"   rules kept after translation: {span(kept_n, '{:.1f}')}")
    print(f"   states covered, of the table's {n_states}: {span(cover_all)}")
    print(f"   states covered, of those the baseline visited: {span(cover_seen)}")
    print(f"   baseline's visits in covered states: {span(visits_base)}")
    print(f"   target's visits in covered states: {span(visits_target)}\n")
    totals = {int(c.sum()) for arm in ("source", "target", "baseline") for c in result.tables[arm][1]}
    print(f"2. Moves into walls (share of all steps; epsilon: expected from the visits, the rest greedy); "
          f"every run's visit counts sum to {sorted(totals)} (the steps: {spec.steps:,})")
    for arm, observer, eps in (("source", source_obs, model.learner(spec.source.learner).epsilon),
                               ("target", target_obs, learner.epsilon), ("baseline", target_obs, learner.epsilon)):
        wall = walls(observer)
        counts = result.tables[arm][1].reshape(-1, *wall.shape)
        allowed = np.ones(wall.shape, bool) if observer.allowed is None else np.asarray(observer.allowed, bool)
        into, by_eps = [], []
        for c in counts:
            visits = c.sum(axis=1)
            into.append((c * wall).sum() / c.sum())
            share = (wall & allowed).sum(axis=1) / allowed.sum(axis=1)
            by_eps.append(eps * (visits * share).sum() / c.sum())
        greedy = list(np.subtract(into, by_eps))
        print(f"   {arm:8s} into walls {span(into)}; epsilon {span(by_eps)}; greedy {span(greedy)}")


if __name__ == "__main__":
    main()
