"""benchmarks/tight_loop.py, the yardstick of the engine's speed: it runs the task it states."""

import importlib.util
import subprocess
import sys

import numpy as np

from tests.conftest import ROOT

PATH = ROOT / "benchmarks" / "tight_loop.py"


def _module():
    spec = importlib.util.spec_from_file_location("tight_loop", PATH)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # (numba's on-disk cache imports the module by name)
    spec.loader.exec_module(module)
    return module


def test_the_tight_loop_forages_and_is_reproducible():
    tight = _module()
    food = tight.run(2, 20_500)
    assert food.shape == (2, 21)  # one bin per 1000 steps, the last one shorter
    assert np.array_equal(food, tight.run(2, 20_500))  # seeded: the same numbers again
    assert not np.array_equal(food[0], food[1])  # each run its own stream
    assert (food[:, :20] <= 1000).all() and food[:, 20].max() <= 500
    assert (food[:, :3] > 0).all()  # 100 items on 225 cells: even the first steps find some


def test_the_tight_loop_prints_its_speed_and_the_load():
    out = subprocess.run([sys.executable, str(PATH), "--runs", "1", "--steps", "2000", "--repeats", "1"],
                         capture_output=True, text=True, check=True, cwd=ROOT).stdout
    assert out.startswith("tight loop: ") and "M env-steps/s" in out and "load average" in out
