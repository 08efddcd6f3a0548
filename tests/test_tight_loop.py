"""benchmarks/tight_loop.py, the yardstick of the engine's speed: it runs the task it states.

Both tests run it in a fresh process whose numba cache is under ``tmp_path``
(its compiled code is not written beside the script).
"""

import json
import os
import subprocess
import sys

import numpy as np

from tests.conftest import ROOT

PATH = ROOT / "benchmarks" / "tight_loop.py"

TWICE = """
import json, sys
sys.path.insert(0, sys.argv[1])
import tight_loop
print(json.dumps([tight_loop.run(2, 20_500).tolist(), tight_loop.run(2, 20_500).tolist()]))
"""


def _run(args, tmp_path):
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path))
    return subprocess.run([sys.executable, *args], capture_output=True, text=True, check=True, cwd=tmp_path,
                          env=env).stdout


def test_the_tight_loop_forages_and_is_reproducible(tmp_path):
    first, again = (np.array(x) for x in json.loads(_run(["-c", TWICE, str(PATH.parent)], tmp_path)))
    assert first.shape == (2, 21)  # one bin per 1000 steps, the last one shorter
    assert np.array_equal(first, again)  # seeded: the same numbers again
    assert not np.array_equal(first[0], first[1])  # each run its own stream
    assert (first[:, :20] <= 1000).all() and first[:, 20].max() <= 500
    assert (first[:, :3] > 0).all()  # 100 items on 225 cells: even the first steps find some


def test_the_tight_loop_prints_its_speed_and_the_load(tmp_path):
    out = _run([str(PATH), "--runs", "1", "--steps", "2000", "--repeats", "1"], tmp_path)
    assert out.startswith("tight loop: ") and "M env-steps/s" in out and "load average" in out
