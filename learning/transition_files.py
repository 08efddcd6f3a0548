"""Saved transitions: ``.transitions.npz`` files of :class:`~semiotics.learning.transitions.Transitions`.

A file holds the six row arrays (``run``, ``state``, ``action``, ``next``,
``reward``, ``count``; int64) and ``meta``, a JSON text with the agent, its
sensors, alphabets and actions and the number of runs. Loading checks all of
it before use (never unpickling); writing is atomic.
"""

from __future__ import annotations

import io
import json
import math
import os
import zipfile
import zlib
from pathlib import Path
from typing import Any

import numpy as np

from semiotics.errors import DataError
from semiotics.files import atomic_write_bytes
from semiotics.learning.tables import array_header, data_error, read_member, read_meta
from semiotics.learning.transitions import COLUMNS, Transitions, describe
from semiotics.limits import current_limits, how_to_raise

__all__ = ["save_transitions", "load_transitions", "check_rows", "FORMAT"]

FORMAT = "semiotics-transitions-1"


def save_transitions(path: str | os.PathLike[str], transitions: Transitions,
                     extra: dict[str, Any] | None = None) -> None:
    """Write transitions atomically (a temporary file renamed into place)."""
    t = transitions
    meta = {"format": FORMAT, "agent": t.agent, "sensors": list(t.sensors), "alphabets": [list(a) for a in t.alphabets],
            "actions": list(t.actions), "runs": t.runs, **(extra or {})}
    buffer = io.BytesIO()
    arrays: dict[str, Any] = {name: np.asarray(getattr(t, name), dtype=np.int64) for name in COLUMNS}
    arrays["meta"] = np.array(json.dumps(meta, sort_keys=True))
    np.savez_compressed(buffer, **arrays)
    atomic_write_bytes(path, buffer.getvalue())


def load_transitions(path: str | os.PathLike[str], observer: Any = None) -> Transitions:
    """Read and check saved transitions; with ``observer``, check they fit that agent.

    Raises
    ------
    DataError
        For a missing or damaged file, missing arrays, arrays that are not
        one-dimensional integers of one length, indexes out of range (runs,
        states, actions, rewards 0/1), counts below 1, rows not sorted or
        repeated, or sensors, alphabets and actions that differ from the observer's.
    """
    shown = os.fspath(path)
    if not Path(path).is_file():
        raise data_error(shown, "no such transitions file")
    try:
        if not zipfile.is_zipfile(path):
            raise data_error(shown, "not a .npz transitions file (the file is not a zip archive)")
        with zipfile.ZipFile(path) as archive:
            return _load_archive(archive, shown, observer)
    except DataError:
        raise
    except RecursionError:
        raise data_error(shown, "damaged transitions description: nested too deeply") from None
    except (ValueError, OSError, zipfile.BadZipFile, zlib.error, EOFError, KeyError, NotImplementedError,
            RuntimeError) as err:
        raise data_error(shown, f"damaged transitions file: {type(err).__name__}: {str(err)[:200]}") from None


def _load_archive(archive: zipfile.ZipFile, shown: str, observer: Any) -> Transitions:
    limits = current_limits()
    names = {n[:-4] for n in archive.namelist() if n.endswith(".npy")}
    missing = ({*COLUMNS, "meta"}) - names
    if missing:
        raise data_error(shown, f"not a semiotics transitions file: missing {', '.join(sorted(missing))}",
                    "transitions are written by semiotics.learning.transition_files.save_transitions")
    headers = {name: array_header(archive, f"{name}.npy") for name in (*COLUMNS, "meta")}
    if any(dtype.hasobject for _, dtype in headers.values()):
        raise data_error(shown, "arrays of Python objects are refused (allow_pickle=False)")
    meta = read_meta(archive, shown)
    if meta.get("format") != FORMAT:
        raise data_error(shown, f"unknown transitions format {str(meta.get('format'))[:40]!r} (expected {FORMAT})")
    try:
        found: dict[str, Any] = {"agent": str(meta["agent"]), "sensors": tuple(str(s) for s in meta["sensors"]),
                    "alphabets": tuple(tuple(str(v) for v in a) for a in meta["alphabets"]),
                    "actions": tuple(str(a) for a in meta["actions"])}
        runs = meta["runs"]
    except (KeyError, TypeError) as err:
        raise data_error(shown, f"damaged transitions description: {type(err).__name__} {err}") from None
    if isinstance(runs, bool) or not isinstance(runs, int) or not 1 <= runs <= limits.max_runs:
        raise data_error(shown, f"damaged transitions description: runs must be 1 .. {limits.max_runs}, not {runs!r}")
    if len(found["sensors"]) != len(found["alphabets"]) or not found["actions"]:
        raise data_error(shown, "damaged transitions description: sensors, alphabets and actions do not fit together")
    if observer is not None:
        mine = describe(observer)
        for key in ("agent", "sensors", "alphabets", "actions"):
            if found[key] != mine[key]:
                raise data_error(shown, f"the transitions' {key} {found[key]} differ from {observer.agent}'s {mine[key]}")
    shape, dtype = headers["run"]
    for name in COLUMNS:
        s, d = headers[name]
        if len(s) != 1 or d.kind not in "iu" or s != shape:
            raise data_error(shown, f"{name} must be a one-dimensional integer array of the length of run "
                               f"{shape}, not {d} {s}")
    rows = shape[0] if shape else 0
    if rows * len(COLUMNS) * 8 > limits.max_memory:
        raise data_error(shown, f"the transitions take {rows * len(COLUMNS) * 8} bytes, above the limit max_memory = "
                           f"{limits.max_memory}", how_to_raise("max_memory"))
    columns = {name: read_member(archive, f"{name}.npy", headers[name][0], headers[name][1], shown).astype(np.int64)
               for name in COLUMNS}
    n_states = math.prod(len(a) for a in found["alphabets"])
    check_rows(shown, columns, runs, n_states, len(found["actions"]))
    return Transitions(found["agent"], found["sensors"], found["alphabets"], found["actions"], runs,
                       *(columns[n] for n in COLUMNS))


def check_rows(shown: str, columns: dict[str, np.ndarray], runs: int, n_states: int, n_actions: int) -> None:
    """Refuse rows (the arrays :data:`~semiotics.learning.transitions.COLUMNS` names) with an index out of
    range (runs, states, actions, rewards 0/1), a count below 1 or above 2^53, or rows not sorted by
    (run, state, action, next, reward) without repeats.

    Raises
    ------
    DataError
        Naming ``shown`` (the file the rows came from).

    Examples
    --------
    >>> rows = {"run": np.array([0, 0]), "state": np.array([1, 1]), "action": np.array([0, 0]),
    ...         "next": np.array([2, 2]), "reward": np.array([0, 1]), "count": np.array([3, 1])}
    >>> check_rows("t.npz", rows, 1, 4, 2)
    >>> check_rows("t.npz", {**rows, "reward": np.array([1, 0])}, 1, 4, 2)
    Traceback (most recent call last):
    ...
    semiotics.errors.DataError: t.npz: error: the rows are not sorted by (run, state, action, next, reward) without repeats
    """
    rows = len(columns["run"])
    for name, high in (("run", runs), ("state", n_states), ("action", n_actions), ("next", n_states), ("reward", 2)):
        values = columns[name]
        if values.size and (values.min() < 0 or values.max() >= high):
            raise data_error(shown, f"{name} holds values outside 0 .. {high - 1}")
    if columns["count"].size and columns["count"].min() < 1:
        raise data_error(shown, "count holds values below 1")
    if columns["count"].size and int(columns["count"].max()) > 2**53:
        raise data_error(shown, "count holds values above 2^53")
    order = np.lexsort(tuple(columns[n] for n in reversed(COLUMNS[:5])))
    if rows and (np.any(order != np.arange(rows)) or _repeated(columns)):
        raise data_error(shown, "the rows are not sorted by (run, state, action, next, reward) without repeats")


def _repeated(columns: dict[str, np.ndarray]) -> bool:
    same = np.ones(len(columns["run"]) - 1, dtype=bool)
    for name in COLUMNS[:5]:
        same &= columns[name][1:] == columns[name][:-1]
    return bool(same.any())
