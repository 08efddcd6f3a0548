"""Hostile cases against the runner: planted links, forged checkpoints, FIFOs, huge grids, bad schedulers.

Each case runs the command line in a subprocess with a timeout, so a hang is a
failure of the test, not of the test run.
"""

import os
import shutil
import socket
import subprocess
import sys
import threading

import numpy as np
import pytest

from tests.conftest import PAPER, ROOT

SMALL = ["--experiment", "fig4", "--steps", "2000", "--runs", "2", "--episode", "500", "-q"]
TIMEOUT = 120


def semiotics(*args, cwd, timeout=TIMEOUT):
    """Run ``semiotics ARGS`` (a fresh interpreter) in ``cwd``; the completed process."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run([sys.executable, "-m", "semiotics", *map(str, args)], cwd=cwd, env=env, timeout=timeout,
                          capture_output=True, text=True)


def one_line_error(proc, *needles):
    """Exit 1, an ``error:`` report and no traceback."""
    assert proc.returncode == 1, (proc.returncode, proc.stderr)
    assert "Traceback" not in proc.stderr and "error:" in proc.stderr, proc.stderr
    for needle in needles:
        assert needle in proc.stderr, proc.stderr


@pytest.fixture
def victim(tmp_path):
    path = tmp_path / "victim"
    path.write_text("precious\n")
    yield path
    assert path.read_text() == "precious\n"  # never touched, whatever the case


# ---- no file written through a link, nothing outside the output folder -----------------------

def test_a_planted_lock_link_does_not_touch_its_target(tmp_path, victim):
    (tmp_path / "out" / "fig4").mkdir(parents=True)
    os.symlink(victim, tmp_path / "out" / "fig4" / ".lock")
    proc = semiotics("run", PAPER, *SMALL, "--out", "out", cwd=tmp_path)
    one_line_error(proc, ".lock' is a symbolic link")


@pytest.mark.parametrize("where", ["fig4", "fig4/runs", "fig4/tables"])
def test_a_planted_folder_link_is_refused_and_nothing_lands_outside(tmp_path, where):
    outside = tmp_path / "outside"
    outside.mkdir()
    link = tmp_path / "out" / where
    link.parent.mkdir(parents=True, exist_ok=True)
    os.symlink(outside, link)
    proc = semiotics("run", PAPER, *SMALL, "--out", "out", "--save-tables", cwd=tmp_path)
    if where == "fig4/runs":  # a plain run starts its runs folder afresh: the link is removed, not followed
        assert proc.returncode == 0, proc.stderr
        assert not (tmp_path / "out" / where).is_symlink() and (tmp_path / "out" / where).is_dir()
    else:
        one_line_error(proc, "is a symbolic link")
    assert list(outside.iterdir()) == []


def test_a_sweep_cell_link_is_refused(tmp_path):
    outside = tmp_path / "outside"
    outside.mkdir()
    (tmp_path / "sw" / "cells").mkdir(parents=True)
    os.symlink(outside, tmp_path / "sw" / "cells" / "cell_000")
    proc = semiotics("sweep", PAPER, "--experiment", "fig4", "--grid", "learner.greedy.alpha=0.1,0.3",
                     "--set", "experiment.fig4.steps=1000", "--set", "experiment.fig4.episode=500", "--runs", "2",
                     "--out", "sw", "-q", cwd=tmp_path)
    one_line_error(proc, "cell_000' is a symbolic link")
    assert list(outside.iterdir()) == []


def test_a_named_output_replaces_a_link_never_writes_through_it(tmp_path, victim):
    os.symlink(victim, tmp_path / "world.png")
    proc = semiotics("render", PAPER, "--world", "paper", "-o", "world.png", "--force", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert not (tmp_path / "world.png").is_symlink()
    assert (tmp_path / "world.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


# ---- checkpoints: forged arrays, FIFOs ----------------------------------------------------------

@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """A finished small run with its tables saved (its run files are the genuine ones)."""
    where = tmp_path_factory.mktemp("finished")
    proc = semiotics("run", PAPER, *SMALL, "--out", "out", "--save-tables", cwd=where)
    assert proc.returncode == 0, proc.stderr
    return where


def _forge(path, **arrays):
    """Rewrite arrays of a run file, keeping its run, seed, key and digest (what a forger copies)."""
    with np.load(path) as archive:
        data = {k: archive[k] for k in archive.files}
    data.update(arrays)
    with open(path, "wb") as handle:
        np.savez(handle, **data)


FORGERIES = {
    "curve replaced": lambda d: {"curve_target": d["curve_target"] + 7.0},
    "q zeroed": lambda d: {"q_target": np.zeros_like(d["q_target"])},
    "int64 curve": lambda d: {"curve_target": d["curve_target"].astype(np.int64)},
}


@pytest.mark.parametrize("case", list(FORGERIES))
def test_a_forged_checkpoint_is_recomputed_with_a_warning_or_refused_with_strict(finished, tmp_path, case):
    shutil.copytree(finished / "out", tmp_path / "out")
    run_file = tmp_path / "out" / "fig4" / "runs" / "run_00001.npz"
    with np.load(run_file) as archive:
        genuine = {k: archive[k] for k in archive.files}
    _forge(run_file, **FORGERIES[case](genuine))
    strict = semiotics("run", PAPER, *SMALL, "--out", "out", "--save-tables", "--resume", "--strict", cwd=tmp_path)
    one_line_error(strict, "run_00001.npz")
    proc = semiotics("run", PAPER, *SMALL, "--out", "out", "--save-tables", "--resume", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "warning:" in proc.stderr and "run_00001.npz" in proc.stderr and "computed again" in proc.stderr
    for name in ("curves.csv", "metrics.json"):  # the same results as the uninterrupted run
        assert (tmp_path / "out" / "fig4" / name).read_bytes() == (finished / "out" / "fig4" / name).read_bytes()


@pytest.mark.parametrize("name", ["run_00000.npz", "key.txt"])
def test_a_fifo_in_place_of_a_checkpoint_does_not_block_resume(finished, tmp_path, name):
    shutil.copytree(finished / "out", tmp_path / "out")
    path = tmp_path / "out" / "fig4" / "runs" / name
    path.unlink()
    os.mkfifo(path)
    proc = semiotics("run", PAPER, *SMALL, "--out", "out", "--save-tables", "--resume", cwd=tmp_path, timeout=90)
    if name == "key.txt":
        one_line_error(proc, "key.txt: cannot read", "not a regular file")
    else:
        assert proc.returncode == 0, proc.stderr
        assert "run_00000.npz" in proc.stderr and "not a regular file" in proc.stderr
        assert (tmp_path / "out" / "fig4" / "curves.csv").read_bytes() == \
            (finished / "out" / "fig4" / "curves.csv").read_bytes()


def test_a_linked_checkpoint_is_not_followed(finished, tmp_path, victim):
    shutil.copytree(finished / "out", tmp_path / "out")
    path = tmp_path / "out" / "fig4" / "runs" / "run_00000.npz"
    path.unlink()
    os.symlink(victim, path)
    proc = semiotics("run", PAPER, *SMALL, "--out", "out", "--save-tables", "--resume", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "symbolic link" in proc.stderr and not path.is_symlink()


# ---- sweeps bounded before any work -------------------------------------------------------------

def _values(n, start=1):
    return ",".join(str(start + i) for i in range(n))


@pytest.mark.parametrize("grid, needle", [
    ([f"world.paper.food={_values(3000)}", f"experiment.fig4.seed={_values(2999)}"], "max_sweep_cells"),
    ([f"world.paper.food={_values(300)}", f"experiment.fig4.seed={_values(300)}"], "90,000 cells"),
    (["experiment.fig4.steps=9000000000", "experiment.fig4.seed=1,2"], "max_sweep_steps"),
])
def test_a_huge_grid_is_refused_before_any_work(tmp_path, grid, needle):
    args = [a for g in grid for a in ("--grid", g)] + ["--set", "experiment.fig4.episode=100000"]
    proc = semiotics("sweep", PAPER, "--experiment", "fig4", *args, "--out", "sw", cwd=tmp_path, timeout=60)
    one_line_error(proc, needle, "SEMIOTICS_MAX_SWEEP")
    assert not (tmp_path / "sw").exists()


# ---- scheduler misuse -----------------------------------------------------------------------------

SWEEP = ["--experiment", "fig4", "--grid", "learner.greedy.alpha=0.1,0.3", "--runs", "2", "--out", "sw", "-q"]


@pytest.mark.parametrize("address, needle", [
    ("tls://127.0.0.1:8786", "only tcp:// addresses"),
    ("", "--scheduler needs an address"),
    ("tcp://127.0.0.1:99999", "the port must be 1 to 65535"),
    ("127.0.0.1", "is not an address HOST:PORT"),
])
def test_a_malformed_scheduler_address_is_one_line(tmp_path, address, needle):
    pytest.importorskip("distributed")
    proc = semiotics("sweep", PAPER, *SWEEP, "--scheduler", address, cwd=tmp_path, timeout=60)
    one_line_error(proc, needle)
    assert not (tmp_path / "sw").exists()


class _Server:
    """A TCP service on 127.0.0.1 that is not Dask: it sends ``banner`` (or nothing) to each connection."""

    def __init__(self, banner):
        self.banner = banner
        self.sock = socket.socket()
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen(8)
        self.port = self.sock.getsockname()[1]
        self.conns = []
        threading.Thread(target=self.serve, daemon=True).start()

    def serve(self):
        while True:
            try:
                conn, _ = self.sock.accept()
            except OSError:
                return
            self.conns.append(conn)
            if self.banner:
                try:
                    conn.sendall(self.banner)
                except OSError:
                    pass

    def close(self):
        self.sock.close()
        for conn in self.conns:
            conn.close()


@pytest.mark.parametrize("banner, needle", [
    (b"HTTP/1.1 400 Bad Request\r\nContent-Length: 0\r\n\r\n", "is not a Dask scheduler"),
    (b"\xff" * 64, "is not a Dask scheduler"),
    (b"", "nothing answered within"),
])
def test_a_service_that_is_not_dask_is_named_as_such(tmp_path, banner, needle):
    pytest.importorskip("distributed")
    server = _Server(banner)
    try:
        from semiotics.errors import ConfigurationError
        from semiotics.learning.sweep import dask_client

        with pytest.raises(ConfigurationError, match=needle):
            dask_client(scheduler=f"tcp://127.0.0.1:{server.port}", timeout=2.0)
        proc = semiotics("sweep", PAPER, *SWEEP, "--scheduler", f"127.0.0.1:{server.port}", cwd=tmp_path, timeout=90)
        one_line_error(proc, needle)
        assert "out of memory" not in proc.stderr
    finally:
        server.close()


def test_a_small_file_is_read_under_a_memory_limit_far_below_the_read_limit(tmp_path):
    """read_regular allocates what the file holds, not its limit (resume under ulimit -v)."""
    import subprocess
    import sys

    small = tmp_path / "small.txt"
    small.write_bytes(b"abc")
    code = ("import resource; resource.setrlimit(resource.RLIMIT_AS, (2 * 1024**3, 2 * 1024**3)); "
            "from semiotics.files import read_regular; import sys; "
            f"print(read_regular({str(small)!r}, 12 * 1024**3).decode())")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0 and done.stdout.strip() == "abc", done.stderr[-2000:]
