"""semiotics.learning.workers: workers ignore Ctrl-C and die with their parent."""

import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

from semiotics.learning.workers import worker_pool

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="fork and prctl are Linux's")


def _sigint_disposition(_: int) -> str:
    return "ignored" if signal.getsignal(signal.SIGINT) == signal.SIG_IGN else "default"


def test_workers_ignore_sigint():
    import multiprocessing

    before = signal.getsignal(signal.SIGINT)
    with worker_pool(2, multiprocessing.get_context("fork")) as pool:
        assert list(pool.map(_sigint_disposition, range(4))) == ["ignored"] * 4
    assert signal.getsignal(signal.SIGINT) is before  # the parent's own is untouched


def test_a_worker_whose_parent_is_gone_ends_at_once():
    code = "from semiotics.learning.workers import follow_parent; follow_parent(1); print('alive')"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert done.returncode == 1 and "alive" not in done.stdout


SCRIPT = textwrap.dedent("""
    import multiprocessing, os, signal, sys, time
    from semiotics.learning.workers import worker_pool

    # As a program started from a terminal: Ctrl-C raises KeyboardInterrupt. A test
    # run in the background (CI) may inherit SIGINT ignored, or reset to the default.
    signal.signal(signal.SIGINT, signal.default_int_handler)

    def pid(_):
        time.sleep(0.2)
        return os.getpid()

    def main():
        pool = worker_pool(2, multiprocessing.get_context("fork"))
        pids = sorted(set(pool.map(pid, range(8))))
        try:  # (the line inside: a Ctrl-C right after it is still this handler's)
            print(" ".join(map(str, pids)), flush=True)
            time.sleep(120)
        except KeyboardInterrupt:
            pool.shutdown()
            print("interrupted", flush=True)
            sys.exit(130)

    main()
""")


def _start(tmp_path):
    script = tmp_path / "pool.py"
    script.write_text(SCRIPT)
    proc = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True)
    line = proc.stdout.readline()
    return proc, [int(p) for p in line.split()]


def _alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    with open(f"/proc/{pid}/stat") as handle:  # a zombie waiting for its reaper is gone too
        return handle.read().split(")")[-1].split()[0] != "Z"


def test_workers_die_when_their_parent_is_killed(tmp_path):
    proc, workers = _start(tmp_path)
    try:
        assert workers and all(_alive(w) for w in workers)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
        deadline = time.monotonic() + 10
        while any(_alive(w) for w in workers) and time.monotonic() < deadline:
            time.sleep(0.1)
        survivors = [w for w in workers if _alive(w)]
    finally:
        for w in workers:  # never leave a process behind, even when the test fails
            if _alive(w):
                os.kill(w, signal.SIGKILL)
    assert survivors == []


def test_ctrl_c_reaches_the_parent_only_and_prints_no_worker_tracebacks(tmp_path):
    proc, workers = _start(tmp_path)
    os.killpg(proc.pid, signal.SIGINT)  # as a terminal does: the whole process group
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 130 and "interrupted" in out
    assert "Traceback" not in err and "KeyboardInterrupt" not in err
