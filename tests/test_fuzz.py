"""Fuzzing: mutated and random input accepted only with the project's own errors.

Text is driven through ``load``, ``evaluate``, the semantic network, the
``format`` round trip, observers and mappings; crafted ``.npz`` files through
``load_table`` and ``transfer``. Any exception that is not a
:class:`~semiotics.errors.SemioticsError` fails, and so does a formatted model
that does not load back equal.

A few seconds by default; ``SEMIOTICS_FUZZ_EXAMPLES=30000`` runs that many
inputs per test (``SEMIOTICS_FUZZ_SEED`` picks another sequence of them).
"""

import contextlib
import io
import json
import os
import tempfile
import time
import zipfile
from collections import Counter
from pathlib import Path

import numpy as np
from hypothesis import HealthCheck, given, seed, settings
from hypothesis import strategies as st

from semiotics import SemioticsError, load
from semiotics.learning.tables import load_table, save_table
from semiotics.learning.transfer import transfer
from semiotics.limits import Limits, use_limits
from semiotics.logic.inference import evaluate
from semiotics.model.formatting import format_model
from semiotics.network.graph import build_network
from semiotics.network.mapping import build_mapping
from semiotics.worlds.sensing import build_observer
from tests.conftest import PAPER, ROOT

EXAMPLES = int(os.environ.get("SEMIOTICS_FUZZ_EXAMPLES", "40"))
FUZZ = settings(max_examples=EXAMPLES, deadline=None, database=None, derandomize=False,
                suppress_health_check=list(HealthCheck))
SEED = int(os.environ.get("SEMIOTICS_FUZZ_SEED", "10"))
#: Small limits, so that a mutated file asking for much fails fast instead of running long.
LIMITS = Limits(max_facts=200_000, max_table_entries=2_000_000, max_grid_cells=100_000, max_memory=512 * 1024**2,
                max_rounds=1_000, max_seconds=20)
#: The most CPU seconds one input may take (CPU time of this process: what the input costs, whatever the
#: machine's load; wall-clock time under a shared machine's load and nice -n 19 says little).
SLOWEST = float(os.environ.get("SEMIOTICS_FUZZ_SLOWEST", "10"))
#: What each test saw: inputs tried, and how far each got.
SEEN: Counter[str] = Counter()

SEEDS = [
    PAPER.read_text(),
    (ROOT / "examples" / "beyond.sign").read_text(),
    'sign S1 { percept cell(0, 0) }\nsign a { percept S1 }\nworld w { size 3 x 3; food 1 }\n'
    'sign agent { name "@" } sign food { name "F" } sign obstacle { name "#" } sign empty { name "0" }\n',
    "edge(a, b). edge(b, c). path(?x, ?y) :- edge(?x, ?y).\npath(?x, ?z) :- edge(?x, ?y), path(?y, ?z).\n"
    "query path(a, ?z).\nq(?x) :- path(?x, ?y), not edge(?y, ?x), ?x != ?y.\n",
]

TOKENS = [
    "sign", "query", "include", "world", "learner", "experiment", "name", "percept", "meaning", "action",
    "cell", "position", "not", "move", "with", "from", "x", "S1", "S2", "S9", "typeA", "typeB", "xy", "food",
    "obstacle", "empty", "agent", "paper", "greedy", "soft", "fig4", "size", "border", "food_sign", "init",
    "uniform", "constant", "zeros", "steps", "runs", "episode", "seed", "sources", "aggregate", "mapping",
    "by_cell", "symmetry", "rotations", "dihedral", "unmatched", "broadcast", "counting", "policy", "softmax",
    "0", "1", "-1", "3", "15", "1000000", "-9223372036854775809", "9223372036854775807", "9" * 4400,
    "1e400", "-1e400", "1e308", "1e-400", "0.5", "2.0e10", "(", ")", "{", "}", ",", ".", ";", ":-", ":", "?x",
    "?y", "?", "=", "!=", "<", ">=", "-", '"@"', '"F"', '"\\q"', '"', "#", "\n", " ", "\t", "é", "\x00",
    'include "other.sign"', 'include "/etc/passwd"', 'include "../up.sign"', 'include "self.sign"',
    "cell(1000000, 0)", "size 100000 x 100000", "init uniform(0, 1e400)", "init constant(1e300)",
    "f(" * 40 + "1" + ")" * 40, "pair(?x, ?y) :- n(?x), n(?y).", "sign(?x)", "p(1e400).",
    'from "t.npz"', "centre_shows_contents.", "is_a(wall, obstacle).", "vocabulary(S2, food).",
]


NUMBERS = st.one_of(
    st.integers(-(2**70), 2**70).map(str), st.sampled_from(["9" * 4400, "-9223372036854775809", "1e400", "-1e400",
                                                          "1e308", "-0.0", "1e-400", "4.9e-324", "0", "15"]),
    st.floats(allow_nan=False, allow_infinity=False).map(repr),
)
NAMES = st.sampled_from(["S1", "S2", "S9", "typeA", "typeB", "xy", "food", "sign", "cell", "x", "agent", "new"])
VALUES = st.one_of(NUMBERS, NAMES, st.text(alphabet='ab"\\\n\t@é ', max_size=6).map(lambda t: '"' + t + '"'))


@st.composite
def hostile_statement(draw):
    """One statement in the language, with a hostile value where the grammar takes one."""
    n, v = draw(NUMBERS), draw(VALUES)
    depth = draw(st.sampled_from([1, 2, 30, 33, 2000]))
    return draw(st.sampled_from([
        f"p({v}, {draw(VALUES)}).", f"sign new {{ percept cell({n}, {draw(NUMBERS)}) }}",
        f"sign newact {{ action move({n}, {draw(NUMBERS)}) }}", f"world w2 {{ size {n} x {draw(NUMBERS)} }}",
        f"learner l2 {{ init uniform({n}, {draw(NUMBERS)}) }}", f"learner l3 {{ init constant({n}) }}",
        f"learner l4 {{ temperature {n}; epsilon {draw(NUMBERS)} }}", f"world w3 {{ food {n}; obstacles {v} }}",
        "learner l5 { init " + "f(" * depth + "1" + ")" * depth + " }", f"q(?x) :- p(?x), ?x < {v}.",
        f"experiment e2 {{ world paper; source typeA with greedy; target typeB with greedy; steps {n}; runs {v} }}",
        f"query p({v}, ?y).", f"sign T{draw(st.integers(0, 40))} {{ percept cell({n}, 0) }}",
        "sign wide { percept " + ", ".join(f"S{1 + i % 9}" for i in range(draw(st.integers(1, 40)))) + " }",
        f"is_a({draw(NAMES)}, {draw(NAMES)}).", f"vocabulary({draw(NAMES)}, {draw(NAMES)}).",
        _many_sensors(draw(st.integers(1, 40)), draw(st.integers(1, 3))),
    ]))


def _many_sensors(count: int, reach: int) -> str:
    """``count`` new sensors within ``reach`` cells, and an agent with all of them."""
    cells = [(dx, dy) for dx in range(-reach, reach + 1) for dy in range(-reach, reach + 1)]
    signs = "".join(f"sign U{i} {{ percept cell({cells[i % len(cells)][0]}, {i // len(cells)}) }}\n"
                    for i in range(count))
    return signs + "sign many { percept " + ", ".join(f"U{i}" for i in range(count)) + " }"


@st.composite
def mutated_text(draw):
    """A seed text with a few edits (deletions, duplications, insertions, swaps, hostile
    statements), or random text."""
    if draw(st.integers(0, 9)) == 0:
        return draw(st.text(max_size=300))
    text = draw(st.sampled_from(SEEDS))
    if draw(st.booleans()):
        return text + "\n" + "\n".join(draw(st.lists(hostile_statement(), min_size=1, max_size=3))) + "\n"
    for _ in range(draw(st.integers(1, 6))):
        n = len(text)
        a = draw(st.integers(0, n))
        b = draw(st.integers(a, min(n, a + draw(st.sampled_from([1, 5, 40, 400])))))
        kind = draw(st.integers(0, 3))
        if kind == 0:
            text = text[:a] + text[b:]
        elif kind == 1:
            text = text[:b] + text[a:b] + text[b:]
        elif kind == 2:
            text = text[:a] + draw(st.sampled_from(TOKENS)) + text[a:]
        else:
            text = text[:a] + draw(st.sampled_from(TOKENS)) + text[b:]
    return text


@contextlib.contextmanager
def fuzz_folder():
    """A working folder with files that includes may name."""
    with tempfile.TemporaryDirectory() as folder:
        here = Path(folder)
        (here / "other.sign").write_text('sign extra { name "E" }\nextra_fact(1).\n')
        (here / "self.sign").write_text('include "self.sign"\n')
        (here / "sub").mkdir()
        (here / "sub" / "up.sign").write_text("p(1).\n")
        before = os.getcwd()
        os.chdir(here)
        try:
            with use_limits(LIMITS):
                yield here
        finally:
            os.chdir(before)


def drive_text(text: str) -> str:
    """Every stage the text can reach; the name of the last stage reached."""
    try:
        model = load(text, name="fuzz.sign")
    except SemioticsError:
        return "refused by load"
    build_network(model)
    formatted = format_model(model)
    again = load(formatted, name="formatted.sign")
    assert again == model, f"format round trip changed the model:\n{formatted}"
    try:
        interpretation = evaluate(model)
    except SemioticsError:
        return "refused by evaluate"
    agents = [s.name for s in model.signs_of_kind("agent")][:4]
    for world in model.worlds[:2]:
        for agent in agents:
            with contextlib.suppress(SemioticsError):
                build_observer(interpretation, agent, world)
    for source in agents:
        for target in agents:
            for kind in ("by_name", "by_cell"):
                with contextlib.suppress(SemioticsError):
                    build_mapping(interpretation, source, target, mapping=kind, unmatched="broadcast")
    return "evaluated"


@seed(SEED)
@FUZZ
@given(mutated_text())
def _fuzz_text(text):
    with fuzz_folder():
        SEEN["text inputs"] += 1
        SEEN["text " + drive_text(text)] += 1
    _progress("text")


def _progress(kind: str) -> None:
    """Every 1000 inputs of a long run, the counts so far (a failure stops the run at once)."""
    if SEEN[f"{kind} inputs"] % 1000 == 0 and EXAMPLES > 1000:
        _report(kind, "so far")


def _report(kind: str, when: str = "done") -> None:
    """Print what was tried (shown with -s), and append it to $SEMIOTICS_FUZZ_REPORT when set."""
    line = f"fuzz {kind} ({when}): " + ", ".join(f"{k} {v}" for k, v in sorted(SEEN.items()) if k.startswith(kind))
    print(line)
    report = os.environ.get("SEMIOTICS_FUZZ_REPORT")
    if report:
        with open(report, "a", encoding="utf-8") as handle:
            handle.write(line + "\n")


def test_fuzzed_text_meets_only_our_errors():
    before = SEEN["text inputs"]
    _fuzz_text()
    # Hypothesis stops at the first failure; without one, every example ran.
    assert SEEN["text inputs"] - before >= EXAMPLES
    _report("text")


# ---- hostile text: what the second red-team pass found -------------------------------

OPERATORS = st.sampled_from([" + ", " - ", " * ", " / ", " % ", "-", " - -"])
CONTROL = st.sampled_from(["\x00", "\x01", "\x07", "\x1b", "\x7f", "\r", "\t", "\u2028", "\ufeff", "\\x00",
                           "\x85", "\u202e", "\ufffe", "\U0010ffff", "\x0c"])


@st.composite
def expression_chain(draw):
    """A rule whose expression is a long chain of operators or unary minus signs."""
    terms = draw(st.integers(1, 160))
    if draw(st.booleans()):
        ops = [draw(OPERATORS) for _ in range(min(terms, 8))]
        body = "?m" + "".join(ops[i % len(ops)] + draw(st.sampled_from(["?m", "2", "1.5", "(?m)"])) for i in range(terms))
    else:
        body = "-" * terms + "?m"
    return f"m(3).\nn(?n) :- m(?m), ?n = {body}.\nquery n(?x).\n"


@st.composite
def whitespace_run(draw):
    """A statement start followed by a long run of blanks, newlines or comments (and maybe nothing after)."""
    start = draw(st.sampled_from(["include", "p(", "p(1,", "p(1", "sign s {", "q(?x) :-", "world w {", '"',
                                  "p(1).", "#", "", "a" * 1000]))
    unit = draw(st.sampled_from([" ", "\t", "\n", " \n", "# c\n", "\r\n", "\f"]))
    end = draw(st.sampled_from(["", ".", ")", "\"x.sign\"", "}", "p(1)."]))
    return start + unit * draw(st.integers(1, 30_000 // len(unit))) + end


@st.composite
def control_characters(draw):
    """NUL and other control characters in strings, include names, names and comments."""
    c = draw(CONTROL)
    where = draw(st.sampled_from([
        'include "a{c}b.sign"\n', 'include "{c}"\n', 'include "other.sign{c}"\n', 'p("a{c}b").\n',
        'sign s {{ name "{c}" }}\n', "p(a{c}b).\n", "# {c}\np(1).\n", "p(1).{c}\n", 'query p("{c}").\n',
        'include "' + "x" * draw(st.sampled_from([255, 256, 4096, 5000])) + '.sign"\n',
        'include "' + "d/" * draw(st.integers(1, 3000)) + 'x.sign"\n',
    ]))
    return where.format(c=c) + draw(st.sampled_from(["", "p(1).\n", SEEDS[3]]))


@st.composite
def runaway_arithmetic(draw):
    """Recursive rules that square, overflow to infinity, make NaN or count without end."""
    start = draw(st.sampled_from(["2", "3", "-2", "1e308", "1.5", "9223372036854775807", "-9223372036854775808", "0"]))
    step = draw(st.sampled_from(["?x * ?x", "?x * 10", "?x * 10 - ?x * 10", "?x + 1", "?x - 1", "?x / 0",
                                 "?x * -?x", "?x + ?x", "?x * 1e10", "?x % 0", "-?x", "?x / 2"]))
    bound = draw(st.sampled_from(["", ", ?x < 1000", ", ?y != ?x"]))
    return f"n({start}).\nn(?y) :- n(?x){bound}, ?y = {step}.\nquery n(?v).\n"


@st.composite
def long_bodies(draw):
    """A rule (or an aggregate) of hundreds of body literals, around the limit max_body_literals."""
    count = draw(st.sampled_from([1, 99, 100, 101, 500, 2000]))
    atom = draw(st.sampled_from(["a(?x{i})", "a(?x)", "not b(?x{i})", "?x{i} = 1"]))
    literals = ", ".join(atom.format(i=i) for i in range(count))
    if draw(st.booleans()):
        return f"a(1).\nz(?n) :- a(?y), ?n = count : {{ {literals} }}.\n"
    return f"a(1).\nz(?x) :- a(?x), {literals}.\n"


@st.composite
def repeated_sensors(draw):
    """An agent whose percept repeats one sensor, or lists thousands of unknown ones."""
    count = draw(st.sampled_from([2, 100, 5000, 20000]))
    names = ["C"] * count if draw(st.booleans()) else [f"C{i}" for i in range(min(count, 3000))]
    return "sign C { percept cell(0, 1) }\nsign A { percept " + ", ".join(names) + " }\n"


HOSTILE_TEXT = st.one_of(expression_chain(), whitespace_run(), control_characters(), runaway_arithmetic(),
                         long_bodies(), repeated_sensors())


@seed(SEED)
@FUZZ
@given(HOSTILE_TEXT)
def _fuzz_hostile(text):
    with fuzz_folder():
        SEEN["hostile inputs"] += 1
        began, wall = time.process_time(), time.perf_counter()
        SEEN["hostile " + drive_text(text)] += 1
        took = time.process_time() - began
        SEEN["hostile slowest cpu ms"] = max(SEEN["hostile slowest cpu ms"], round(took * 1000))
        SEEN["hostile slowest wall ms"] = max(SEEN["hostile slowest wall ms"], round((time.perf_counter() - wall) * 1000))
        assert took < SLOWEST, f"{took:.1f} CPU s for one input (more than {SLOWEST} s): {text[:200]!r}"
    _progress("hostile")


def test_hostile_text_meets_only_our_errors_in_time():
    before = SEEN["hostile inputs"]
    _fuzz_hostile()
    assert SEEN["hostile inputs"] - before >= EXAMPLES
    _report("hostile")


# ---- tables ----------------------------------------------------------------------------

_MODEL = load(PAPER)
_INTERPRETATION = evaluate(_MODEL)
_SOURCE = build_observer(_INTERPRETATION, "typeA", _MODEL.world("paper"))
_MAPPING = build_mapping(_INTERPRETATION, "typeA", "typeB")
_SHAPE = (*_SOURCE.shape, len(_SOURCE.actions))
_META = {"format": "semiotics-table-1", "agent": "typeA", "sensors": list(_SOURCE.sensors),
         "alphabets": [list(a) for _, a in _SOURCE.axes], "actions": list(_SOURCE.actions.names)}


def _valid_bytes(runs: int | None, compressed: bool) -> bytes:
    shape = _SHAPE if runs is None else (runs, *_SHAPE)
    rng = np.random.default_rng(runs or 0)
    if not compressed:  # stored members: a flipped byte often leaves a readable archive
        buffer = io.BytesIO()
        np.savez(buffer, q=rng.random(shape), counts=rng.integers(0, 5, shape), meta=np.array(json.dumps(_META)))
        return buffer.getvalue()
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "t.npz"
        save_table(path, rng.random(shape), rng.integers(0, 5, shape), agent="typeA", sensors=_SOURCE.sensors,
                   alphabets=tuple(a for _, a in _SOURCE.axes), actions=_SOURCE.actions.names)
        return path.read_bytes()


_VALID = {(runs, compressed): _valid_bytes(runs, compressed) for runs in (None, 2) for compressed in (True, False)}

json_values = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats(allow_nan=False) | st.text(max_size=8),
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=8), inner, max_size=4),
    max_leaves=20,
)
dtypes = st.sampled_from(["<f8", "<f4", "<i8", "<i4", "|b1", "<c16", "<U3", "|u1"])
shapes = st.sampled_from([_SHAPE, (1, *_SHAPE), (2, *_SHAPE), (0, *_SHAPE), _SHAPE[:-1], (3,), (), (2, 3, 5),
                          (*_SHAPE[:-1], 4)])
fills = st.sampled_from([0.0, 1.0, -3.5, 1e300, -1e308, 1e308, float("inf"), float("nan"), 2**62])


@st.composite
def crafted_table(draw):
    """The bytes of a ``.npz`` file: a valid table with bytes changed, or arrays and meta of any kind."""
    if draw(st.booleans()):
        data = bytearray(_VALID[draw(st.sampled_from(list(_VALID)))])
        for _ in range(draw(st.integers(1, 5))):
            at = draw(st.integers(0, len(data) - 1))
            kind = draw(st.integers(0, 2))
            if kind == 0:
                data[at] ^= draw(st.integers(1, 255))
            elif kind == 1:
                del data[at:]
                if not data:
                    break
            else:
                data[at:at] = draw(st.binary(min_size=1, max_size=16))
        return bytes(data)
    members: dict[str, bytes] = {}
    plausible = draw(st.booleans())  # right dtypes and shapes: only the values vary
    runs = draw(st.sampled_from([None, 1, 2]))
    for name in ("q", "counts"):
        if draw(st.integers(0, 9)) == 0:
            continue
        if plausible:
            dtype = "<f8" if name == "q" else "<i8"
            shape = _SHAPE if runs is None else (runs, *_SHAPE)
        else:
            dtype, shape = draw(dtypes), draw(shapes)
        fill = draw(fills)
        with np.errstate(all="ignore"):
            array = np.full(shape, fill).astype(dtype) if not dtype.startswith("<U") else np.full(shape, "ab")
        buffer = io.BytesIO()
        np.lib.format.write_array(buffer, array, allow_pickle=False)
        members[f"{name}.npy"] = buffer.getvalue()
    meta = dict(_META)
    choice = draw(st.sampled_from([0, 0, 0, 1, 2, 3, 4]))
    if choice == 1:
        meta.pop(draw(st.sampled_from(sorted(meta))))
    elif choice == 2:
        meta[draw(st.sampled_from(sorted(meta)))] = draw(json_values)
    elif choice == 3:
        meta = draw(json_values)  # type: ignore[assignment]
    text = json.dumps(meta) if choice != 4 else "[" * draw(st.integers(1, 50_000))
    buffer = io.BytesIO()
    np.lib.format.write_array(buffer, np.array(text), allow_pickle=False)
    members[draw(st.sampled_from(["meta.npy", "meta.npy", "meta.npy", "other.npy"]))] = buffer.getvalue()
    out = io.BytesIO()
    with zipfile.ZipFile(out, "w", draw(st.sampled_from([zipfile.ZIP_STORED, zipfile.ZIP_DEFLATED]))) as archive:
        for name, data in members.items():
            archive.writestr(name, data)
    return out.getvalue()


@seed(SEED)
@FUZZ
@given(crafted_table())
def _fuzz_tables(data):
    SEEN["table inputs"] += 1
    _progress("table")
    with tempfile.TemporaryDirectory() as folder, use_limits(LIMITS):
        path = Path(folder) / "t.npz"
        path.write_bytes(data)
        try:
            table = load_table(path, _SOURCE)
        except SemioticsError:
            SEEN["table refused"] += 1
            return
        qs = table.q if table.runs is not None else table.q[None]
        cs = table.counts if table.runs is not None else table.counts[None]
        for q, counts in zip(qs, cs, strict=True):
            for method in ("average", "weighted"):
                result = transfer(q, counts, _MAPPING, method)
                assert np.isfinite(result).all(), "a table that loads must transfer to finite values"
        SEEN["table transferred"] += 1


def test_crafted_tables_meet_only_our_errors():
    before = SEEN["table inputs"]
    _fuzz_tables()
    assert SEEN["table inputs"] - before >= EXAMPLES
    _report("table")
