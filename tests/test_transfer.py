"""semiotics.learning.transfer: the array transfer equals a brute-force loop over generates."""

import itertools

import numpy as np
import pytest

from semiotics import ConfigurationError, DataError, load
from semiotics.learning.transfer import aggregate, transfer
from semiotics.logic.inference import evaluate
from semiotics.network.mapping import build_mapping
from tests.conftest import PAPER


def brute_force(q, counts, mapping, method, initial):
    index = {s: i for i, s in enumerate(itertools.product(*(a.alphabet for a in mapping.source_axes)))}
    qf = q.reshape(-1, q.shape[-1])
    cf = counts.reshape(-1, counts.shape[-1])
    out = initial.copy().reshape(-1, q.shape[-1])
    for t, target in enumerate(mapping.target_states()):
        rows = [index[s] for s in mapping.generates(target)]
        for a in range(q.shape[-1]):
            if method == "average":
                used = [qf[r, a] for r in rows if cf[r, a] > 0]
                if used:
                    out[t, a] = sum(used) / len(used)
            else:
                weight = sum(cf[r, a] for r in rows)
                if weight > 0:
                    out[t, a] = sum(cf[r, a] * qf[r, a] for r in rows) / weight
    return out.reshape(initial.shape)


@pytest.mark.parametrize("method", ["average", "weighted"])
@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("zero_fraction", [0.0, 0.7, 0.995])
def test_array_transfer_equals_brute_force(method, seed, zero_fraction, paper_model):
    m = build_mapping(evaluate(paper_model), "typeA", "typeB")
    rng = np.random.default_rng(seed)
    shape = m.source_shape + (5,)
    q = rng.normal(size=shape)
    counts = rng.integers(1, 50, size=shape) * (rng.random(shape) >= zero_fraction)
    initial = rng.uniform(size=m.target_shape + (5,))
    got = transfer(q, counts, m, method, initial)
    want = brute_force(q, counts, m, method, initial)
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)
    untouched = counts.reshape(1, 3, 3, 3, 3, -1, 5).sum(axis=5) == 0
    assert np.array_equal(got[untouched], initial[untouched])


def test_transfer_with_reordered_sensors_matches_brute_force():
    text = PAPER.read_text() + "\nsign twisted { percept S4, S1, S3 }\n"
    m = build_mapping(evaluate(load(text)), "typeA", "twisted")
    rng = np.random.default_rng(3)
    q = rng.normal(size=m.source_shape + (5,))
    counts = rng.integers(0, 3, size=q.shape)
    initial = np.zeros(m.target_shape + (5,))
    np.testing.assert_allclose(transfer(q, counts, m, "average", initial), brute_force(q, counts, m, "average", initial))


def test_transfer_checks_its_inputs(paper_model):
    m = build_mapping(evaluate(paper_model), "typeA", "typeB")
    with pytest.raises(ConfigurationError):
        transfer(np.zeros(m.source_shape + (5,)), np.zeros(m.source_shape + (5,)), m, "median")
    with pytest.raises(DataError, match="must have shape"):
        transfer(np.zeros((3, 5)), np.zeros((3, 5)), m)


def test_aggregate_weights_by_counts():
    q = np.array([[1.0, 5.0], [3.0, 7.0]])
    c = np.array([[1, 0], [3, 0]])
    mean, total = aggregate(q, c)
    assert mean.tolist() == [2.5, 6.0] and total.tolist() == [4, 0]


def test_counting_nonzero_values_matches_brute_force(paper_model):
    m = build_mapping(evaluate(paper_model), "typeA", "typeB")
    rng = np.random.default_rng(9)
    q = rng.normal(size=m.source_shape + (5,)) * (rng.random(m.source_shape + (5,)) < 0.5)
    counts = rng.integers(0, 3, size=q.shape)
    initial = np.zeros(m.target_shape + (5,))
    got = transfer(q, counts, m, "average", initial, counting="nonzero")
    # brute force: "nonzero" means Q != 0, whatever the visits
    want = brute_force(q, (q != 0).astype(int), m, "average", initial)
    np.testing.assert_allclose(got, want, atol=1e-12)
    assert not np.allclose(got, transfer(q, counts, m, "average", initial))
