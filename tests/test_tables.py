"""semiotics.learning.tables: save/load round trip and refusal of bad tables."""

import numpy as np
import pytest

from semiotics import DataError
from semiotics.learning.tables import load_table, save_result, save_table
from semiotics.logic.inference import evaluate
from semiotics.network.actions import PAPER_ACTIONS
from semiotics.worlds.observe import build_observer
from tests.conftest import train_agent


@pytest.fixture(scope="module")
def result(paper_model):
    return train_agent(paper_model, "typeB", "greedy", "paper", steps=3000, runs=2, seed=3)


def test_round_trip_keeps_arrays_and_description(tmp_path, result, paper_model):
    path = tmp_path / "t.npz"
    save_result(path, result, run=1)
    observer = build_observer(evaluate(paper_model), "typeB", paper_model.world("paper"))
    table = load_table(path, observer)
    assert np.array_equal(table.q, result.q[1]) and np.array_equal(table.counts, result.counts[1])
    assert table.agent == "typeB" and table.sensors == ("S1", "S2", "S3", "S4", "S5")
    assert table.meta["learner"]["alpha"] == 0.1 and table.meta["seed"] == 3 and table.runs is None
    save_result(tmp_path / "all.npz", result)
    assert load_table(tmp_path / "all.npz", observer).runs == 2


def _render(err):
    return err.value.render().splitlines()[0]


def test_a_table_for_other_sensors_is_rejected(tmp_path, result, paper_model):
    path = tmp_path / "b.npz"
    save_result(path, result, run=0)
    observer_a = build_observer(evaluate(paper_model), "typeA", paper_model.world("paper"))
    with pytest.raises(DataError) as err:
        load_table(path, observer_a)
    assert _render(err) == f"{path}: error: the table is for typeB (S1, S2, S3, S4, S5), not for typeA (S1, S2, S3, S4, S5, S6, S7, S8, S9)"


def test_wrong_shapes_are_rejected(tmp_path):
    path = tmp_path / "w.npz"
    save_table(path, np.zeros((1, 3, 3, 3, 4)), np.zeros((1, 3, 3, 3, 4), np.int64), agent="typeB",
               sensors=("S1", "S2", "S3", "S4", "S5"), alphabets=(("a",),) + (("f", "o", "e"),) * 4,
               actions=PAPER_ACTIONS)
    with pytest.raises(DataError, match="q has shape"):
        load_table(path)
    save_table(path, np.zeros((1, 3, 5)), np.zeros((1, 3, 4), np.int64), agent="t",
               sensors=("S1", "S2"), alphabets=(("a",), ("f", "o", "e")), actions=PAPER_ACTIONS)
    with pytest.raises(DataError, match="counts has shape"):
        load_table(path)


def test_pickled_object_arrays_are_refused(tmp_path):
    path = tmp_path / "p.npz"
    np.savez(path, q=np.array([{"evil": 1}], dtype=object), counts=np.zeros(1), meta=np.array("{}"))
    with pytest.raises(DataError) as err:
        load_table(path)
    assert "allow_pickle=False" in err.value.render()


def test_missing_damaged_and_foreign_files(tmp_path):
    with pytest.raises(DataError, match="no such table file"):
        load_table(tmp_path / "none.npz")
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"not a zip at all")
    with pytest.raises(DataError, match="not a .npz table"):
        load_table(junk)
    other = tmp_path / "other.npz"
    np.savez(other, x=np.zeros(3))
    with pytest.raises(DataError, match="missing counts, meta, q"):
        load_table(other)


def test_a_failed_save_leaves_the_old_file(tmp_path, result, monkeypatch):
    path = tmp_path / "keep.npz"
    save_result(path, result, run=0)
    before = path.read_bytes()

    def broken(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(np, "savez_compressed", broken)
    with pytest.raises(OSError):
        save_result(path, result, run=1)
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep.npz"]
