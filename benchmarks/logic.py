"""Speed of the inference engine against clingo, side by side in one run.

Each workload is a program written as text, run end to end in process: parse
the text, evaluate it, count the answers. Our engine runs twice, with
provenance on (every derived fact keeps its first derivation; ``explain``
rebuilds proofs from it) and off. clingo grounds and solves the same program
(``#show`` of the one relation counted). The three answer counts are checked
to agree. The three run in turn in each repeat; the table gives the medians
of the times and of the per-repeat ratios, and the machine's load average
before and after.

- ``chain N``: transitive closure of a chain of N nodes (N*(N-1)/2 answers).
- ``random-tc``: transitive closure of random directed graphs of 400 nodes
  and 400, 800 or 1600 edges (three densities).
- ``same-gen``: same generation (cousins at any depth) over a random tree of
  3000 nodes.
- ``negation``: the pairs of nodes of a random graph (200 nodes, 300 edges)
  with no path between them: transitive closure, then a stratified negation.
- ``arithmetic``: counting up to 1000 by a recursive rule with ``+`` bounded
  by a comparison, then the pairs whose sum is a multiple of 7 (``%``).
- ``head-arith``: counting up to 3000 with the arithmetic in the head
  (``num(?x + 1) :- num(?x), ?x < N``).
- ``aggregates``: count, sum and max per node over a random weighted graph
  (2000 nodes, 8000 edges), clingo's ``#count``/``#sum``/``#max`` beside ours.

clingo is a benchmark-only dependency (``pip install -e ".[bench]"``); without it
its column is skipped. Also times ``build_mapping`` plus the full
``generates`` enumeration for typeA -> typeB on examples/paper.sign.

    python benchmarks/logic.py [--repeats 5] [--only random-tc same-gen]
"""

from __future__ import annotations

import argparse
import os
import random
import statistics
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class Workload:
    name: str
    facts: str  # facts, written the same way in both languages
    ours: str  # our rules
    clingo: str  # the same rules in clingo's syntax
    counted: str  # the relation whose size is the answer count
    arity: int


def _edges_text(edges: list[tuple[int, int]], predicate: str = "edge") -> str:
    return "".join(f"{predicate}(n{a},n{b}).\n" for a, b in edges)


def chain(n: int) -> Workload:
    return Workload(
        f"chain {n}", _edges_text([(i, i + 1) for i in range(n - 1)]),
        "path(?x, ?y) :- edge(?x, ?y).\npath(?x, ?z) :- edge(?x, ?y), path(?y, ?z).\n",
        "path(X,Y) :- edge(X,Y).\npath(X,Z) :- edge(X,Y), path(Y,Z).\n",
        "path", 2,
    )


def random_graph(nodes: int, edges: int, seed: int) -> list[tuple[int, int]]:
    rng = random.Random(seed)
    found: set[tuple[int, int]] = set()
    while len(found) < edges:
        a, b = rng.randrange(nodes), rng.randrange(nodes)
        if a != b:
            found.add((a, b))
    return sorted(found)


def random_tc(nodes: int = 400, edges: int = 800) -> Workload:
    return Workload(
        f"random-tc {nodes}/{edges}", _edges_text(random_graph(nodes, edges, seed=1)),
        "path(?x, ?y) :- edge(?x, ?y).\npath(?x, ?z) :- edge(?x, ?y), path(?y, ?z).\n",
        "path(X,Y) :- edge(X,Y).\npath(X,Z) :- edge(X,Y), path(Y,Z).\n",
        "path", 2,
    )


def same_generation(nodes: int = 3000, seed: int = 2) -> Workload:
    rng = random.Random(seed)
    # A random recursive tree: each node's parent is uniform among the nodes before it.
    parents = [(rng.randrange(i), i) for i in range(1, nodes)]
    return Workload(
        f"same-gen {nodes}", _edges_text(parents, "parent"),
        "sg(?x, ?y) :- parent(?p, ?x), parent(?p, ?y), ?x != ?y.\n"
        "sg(?x, ?y) :- parent(?p, ?x), sg(?p, ?q), parent(?q, ?y).\n",
        "sg(X,Y) :- parent(P,X), parent(P,Y), X != Y.\nsg(X,Y) :- parent(P,X), sg(P,Q), parent(Q,Y).\n",
        "sg", 2,
    )


def negation() -> Workload:
    edges = random_graph(200, 300, seed=3)
    nodes = "".join(f"node(n{i}).\n" for i in range(200))
    return Workload(
        "negation 200/300", nodes + _edges_text(edges),
        "path(?x, ?y) :- edge(?x, ?y).\npath(?x, ?z) :- edge(?x, ?y), path(?y, ?z).\n"
        "apart(?x, ?y) :- node(?x), node(?y), not path(?x, ?y).\n",
        "path(X,Y) :- edge(X,Y).\npath(X,Z) :- edge(X,Y), path(Y,Z).\n"
        "apart(X,Y) :- node(X), node(Y), not path(X,Y).\n",
        "apart", 2,
    )


def arithmetic(n: int = 1000) -> Workload:
    return Workload(
        f"arithmetic {n}", "num(0).\n",
        f"num(?y) :- num(?x), ?y = ?x + 1, ?y < {n}.\n"
        "sum7(?x, ?y, ?s) :- num(?x), num(?y), ?x < ?y, ?s = ?x + ?y, ?s % 7 = 0.\n",
        f"num(Y) :- num(X), Y = X + 1, Y < {n}.\n"
        "sum7(X,Y,S) :- num(X), num(Y), X < Y, S = X + Y, S \\ 7 = 0.\n",
        "sum7", 3,
    )


def head_arithmetic(n: int = 3000) -> Workload:
    return Workload(
        f"head-arith {n}", "num(0).\n",
        f"num(?x + 1) :- num(?x), ?x < {n - 1}.\n",
        f"num(X+1) :- num(X), X < {n - 1}.\n",
        "num", 1,
    )


def aggregates(nodes: int = 2000, edges: int = 8000) -> Workload:
    graph = random_graph(nodes, edges, seed=4)
    text = "".join(f"node(n{i}).\n" for i in range(nodes)) + "".join(
        f"w(n{a},n{b},{(a * 7 + b) % 10}).\n" for a, b in graph)
    return Workload(
        f"aggregates {nodes}/{edges}", text,
        "deg(?x, ?n) :- node(?x), ?n = count : w(?x, _, _).\n"
        "weight(?x, ?s) :- node(?x), ?s = sum ?k : w(?x, _, ?k).\n"
        "heavy(?x, ?m) :- node(?x), ?m = max ?k : w(_, ?x, ?k).\n"
        "stat(?x, ?n, ?s, ?m) :- deg(?x, ?n), weight(?x, ?s), heavy(?x, ?m).\n",
        "deg(X,N) :- node(X), N = #count{Y,K : w(X,Y,K)}.\n"
        "weight(X,S) :- node(X), S = #sum{K,Y : w(X,Y,K)}.\n"
        "heavy(X,M) :- node(X), w(_,X,_), M = #max{K,Y : w(Y,X,K)}.\n"
        "stat(X,N,S,M) :- deg(X,N), weight(X,S), heavy(X,M).\n",
        "stat", 4,
    )


def ours(workload: Workload, provenance: bool = True) -> int:
    from semiotics import load
    from semiotics.logic.inference import evaluate

    interpretation = evaluate(load(workload.facts + workload.ours), provenance=provenance, use_prelude=False)
    return len(interpretation.facts(workload.counted))


def clingo_count(workload: Workload) -> int:
    import clingo

    control = clingo.Control(["--warn=none"])
    control.add("base", [], workload.facts + workload.clingo + f"#show {workload.counted}/{workload.arity}.\n")
    control.ground([("base", [])])
    count = 0

    def on_model(model: clingo.Model) -> None:
        nonlocal count
        count = len(model.symbols(shown=True))

    control.solve(on_model=on_model)
    return count


def timed(fn: Callable[..., int], *args: object, repeats: int) -> tuple[float, int]:
    times, result = [], 0
    for _ in range(repeats):
        t0 = time.perf_counter()
        result = fn(*args)
        times.append(time.perf_counter() - t0)
    return statistics.median(times), result


def interleaved(runs: dict[str, Callable[[], int]], repeats: int) -> dict[str, tuple[list[float], list[float], int]]:
    """Each function once per repeat, in turn, so that a change in the machine's
    load falls on all of them alike; the wall-clock and CPU times of each, and
    its last result."""
    out: dict[str, tuple[list[float], list[float], int]] = {name: ([], [], 0) for name in runs}
    for _ in range(repeats):
        for name, fn in runs.items():
            c0, t0 = time.process_time(), time.perf_counter()
            result = fn()
            wall, cpu = time.perf_counter() - t0, time.process_time() - c0
            out[name][0].append(wall)
            out[name][1].append(cpu)
            out[name] = (out[name][0], out[name][1], result)
    return out


def _ratio(found: dict[str, tuple[list[float], list[float], int]], name: str, kind: int) -> float:
    """The median of the per-repeat ratios of ``name``'s times to clingo's (kind 0: wall, 1: CPU)."""
    return statistics.median(a / b for a, b in zip(found[name][kind], found["clingo"][kind], strict=True))


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--only", nargs="*", help="workload names to run (prefixes), default all")
    args = parser.parse_args()
    try:
        import clingo  # noqa: F401

        have_clingo = True
    except ImportError:
        have_clingo = False
    workloads = [chain(200), chain(1000), random_tc(400, 400), random_tc(400, 800), random_tc(400, 1600),
                 same_generation(), negation(), arithmetic(), head_arithmetic(), aggregates()]
    if args.only:
        workloads = [w for w in workloads if any(w.name.startswith(o) for o in args.only)]
    ours(chain(3))  # build the parser outside the timings
    print("load average (1, 5, 15 min) at the start: {:.2f} {:.2f} {:.2f}".format(*os.getloadavg()))
    print(f"medians of {args.repeats} runs, end to end from text, the engines in turn in each repeat;")
    print("ratios: the medians of the per-repeat ratios ours / clingo, provenance on and off,")
    print("of wall-clock time and of CPU time (this process's, clingo's included)")
    print(f"{'workload':<22} {'answers':>9} {'ours+prov (s)':>14} {'ours no prov (s)':>17} "
          f"{'clingo (s)':>11} {'prov/clingo':>12} {'noprov/clingo':>14} {'cpu prov':>9} {'cpu noprov':>11}")
    for workload in workloads:
        runs: dict[str, Callable[[], int]] = {
            "prov": lambda w=workload: ours(w, True),
            "plain": lambda w=workload: ours(w, False),
        }
        if have_clingo:
            runs["clingo"] = lambda w=workload: clingo_count(w)
        found = interleaved(runs, args.repeats)
        count = found["prov"][2]
        assert found["plain"][2] == count, (found["plain"][2], count)
        t_prov, t_plain = statistics.median(found["prov"][0]), statistics.median(found["plain"][0])
        line = f"{workload.name:<22} {count:>9} {t_prov:>14.3f} {t_plain:>17.3f}"
        if have_clingo:
            assert found["clingo"][2] == count, (workload.name, found["clingo"][2], count)
            line += (f" {statistics.median(found['clingo'][0]):>11.3f} {_ratio(found, 'prov', 0):>12.2f}"
                     f" {_ratio(found, 'plain', 0):>14.2f} {_ratio(found, 'prov', 1):>9.2f}"
                     f" {_ratio(found, 'plain', 1):>11.2f}")
        else:
            line += f" {'(no clingo)':>11}"
        print(line, flush=True)
    print("load average (1, 5, 15 min) at the end: {:.2f} {:.2f} {:.2f}".format(*os.getloadavg()))

    if args.only:
        return
    from semiotics import load
    from semiotics.logic.inference import evaluate
    from semiotics.network.mapping import build_mapping

    paper = Path(__file__).resolve().parent.parent / "examples" / "paper.sign"
    model = load(paper)

    def mapping_and_generates() -> int:
        mapping = build_mapping(evaluate(model), "typeA", "typeB")
        return sum(1 for target in mapping.target_states() for _ in mapping.generates(target))

    t_map, total = timed(mapping_and_generates, repeats=args.repeats)
    print(f"mapping typeA -> typeB + full generates enumeration: {total} source states in {t_map:.3f} s (median)")


if __name__ == "__main__":
    main()
