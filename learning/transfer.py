"""The paper's transfer functions, as array operations over a mapping's axes.

Eq. 5 (``average``): ``Q_t(s_t, a)`` is the mean of ``Q_s(s_s, a)`` over the
source states ``s_t`` generates, counting only entries the source experienced
(visit count ``c(s_s, a) > 0``). Eq. 6 (``weighted``): the visit-weighted mean
``sum c Q / sum c``. A target entry with no experienced source entry keeps its
initial value.

The source table is transposed so that the axes matched to target axes come
first, in target order, then the action axis, then the free source axes, which
are flattened and reduced over: no Python loop over states.
"""

from __future__ import annotations

import numpy as np

from grammar.errors import ConfigurationError, DataError
from semiotics.mapping import Mapping
from worlds.objects import N_ACTIONS

__all__ = ["transfer", "aggregate", "METHODS"]

METHODS = ("average", "weighted")


def _grouped(table: np.ndarray, mapping: Mapping) -> np.ndarray:
    """Source table as (*target_shape, n_actions, n_generated)."""
    k = len(mapping.source_axes)
    order = (*mapping.target_to_source, k, *mapping.free_source_axes)
    moved = np.transpose(table, order)
    return moved.reshape((*mapping.target_shape, table.shape[-1], -1))


def transfer(q: np.ndarray, counts: np.ndarray, mapping: Mapping, method: str = "average",
             initial: np.ndarray | None = None) -> np.ndarray:
    """The target's initial table from a source table and its visit counts.

    Parameters
    ----------
    q, counts
        The source's table and visit counts, shape (*source_shape, n_actions).
    mapping
        From :meth:`semiotics.Model.mapping` (source, target).
    method
        ``average`` (Eq. 5) or ``weighted`` (Eq. 6).
    initial
        The target's initial table (shape (*target_shape, n_actions)); entries
        with no experienced source entry keep it. Default zeros.

    Examples
    --------
    >>> from semiotics import load
    >>> m = load("examples/paper.sign").mapping("typeA", "typeB")
    >>> q = np.ones(m.source_shape + (5,)); c = np.zeros(q.shape, int); c[0, 0, 0, 0, 0, 0, 0, 0, 0, 2] = 3
    >>> t = transfer(q * 2, c, m, initial=np.full(m.target_shape + (5,), -1.0))
    >>> t[0, 0, 0, 0, 0, 2], t[0, 0, 0, 0, 0, 1]
    (np.float64(2.0), np.float64(-1.0))
    """
    if method not in METHODS:
        raise ConfigurationError(f"unknown transfer method '{method}'", None, "methods: average, weighted")
    expected = (*mapping.source_shape, N_ACTIONS)
    if q.shape != expected or counts.shape != expected:
        raise DataError(f"the source table of {mapping.source} must have shape {expected}, not {q.shape} "
                        f"(counts {counts.shape})")
    target_shape = (*mapping.target_shape, N_ACTIONS)
    base = np.zeros(target_shape) if initial is None else np.asarray(initial, dtype=np.float64)
    if base.shape != target_shape:
        raise DataError(f"the initial table of {mapping.target} must have shape {target_shape}, not {base.shape}")
    values = _grouped(np.asarray(q, dtype=np.float64), mapping)
    visits = _grouped(np.asarray(counts), mapping)
    if method == "average":
        weight = (visits > 0).astype(np.float64)
    else:
        weight = visits.astype(np.float64)
    total = weight.sum(axis=-1)
    summed = (values * weight).sum(axis=-1)
    out = base.copy()
    seen = total > 0
    out[seen] = summed[seen] / total[seen]
    return out


def aggregate(q: np.ndarray, counts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Combine K tables of one agent (leading axis K): the visit-weighted mean of
    Q where any was visited (else the plain mean), and the summed counts."""
    q = np.asarray(q, dtype=np.float64)
    counts = np.asarray(counts)
    total = counts.sum(axis=0)
    weighted = (q * counts).sum(axis=0)
    mean = q.mean(axis=0)
    out = np.where(total > 0, weighted / np.maximum(total, 1), mean)
    return out, total
