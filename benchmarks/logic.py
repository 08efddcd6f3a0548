"""Speed of the inference engine against clingo, side by side in one run.

Transitive closure of a chain of N nodes (N*(N-1)/2 answers), end to end from
text: parse the program, evaluate it, count the answers. Our engine runs with
provenance on (every derived fact keeps its first derivation). clingo is a
benchmark-only dependency (``pip install clingo``); without it its column is
skipped. Also times ``Model.mapping`` plus the full ``generates`` enumeration
for typeA -> typeB on examples/paper.sign.

    python benchmarks/logic.py [--sizes 200 1000] [--repeats 3]
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

RULES = "path(?x, ?y) :- edge(?x, ?y).\npath(?x, ?z) :- edge(?x, ?y), path(?y, ?z).\n"


def chain_text(n: int) -> str:
    return "".join(f"edge(n{i}, n{i + 1}).\n" for i in range(n - 1)) + RULES


def ours(text: str, provenance: bool = True) -> int:
    from semiotics import load
    from semiotics.logic.inference import evaluate

    interpretation = evaluate(load(text), provenance=provenance, use_prelude=False)
    return len(interpretation.facts("path"))


def clingo_count(n: int) -> int:
    import clingo

    program = "".join(f"edge(n{i},n{i + 1}).\n" for i in range(n - 1))
    program += "path(X,Y) :- edge(X,Y).\npath(X,Z) :- edge(X,Y), path(Y,Z).\n#show path/2.\n"
    control = clingo.Control(["--warn=none"])
    control.add("base", [], program)
    control.ground([("base", [])])
    count = 0

    def on_model(model: clingo.Model) -> None:
        nonlocal count
        count = len(model.symbols(shown=True))

    control.solve(on_model=on_model)
    return count


def timed(fn, *args, repeats: int) -> tuple[float, object]:
    times, result = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        result = fn(*args)
        times.append(time.perf_counter() - t0)
    return statistics.median(times), result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[200, 1000])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    try:
        import clingo  # noqa: F401

        have_clingo = True
    except ImportError:
        have_clingo = False
    ours("edge(a, b). " + RULES)  # build the parser outside the timings
    print(f"{'N':>6} {'answers':>9} {'ours+prov (s)':>14} {'ours no prov (s)':>17} {'clingo (s)':>11} {'ours/clingo':>12}")
    for n in args.sizes:
        text = chain_text(n)
        t_prov, count = timed(ours, text, True, repeats=args.repeats)
        t_plain, _ = timed(ours, text, False, repeats=args.repeats)
        expected = n * (n - 1) // 2
        assert count == expected, (count, expected)
        if have_clingo:
            t_clingo, c = timed(clingo_count, n, repeats=args.repeats)
            assert c == expected, (c, expected)
            print(f"{n:>6} {count:>9} {t_prov:>14.3f} {t_plain:>17.3f} {t_clingo:>11.3f} {t_prov / t_clingo:>12.2f}")
        else:
            print(f"{n:>6} {count:>9} {t_prov:>14.3f} {t_plain:>17.3f} {'(no clingo)':>11}")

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
