"""semiotics.learning.sweep: grids, outputs, schedulers (serial, processes, Dask) and resume."""

import csv
import json
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from semiotics.cli import main
from semiotics.errors import ConfigurationError
from semiotics.learning.experiment import ExperimentInterrupted, run_experiment
from semiotics.learning.sweep import dask_client, parse_grid, run_sweep
from semiotics.model.overrides import apply_overrides
from tests.conftest import PAPER, ROOT

GRID = ["learner.greedy.alpha=0.1,0.3", "experiment.fig4.steps=2000"]
SMALL = ["experiment.fig4.episode=500"]
FILES = ("sweep.csv", "summary.csv", "sweep.json")


@pytest.fixture(scope="module")
def model():
    from semiotics import load

    return apply_overrides(load(PAPER), SMALL)


@pytest.fixture(scope="module")
def serial(model, tmp_path_factory):
    out = tmp_path_factory.mktemp("serial")
    return run_sweep(model, "fig4", GRID, out, runs=3, plots=False)


def _same_outputs(a: Path, b: Path) -> None:
    for name in FILES:
        assert (a / name).read_text() == (b / name).read_text(), name
    for cell in sorted((a / "cells").iterdir()):
        for name in ("curves.csv", "metrics.json"):
            assert (cell / "fig4" / name).read_text() == (b / "cells" / cell.name / "fig4" / name).read_text()


def test_grid_cells_are_the_cartesian_product():
    grid = parse_grid(["learner.greedy.init=uniform(0, 1),zeros", "world.paper.food=25,50,100"])
    assert grid.values[0] == ("uniform(0, 1)", "zeros")
    cells = grid.cells()
    assert len(cells) == 6 and cells[1] == {"learner.greedy.init": "uniform(0, 1)", "world.paper.food": "50"}


@pytest.mark.parametrize("texts, message", [
    ([], "at least one --grid"),
    (["learner.greedy.alpha"], "KIND.NAME.SETTING=VALUE"),
    (["learner.greedy.alpha=0.1,,0.3"], "one is empty"),
    (["learner.greedy.alpha=0.1", "learner.greedy.alpha=0.2"], "swept twice"),
    (["learner.greedy.alpha=0.1,0.1"], "lists a value twice"),
])
def test_bad_grids_are_refused(texts, message):
    with pytest.raises(ConfigurationError, match=message):
        parse_grid(texts)


def test_a_bad_value_is_refused_before_anything_runs(model, tmp_path):
    with pytest.raises(ConfigurationError) as info:
        run_sweep(model, "fig4", ["learner.greedy.alpha=0.1,2"], tmp_path / "out", runs=2)
    assert info.value.render().startswith("--grid learner.greedy.alpha=2: error: 'alpha' must be in [0, 1], not 2")
    assert not (tmp_path / "out").exists()


def test_outputs_and_each_cell_equals_run_with_the_same_overrides(model, serial, tmp_path):
    out = serial.out
    for name in FILES:
        assert (out / name).stat().st_size > 0, name
    rows = list(csv.DictReader((out / "sweep.csv").open()))
    assert len(rows) == 2 * 3 * 3  # cells x arms (source, target, baseline) x runs
    assert list(rows[0])[:5] == ["cell", "learner.greedy.alpha", "experiment.fig4.steps", "arm", "run"]
    summary = list(csv.DictReader((out / "summary.csv").open()))
    assert [r["learner.greedy.alpha"] for r in summary] == ["0.1", "0.3"]
    document = json.loads((out / "sweep.json").read_text())
    assert document["grid"]["experiment.fig4.steps"] == ["2000"] and len(document["cells"]) == 2
    cell = serial.cells[1]
    alone = run_experiment(model, "fig4", out=tmp_path, overrides=cell, runs=3)
    assert np.array_equal(alone.curves, serial.results[1].curves)
    assert (tmp_path / "fig4" / "curves.csv").read_text() == (out / "cells" / "cell_001" / "fig4" / "curves.csv").read_text()
    assert json.loads((out / "cells" / "cell_001" / "fig4" / "config.json").read_text())["overrides"] == cell
    # the per-run rows agree with the cell's own metrics
    target = [float(r["jumpstart"]) for r in rows if r["cell"] == "1" and r["arm"] == "target"]
    assert np.mean(target) == pytest.approx(float(summary[1]["jumpstart_target"]))


def test_local_processes_give_identical_files(model, serial, tmp_path):
    run_sweep(model, "fig4", GRID, tmp_path, runs=3, jobs=2, plots=False)
    _same_outputs(serial.out, tmp_path)


def test_in_process_dask_cluster_gives_identical_files(model, serial, tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        run_sweep(model, "fig4", GRID, tmp_path, runs=3, client=client, plots=False)
    _same_outputs(serial.out, tmp_path)


def test_interrupted_sweep_keeps_runs_and_resume_is_identical(model, serial, tmp_path):
    def stop_after_four(done, total, cells_done, cells, steps):
        if done >= 4:
            raise KeyboardInterrupt

    with pytest.raises(ExperimentInterrupted) as info:
        run_sweep(model, "fig4", GRID, tmp_path, runs=3, progress=stop_after_four, plots=False)
    assert info.value.done == 4 and info.value.total == 6 and "--resume" in info.value.render()
    assert len(list(tmp_path.glob("cells/*/fig4/runs/run_*.npz"))) == 4
    assert not (tmp_path / "sweep.csv").exists()
    seen = []
    run_sweep(model, "fig4", GRID, tmp_path, runs=3, resume=True, progress=lambda *a: seen.append(a[0]), plots=False)
    assert seen[0] == 4 and seen[-1] == 6
    _same_outputs(serial.out, tmp_path)


def test_missing_dask_is_a_clear_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)
    with pytest.raises(ConfigurationError, match="need Dask, which is not installed") as info:
        dask_client(workers=1)
    assert "semiotic-worlds[cluster]" in info.value.render()


def test_cli_sweep_prints_a_table_and_a_progress_bar_and_reports_bad_grids(capsys, tmp_path, monkeypatch):
    argv = ["sweep", str(PAPER), "--experiment", "fig4", "--grid", "learner.greedy.alpha=0.1,0.3",
            "--set", "experiment.fig4.episode=500", "--set", "experiment.fig4.steps=1000", "--runs", "2",
            "--out", str(tmp_path)]
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True)  # the bar is drawn on a terminal only
    assert main(argv) == 0
    out, err = capsys.readouterr()
    assert "transfer ratio" in out and out.count("\n0.3") + out.count(" 0.3 ") >= 1
    assert "4/4" in err and "cells 2/2" in err and "env-steps/s" in err and "<00:00" in err  # done, rate, remaining
    monkeypatch.undo()
    assert main([*argv[:4], "--grid", "learner.greedy.alfa=0.1", "--out", str(tmp_path / "bad")]) == 1
    err = capsys.readouterr().err
    assert err.startswith("--grid learner.greedy.alfa=0.1: error: unknown setting 'alfa' of learner 'greedy'")
    with pytest.raises(SystemExit) as info:  # bad usage: status 2
        main([*argv, "--runs", "0"])
    assert info.value.code == 2
    with pytest.raises(SystemExit):
        main([*argv, "--workers", "2", "--scheduler", "tcp://127.0.0.1:1"])


def test_unreachable_scheduler_is_a_clear_error():
    pytest.importorskip("distributed")
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    with pytest.raises(ConfigurationError, match="cannot reach the Dask scheduler"):
        dask_client(scheduler=f"tcp://127.0.0.1:{port}", timeout=1.0)


def test_examples_sweeps_sign_runs_on_a_tiny_budget(tmp_path):
    argv = ["sweep", str(ROOT / "examples" / "sweeps.sign"), "--experiment", "softmax",
            "--grid", "experiment.softmax.source_steps=500,1000", "--grid", "experiment.softmax.world=room25",
            "--set", "experiment.softmax.steps=1000", "--set", "experiment.softmax.episode=250", "--runs", "2",
            "--out", str(tmp_path), "-q"]
    assert main(argv) == 0
    rows = list(csv.DictReader((tmp_path / "sweep.csv").open()))
    assert len(rows) == 2 * 3 * 2
    source = [r for r in rows if r["arm"] == "source" and r["experiment.softmax.source_steps"] == "500"]
    assert source and all(float(r["total"]) >= 0 for r in source)
    curves = (tmp_path / "cells" / "cell_000" / "softmax" / "curves.csv").read_text().splitlines()
    assert sum(line.startswith("source,0,") for line in curves) == 2  # 500 steps: two episodes of 250
    assert sum(line.startswith("target,0,") for line in curves) == 4
    for name in ("heatmap.png", "plot_experiment.softmax.source_steps.png", "plot_experiment.softmax.world.png"):
        assert (tmp_path / name).stat().st_size > 0


# ---- a real cluster: a scheduler and two workers, started here ------------------------------

def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.fixture
def cluster(tmp_path):
    pytest.importorskip("distributed")
    dask = Path(sys.executable).parent / "dask"
    command = [str(dask)] if dask.exists() else [sys.executable, "-m", "dask"]
    address = f"tcp://127.0.0.1:{_free_port()}"
    logs = open(tmp_path / "cluster.log", "w")  # noqa: SIM115 - closed in finally
    procs = [subprocess.Popen([*command, "scheduler", "--host", "127.0.0.1", "--port", address.rsplit(":", 1)[1],
                               "--no-dashboard"], stdout=logs, stderr=logs)]
    try:
        for _ in range(2):
            procs.append(subprocess.Popen([*command, "worker", address, "--nthreads", "1", "--nworkers", "1",
                                           "--no-dashboard", "--host", "127.0.0.1"], stdout=logs, stderr=logs))
        import distributed

        deadline = time.monotonic() + 60
        while True:
            try:
                with distributed.Client(address, timeout=5) as client:
                    client.wait_for_workers(2, timeout=max(1.0, deadline - time.monotonic()))
                break
            except (OSError, TimeoutError):
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.5)
        yield address, procs
    finally:
        for proc in reversed(procs):
            if proc.poll() is None:
                proc.send_signal(signal.SIGTERM)
        for proc in procs:
            try:
                proc.wait(timeout=3)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
        logs.close()


def test_real_cluster_gives_the_serial_results_even_when_a_worker_is_lost(model, cluster, tmp_path, capsys):
    address, procs = cluster
    grid = ["learner.greedy.alpha=0.1,0.3"]
    longer = ["experiment.fig4.steps=100000", "experiment.fig4.episode=10000"]  # runs long enough to lose a worker mid-way
    serial = run_sweep(apply_overrides(model, longer), "fig4", grid, tmp_path / "serial", runs=3, plots=False)
    lost = threading.Event()

    def kill_a_worker_after_the_first_run():
        while not list((tmp_path / "cli").glob("cells/*/fig4/runs/run_*.npz")):
            time.sleep(0.005)
        procs[2].kill()
        lost.set()

    killer = threading.Thread(target=kill_a_worker_after_the_first_run, daemon=True)
    killer.start()
    argv = ["sweep", str(PAPER), "--experiment", "fig4", "--grid", grid[0],
            *[a for s in longer for a in ("--set", s)], "--runs", "3", "--scheduler", address, "-q",
            "--out", str(tmp_path / "cli")]
    assert main(argv) == 0, capsys.readouterr().err
    killer.join(timeout=10)
    assert lost.is_set() and procs[2].poll() is not None
    _same_outputs(serial.out, tmp_path / "cli")


def test_more_local_workers_than_cpus_is_refused_before_any_work(tmp_path, capsys):
    from semiotics.cli import main
    from tests.conftest import PAPER

    for flag in ("--jobs", "--workers"):
        out = tmp_path / flag.strip("-")
        code = main(["sweep", str(PAPER), "--experiment", "fig4", "--grid", "learner.greedy.alpha=0.1,0.2",
                     flag, "99999999", "--out", str(out), "-q"])
        assert code == 1 and "CPUs of this machine" in capsys.readouterr().err
        assert not out.exists()
