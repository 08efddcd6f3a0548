"""``semiotics query --json`` against clingo's command line, end to end, side by side.

Each command runs in a fresh process and writes its whole answer to a file:
``semiotics query FILE "path(?x, ?y)" --json`` against ``clingo FILE
--outf=2`` (clingo's JSON) and clingo's plain text output (the clingo
package's command line, ``python -m clingo``; clingo is a benchmark-only
dependency: ``pip install clingo``), on the transitive closure of a chain of
N nodes (N*(N-1)/2 answers). Prints the median wall time of each.

    python benchmarks/query_cli.py [--size 1000] [--repeats 3]
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def ours_text(n: int) -> str:
    return "".join(f"edge(n{i}, n{i + 1}).\n" for i in range(n - 1)) + (
        "path(?x, ?y) :- edge(?x, ?y).\npath(?x, ?z) :- edge(?x, ?y), path(?y, ?z).\n")


def clingo_text(n: int) -> str:
    return "".join(f"edge(n{i},n{i + 1}).\n" for i in range(n - 1)) + (
        "path(X,Y) :- edge(X,Y).\npath(X,Z) :- edge(X,Y), path(Y,Z).\n#show path/2.\n")


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--size", type=int, default=1000)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    n = args.size
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}  # as an installed package
    with tempfile.TemporaryDirectory() as tmp:
        ours, theirs, sink_path = Path(tmp) / "chain.sign", Path(tmp) / "chain.lp", Path(tmp) / "out"
        ours.write_text(ours_text(n))
        theirs.write_text(clingo_text(n))
        runs = {"semiotics query --json": [sys.executable, "-m", "semiotics", "query", str(ours), "path(?x, ?y)",
                                           "--json"]}
        if importlib.util.find_spec("clingo") is not None:
            runs["clingo --outf=2 (JSON)"] = [sys.executable, "-m", "clingo", str(theirs), "--outf=2"]
            runs["clingo (text)"] = [sys.executable, "-m", "clingo", str(theirs)]
        times: dict[str, list[float]] = {name: [] for name in runs}
        for _ in range(args.repeats):  # interleaved, so a change of load hits every command alike
            for name, argv in runs.items():
                with open(sink_path, "wb") as sink:
                    start = time.perf_counter()
                    subprocess.run(argv, stdout=sink, env=env, check=name.startswith("semiotics"))
                    times[name].append(time.perf_counter() - start)
                if name.startswith("semiotics"):
                    answers = len(json.loads(sink_path.read_text())[0]["answers"])
                    assert answers == n * (n - 1) // 2, answers
    print(f"chain of {n} ({n * (n - 1) // 2} answers), median of {args.repeats} fresh processes each:")
    medians = {name: statistics.median(t) for name, t in times.items()}
    base = medians.get("clingo --outf=2 (JSON)")
    for name, t in medians.items():
        ratio = f"  ({t / base:.2f}x clingo JSON)" if base else "  (clingo not installed)"
        print(f"  {name:<24} {t:7.3f} s{ratio}")


if __name__ == "__main__":
    main()
