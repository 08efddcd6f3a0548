"""What planning over signs buys: the arms of docs/results/planning.md, paired by seed.

For typeB and typeA of examples/planning.sign, argmax and softmax, every arm
trains R runs with the same run seeds (run k of every arm: the same world
draws and, for arms with the same ``init``, the same initial table), so each
arm is compared run by run with the Q-learning baseline (paired). Arms:

* ``baseline``: the paper's learner (greedy or boltz), no planning;
* ``transfer``: the paper's transfer (Eq. 5, ``transfer average``) from a
  typeA source trained for the same budget (source run k from its own seed
  stream), typeB only;
* ``look1``, ``look2``: lookahead 1 and 2 with ``model signs`` (look2 on a
  shorter budget: it is slow);
* ``signs_only``: lookahead 1 over a zero table that never learns (alpha 0);
* ``dyna5``, ``dyna20``: Dyna-Q with ``model experience``;
* ``from_typeA``: lookahead 1 with the source typeA's learned model (its
  recorded transitions, translated by the correspondence), typeB only, the
  same sources as ``transfer``.

Per arm: jumpstart (food in episode 1), asymptote (mean of the last 10% of
episodes), area (total food), time to threshold (first episode whose 5-episode
moving average reaches 90% of the baseline's mean asymptote); each as the mean
over runs, and the paired difference from the baseline with its t interval and
its percentile bootstrap interval (2,000 resamples of the pairs,
:func:`semiotics.learning.metrics.difference`). Writes planning.json, the
curves' figures and prints the tables (Markdown).

    python examples/planning_report.py [--runs 30] [--steps 300000] [--look2-steps 30000] [--out docs/results]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import time
from pathlib import Path

import numpy as np

from semiotics import load
from semiotics.learning.metrics import difference, run_values
from semiotics.learning.planning import learner_model
from semiotics.learning.train import Budget, initial_tables, train
from semiotics.learning.transfer import transfer
from semiotics.logic.inference import evaluate
from semiotics.network.mapping import build_mapping
from semiotics.worlds.rng import run_seeds
from semiotics.worlds.sensing import build_observer

ROOT = Path(__file__).resolve().parent.parent
METRICS = ("jumpstart", "asymptote", "total", "time_to_threshold")


def _arms(policy: str, agent: str) -> dict[str, str]:
    soft = "_soft" if policy == "softmax" else ""
    arms = {"baseline": "boltz" if soft else "greedy"}
    if agent == "typeB":
        arms["transfer"] = arms["baseline"]
    arms.update({"look1": f"look1{soft}", "look2": f"look2{soft}", "signs_only": f"signs_only{soft}",
                 "dyna5": f"dyna5{soft}", "dyna20": f"dyna20{soft}"})
    if agent == "typeB":
        arms["from_typeA"] = f"from_typeA{soft}"
    return arms


def measure(runs: int, steps: int, look2_steps: int, jobs: int, seed: int = 2100) -> dict:
    model = load(ROOT / "examples" / "planning.sign")
    interp = evaluate(model)
    world = model.world("paper")
    mapping = build_mapping(interp, "typeA", "typeB")
    source_obs = build_observer(interp, "typeA", world)
    out: dict = {"runs": runs, "steps": steps, "look2_steps": look2_steps, "seed": seed, "cases": {}}
    for policy in ("argmax", "softmax"):
        base_name = "greedy" if policy == "argmax" else "boltz"
        seeds = run_seeds(seed, runs)
        source = None
        for agent in ("typeB", "typeA"):
            observer = build_observer(interp, agent, world)
            curves: dict[str, np.ndarray] = {}
            seconds: dict[str, float] = {}
            for arm, learner_name in _arms(policy, agent).items():
                learner = model.learner(learner_name)
                budget = Budget(steps=look2_steps if arm == "look2" else steps, runs=runs, episode=1000)
                start = None
                began = time.perf_counter()
                if arm in ("transfer", "from_typeA"):
                    if source is None:
                        source = train(source_obs, model.learner(base_name), Budget(steps=steps, runs=runs),
                                       run_seeds(seed + 1, runs), jobs=jobs, record_transitions=True)
                    if arm == "transfer":
                        init = initial_tables(learner, observer.n_states, len(observer.actions), seeds)
                        shape = (*observer.shape, len(observer.actions))
                        start = np.stack([transfer(source.q[k], source.counts[k], mapping, "average",
                                                   init[k].reshape(shape)) for k in range(runs)])
                if arm == "from_typeA":
                    assert source is not None and source.transitions is not None
                    foods = []
                    for k in range(runs):  # one source model per run: run k plans with source run k's model
                        fixed = learner_model(interp, learner, observer, source.transitions.of_run(k), mapping)
                        one = train(observer, learner, Budget(steps=steps, runs=1, episode=1000), [seeds[k]],
                                    world_model=fixed)
                        foods.append(one.food[0])
                    curves[arm] = np.array(foods, dtype=np.float64)
                else:
                    fixed = learner_model(interp, learner, observer)
                    result = train(observer, learner, budget, seeds, start, jobs=jobs, world_model=fixed)
                    curves[arm] = result.food.astype(np.float64)
                seconds[arm] = time.perf_counter() - began
                print(f"{policy} {agent} {arm}: {seconds[arm]:.0f} s, food/episode {curves[arm].mean():.1f}",
                      flush=True)
            out["cases"][f"{agent} {policy}"] = _summarise(curves, seconds)
            out["cases"][f"{agent} {policy}"]["curves"] = {k: v.mean(axis=0).tolist() for k, v in curves.items()}
    out["load"] = os.getloadavg()
    return out


def back_and_forth(runs: int = 5, steps: int = 20_000, seed: int = 2100) -> dict:
    """Why lookahead stalls, measured: the share of the last half of the steps in which the agent
    steps back to the cell it left the step before (t-2 == t, t-1 elsewhere), and food per
    1000 steps there, for typeB argmax (baseline, look1, look2, signs_only), ``runs`` runs."""
    from semiotics.learning.train import prepare_runs, run_engine

    model = load(ROOT / "examples" / "planning.sign")
    interp = evaluate(model)
    observer = build_observer(interp, "typeB", model.world("paper"))
    out = {}
    for arm in ("greedy", "look1", "look2", "signs_only"):
        learner = model.learner(arm)
        seeds = run_seeds(seed, runs)
        setup = prepare_runs(observer, learner, seeds)
        setup = dataclasses.replace(setup, fixed=learner_model(interp, learner, observer))
        q = initial_tables(learner, observer.n_states, len(observer.actions), seeds)
        counts = np.zeros(q.shape, dtype=np.int64)
        traced = run_engine(setup, q, counts, steps, 1000, record=True)
        pos = traced["positions"][:, steps // 2:]
        back = (pos[:, 2:] == pos[:, :-2]) & (pos[:, 1:-1] != pos[:, 2:])
        out[arm] = {"back_and_forth": float(back.mean()),
                    "food_per_1000": float(traced["rewards"][:, steps // 2:].sum(axis=1).mean() / (steps / 2000))}
    return out


def _summarise(curves: dict[str, np.ndarray], seconds: dict[str, float]) -> dict:
    base = curves["baseline"]
    tail = max(1, int(round(base.shape[1] * 0.1)))
    threshold = 0.9 * float(base[:, -tail:].mean())
    base_values = run_values(base, threshold)
    arms = {}
    for arm, c in curves.items():
        values = run_values(c, threshold)
        row = {"seconds": seconds[arm], "episodes": int(c.shape[1])}
        for metric in METRICS:
            v = values[metric]
            row[metric] = {"mean": float(v.mean()), "sd": float(v.std(ddof=1))}
            row[metric]["runs"] = v.tolist()
            if arm != "baseline":
                # look2 has a shorter budget: its area and asymptote are compared over its own episodes
                b = run_values(base[:, :c.shape[1]], threshold)[metric] if c.shape[1] != base.shape[1] \
                    else base_values[metric]
                d = difference(v, b, paired=True)
                row[metric]["diff"] = [d.mean, d.ci_low, d.ci_high, d.boot_low, d.boot_high]
            if arm == "from_typeA":  # the transferred model against the transferred values, same sources
                d = difference(v, run_values(curves["transfer"], threshold)[metric], paired=True)
                row[metric]["vs_transfer"] = [d.mean, d.ci_low, d.ci_high, d.boot_low, d.boot_high]
        arms[arm] = row
    return {"threshold": threshold, "arms": arms}


def tables(data: dict) -> str:
    lines = []
    for case, found in data["cases"].items():
        lines.append(f"\n**{case}** (threshold {found['threshold']:.0f} food per episode)\n")
        lines.append("| arm | episodes | jumpstart | vs baseline | asymptote | vs baseline | area | vs baseline "
                     "| time to threshold | vs baseline |")
        lines.append("|---|---|---|---|---|---|---|---|---|---|")
        for arm, row in found["arms"].items():
            cells = [arm, str(row["episodes"])]
            for metric in METRICS:
                m = row[metric]
                cells.append(f"{m['mean']:.0f}" if metric != "time_to_threshold" else f"{m['mean']:.1f}")
                if "diff" in m:
                    d = m["diff"]
                    cells.append(f"{d[0]:+.0f} [{d[3]:+.0f}, {d[4]:+.0f}]" if metric != "time_to_threshold"
                                 else f"{d[0]:+.1f} [{d[3]:+.1f}, {d[4]:+.1f}]")
                else:
                    cells.append("")
            lines.append("| " + " | ".join(cells) + " |")
        row = found["arms"].get("from_typeA")
        if row is not None:
            parts = []
            for metric in METRICS:
                d = row[metric]["vs_transfer"]
                parts.append(f"{metric} {d[0]:+.1f} [{d[3]:+.1f}, {d[4]:+.1f}]")
            lines.append(f"\nfrom_typeA - transfer (paired, same sources): {'; '.join(parts)}")
    return "\n".join(lines)


def figures(data: dict, out: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    for case, found in data["cases"].items():
        fig, ax = plt.subplots(figsize=(7, 4))
        for arm, curve in found["curves"].items():
            c = np.asarray(curve)
            smooth = np.convolve(c, np.ones(5) / 5, mode="valid") if len(c) >= 5 else c
            ax.plot(np.arange(len(smooth)) + 1, smooth, label=arm)
        ax.set_xlabel("episode (1000 steps)")
        ax.set_ylabel("food per episode (mean of runs, 5-episode moving average)")
        ax.set_title(f"{case}: {data['runs']} runs per arm, paired by seed")
        ax.legend(fontsize=7, ncol=2)
        fig.tight_layout()
        fig.savefig(out / f"planning_{case.replace(' ', '_')}.png", dpi=90)
        plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=30)
    parser.add_argument("--steps", type=int, default=300_000)
    parser.add_argument("--look2-steps", type=int, default=30_000)
    parser.add_argument("--jobs", type=int, default=1)
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "results")
    parser.add_argument("--cycle-runs", type=int, default=5, help="runs of the back-and-forth measurement")
    parser.add_argument("--cycle-steps", type=int, default=20_000, help="steps of the back-and-forth measurement")
    args = parser.parse_args()
    data = measure(args.runs, args.steps, args.look2_steps, args.jobs)
    data["back_and_forth"] = back_and_forth(args.cycle_runs, args.cycle_steps)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "planning.json").write_text(json.dumps(data, indent=1))
    figures(data, args.out)
    print(tables(data))
    print(f"back and forth (typeB argmax, {args.cycle_runs} runs of {args.cycle_steps:,} steps, the second half):",
          json.dumps(data["back_and_forth"]))
    print(f"load average at the end: {data['load']}")


if __name__ == "__main__":
    main()
