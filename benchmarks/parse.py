"""Speed of ``semiotics.load`` on a generated 10,000-line file.

Prints lines/s for load (parse + includes + validation + facts) and for the
parse alone, as the median of several repeats measured in one run.

    python benchmarks/parse.py [--lines 10000] [--repeats 5]
"""

from __future__ import annotations

import argparse
import statistics
import time


def generate(lines: int) -> str:
    """A file of signs, facts and rules, one statement per line.

    10% sensor signs, 5% agent signs (five sensors each), 8.5% rules with
    negation and a comparison, the rest binary and ternary facts.
    """
    out = ['sign agent { name "@" }', 'sign food { name "F" }', 'sign obstacle { name "#" }']
    n_sensors = max(lines // 10, 1)
    for i in range(n_sensors):
        out.append(f"sign S{i} {{ percept cell({i % 7 - 3}, {i // 7 % 7 - 3}) }}")
    for i in range(max(lines // 20, 1)):
        sensors = ", ".join(f"S{(i + k) % n_sensors}" for k in range(5))
        out.append(f"sign agent{i} {{ percept {sensors} }}")
    r = 0
    while len(out) < lines:
        k = len(out)
        if k % 10 == 0:
            out.append(f"reach{r}(?x, ?z) :- edge(?x, ?y), reach{r}(?y, ?z), not blocked(?y), ?x != ?z.")
            r += 1
        elif k % 2:
            out.append(f"edge(n{k}, n{k + 1}).")
        else:
            out.append(f'weight(n{k}, {k % 13}, "w{k}").')
    return "\n".join(out[:lines]) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--lines", type=int, default=10_000)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()

    from grammar import parse
    from semiotics import load

    text = generate(args.lines)
    n = text.count("\n")
    load("p(a).")  # build the parser once, outside the timings
    parse_times, load_times = [], []
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        parse(text, "bench.sign")
        t1 = time.perf_counter()
        model = load(text, name="bench.sign")
        t2 = time.perf_counter()
        parse_times.append(t1 - t0)
        load_times.append(t2 - t1)
    p, q = statistics.median(parse_times), statistics.median(load_times)
    print(f"lines: {n}  statements: {len(model.signs) + len(model.clauses)}  facts: {len(model.facts)}")
    print(f"parse: median {p:.3f} s  ({n / p:,.0f} lines/s)")
    print(f"load:  median {q:.3f} s  ({n / q:,.0f} lines/s)   aim: {n:,} lines in under 1 s")


if __name__ == "__main__":
    main()
