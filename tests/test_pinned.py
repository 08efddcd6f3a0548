"""The paper's numbers must not move: short runs pinned bit for bit.

``tests/data/pinned/short_runs.json`` was written by the code before the
architecture change (2 runs of 3000 steps per experiment, ``--save-tables``):
every experiment's ``curves.csv`` and a SHA-256 of each saved table and count
array. Any change to the dynamics, the random stream, the policies, the
transfer or the mapping shows up here.
"""

import hashlib
import json

import numpy as np
import pytest

from semiotics.cli import main
from tests.conftest import DATA, ROOT

PINNED = json.loads((DATA / "pinned" / "short_runs.json").read_text())
FILES = {"fig4": "paper", "fig5": "paper", "fig6": "paper", "fig5_aggregate": "paper",
         "finer_to_typeB": "beyond", "rotations_argmax": "beyond", "smaller_to_larger": "beyond"}


def _digest(array: np.ndarray, dtype: type) -> str:
    return hashlib.sha256(np.ascontiguousarray(array, dtype=dtype).tobytes()).hexdigest()


@pytest.mark.parametrize("experiment", sorted(PINNED))
def test_short_run_is_bit_identical_to_the_pinned_one(experiment, tmp_path, capsys):
    source = ROOT / "examples" / f"{FILES[experiment]}.sign"
    code = main(["run", str(source), "--experiment", experiment, "--runs", "2", "--steps", "3000",
                 "--out", str(tmp_path), "-q", "--save-tables"])
    capsys.readouterr()
    assert code == 0
    pinned = PINNED[experiment]
    assert (tmp_path / experiment / "curves.csv").read_text() == pinned["curves"]
    for arm, digests in pinned["tables"].items():
        with np.load(tmp_path / experiment / "tables" / f"{arm}.npz", allow_pickle=False) as saved:
            assert list(saved["q"].shape) == digests["shape"]
            assert _digest(saved["q"], np.float64) == digests["q"], arm
            assert _digest(saved["counts"], np.int64) == digests["counts"], arm
