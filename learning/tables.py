"""Saved tables: ``.npz`` files with ``q``, ``counts`` and what made them.

A file holds the arrays ``q`` (float64) and ``counts`` (int64) of shape
(|alphabet 1|, ..., |alphabet k|, n_actions), optionally with a leading runs
axis, and ``meta``: a JSON text with the agent, its sensors and alphabets, its
actions (in table order; a table written before actions were recorded has the
paper's five), the learner settings and the seed. Loading checks all of it (and never unpickles:
``allow_pickle=False``); writing is atomic.
"""

from __future__ import annotations

import io
import json
import os
import zipfile
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from semiotics.errors import DataError
from semiotics.files import atomic_write_bytes
from semiotics.network.actions import PAPER_ACTIONS
from semiotics.positions import Position

if TYPE_CHECKING:
    from semiotics.learning.train import Result
    from semiotics.worlds.observe import Observer

__all__ = ["Table", "save_table", "load_table", "save_result", "FORMAT"]

FORMAT = "semiotics-table-1"


@dataclass(frozen=True, eq=False)
class Table:
    """A loaded table and its description."""

    q: np.ndarray
    counts: np.ndarray
    agent: str
    sensors: tuple[str, ...]
    alphabets: tuple[tuple[str, ...], ...]
    actions: tuple[str, ...]
    meta: dict[str, Any]

    @property
    def runs(self) -> int | None:
        """The size of the leading runs axis, or None for one table."""
        return self.q.shape[0] if self.q.ndim == len(self.sensors) + 2 else None


def save_table(path: str | os.PathLike[str], q: np.ndarray, counts: np.ndarray, *, agent: str,
               sensors: tuple[str, ...], alphabets: tuple[tuple[str, ...], ...], actions: tuple[str, ...],
               extra: dict[str, Any] | None = None) -> None:
    """Write a table atomically (a temporary file renamed into place)."""
    meta = {"format": FORMAT, "agent": agent, "sensors": list(sensors), "alphabets": [list(a) for a in alphabets],
            "actions": list(actions), **(extra or {})}
    buffer = io.BytesIO()
    np.savez_compressed(buffer, q=np.asarray(q, dtype=np.float64), counts=np.asarray(counts, dtype=np.int64),
                        meta=np.array(json.dumps(meta, sort_keys=True)))
    data = buffer.getvalue()
    atomic_write_bytes(path, data)


def save_result(path: str | os.PathLike[str], result: Result, run: int | None = None) -> None:
    """Save the tables of a training result (every run, or one)."""
    q = result.q if run is None else result.q[run]
    counts = result.counts if run is None else result.counts[run]
    extra = {"learner": {k: (str(v) if k == "init" else v) for k, v in asdict(result.learner).items() if k != "position"},
             "world": result.world.name, "steps": result.steps, "seed": result.seed,
             "run": run, "runs": None if run is not None else result.runs}
    save_table(path, q, counts, agent=result.agent, sensors=result.sensors, alphabets=result.alphabets,
               actions=result.actions, extra=extra)


def _fail(path: str, message: str, hint: str | None = None) -> DataError:
    return DataError(message, Position(path, 0, 0), hint)


def load_table(path: str | os.PathLike[str], observer: Observer | None = None) -> Table:
    """Read and check a saved table; with ``observer``, check it fits that agent.

    Raises
    ------
    DataError
        For a missing or damaged file, missing arrays, arrays of objects,
        shapes that disagree, or sensors and alphabets that differ from the
        observer's.
    """
    shown = os.fspath(path)
    if not Path(path).is_file():
        raise _fail(shown, "no such table file")
    try:
        with np.load(path, allow_pickle=False) as archive:
            names = set(archive.files)
            missing = {"q", "counts", "meta"} - names
            if missing:
                raise _fail(shown, f"not a semiotics table: missing {', '.join(sorted(missing))}",
                            "tables are written by 'semiotics run --save-tables' or semiotics.learning.tables.save_table")
            q, counts, meta_text = archive["q"], archive["counts"], archive["meta"]
    except DataError:
        raise
    except ValueError as err:
        raise _fail(shown, f"unreadable table: {err}",
                    "arrays of Python objects are refused (allow_pickle=False)") from None
    except (OSError, zipfile.BadZipFile, EOFError) as err:
        raise _fail(shown, f"not a readable .npz file: {err}") from None
    try:
        meta = json.loads(str(meta_text))
        agent = str(meta["agent"])
        sensors = tuple(str(s) for s in meta["sensors"])
        alphabets = tuple(tuple(str(v) for v in a) for a in meta["alphabets"])
        actions = tuple(str(a) for a in meta.get("actions", PAPER_ACTIONS))
    except (ValueError, KeyError, TypeError) as err:
        raise _fail(shown, f"damaged table description: {err}") from None
    if meta.get("format") != FORMAT:
        raise _fail(shown, f"unknown table format {meta.get('format')!r} (expected {FORMAT})")
    if not np.issubdtype(q.dtype, np.floating) or not np.issubdtype(counts.dtype, np.integer):
        raise _fail(shown, f"q must hold floats and counts integers, not {q.dtype} and {counts.dtype}")
    shape = tuple(len(a) for a in alphabets) + (len(actions),)
    if len(sensors) != len(alphabets) or q.shape[-len(shape):] != shape or q.ndim not in (len(shape), len(shape) + 1):
        raise _fail(shown, f"q has shape {q.shape}, but {agent}'s sensors and actions give {shape}")
    if counts.shape != q.shape:
        raise _fail(shown, f"counts has shape {counts.shape}, but q has {q.shape}")
    if not np.all(np.isfinite(q)):
        raise _fail(shown, "q holds values that are not finite")
    if (counts < 0).any():
        raise _fail(shown, "counts holds negative values")
    if observer is not None:
        expected = tuple(observer.sensors), tuple(a for _, a in observer.axes)
        if agent != observer.agent or sensors != expected[0] or alphabets != expected[1]:
            raise _fail(
                shown,
                f"the table is for {agent} ({', '.join(sensors)}), not for {observer.agent} "
                f"({', '.join(observer.sensors)})" if sensors != expected[0] or agent != observer.agent
                else f"the table's alphabets {alphabets} differ from {observer.agent}'s {expected[1]}",
            )
    if observer is not None and actions != observer.actions.names:
        raise _fail(shown, f"the table's actions ({', '.join(actions)}) differ from {observer.agent}'s "
                           f"({', '.join(observer.actions.names)})")
    return Table(q, counts, agent, sensors, alphabets, actions, meta)
