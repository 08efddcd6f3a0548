"""Speed of the compiled engine against the reference, side by side in one run.

Prints env-steps/s (world step + observation + policy + Q update) for typeA
and typeB, argmax and softmax, with 1 and 2 worker processes (``train``, end
to end), the reference implementation's speed and the ratio; then the compile
time with an empty numba cache, and the time of the same first call once the
on-disk cache is warm (each in a fresh process).

Beside them, the hand-written tight loop of the same task (``benchmarks/tight_loop.py``,
no project code: typeA with argmax) measured alternately with them, and the
ratio of each row to it. ``--profile`` times each part of a step of typeA
alone, in micro-kernels.

Then agent-steps/s of the compiled team loop (several agents in one world,
``train_team`` of ``examples/team.sign``, one process), side by side with the
single-agent figure of the same batch measured in the same run.

    python benchmarks/engine.py [--runs 10] [--steps 1000000] [--repeats 3] [--team-only] [--profile]

With ``--against PYTHON`` (the interpreter of another install, e.g. a venv of
the commit before a change), it measures the same cases in both installs
instead, alternating the two in fresh processes, and prints both medians and
their ratio side by side.

    python benchmarks/engine.py --against /work/venvs/pre/bin/python --runs 4 --steps 1000000
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

FIRST_CALL = """
import time
t0 = time.perf_counter()
from semiotics import load
from semiotics.learning.train import Budget, train
from semiotics.logic import evaluate
from semiotics.worlds.sensing import build_observer
m = load({paper!r})
obs = build_observer(evaluate(m), "typeB", m.world("paper"))
train(obs, m.learner("greedy"), Budget(1000), seed=0)
train(obs, m.learner("boltz"), Budget(1000), seed=0)
print(time.perf_counter() - t0)
"""


def first_call_seconds(cache: str) -> float:
    env = dict(os.environ, NUMBA_CACHE_DIR=cache)
    code = FIRST_CALL.format(paper=str(ROOT / "examples" / "paper.sign"))
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    return float(out.stdout.strip().splitlines()[-1])


def reference_speed(model, agent: str, learner: str, steps: int) -> float:
    from semiotics.learning.reference import run_reference
    from semiotics.learning.train import initial_tables, prepare_runs
    from semiotics.worlds.foraging.world import World
    from semiotics.worlds.rng import PyStream, run_seeds
    from semiotics.worlds.sensing import build_observer

    spec = model.learner(learner)
    from semiotics.logic.inference import evaluate

    observer = build_observer(evaluate(model), agent, model.world("paper"))
    seeds = run_seeds(0, 1)
    setup = prepare_runs(observer, spec, seeds)
    q = initial_tables(spec, observer.n_states, len(observer.actions), seeds)[0]
    counts = q.astype("int64") * 0
    world = World(observer.layout, PyStream(int(setup.states[0])), [observer.actions.moves], setup.worlds[0])
    t0 = time.perf_counter()
    run_reference(world, observer, spec, q, counts, steps, 1000)
    return steps / (time.perf_counter() - t0)


def team_speeds(args: argparse.Namespace) -> None:
    from semiotics import load
    from semiotics.learning.train import Budget, train, train_team
    from semiotics.logic import evaluate
    from semiotics.worlds.sensing import build_observer

    model = load(ROOT / "examples" / "team.sign")
    interp = evaluate(model)
    world = model.world("paper")
    greedy = model.learner("greedy")
    cases = {"typeB alone (single-agent engine)": None, "typeB alone (team engine)": ("typeB",),
             "typeA + typeB": ("typeA", "typeB"), "typeA x2 + typeB x2": ("typeA", "typeA", "typeB", "typeB"),
             "typeA + typeB, share every 1000": ("typeA", "typeB")}
    train_team(interp, [build_observer(interp, "typeB", world)], [greedy], Budget(100, 2), seed=0)  # compile
    print(f"several agents in one world (examples/team.sign, argmax, 1 process, {args.runs} runs x {args.steps:,} steps)")
    print(f"{'team':34} {'agent-steps/s (M/s)':>20}")
    speeds: dict[str, float] = {}
    for label, members in cases.items():
        times = []
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            if members is None:
                train(build_observer(interp, "typeB", world), greedy, Budget(args.steps, args.runs), seed=1)
            else:
                obs = [build_observer(interp, a, world) for a in members]
                train_team(interp, obs, [greedy] * len(obs), Budget(args.steps, args.runs), seed=1,
                           share_every=1000 if "share" in label else None)
            times.append(time.perf_counter() - t0)
        n = 1 if members is None else len(members)
        speeds[label] = args.runs * args.steps * n / statistics.median(times)
        print(f"{label:34} {speeds[label] / 1e6:>20.2f}", flush=True)
    alone, team = speeds["typeB alone (single-agent engine)"], speeds["typeB alone (team engine)"]
    shared, unshared = speeds["typeA + typeB, share every 1000"], speeds["typeA + typeB"]
    print(f"team engine / single-agent engine, typeB alone: {team / alone:.2f}; sharing / not sharing: "
          f"{shared / unshared:.2f}; load average {os.getloadavg()[0]:.2f}")


def _profile_kernels():  # compiled on first use only: the other modes need none of it
    from numba import njit

    from semiotics.learning.policy import best, choose
    from semiotics.worlds.core import draw, observe, step_one

    @njit(cache=False, _nrt=False)
    def draws(streams, n):
        acc = 0.0
        for _ in range(n):
            acc += draw(streams, 0)
        return acc

    @njit(cache=False, _nrt=False)
    def observes(grid, cells, sensing):
        acc = 0
        for c in cells:
            acc += observe(grid, c, sensing, 0)
        return acc

    @njit(cache=False, _nrt=False)
    def chooses(q, states, n, policy, acting, streams, weights):
        acc = 0
        for s in states:
            acc += choose(q, 0, s * n, 0, s, policy, acting, streams, weights)
        return acc

    @njit(cache=False, _nrt=False)
    def bests(q, states, n, acting):
        acc = 0.0
        for s in states:
            acc += best(q, 0, s * n, 0, s, acting)
        return acc

    @njit(cache=False, _nrt=False)
    def updates(q, counts, keys, values, with_counts):
        for t in range(keys.shape[0]):
            k = keys[t]
            q[0, k] += 0.1 * ((values[t] + 0.9 * q[0, k]) - q[0, k])
            if with_counts:
                counts[0, k] += 1

    @njit(cache=False, _nrt=False)
    def steps_one(grid, free, n_free, agent, moves, streams):
        reward = 0
        for mv in moves:
            agent, got = step_one(grid, free, n_free, agent, mv, streams, 0)
            reward += got
        return reward

    @njit(cache=False, _nrt=False)
    def bins(food, n, episode, divide):
        at, left = 0, episode
        for t in range(n):
            if divide:
                food[t // episode] += t & 1
            else:
                food[at] += t & 1
                left -= 1
                if left == 0:
                    at += 1
                    left = episode

    @njit(cache=False, _nrt=False)
    def streams_over(q, counts, n):
        """A plain pass of count-weighted sums over n entries: what any merge of n entries must at least do."""
        summed, total = 0.0, 0.0
        size = q.shape[1]
        for first in range(0, n, size):
            for k in range(min(size, n - first)):
                w = float(counts[0, k])
                summed += w * q[0, k]
                total += w
        return summed / max(total, 1.0)

    return draws, observes, chooses, bests, updates, steps_one, bins, streams_over


def profile(args: argparse.Namespace) -> None:
    """Where the time of one step of typeA goes: each part of the compiled loop
    timed alone in a micro-kernel, ns per call (median of ``args.repeats``)."""
    import numpy as np

    from semiotics import load
    from semiotics.learning.engine import Carry, Tables, Traces, advance, begin, no_record
    from semiotics.learning.policy import acting_arrays, policy_arrays
    from semiotics.learning.train import Budget, initial_tables, prepare_runs, run_engine, train
    from semiotics.logic import evaluate
    from semiotics.worlds.core import pack_sensing, world_arrays
    from semiotics.worlds.sensing import build_observer

    sys.path.insert(0, str(ROOT / "benchmarks"))
    import tight_loop

    draws, observes, chooses, bests, updates, steps_one, bins, streams_over = _profile_kernels()
    model = load(ROOT / "examples" / "paper.sign")
    interp = evaluate(model)
    obs = build_observer(interp, "typeA", model.world("paper"))
    n = args.steps
    rng = np.random.default_rng(0)
    setup = prepare_runs(obs, model.learner("greedy"), [np.random.SeedSequence(1)])
    worlds = world_arrays(setup.worlds, setup.states)
    grid, free, n_free = worlds.grids[0], worlds.free[0], int(worlds.n_free[0])
    sensing, acting = pack_sensing([obs]), acting_arrays([obs])
    masked = acting._replace(masked=np.ones(1, dtype=np.bool_), allowed=np.ones(obs.n_states * 5, dtype=np.bool_),
                             n_allowed=np.full(obs.n_states, 5, dtype=np.int64))
    greedy, boltz = policy_arrays([model.learner("greedy")]), policy_arrays([model.learner("boltz")])
    q = initial_tables(model.learner("greedy"), obs.n_states, 5, [np.random.SeedSequence(2)]).reshape(1, -1)
    counts = np.zeros(q.shape, dtype=np.int64)
    # The cells of a real trajectory (a run of n steps), and the states they show on its first grid:
    # the micro-kernels then touch the tables with the loop's own locality.
    trained_q, trained_counts = q.reshape(1, obs.n_states, 5).copy(), np.zeros((1, obs.n_states, 5), dtype=np.int64)
    cells = run_engine(setup, trained_q, trained_counts, n, 1000, record=True)["positions"][0].copy()
    first_grid = setup.worlds[0].grid
    states = np.array([obs.index(first_grid, int(c)) for c in cells[:min(n, 200_000)]], dtype=np.int64)
    states = np.resize(states, n)
    keys = states * 5 + rng.integers(0, 5, n)
    values = rng.integers(0, 2, n).astype(np.float64)
    moves = acting.moves[0][rng.integers(0, 5, n)]
    weights = np.empty(5)
    streams = np.array([7], dtype=np.uint64)
    food = np.zeros(n // 1000 + 1, dtype=np.int64)
    parts = {
        "random stream (one draw)": lambda: draws(streams, n),
        "observation (8 sensors)": lambda: observes(grid, cells, sensing),
        "choice, argmax, no mask": lambda: chooses(q, states, 5, greedy, acting, streams, weights),
        "choice, argmax, with a mask": lambda: chooses(q, states, 5, greedy, masked, streams, weights),
        "choice, softmax, no mask": lambda: chooses(q, states, 5, boltz, acting, streams, weights),
        "max backup": lambda: bests(q, states, 5, acting),
        "update, Q only": lambda: updates(q, counts, keys, values, False),
        "update, Q and visit count": lambda: updates(q, counts, keys, values, True),
        "world step (one agent)": lambda: steps_one(grid.copy(), free, n_free, int(worlds.agents[0, 0]), moves,
                                                    streams),
        "episode bin, a division per step": lambda: bins(food, n, 1000, True),
        "episode bin, counted down": lambda: bins(food, n, 1000, False),
    }

    def timed(run) -> float:
        run()  # compile
        times = []
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            run()
            times.append(time.perf_counter() - t0)
        return statistics.median(times) / n * 1e9

    print(f"micro-kernels of typeA's step ({n:,} calls each over the cells of a real run, median of {args.repeats}; "
          f"load average {os.getloadavg()[0]:.2f} at the start)")
    print(f"{'part':36} {'ns per call':>12}")
    for name, run in parts.items():
        print(f"{name:36} {timed(run):>12.2f}")
    # A call of the compiled loop with no steps: the cost of a chunk boundary.
    tables = Tables(q.copy(), counts.copy(), np.zeros(1, dtype=np.int64))
    carry = Carry(np.zeros((1, 1), dtype=np.int64), np.zeros((1, 1), dtype=np.int64))
    traces = Traces(np.zeros((1, 1, 1), dtype=np.int64), np.zeros((1, 1, 0), dtype=np.int64),
                    np.zeros((1, 1, 0), dtype=np.int64))
    begin(tables, worlds, sensing, greedy, acting, carry)
    chunk = timed(lambda: [advance(tables, worlds, sensing, acting, greedy, carry, 0, 0, 1000, traces,
                                   no_record(1, 1)) for _ in range(1000)]) * n / 1000
    print(f"{'a chunk boundary (a call, no steps)':36} {chunk:>12.0f}")
    learner = model.learner("greedy")
    train(obs, learner, Budget(1000, 1), seed=0)
    whole = timed(lambda: train(obs, learner, Budget(n, 1), seed=1))
    tight = timed(lambda: tight_loop.run(1, n))
    print(f"{'the whole step, engine (train)':36} {whole:>12.2f}")
    print(f"{'the whole step, tight loop':36} {tight:>12.2f}")
    # A share point of typeA + typeB (examples/team.sign), against a plain pass over as many entries.
    from semiotics.learning.engine import share
    from semiotics.learning.train import sharing_arrays, sharing_mappings, table_bases
    from semiotics.worlds.sensing import common_layout

    team = load(ROOT / "examples" / "team.sign")
    team_interp = evaluate(team)
    members = common_layout([build_observer(team_interp, a, team.world("paper")) for a in ("typeA", "typeB")])
    sharing = sharing_arrays(members, sharing_mappings(team_interp, members), 1000, 10**6)
    bases, total = table_bases(members)
    shared = Tables(rng.uniform(size=(1, total)), rng.integers(0, 3, size=(1, total)), bases)
    team_acting = acting_arrays(members)
    entries = total + int(sharing.ptr[-1]) * 5  # every target entry written, every generated source entry read
    merge_ms = timed(lambda: share(shared, team_acting, sharing)) * n / 1e6
    plain_ms = timed(lambda: streams_over(shared.q, shared.counts, entries)) * n / 1e6
    print(f"{'a share point, typeA + typeB':36} {merge_ms:>9.2f} ms ({entries:,} entries)")
    print(f"{'a plain pass over as many entries':36} {plain_ms:>9.2f} ms")
    print(f"load average {os.getloadavg()[0]:.2f} at the end")



SIDE_BY_SIDE = """
import json, sys, time
from semiotics import load
from semiotics.learning.train import Budget, train
try:
    from semiotics.learning.train import train_team
except ImportError:  # (an install from before the one-path merge)
    from semiotics.learning.team import train_team
from semiotics.logic import evaluate
try:
    from semiotics.worlds.sensing import build_observer
except ImportError:  # (an install from before semiotics.worlds.sensing)
    from semiotics.worlds.observe import build_observer
root, runs, steps = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
paper = load(root + "/examples/paper.sign"); team = load(root + "/examples/team.sign")
pi, ti = evaluate(paper), evaluate(team)
single = {a: build_observer(pi, a, paper.world("paper")) for a in ("typeA", "typeB")}
members = [build_observer(ti, a, team.world("paper")) for a in ("typeA", "typeB")]
greedy = team.learner("greedy")
cases = {
    "one agent: typeB argmax": lambda b: train(single["typeB"], paper.learner("greedy"), b, seed=1),
    "one agent: typeB softmax": lambda b: train(single["typeB"], paper.learner("boltz"), b, seed=1),
    "one agent: typeA argmax": lambda b: train(single["typeA"], paper.learner("greedy"), b, seed=1),
    "team: typeA + typeB": lambda b: train_team(ti, members, [greedy] * 2, b, seed=1),
    "team: typeA + typeB, share every 1000": lambda b: train_team(ti, members, [greedy] * 2, b, seed=1,
                                                                  share_every=1000),
}
out = {}
for name, run in cases.items():
    run(Budget(2000, 2))  # compile, or load the on-disk cache
    t0 = time.perf_counter()
    run(Budget(steps, runs))
    out[name] = time.perf_counter() - t0
print(json.dumps(out))
"""


def side_by_side(args: argparse.Namespace) -> None:
    """The same cases in this install and in ``args.against``'s, alternating, medians of ``args.repeats``."""
    trees = {"this": sys.executable, "against": args.against}
    times: dict[str, dict[str, list[float]]] = {t: {} for t in trees}
    for _ in range(args.repeats):
        for tree, python in trees.items():
            out = subprocess.run([python, "-c", SIDE_BY_SIDE, str(ROOT), str(args.runs), str(args.steps)],
                                 capture_output=True, text=True, check=True, cwd=tempfile.gettempdir())
            for name, seconds in json.loads(out.stdout.strip().splitlines()[-1]).items():
                times[tree].setdefault(name, []).append(seconds)
    print(f"{args.runs} runs x {args.steps:,} steps, 1 process, median of {args.repeats} alternating runs; "
          f"load average {os.getloadavg()[0]:.2f} at the end")
    print(f"{'case':40} {'this (M/s)':>11} {'against (M/s)':>14} {'this/against':>13}")
    for name, seconds in times["this"].items():
        agents = 2 if name.startswith("team") else 1
        this = args.runs * args.steps * agents / statistics.median(seconds) / 1e6
        other = args.runs * args.steps * agents / statistics.median(times["against"][name]) / 1e6
        print(f"{name:40} {this:>11.2f} {other:>14.2f} {this / other:>13.2f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=10)
    parser.add_argument("--steps", type=int, default=1_000_000, help="steps per run")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--reference-steps", type=int, default=30_000)
    parser.add_argument("--team-only", action="store_true", help="only the several-agents table")
    parser.add_argument("--against", help="the python of another install: measure both side by side")
    parser.add_argument("--profile", action="store_true",
                        help="where the time of a step goes: each part of the loop alone, ns per call")
    args = parser.parse_args()
    if args.profile:
        profile(args)
        return
    if args.against:
        side_by_side(args)
        return
    if args.team_only:
        team_speeds(args)
        return

    from semiotics import load
    from semiotics.learning.train import Budget, train
    from semiotics.logic import evaluate
    from semiotics.worlds.sensing import build_observer

    model = load(ROOT / "examples" / "paper.sign")
    interpretation = evaluate(model)
    observers = {a: build_observer(interpretation, a, model.world("paper")) for a in ("typeA", "typeB")}
    for learner in ("greedy", "boltz"):  # compile, or load the on-disk cache
        train(observers["typeB"], model.learner(learner), Budget(100, 2), seed=0)
    total = args.runs * args.steps
    sys.path.insert(0, str(ROOT / "benchmarks"))
    import tight_loop

    tight_loop.run(1, 1000)  # compile, or load the on-disk cache
    print(f"{args.runs} runs x {args.steps:,} steps = {total:,} env-steps per measurement; median of {args.repeats}; "
          f"load average {os.getloadavg()[0]:.2f} at the start")
    print(f"{'agent':6} {'policy':8} {'1 proc (M/s)':>13} {'2 procs (M/s)':>14} {'2p/1p':>6} {'tight (M/s)':>12} "
          f"{'1p/tight':>9} {'reference (k/s)':>16} {'1p/reference':>13}")
    for agent in ("typeA", "typeB"):
        for learner, policy in (("greedy", "argmax"), ("boltz", "softmax")):
            times: dict[int, list[float]] = {1: [], 2: []}
            tight_times = []
            for _ in range(args.repeats):  # the cases alternate, so that a change of load hits them alike
                for jobs in (1, 2):
                    t0 = time.perf_counter()
                    train(observers[agent], model.learner(learner), Budget(args.steps, args.runs), seed=1, jobs=jobs)
                    times[jobs].append(time.perf_counter() - t0)
                t0 = time.perf_counter()
                tight_loop.run(args.runs, args.steps)  # (typeA with greedy: the one task it does)
                tight_times.append(time.perf_counter() - t0)
            speeds = {jobs: total / statistics.median(t) for jobs, t in times.items()}
            tight = total / statistics.median(tight_times)
            ref = reference_speed(model, agent, learner, args.reference_steps)
            print(f"{agent:6} {policy:8} {speeds[1] / 1e6:>13.2f} {speeds[2] / 1e6:>14.2f} {speeds[2] / speeds[1]:>6.2f} "
                  f"{tight / 1e6:>12.2f} {speeds[1] / tight:>9.2f} {ref / 1e3:>16.1f} {speeds[1] / ref:>13.0f}",
                  flush=True)
    print("tight: benchmarks/tight_loop.py, typeA argmax written by hand (the yardstick of every row); "
          f"load average {os.getloadavg()[0]:.2f} at the end")
    team_speeds(args)
    with tempfile.TemporaryDirectory() as cache:
        cold = first_call_seconds(cache)
        warm = first_call_seconds(cache)
    print(f"first call in a fresh process (imports + compile, empty cache): {cold:.2f} s; "
          f"with the on-disk cache warm: {warm:.2f} s")


if __name__ == "__main__":
    main()
