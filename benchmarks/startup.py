"""Start-up time of the command line: ``python -m semiotics check FILE`` on a one-line file.

Prints the median wall time of N runs of the command (a fresh process each),
side by side with the same command preceded by the start-up work it used to do
(building the LALR parser from the grammar with lark's strict collision check,
importing networkx and numpy), and the parser alone in a fresh process:
loading the generated tables against building it.

    python benchmarks/startup.py [--repeats 15]
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

BEFORE = """
import sys
from lark import Lark
import networkx, numpy
from semiotics.grammar.parser import PARSER_OPTIONS, Separators, grammar_text
Lark(grammar_text(), strict=True, postlex=Separators(), **PARSER_OPTIONS)
from semiotics.cli import main
sys.exit(main(sys.argv[1:]))
"""


def wall(argv: list[str], repeats: int) -> float:
    """The median wall time of ``argv`` over ``repeats`` fresh processes.

    Bytecode caching is on (``PYTHONDONTWRITEBYTECODE`` removed), as for an
    installed package: otherwise every start recompiles every module.
    """
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        subprocess.run(argv, check=True, stdout=subprocess.DEVNULL, env=env)
        times.append(time.perf_counter() - start)
    return statistics.median(times)


# As a plain `pip install` has it: interegular (test extra, for lark's strict check) absent.
PLAIN = """
import sys
sys.modules["interegular"] = None  # import fails, as when it is not installed
from semiotics.cli import main
sys.exit(main(sys.argv[1:]))
"""

BUILD = """
import time
from lark import Lark
from semiotics.grammar.parser import PARSER_OPTIONS, Separators, grammar_text
start = time.perf_counter()
Lark(grammar_text(), strict=True, postlex=Separators(), **PARSER_OPTIONS)
print(time.perf_counter() - start)
"""

LOAD = """
import time
start = time.perf_counter()
from lark import Lark
from semiotics.grammar import tables
from semiotics.grammar.parser import Separators
Lark._load_from_dict(tables.DATA, tables.MEMO, postlex=Separators())
print(time.perf_counter() - start)
"""


def first_time(code: str, repeats: int) -> float:
    """The median of the seconds ``code`` prints, each in a fresh process (the cost at a start)."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    return statistics.median(
        float(subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True,
                             env=env).stdout) for _ in range(repeats))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=15)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        file = Path(tmp) / "one.sign"
        file.write_text("is_a(food, object).\n")
        wall([sys.executable, "-m", "semiotics", "check", str(file)], 2)  # warm the caches (pyc, disk)
        python = wall([sys.executable, "-c", "pass"], args.repeats)
        now = wall([sys.executable, "-m", "semiotics", "check", str(file)], args.repeats)
        plain = wall([sys.executable, "-c", PLAIN, "check", str(file)], args.repeats)
        before = wall([sys.executable, "-c", BEFORE, "check", str(file)], args.repeats)
    build, load = first_time(BUILD, max(args.repeats // 3, 3)), first_time(LOAD, max(args.repeats // 3, 3))
    print(f"python -m semiotics check (one-line file), median of {args.repeats} runs:")
    print(f"  now (tables loaded, lazy imports):                 {now:.3f} s")
    print(f"  now, without interegular (a plain pip install):    {plain:.3f} s")
    print(f"  with the old start-up work (strict build, nx, np): {before:.3f} s")
    print(f"  python -c pass, for scale:                         {python:.3f} s")
    print("the parser alone, first time in a fresh process, median:")
    print(f"  build it from sign.lark (strict check):            {build:.3f} s")
    print(f"  load it from grammar/tables.py (lark import incl): {load:.3f} s")


if __name__ == "__main__":
    main()
