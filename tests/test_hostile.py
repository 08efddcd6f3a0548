"""The red-team cases of the second hostile-input pass, each run as a command in a
subprocess with a time bound the test enforces: the exit status, and one
positioned error line (``FILE:LINE:COL: error: ...``), never a traceback.

Also: read-only output folders, written by a user who is not root (the
tests run as root here, so a forked child drops to ``nobody`` first).
"""

import contextlib
import io
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

from tests.conftest import PAPER, ROOT

#: Seconds one case may take (startup included); the cases end in about one on an idle machine.
BOUND = float(os.environ.get("SEMIOTICS_HOSTILE_BOUND", "30"))
OBJECTS = 'sign agent { name "@" }\nsign food { name "F" }\nsign obstacle { name "#" }\nsign empty { name "0" }\n'


def semiotics(*argv, cwd=None, bound=BOUND, env=None):
    """Run ``semiotics ARGV`` in a child; (exit status, stdout, stderr, seconds)."""
    began = time.monotonic()
    done = subprocess.run([sys.executable, "-m", "semiotics", *map(str, argv)], capture_output=True, text=True,
                          timeout=bound, cwd=cwd or ROOT, env={**os.environ, **(env or {})})
    return done.returncode, done.stdout, done.stderr, time.monotonic() - began


def first_error(err: str, path) -> str:
    """The first line of ``err``, checked to be a positioned error into ``path`` (no traceback anywhere)."""
    assert "Traceback" not in err and "RecursionError" not in err, err[-2000:]
    line = err.splitlines()[0]
    assert re.match(rf"^{re.escape(str(path))}:\d+:\d+: error: ", line), line
    return line


def write(path: Path, text: str) -> Path:
    path.write_text(text, encoding="utf-8")
    return path


# ---- item 4: runaway arithmetic -------------------------------------------------------

@pytest.mark.parametrize("program, where, message", [
    ("n(2).\nn(?y) :- n(?x), ?y = ?x * ?x.\n", ":2:17:",
     "arithmetic out of range in '?y = ?x * ?x': the integer 18446744073709551616 does not fit in 64 bits"),
    ("p(1e308).\np(?y) :- p(?x), ?y = ?x * 10 - ?x * 10.\n", ":2:17:", "the number is nan"),
    ("p(1e308).\np(?y) :- p(?x), ?y = ?x * 10.\n", ":2:17:", "the number is inf"),
    ("n(0).\nn(?y) :- n(?x), ?y = ?x + 1.\n", ":2:1:",
     "the recursion did not end after max_rounds=100000 rounds, the rule n(?y) :- n(?x), ?y = ?x + 1."),
])
@pytest.mark.parametrize("command", ["check", "query"])
def test_runaway_arithmetic_is_an_error_at_the_rule(tmp_path, program, where, message, command):
    path = write(tmp_path / "loop.sign", program)
    extra = ["n(?v)"] if command == "query" else []
    code, _, err, _ = semiotics(command, path, *extra)
    line = first_error(err, path)
    assert code == 1 and where in line and message in line


def test_the_time_budget_stops_a_long_evaluation_at_the_rule(tmp_path):
    facts = " ".join(f"a({i})." for i in range(2000))
    path = write(tmp_path / "cross.sign", facts + "\np(?x, ?y, ?z) :- a(?x), a(?y), a(?z).\n")
    code, _, err, took = semiotics("check", path, "--max-seconds", "1", "--max-facts", "10000000000")
    line = first_error(err, path)
    assert code == 1 and ":2:1: error: evaluation took more than max_seconds=1 s, in the rule p(" in line
    assert took < 15


# ---- item 5: long expressions -----------------------------------------------------------

@pytest.mark.parametrize("expression", [" + ".join(["?m"] * 500), "-" * 600 + "?m", " * ".join(["-?m"] * 300)])
def test_long_expressions_are_refused_at_a_stated_depth(tmp_path, expression):
    path = write(tmp_path / "long.sign", f"m(1).\nn(?n) :- m(?m), ?n = {expression}.\n")
    code, _, err, _ = semiotics("check", path)
    line = first_error(err, path)
    assert code == 1 and "arithmetic nested more than 100 operators deep" in line
    assert "SEMIOTICS_MAX_EXPRESSION_DEPTH" in err


def test_an_expression_at_the_depth_limit_is_evaluated(tmp_path):
    path = write(tmp_path / "deep.sign", "m(1).\nn(?n) :- m(?m), ?n = " + " + ".join(["?m"] * 101) + ".\n")
    code, out, err, _ = semiotics("query", path, "n(?v)", "--explain")
    assert code == 0 and "n(101)" in out, err


# ---- item 6: include names ---------------------------------------------------------------

@pytest.mark.parametrize("name, message", [
    ("a\x00b.sign", "an include name may not hold the control character '\\x00'"),
    ("a\x1bb.sign", "an include name may not hold the control character '\\x1b'"),
    ("a" * 5000 + ".sign", "the name is longer than 4095 bytes"),
    ("a" * 300 + ".sign", "a part of the name is longer than 255 bytes"),
])
@pytest.mark.parametrize("command", ["check", "query"])
def test_impossible_include_names_are_positioned_errors(tmp_path, name, message, command):
    path = write(tmp_path / "inc.sign", f'p(1).\ninclude "{name}"\n')
    code, _, err, _ = semiotics(command, path, *(["p(?x)"] if command == "query" else []))
    line = first_error(err, path)
    assert code == 1 and ":2:1: error: cannot include" in line and message in line


def test_load_gives_the_position_of_a_too_long_include_name(tmp_path):
    from semiotics import load
    from semiotics.errors import SignReferenceError

    path = write(tmp_path / "inc.sign", 'include "' + "a" * 5000 + '.sign"\n')
    with pytest.raises(SignReferenceError) as info:
        load(path)
    assert str(info.value.position) == f"{path}:1:1" and info.value.code == "bad-include-name"


# ---- item 7: the meaning's states ---------------------------------------------------------

def test_check_and_meaning_refuse_a_meaning_at_the_same_limit_at_the_agent(tmp_path):
    sensors = "".join(f"sign T{i} {{ percept cell({i % 7 - 3}, {i // 7 - 3}) }}\n" for i in range(40))
    path = write(tmp_path / "wide.sign", OBJECTS + sensors + "sign big { percept " +
                 ", ".join(f"T{i}" for i in range(40)) + " }\n")
    lines = []
    for argv in (["check", path], ["meaning", path, "--agent", "big"]):
        code, _, err, _ = semiotics(*argv)
        lines.append(first_error(err, path))
        assert code == 1
    assert lines[0] == lines[1] and f"{path}:45:1: error: the meaning of 'big' would range over" in lines[0]
    assert "above the limit max_meaning_states" in lines[0]


# ---- item 8: lexing in linear time --------------------------------------------------------

@pytest.mark.parametrize("text", ["include" + " " * 100_000, "p(" + " " * 1_000_000, 'p("' + "x" * 2_000_000,
                                  "# c\n" * 250_000 + "p(", "a" * 2_000_000])
def test_long_runs_of_blanks_and_long_tokens_lex_in_time(tmp_path, text):
    path = write(tmp_path / "ws.sign", text)
    code, _, err, took = semiotics("check", path, bound=20)
    first_error(err, path)
    assert code == 1 and took < 20


# ---- item 10: the prelude's joins --------------------------------------------------------

def test_twenty_thousand_actions_are_refused_before_evaluating(tmp_path):
    actions = "".join(f"sign a{i} {{ action move({i % 200}, {i // 200}) }}\n" for i in range(20_000))
    path = write(tmp_path / "actions.sign", OBJECTS + actions)
    code, _, err, _ = semiotics("check", path)
    line = first_error(err, path)
    assert code == 1 and ":5:1: error: 20000 action signs, above the limit max_actions = 1000" in line


def test_three_thousand_agents_are_refused_before_evaluating(tmp_path):
    agents = "".join(f"sign g{i} {{ percept S1 }}\n" for i in range(3000))
    path = write(tmp_path / "agents.sign", OBJECTS + "sign S1 { percept cell(0, -1) }\n" + agents)
    code, _, err, _ = semiotics("check", path)
    line = first_error(err, path)
    assert code == 1 and ":6:1: error: 3000 agent signs, above the limit max_agents = 500" in line
    assert "prelude.sign" not in err and "recursive" not in err


def test_a_join_too_large_for_the_budget_names_the_users_sign(tmp_path):
    agents = "".join(f"sign g{i} {{ percept S1 }}\n" for i in range(400))
    path = write(tmp_path / "agents.sign", OBJECTS + "sign S1 { percept cell(0, -1) }\n" + agents)
    code, _, err, _ = semiotics("check", path, "--max-facts", "100000")
    line = first_error(err, path)
    assert code == 1 and ":5:1: error: the framework's rules would derive about" in line
    assert "corresponds (agents sharing a sensor) alone derives 160000" in line and "'S1'" in line


def test_a_budget_error_in_a_framework_rule_points_at_the_users_facts(tmp_path):
    chain = "".join(f"is_a(k{i}, k{i + 1}).\n" for i in range(1000))
    path = write(tmp_path / "kinds.sign", OBJECTS + chain)
    code, _, err, _ = semiotics("check", path, "--max-facts", "20000")
    line = first_error(err, path)
    assert code == 1 and ":5:1: error: fact budget exceeded" in line
    assert "the framework's rule kind_of(" in line and "'is_a' facts" in line and "recursive rule" not in err


# ---- read-only output folders, as a user who is not root ---------------------------------

def _as_nobody(argv, cwd):
    """Run ``semiotics ARGV`` as uid/gid 65534 in a forked child that drops root
    first; (status, stderr). The child runs the command line in-process (the
    interpreter lives under /root, which nobody may not enter), so the parent
    runs ``argv`` once beforehand, writably, to import every module it needs."""
    from semiotics.cli import main

    with tempfile.TemporaryDirectory() as warm:
        warm_argv = [str(a) for a in argv]
        if "--out" in warm_argv:
            warm_argv[warm_argv.index("--out") + 1] = warm
        if "-o" in warm_argv:
            warm_argv[warm_argv.index("-o") + 1] = os.path.join(warm, "out.json")
        before = os.getcwd()
        os.chdir(cwd)
        try:
            with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
                main(warm_argv)
        finally:
            os.chdir(before)
    read, write_end = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: drop privileges, run the command with stderr to the pipe
        code = 127
        try:
            os.close(read)
            os.setgroups([])
            os.setgid(65534)
            os.setuid(65534)
            os.dup2(write_end, 2)
            os.dup2(os.open(os.devnull, os.O_WRONLY), 1)
            os.chdir(cwd)
            sys.stderr = open(2, "w", closefd=False)  # (pytest captures the usual one)
            code = main([str(a) for a in argv])
            sys.stderr.flush()
        except BaseException as err:  # pragma: no cover - shown by the test's failure
            os.write(write_end, f"child failed: {err!r}".encode())
        finally:
            os._exit(code)
    os.close(write_end)
    deadline = time.monotonic() + BOUND
    with os.fdopen(read, "rb") as handle:
        data = handle.read()
    while True:
        done, status = os.waitpid(pid, os.WNOHANG)
        if done:
            break
        if time.monotonic() > deadline:
            os.kill(pid, 9)
            os.waitpid(pid, 0)
            pytest.fail("the command as nobody did not end in time")
        time.sleep(0.05)
    return os.waitstatus_to_exitcode(status), data.decode("utf-8", "replace")


needs_root = pytest.mark.skipif(not hasattr(os, "geteuid") or os.geteuid() != 0,
                                reason="dropping to another user needs root (as a non-root user, run the tests "
                                       "in a read-only folder by hand)")


@pytest.fixture
def shared():
    """A folder every user may enter and read (pytest's own is private to root),
    holding a copy of the paper's file."""
    folder = Path(tempfile.mkdtemp(prefix="semiotics-shared-"))
    try:
        folder.chmod(0o755)
        for parent in folder.parents:
            if parent.stat().st_mode & 0o001 == 0:  # pragma: no cover - a private temporary folder
                pytest.skip("the temporary folder is not reachable by other users")
        paper = folder / "paper.sign"
        paper.write_text(PAPER.read_text())
        paper.chmod(0o644)
        yield folder
    finally:
        for path in (folder, *folder.rglob("*")):
            if path.is_dir() and not path.is_symlink():
                path.chmod(0o755)
        shutil.rmtree(folder)


@needs_root
@pytest.mark.parametrize("layout", ["folder read-only", "experiment folder read-only"])
def test_a_read_only_output_folder_is_a_one_line_error_for_a_user(shared, layout):
    out = shared / "results"
    out.mkdir()
    if layout == "experiment folder read-only":
        (out / "fig4").mkdir()
        (out / "fig4").chmod(0o555)
    out.chmod(0o555)
    code, err = _as_nobody(["run", "paper.sign", "--experiment", "fig4", "--runs", "1", "--steps", "200", "--episode", "100",
                            "--out", "results", "-q"], shared)
    assert code == 1, err
    lines = [line for line in err.splitlines() if line.strip()]
    assert "Traceback" not in err and len(lines) == 1 and lines[0].startswith("error: "), err
    assert "results" in lines[0]
    assert not list((out / "fig4").glob("*")) if (out / "fig4").exists() else True


@needs_root
def test_a_read_only_output_file_is_not_replaced_for_a_user(shared):
    target = shared / "graph.json"
    target.write_text("mine\n")
    target.chmod(0o444)
    shared.chmod(0o555)  # nobody may not create the temporary file beside it either
    code, err = _as_nobody(["graph", "paper.sign", "-o", "graph.json", "--force"], shared)
    lines = [line for line in err.splitlines() if line.strip()]
    assert code == 1 and len(lines) == 1 and lines[0].startswith("error: ") and "Traceback" not in err, err
    assert target.read_text() == "mine\n"


# ---- third pass (a red-team review of main) ----------------------------------------------

@pytest.mark.parametrize("body", [
    "a(?w), b(?x), c(?y), d(?v), ?w + ?x + ?y + ?v < 0",  # the last atom's rows all fail the test
    "a(?w), b(?x), c(?y), ?s = ?w + ?x + ?y, ?s < 0, d(?v)",  # an assignment fails before the last atom
])
def test_the_time_budget_binds_in_a_join_that_derives_nothing(tmp_path, body):
    facts = "\n".join(f"{r}({i})." for r in "abcd" for i in range(150))
    path = write(tmp_path / "cross.sign", facts + f"\nz(?w) :- {body}.\n")
    code, _, err, took = semiotics("check", path, "--max-seconds", "1")
    line = first_error(err, path)
    assert code == 1 and ":601:1: error: evaluation took more than max_seconds=1 s" in line
    # Startup (about half a second on an idle machine) + the budget + one look at the clock.
    assert took < 1 + 3 * _startup(), (took, _startup())


_STARTUP: list[float] = []


def _startup() -> float:
    """Seconds ``semiotics check`` takes on a trivial file here and now (the machine may be loaded)."""
    if not _STARTUP:
        with tempfile.TemporaryDirectory() as folder:
            path = write(Path(folder) / "one.sign", "a(1).\n")
            _STARTUP.append(max(semiotics("check", path)[3], 0.3))
    return _STARTUP[0]


@pytest.mark.parametrize("rule", [
    "z(?x0) :- " + ", ".join(f"a(?x{i})" for i in range(600)) + ".",
    "z(?n) :- a(?y), ?n = count : { " + ", ".join(f"a(?x{i})" for i in range(600)) + " }.",
])
def test_a_rule_with_hundreds_of_literals_is_refused_at_the_limit(tmp_path, rule):
    path = write(tmp_path / "long.sign", f"a(1).\n{rule}\n")
    code, _, err, _ = semiotics("check", path)
    line = first_error(err, path)
    assert code == 1 and "literals in its body, above the limit max_body_literals = 100" in line
    assert "SEMIOTICS_MAX_BODY_LITERALS=N" in err


def test_a_rule_at_the_body_limit_is_evaluated(tmp_path):
    rule = "z(?x0) :- " + ", ".join(f"a(?x{i})" for i in range(100)) + "."
    path = write(tmp_path / "long.sign", f"a(1).\n{rule}\nquery z(?v).\n")
    code, out, err, _ = semiotics("query", path, "z(?v)")
    assert code == 0 and "1" in out, err


def _numeric_options():
    """(command, the arguments it requires, one numeric option) for every numeric option of every command."""
    import argparse

    from semiotics.cli.main import COMMANDS, _command_parser, build_parser
    from semiotics.cli.options import path_text

    parser = build_parser()
    for command in COMMANDS:
        sub = _command_parser(parser, command.name)
        required: list[str] = []
        for action in sub._actions:
            if not action.option_strings and action.nargs != "?":
                required.append(action.choices[0] if action.choices else "x")
            elif action.required:
                value = "collect:2" if action.dest == "task" else next(iter(action.choices)) if action.choices else "x"
                required += [action.option_strings[-1], value]
        for action in sub._actions:
            if action.option_strings and action.type not in (None, path_text) and action.dest != "task" \
                    and not isinstance(action, argparse._VersionAction):
                yield command.name, required, action


NUMERIC = list(_numeric_options())


def test_the_sweep_of_numeric_options_finds_the_options():
    names = {(c, a.option_strings[-1]) for c, _, a in NUMERIC}
    for expected in [("run", "--runs"), ("run", "--replicate"), ("sweep", "--runs"), ("compare", "--resamples"),
                     ("compare", "--equivalence"), ("experience", "--min-precision"), ("render", "--fps"),
                     ("check", "--max-seconds"), ("generates", "--limit")]:
        assert expected in names
    assert len(NUMERIC) > 40


@pytest.mark.parametrize("command, required, action", NUMERIC, ids=[f"{c} {a.option_strings[-1]}" for c, _, a in NUMERIC])
def test_every_bad_numeric_flag_value_is_bad_usage(command, required, action, capsys):
    from semiotics.cli import options
    from semiotics.cli.main import main

    flag = action.option_strings[-1]
    assert action.type.__module__.startswith("semiotics.cli."), f"{command} {flag}: type {action.type}"
    zero_is_valid = action.type is options.natural_int
    is_float = action.type in (options.positive_float, options.unit_interval)
    bad = ["-1", "abc", "1e999", "nan", "inf", "", *([] if zero_is_valid else ["0"])]
    for value in bad + ([] if is_float else ["1" + "0" * 30, "1.5"]):
        with pytest.raises(SystemExit) as stop:
            main([command, *required, f"{flag}={value}"])
        err = capsys.readouterr().err
        assert stop.value.code == 2, (command, flag, value, err)
        assert f"semiotics {command}: error: argument {flag}" in err.replace(f"{action.option_strings[0]}/", ""), err


def _output_options():
    from semiotics.cli.options import path_text

    seen = set()
    for command, required, action in _all_options():
        if action.type is path_text and command not in seen:
            seen.add(command)
            yield command, required, action.option_strings[-1]


def _all_options():
    from semiotics.cli.main import COMMANDS, _command_parser, build_parser

    parser = build_parser()
    for command in COMMANDS:
        sub = _command_parser(parser, command.name)
        required = next(r for c, r, _ in NUMERIC if c == command.name) if any(c == command.name for c, _, _ in NUMERIC) else []
        for action in sub._actions:
            yield command.name, required, action


OUTPUTS = list(_output_options())


@pytest.mark.parametrize("command, required, flag", OUTPUTS, ids=[f"{c} {f}" for c, _, f in OUTPUTS])
def test_an_empty_output_path_is_bad_usage(command, required, flag, capsys, tmp_path, monkeypatch):
    from semiotics.cli.main import main

    monkeypatch.chdir(tmp_path)
    for value in ["", "a\0b"]:
        with pytest.raises(SystemExit) as stop:
            main([command, *required, f"{flag}={value}"])
        assert stop.value.code == 2 and f"semiotics {command}: error: argument " in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_every_output_flag_is_checked_for_an_empty_path():
    assert {c for c, _, _ in OUTPUTS} >= {"run", "sweep", "team", "transfer", "plot", "render", "experience", "graph",
                                         "format"}


@pytest.mark.parametrize("command", ["run", "team"])
def test_strict_without_resume_is_bad_usage(command, capsys, tmp_path):
    from semiotics.cli.main import main

    code = main([command, str(PAPER), "--strict", "-o", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 2 and f"semiotics {command}: error: --strict applies to --resume" in err, err
    assert err.startswith("usage: semiotics " + command)
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("char", ["\x00", "\x01", "\x1b", "\x7f", "\x85", "\u202e", "\u2028", "\ufffe", "\U0010ffff"])
@pytest.mark.parametrize("layout", [
    'p("aXb").\n',  # a plain fact (read without lark)
    'sign x { name "aXb" }\n',  # a sign's paper name
    'sign x { name "y" }\nis_a("aXb", x).\nq(?v) :- is_a(?v, x).\n',  # after a block: lark
])
def test_control_characters_in_strings_are_refused_at_the_character(tmp_path, char, layout):
    path = tmp_path / "ctl.sign"
    path.write_text(layout.replace("X", char), encoding="utf-8")
    code, out, err, _ = semiotics("graph", path, "-o", tmp_path / "g.graphml")
    line = first_error(err, path)
    row = next(i for i, text in enumerate(layout.splitlines(), 1) if "X" in text)
    column = layout.splitlines()[row - 1].index("X") + 1
    assert code == 1 and f":{row}:{column}: error: a string may not hold the control character U+{ord(char):04X}" in line
    assert char not in err and not (tmp_path / "g.graphml").exists()
    excerpt, caret = err.splitlines()[1:3]
    assert excerpt[caret.index("^"):].startswith(ascii(char)[1:-1])  # the caret under the escaped character


def test_escaped_new_lines_and_tabs_in_names_give_valid_exports(tmp_path):
    import json
    import xml.dom.minidom

    path = write(tmp_path / "esc.sign", 'sign x { name "y\\n\\tz" }\nis_a("a\\nb\\"c", x).\n')
    for fmt in ("graphml", "gexf", "json"):
        code, _, err, _ = semiotics("graph", path, "-o", tmp_path / f"g.{fmt}")
        assert code == 0, err
        text = (tmp_path / f"g.{fmt}").read_text(encoding="utf-8")
        if fmt == "json":
            assert '"a\\nb\\"c"' in {node["id"] for node in json.loads(text)["nodes"]}  # the constant, as written
        else:
            assert "a\\nb" in xml.dom.minidom.parseString(text).toxml()  # well-formed, with the constant


def test_control_characters_in_error_excerpts_are_shown_escaped_with_the_caret_right(tmp_path):
    path = tmp_path / "ff.sign"
    path.write_bytes(b"p(1).\n\x0c\x0c p(2) q.\n")  # form feeds are blanks; 'q' is the error
    code, _, err, _ = semiotics("check", path)
    line = first_error(err, path)
    assert code == 1 and ":2:9: error: unexpected name 'q'" in line
    excerpt, caret = err.splitlines()[1:3]
    assert "\x0c" not in err and excerpt.strip().startswith("\\x0c\\x0c p(2)")
    assert excerpt[caret.index("^")] == "q"
    path.write_bytes(b"p(1).\n\x1b[2J\n")
    code, _, err, _ = semiotics("check", path)
    assert code == 1 and "\x1b" not in err and "\\x1b[2J" in err


def _saved_typea_table(folder: Path) -> Path:
    import numpy as np

    from semiotics.learning.tables import save_table
    from tests.test_hostile_cli import TYPEA, TYPEA_SHAPE

    table = folder / "a.npz"
    save_table(table, np.zeros(TYPEA_SHAPE), np.zeros(TYPEA_SHAPE, np.int64), **TYPEA)
    return table


@pytest.mark.parametrize("case", ["sign", "table"])
def test_an_output_onto_an_input_of_the_command_is_refused_even_with_force(tmp_path, capsys, case):
    from semiotics.cli.main import main

    sign = tmp_path / "paper.sign"
    shutil.copy(PAPER, sign)
    table = _saved_typea_table(tmp_path)
    before = {p: p.read_bytes() for p in (sign, table)}
    if case == "sign":
        argv = ["graph", sign, "--format", "json", "-o", sign]
    else:
        os.link(table, tmp_path / "alias.npz")  # the same file by another name
        argv = ["transfer", sign, "--source", "typeA", "--target", "typeB", "--table", table, "-o", tmp_path / "alias.npz"]
    assert main([*map(str, argv), "--force"]) == 1
    err = capsys.readouterr().err
    assert "it is an input of the command" in err and "not replaced" in err, err
    assert {p: p.read_bytes() for p in (sign, table)} == before


@pytest.mark.parametrize("argv, name", [
    (["graph", PAPER, "--format", "json"], "out.json"),
    (["format", PAPER], "out.sign"),
    (["render", PAPER, "--world", "paper"], "out.png"),
    (["experience", PAPER, "--agent", "typeA", "--table", "{table}", "--run", "0", "facts"], "out.sign"),
    (["transfer", PAPER, "--source", "typeA", "--target", "typeB", "--table", "{table}"], "out.npz"),
])
def test_an_existing_output_is_replaced_only_with_force(tmp_path, capsys, argv, name):
    from semiotics.cli.main import main

    table = _saved_typea_table(tmp_path)
    target = tmp_path / name
    target.write_bytes(b"mine")
    argv = [str(a).replace("{table}", str(table)) for a in argv] + ["-o", str(target)]
    assert main(argv) == 1
    err = capsys.readouterr().err
    assert err == f"error: '{target}' exists; not replaced\ngive --force to replace it, or another -o\n"
    assert target.read_bytes() == b"mine"
    assert main([*argv, "--force"]) == 0, capsys.readouterr().err
    assert target.read_bytes() != b"mine"


def test_plot_refuses_to_replace_a_file_it_reads(tmp_path, capsys):
    from semiotics.cli.main import main

    folder = tmp_path / "fig4"
    assert main(["run", str(PAPER), "-e", "fig4", "--runs", "2", "--steps", "600", "--episode", "300",
                 "-o", str(tmp_path), "-q"]) == 0
    curves = (folder / "curves.csv").read_bytes()
    assert main(["plot", str(folder), "-o", str(folder / "curves.csv"), "--force"]) == 1
    assert "it is an input of the command (DIR)" in capsys.readouterr().err
    assert (folder / "curves.csv").read_bytes() == curves


def test_run_help_says_it_runs_team_experiments_too(capsys):
    from semiotics.cli.main import main

    with pytest.raises(SystemExit):
        main(["run", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "run experiments, transfer and team:" in text


def test_generates_says_when_the_list_was_cut(capsys):
    from semiotics.cli.main import main

    argv = ["generates", str(PAPER), "--source", "typeA", "--target", "typeB", "--state", "@,F,0,0,0"]
    assert main([*argv, "--count"]) == 0
    total = int(capsys.readouterr().out)
    assert main([*argv, "--limit", "3"]) == 0
    out, err = capsys.readouterr()
    assert len(out.splitlines()) == 3 and err == f"... 3 of {total} source states shown (--limit 3)\n"
    assert main([*argv, "--limit", str(total)]) == 0
    out, err = capsys.readouterr()
    assert len(out.splitlines()) == total and err == ""


def test_a_team_run_of_one_run_says_it_has_no_interval(tmp_path, capsys):
    from semiotics.cli.main import main

    assert main(["run", str(ROOT / "examples" / "team.sign"), "-e", "pair", "--runs", "1", "--steps", "400",
                 "--episode", "200", "-o", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "(one run: no interval)" in out and "nan" not in out
    assert "food per episode of each agent; mean [95% t interval over runs]" in out and "±" not in out


def test_a_team_sweep_does_not_claim_plots(tmp_path, capsys):
    from semiotics.cli.main import main

    assert main(["sweep", str(ROOT / "examples" / "team.sign"), "-e", "pair", "--grid", "learner.greedy.alpha=0.1,0.3",
                 "--runs", "2", "--set", "experiment.pair.steps=400", "--set", "experiment.pair.episode=200",
                 "-o", str(tmp_path), "-q"]) == 0
    assert main(["sweep", str(ROOT / "examples" / "team.sign"), "-e", "pair", "--grid", "learner.greedy.alpha=0.1,0.3",
                 "--runs", "2", "--set", "experiment.pair.steps=400", "--set", "experiment.pair.episode=200",
                 "-o", str(tmp_path), "--resume"]) == 0
    out = capsys.readouterr().out
    assert f"sweep.csv, summary.csv and sweep.json in {tmp_path}/" in out and "plots" not in out
    assert not list(tmp_path.glob("*.png"))


@pytest.mark.parametrize("rules, hint", [
    ("p(?x, ?y) :- a(?x), a(?y).", "the rule joins 2 atoms that share no variable"),
    (" ".join(f"e({i}, {i + 1})." for i in range(300)) + "\nt(?x, ?y) :- e(?x, ?y).\nt(?x, ?z) :- t(?x, ?y), e(?y, ?z).",
     "the rule is recursive: it derives up to one fact per combination"),
    ("n(?y) :- n(?x), a(?d), ?y = ?x * 300 + ?d.\nn(0).", "the rule is recursive and computes new numbers"),
])
def test_the_fact_budget_hint_names_what_in_the_rule_grows(tmp_path, rules, hint):
    facts = " ".join(f"a({i})." for i in range(300))
    path = write(tmp_path / "grow.sign", facts + "\n" + rules + "\n")
    code, _, err, _ = semiotics("check", path, "--max-facts", "20000")
    first_error(err, path)
    assert code == 1 and "fact budget exceeded" in err and err.splitlines()[3].startswith(hint), err
    if "arithmetic" not in hint and "numbers" not in hint:
        assert "arithmetic" not in err


def test_a_sensor_repeated_thousands_of_times_is_one_error_at_once(tmp_path):
    path = write(tmp_path / "rep.sign", "sign C { percept cell(0, 1) }\nsign A { percept " + ", ".join(["C"] * 20000) + " }\n")
    code, _, err, took = semiotics("check", path)
    line = first_error(err, path)
    assert code == 1 and ":2:21: error: sensor 'C' appears twice in the percept of 'A' (19998 more repeats follow)" in line
    assert err.count("error:") == 1 and took < 5 * _startup() + 2, took


def test_thousands_of_errors_are_reported_in_linear_time(tmp_path):
    path = write(tmp_path / "unknown.sign", "sign A { percept " + ", ".join(f"C{i}" for i in range(5000)) + " }\n")
    code, _, err, took = semiotics("check", path)
    assert code == 1 and err.count(": error: ") == 5000 and took < 10 * _startup() + 5, took


def _resigned_with_the_experiment_key(run_file: Path, key: str, new_scheme: bool) -> None:
    """Rewrite a run file's curve and sign it again with ``key`` (what sits in the output folder)."""
    import hashlib
    import hmac

    import numpy as np

    with np.load(run_file) as archive:
        data = {k: archive[k] for k in archive.files}
    data["curve_target"] = data["curve_target"] + 7.0
    arrays = {k: v for k, v in data.items() if not k.startswith("meta_")}
    mac = hmac.new(key.encode(), digestmod=hashlib.sha256)
    index, seed = int(data["meta_run"]), int(data["meta_seed"])
    mac.update((f"key {key}\nrun {index} seed {seed}\n" if new_scheme else f"run {index} seed {seed}\n").encode())
    for name in sorted(arrays):
        array = np.ascontiguousarray(arrays[name])
        mac.update(f"{name} {array.dtype.str} {array.shape}\n".encode())
        mac.update(array.tobytes())
    data["meta_digest"] = np.array(mac.hexdigest())
    with open(run_file, "wb") as handle:
        np.savez(handle, **data)


#: Seconds a small run may take here (a loaded machine; the checks themselves end in about one).
RUN_BOUND = 4 * BOUND
CHECKPOINT_RUN = ["run", PAPER, "--experiment", "fig4", "--steps", "1000", "--runs", "2", "--episode", "500", "-q",
                  "--out", "out"]


@pytest.fixture(scope="module")
def genuine(tmp_path_factory):
    where = tmp_path_factory.mktemp("genuine")
    code, _, err, _ = semiotics(*CHECKPOINT_RUN, cwd=where, bound=RUN_BOUND)
    assert code == 0, err
    return where


@pytest.mark.parametrize("new_scheme", [False, True])
def test_a_checkpoint_re_signed_with_the_key_in_the_output_folder_is_not_used(genuine, tmp_path, new_scheme):
    shutil.copytree(genuine / "out", tmp_path / "out")
    runs = tmp_path / "out" / "fig4" / "runs"
    _resigned_with_the_experiment_key(runs / "run_00001.npz", (runs / "key.txt").read_text().strip(), new_scheme)
    code, _, err, _ = semiotics(*CHECKPOINT_RUN, "--resume", "--strict", cwd=tmp_path, bound=RUN_BOUND)
    assert code == 1 and "run_00001.npz: its arrays do not match its digest" in err, err
    code, _, err, _ = semiotics(*CHECKPOINT_RUN, "--resume", cwd=tmp_path, bound=RUN_BOUND)
    assert code == 0 and "warning:" in err and "run_00001.npz" in err and "computed again" in err, err
    for name in ("curves.csv", "metrics.json"):  # the uninterrupted run's results: the forgery was not used
        assert (tmp_path / "out" / "fig4" / name).read_bytes() == (genuine / "out" / "fig4" / name).read_bytes()


def test_a_checkpoint_of_another_user_is_computed_again_with_a_warning(genuine, tmp_path):
    shutil.copytree(genuine / "out", tmp_path / "out")
    other = {"SEMIOTICS_CHECKPOINT_SECRET": str(tmp_path / "other-user" / "checkpoint.secret")}
    code, _, err, _ = semiotics(*CHECKPOINT_RUN, "--resume", cwd=tmp_path, env=other, bound=RUN_BOUND)
    assert code == 0 and err.count("computed again") == 2, err  # both run files, signed with our secret
    secret = tmp_path / "other-user" / "checkpoint.secret"
    assert secret.stat().st_mode & 0o777 == 0o600 and len(secret.read_bytes()) == 32
    for name in ("curves.csv", "metrics.json"):
        assert (tmp_path / "out" / "fig4" / name).read_bytes() == (genuine / "out" / "fig4" / name).read_bytes()


def test_a_checkpoint_secret_that_is_a_link_or_not_private_is_refused(genuine, tmp_path):
    shutil.copytree(genuine / "out", tmp_path / "out")
    secret = tmp_path / "secret"
    secret.write_bytes(os.urandom(32))
    secret.chmod(0o644)
    code, _, err, _ = semiotics(*CHECKPOINT_RUN, "--resume", cwd=tmp_path, env={"SEMIOTICS_CHECKPOINT_SECRET": str(secret)},
                                bound=RUN_BOUND)
    assert code == 1 and f"the checkpoint secret {secret} is not private to you" in err, err
    secret.chmod(0o600)
    os.symlink(secret, tmp_path / "link")
    code, _, err, _ = semiotics(*CHECKPOINT_RUN, "--resume", cwd=tmp_path,
                                env={"SEMIOTICS_CHECKPOINT_SECRET": str(tmp_path / "link")}, bound=RUN_BOUND)
    assert code == 1 and "cannot read the checkpoint secret" in err and "Traceback" not in err, err


# ---- the outputs an earlier run wrote, read back (red-team review of the merged main) -----------------------

HELLO = ROOT / "examples" / "hello.sign"


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """An experiment's output folder, written once for the cases below."""
    out = tmp_path_factory.mktemp("finished")
    code, _, err, _ = semiotics("run", HELLO, "--runs", "2", "--steps", "2000", "-o", out, "-q")
    assert code == 0, err
    return out / "seer_to_walker"


def _copy(finished, tmp_path, name):
    folder = tmp_path / "copy"
    shutil.copytree(finished, folder)
    (folder / name).unlink()
    return folder


def test_report_refuses_a_fifo_or_a_link_in_place_of_metrics_json(finished, tmp_path):
    folder = _copy(finished, tmp_path, "metrics.json")
    os.mkfifo(folder / "metrics.json")
    code, _, err, seconds = semiotics("report", folder, bound=30)
    assert code == 1 and "not a regular file" in err and seconds < 30, err
    (folder / "metrics.json").unlink()
    (folder / "metrics.json").symlink_to(finished / "metrics.json")
    code, _, err, _ = semiotics("report", folder)
    assert code == 1 and "symbolic link" in err and "Traceback" not in err, err


def test_plot_does_not_read_curves_through_a_link(finished, tmp_path):
    folder = _copy(finished, tmp_path, "curves.csv")
    (folder / "curves.csv").symlink_to(finished / "curves.csv")
    code, _, err, _ = semiotics("plot", folder, "-o", tmp_path / "x.png")
    assert code == 1 and "symbolic link" in err and not (tmp_path / "x.png").exists(), err


@pytest.mark.parametrize("config", ["[" * 100_000, '{"experiment": {"name": "x", "smooth": 1e300}}'])
def test_plot_draws_with_a_damaged_config_and_says_so(finished, tmp_path, config):
    folder = _copy(finished, tmp_path, "config.json")
    (folder / "config.json").write_text(config)
    code, out, err, _ = semiotics("plot", folder, "-o", tmp_path / "x.png")
    assert code == 0 and "Traceback" not in err, err
    assert (tmp_path / "x.png").read_bytes().startswith(b"\x89PNG")


def test_a_fifo_checkpoint_secret_is_refused_before_any_run(tmp_path):
    secret = tmp_path / "secret"
    os.mkfifo(secret)
    code, _, err, seconds = semiotics("run", HELLO, "--runs", "2", "--steps", "2000", "-o", tmp_path / "out", "-q",
                                      env={"SEMIOTICS_CHECKPOINT_SECRET": str(secret)}, bound=60)
    assert code == 1 and "not a regular file" in err and "Traceback" not in err, err
    assert not list((tmp_path / "out").rglob("run_*.npz"))
