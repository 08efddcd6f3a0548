"""Hostile command lines: each a one-line or positioned error, exit 1, and never a traceback."""

import fcntl
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from semiotics.cli import main
from semiotics.learning.tables import save_table
from tests.conftest import PAPER, ROOT

TYPEA_SHAPE = (1,) + (3,) * 8 + (5,)
TYPEA = {"agent": "typeA", "sensors": tuple(f"S{i}" for i in range(1, 10)),
         "alphabets": (("agent",),) + (("food", "obstacle", "empty"),) * 8,
         "actions": ("left", "right", "up", "down", "stay")}


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    assert "Traceback" not in err
    return code, out, err


def write(path, text):
    path.write_text(text)
    return path


def test_check_refuses_what_run_could_not_do(capsys, tmp_path):
    text = PAPER.read_text()
    big = write(tmp_path / "big.sign", text.replace("size 15 x 15", "size 100000 x 100000"))
    code, _, err = run(capsys, "check", big)
    assert code == 1 and "above the limit max_grid_cells" in err and "SEMIOTICS_MAX_GRID_CELLS" in err
    sensors = "".join(f"sign T{i} {{ percept cell({i % 5 - 2}, {i // 5 - 3}) }}\n" for i in range(31))
    agent = "sign huge { percept " + ", ".join(f"T{i}" for i in range(31)) + " }\n"
    wide = write(tmp_path / "wide.sign", text + sensors + agent +
                 "experiment wide { world paper; source huge with greedy; target typeB with greedy }\n")
    code, _, err = run(capsys, "check", wide)
    assert code == 1 and "the Q-table of 'huge' would have" in err and f"{wide}:" in err


@pytest.mark.parametrize("flags, message", [
    (["--steps", "1000000000000000"], "'steps' 1000000000000000 is above the limit max_steps"),
    (["--runs", "1000000000"], "'runs' 1000000000 is above the limit max_runs"),
    (["--jobs", "64"], "--jobs 64 is more than the"),
])
def test_run_flags_beyond_the_limits_fail_before_any_work(capsys, tmp_path, flags, message):
    code, _, err = run(capsys, "run", PAPER, "--experiment", "fig4", "--out", tmp_path, "-q", *flags)
    assert code == 1 and message in err
    assert not (tmp_path / "fig4" / "runs").exists()


@pytest.mark.parametrize("flag", ["--runs", "--seed"])
def test_run_flags_beyond_64_bits_are_bad_usage(capsys, tmp_path, flag):
    with pytest.raises(SystemExit) as info:
        run(capsys, "run", PAPER, "--experiment", "fig4", "--out", tmp_path, "-q", flag, "99999999999999999999999")
    err = capsys.readouterr().err
    assert info.value.code == 2 and f"argument {flag}: 99999999999999999999999 does not fit in 64 bits" in err
    assert not (tmp_path / "fig4").exists()


def test_more_jobs_than_cpus_run_when_forced(capsys, tmp_path):
    from semiotics.learning.budget import available_cpus

    jobs = available_cpus() + 1
    code, _, err = run(capsys, "run", PAPER, "--experiment", "fig4", "--out", tmp_path, "-q", "--runs", "2",
                       "--steps", "1000", "--episode", "500", "--jobs", jobs, "--force-jobs")
    assert code == 0, err


@pytest.mark.parametrize("where", ["file", "devnull", "under a file"])
def test_unwritable_destinations_are_one_line_errors(capsys, tmp_path, where):
    (tmp_path / "afile").write_text("x")
    out = {"file": tmp_path / "afile", "devnull": "/dev/null", "under a file": tmp_path / "afile" / "x"}[where]
    code, _, err = run(capsys, "run", PAPER, "--experiment", "fig4", "--out", out, "--runs", "2", "--steps", "1000")
    assert code == 1 and err.startswith("error: cannot write") and len(err.splitlines()) == 1


def test_transfer_output_under_a_file_and_a_negative_seed(capsys, tmp_path):
    table = tmp_path / "a.npz"
    save_table(table, np.zeros(TYPEA_SHAPE), np.zeros(TYPEA_SHAPE, np.int64), **TYPEA)
    (tmp_path / "afile").write_text("x")
    base = ["transfer", PAPER, "--source", "typeA", "--target", "typeB", "--table", table]
    code, _, err = run(capsys, *base, "-o", tmp_path / "afile" / "out.npz")
    assert code == 1 and err.startswith("error: cannot write") and len(err.splitlines()) == 1
    with pytest.raises(SystemExit) as info:  # bad usage: the command's usage line, status 2
        run(capsys, *base, "--seed", "-5", "-o", tmp_path / "out.npz")
    err = capsys.readouterr().err
    assert info.value.code == 2 and err.startswith("usage: semiotics transfer")
    assert "argument --seed: must be >= 0, not -5" in err


def test_transfer_refuses_a_table_whose_average_would_overflow(capsys, tmp_path):
    table = tmp_path / "a.npz"
    save_table(table, np.full(TYPEA_SHAPE, 1e308), np.ones(TYPEA_SHAPE, np.int64), **TYPEA)
    code, _, err = run(capsys, "transfer", PAPER, "--source", "typeA", "--target", "typeB", "--table", table,
                       "-o", tmp_path / "out.npz")
    assert code == 1 and f"{table}: error:" in err and "overflow" in err
    assert not (tmp_path / "out.npz").exists()


def test_a_second_writer_exits_1_naming_the_holder(capsys, tmp_path):
    (tmp_path / "fig4").mkdir()
    with open(tmp_path / "fig4" / ".lock", "a+") as held:
        fcntl.flock(held.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        held.write("31337\n")
        held.flush()
        code, _, err = run(capsys, "run", PAPER, "--experiment", "fig4", "--out", tmp_path, "--runs", "2")
    assert code == 1 and "being written by another process (pid 31337)" in err


def test_plot_of_a_header_only_curves_file(capsys, tmp_path):
    (tmp_path / "e").mkdir()
    (tmp_path / "e" / "curves.csv").write_text("arm,run,episode,food\n")
    code, _, err = run(capsys, "plot", tmp_path / "e")
    assert code == 1 and "holds no rows, only its header" in err
    (tmp_path / "e" / "curves.csv").write_text("arm,run,episode,food\ntarget,99999999999,1,3\n")
    code, _, err = run(capsys, "plot", tmp_path / "e")
    assert code == 1 and "bad row" in err


@pytest.mark.parametrize("metrics", [
    [], {"target_vs_baseline": []}, {"target_vs_baseline": {"target": 1}},
    {"target_vs_baseline": {"threshold": "x"}}, "just a string",
])
def test_report_of_metrics_of_the_wrong_shape(capsys, tmp_path, metrics):
    (tmp_path / "e").mkdir()
    (tmp_path / "e" / "metrics.json").write_text(json.dumps(metrics))
    code, _, err = run(capsys, "report", tmp_path / "e")
    assert code == 1 and "not the metrics of an experiment" in err


def test_query_of_sign_as_a_predicate(capsys):
    code, out, err = run(capsys, "query", PAPER, "sign(?x)")
    assert code == 0, err
    assert "typeA" in out and "S9" in out


def test_format_refuses_an_infinite_literal(capsys, tmp_path):
    code, out, err = run(capsys, "format", write(tmp_path / "f.sign", "p(1e400).\n"))
    assert code == 1 and out == "" and "number 1e400 is out of range" in err


def test_query_json_is_always_valid_json(capsys, tmp_path):
    from semiotics.cli.logic_commands import _json_value

    assert _json_value(float("inf")) == "inf" and _json_value(float("nan")) == "nan"
    path = write(tmp_path / "f.sign", "p(1.5e300). p(-2.5). p(7).\nquery p(?x).\n")
    code, out, _ = run(capsys, "query", path, "--json")

    def no_constants(name):
        raise AssertionError(f"invalid JSON constant {name}")

    assert code == 0
    answers = json.loads(out, parse_constant=no_constants)[0]["answers"]
    assert sorted(a["x"] for a in answers) == [-2.5, 7, 1.5e300]


def test_max_facts_on_the_command_line(capsys, tmp_path):
    path = write(tmp_path / "p.sign", "pair(?x, ?y) :- n(?x), n(?y).\n" + "".join(f"n({i}).\n" for i in range(300)))
    code, _, err = run(capsys, "query", path, "pair(1, ?y)", "--max-facts", "5000")
    assert code == 1 and f"{path}:1:1: error: fact budget exceeded" in err and "more than max_facts=5000" in err
    assert "rule pair(?x, ?y) :- n(?x), n(?y)." in err and "--max-facts N" in err
    code, out, _ = run(capsys, "query", path, "pair(1, ?y)", "--max-facts", "200000")
    assert code == 0 and len(out.splitlines()) == 303


def test_include_path_on_the_command_line(capsys, tmp_path):
    (tmp_path / "lib").mkdir()
    (tmp_path / "p").mkdir()
    write(tmp_path / "lib" / "base.sign", "from_lib(1).\n")
    main_file = write(tmp_path / "p" / "main.sign", 'include "base.sign"\n')
    code, _, err = run(capsys, "check", main_file)
    assert code == 1 and "no such file" in err
    code, out, err = run(capsys, "check", main_file, "--include-path", tmp_path / "lib")
    assert code == 0, err


@pytest.mark.skipif(not os.path.exists("/dev/zero") or not hasattr(os, "mkfifo"), reason="POSIX devices")
def test_devices_and_fifos_as_the_main_file_exit_at_once(capsys, tmp_path):
    # /dev/zero in a separate process: a reader that does not refuse it fills the memory.
    done = subprocess.run([sys.executable, "-m", "semiotics", "check", "/dev/zero"], capture_output=True,
                          text=True, timeout=60, cwd=ROOT)
    assert done.returncode == 1 and "not a regular file" in done.stderr and "Traceback" not in done.stderr
    fifo = tmp_path / "f.sign"
    os.mkfifo(fifo)
    for target in ("/dev/urandom", fifo):
        code, _, err = run(capsys, "check", target)
        assert code == 1 and "not a regular file" in err


def test_generates_refuses_to_walk_a_table_beyond_the_limit(capsys, tmp_path):
    sensors = "".join(f"sign T{i} {{ percept cell({i % 5 - 2}, {i // 5 - 3}) }}\n" for i in range(31))
    agent = "sign huge { percept " + ", ".join(f"T{i}" for i in range(31)) + " }\n"
    path = write(tmp_path / "wide.sign", PAPER.read_text() + sensors + agent)
    code, _, err = run(capsys, "generates", path, "--source", "huge", "--target", "typeB", "--count",
                       "--unmatched", "broadcast", "--mapping", "by_cell")
    assert code == 1 and "the Q-table of 'huge' would have" in err


def test_two_real_writers_on_one_folder(capsys, tmp_path):
    import signal
    import time

    argv = [sys.executable, "-m", "semiotics", "run", str(PAPER), "--experiment", "fig4", "--out", str(tmp_path),
            "--runs", "2", "--episode", "1000", "-q"]
    first = subprocess.Popen([*argv, "--steps", "60000", "--seed", "1"], cwd=ROOT,
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        lock = tmp_path / "fig4" / ".lock"
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and not (lock.exists() and lock.read_text().strip()):
            time.sleep(0.01)
        os.kill(first.pid, signal.SIGSTOP)  # hold the first writer inside its run, lock taken
        assert first.poll() is None, "the first writer ended before it could be paused"
        code, _, err = run(capsys, *argv[3:], "--steps", "2000", "--seed", "2")
        assert code == 1
        # Refused by the lock, or (when the first writer has already stamped its key) by the check of the
        # folder's settings, which runs first: either way the second writer touches nothing.
        assert (f"being written by another process (pid {first.pid})" in err
                or "holds results of other settings" in err), err
    finally:
        os.kill(first.pid, signal.SIGCONT)
        out, err = first.communicate(timeout=300)
    assert first.returncode == 0, err


@pytest.mark.parametrize("flags, message", [
    (["--steps", "1000000000000000"], "'steps' 1000000000000000 is above the limit max_steps"),
    (["--runs", "1000000000"], "'runs' 1000000000 is above the limit max_runs"),
])
def test_team_flags_beyond_the_limits_fail_before_any_work(capsys, tmp_path, flags, message):
    team = ROOT / "examples" / "team.sign"
    code, _, err = run(capsys, "team", team, "-o", tmp_path, "-q", *flags)
    assert code == 1 and message in err
    assert list(tmp_path.iterdir()) == []
