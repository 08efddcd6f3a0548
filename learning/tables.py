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
import math
import os
import zipfile
import zlib
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from semiotics.errors import DataError
from semiotics.files import atomic_write_bytes, json_depth_ok
from semiotics.limits import FLOAT_LIMIT, check_table_entries, current_limits, how_to_raise
from semiotics.network.actions import PAPER_ACTIONS
from semiotics.positions import Position

if TYPE_CHECKING:
    from semiotics.learning.train import Result
    from semiotics.worlds.sensing import Observer

__all__ = ["Table", "save_table", "load_table", "save_result", "FORMAT", "data_error", "read_meta", "array_header",
           "read_member"]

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


def data_error(path: str, message: str, hint: str | None = None) -> DataError:
    """A :class:`DataError` about a saved file (positioned at the file)."""
    return DataError(message, Position(path, 0, 0), hint)




def read_meta(archive: zipfile.ZipFile, shown: str) -> dict[str, Any]:
    """The JSON description ``meta`` of an archive, bounded in size and depth."""
    limits = current_limits()
    info = archive.getinfo("meta.npy")
    # numpy stores the text as UTF-32: four bytes a character, and a header.
    if info.file_size > 4 * limits.max_json_bytes + 4096:
        raise data_error(shown, f"the table description is larger than the limit of {limits.max_json_bytes} bytes",
                    how_to_raise("max_json_bytes"))
    with archive.open(info) as handle:
        meta_array = np.lib.format.read_array(handle, allow_pickle=False)
    if meta_array.dtype.kind not in "US" or meta_array.shape != ():
        raise data_error(shown, f"damaged table description: a text was expected, not {meta_array.dtype} {meta_array.shape}")
    text = str(meta_array)
    if not json_depth_ok(text, limits.max_json_depth):
        raise data_error(shown, f"damaged table description: JSON nested more than {limits.max_json_depth} deep",
                    how_to_raise("max_json_depth"))
    meta = json.loads(text)
    if not isinstance(meta, dict):
        raise data_error(shown, "damaged table description: a JSON object was expected")
    return meta


def array_header(archive: zipfile.ZipFile, member: str) -> tuple[tuple[int, ...], np.dtype[Any]]:
    """The shape and dtype an ``.npy`` member declares, read without reading its data.

    numpy parses the header as a Python literal; on a damaged header it raises
    whatever its parser does (SyntaxError, tokenize.TokenError, ...): every
    such failure is a ValueError here.
    """
    with archive.open(member) as handle:
        try:
            version = np.lib.format.read_magic(handle)
            if version == (1, 0):
                shape, _, dtype = np.lib.format.read_array_header_1_0(handle)
            elif version in ((2, 0), (3, 0)):
                shape, _, dtype = np.lib.format.read_array_header_2_0(handle)
            else:  # pragma: no cover - read_magic refuses others
                raise ValueError(f"unknown .npy version {version}")
        except (zipfile.BadZipFile, zlib.error, OSError, EOFError):
            raise
        except Exception as err:  # noqa: BLE001 - any parser failure on untrusted bytes
            raise ValueError(f"{member}: damaged .npy header ({type(err).__name__})") from None
    return tuple(int(n) for n in shape), dtype


def read_member(archive: zipfile.ZipFile, member: str, shape: tuple[int, ...], dtype: np.dtype[Any],
                shown: str) -> np.ndarray:
    """One array of an archive, refused when it decompresses to more than its header declares."""
    info = archive.getinfo(member)
    expected = math.prod(shape) * dtype.itemsize
    # The zip directory gives the size once decompressed: a member larger than
    # its header says (a zip bomb, or padding) is refused before decompressing.
    if info.file_size > expected + 65536:
        raise data_error(shown, f"{member} holds {info.file_size} bytes once decompressed, but its header "
                           f"declares {expected} bytes of data")
    with archive.open(info) as handle:
        return np.lib.format.read_array(handle, allow_pickle=False)


def _shape_of(meta: dict[str, Any], shown: str) -> tuple[str, tuple[str, ...], tuple[tuple[str, ...], ...],
                                                        tuple[str, ...]]:
    try:
        agent = str(meta["agent"])
        sensors = tuple(str(s) for s in meta["sensors"])
        alphabets = tuple(tuple(str(v) for v in a) for a in meta["alphabets"])
        actions = tuple(str(a) for a in meta.get("actions", PAPER_ACTIONS))
    except (KeyError, TypeError) as err:
        raise data_error(shown, f"damaged table description: {type(err).__name__} {err}") from None
    if meta.get("format") != FORMAT:
        raise data_error(shown, f"unknown table format {str(meta.get('format'))[:40]!r} (expected {FORMAT})")
    return agent, sensors, alphabets, actions


def load_table(path: str | os.PathLike[str], observer: Observer | None = None) -> Table:
    """Read and check a saved table; with ``observer``, check it fits that agent.

    The file is read defensively: the zip directory and each array's header
    are checked (names, dtypes, shapes against the description and the
    observer, sizes against the limits) before any array is decompressed, and
    the JSON description is bounded in size and depth.

    Raises
    ------
    DataError
        For a missing or damaged file, a file that is not a ``.npz`` archive,
        missing arrays, arrays of objects, shapes that disagree, no runs,
        values that are not finite (or so large that averaging them would
        overflow), or sensors and alphabets that differ from the observer's.
    """
    shown = os.fspath(path)
    if not Path(path).is_file():
        raise data_error(shown, "no such table file")
    try:
        with open(path, "rb") as handle:
            magic = handle.read(6)
        if magic == b"\x93NUMPY":
            raise data_error(shown, "a .npy array, not a .npz table", "tables are .npz archives of q, counts and meta")
        if not zipfile.is_zipfile(path):
            raise data_error(shown, "not a .npz table (the file is not a zip archive)")
        with zipfile.ZipFile(path) as archive:
            return _load_archive(archive, shown, observer)
    except DataError:
        raise
    except RecursionError:
        raise data_error(shown, "damaged table description: nested too deeply") from None
    except (ValueError, OSError, zipfile.BadZipFile, zlib.error, EOFError, KeyError, NotImplementedError,
            RuntimeError) as err:
        raise data_error(shown, f"damaged table file: {type(err).__name__}: {str(err)[:200]}") from None


def _load_archive(archive: zipfile.ZipFile, shown: str, observer: Observer | None) -> Table:
    limits = current_limits()
    names = set(archive.namelist())
    missing = {"q", "counts", "meta"} - {n[:-4] for n in names if n.endswith(".npy")}
    if missing:
        raise data_error(shown, f"not a semiotics table: missing {', '.join(sorted(missing))}",
                    "tables are written by 'semiotics run --save-tables' or semiotics.learning.tables.save_table")
    headers = {name: array_header(archive, f"{name}.npy") for name in ("q", "counts", "meta")}
    if any(dtype.hasobject for _, dtype in headers.values()):
        raise data_error(shown, "arrays of Python objects are refused (allow_pickle=False)")
    meta = read_meta(archive, shown)
    agent, sensors, alphabets, actions = _shape_of(meta, shown)
    if observer is not None:
        expected = tuple(observer.sensors), tuple(a for _, a in observer.axes)
        if agent != observer.agent or sensors != expected[0] or alphabets != expected[1]:
            raise data_error(
                shown,
                f"the table is for {agent} ({', '.join(sensors)}), not for {observer.agent} "
                f"({', '.join(observer.sensors)})" if sensors != expected[0] or agent != observer.agent
                else f"the table's alphabets {alphabets} differ from {observer.agent}'s {expected[1]}",
            )
    if observer is not None and actions != observer.actions.names:
        raise data_error(shown, f"the table's actions ({', '.join(actions)}) differ from {observer.agent}'s "
                           f"({', '.join(observer.actions.names)})")
    if len(sensors) != len(alphabets):
        raise data_error(shown, f"the description lists {len(sensors)} sensors but {len(alphabets)} alphabets")
    shape = tuple(len(a) for a in alphabets) + (len(actions),)
    check_table_entries(agent, shape, Position(shown, 0, 0))
    (q_shape, q_dtype), (c_shape, c_dtype) = headers["q"], headers["counts"]
    if q_dtype.kind != "f" or c_dtype.kind not in "iu":
        raise data_error(shown, f"q must hold floats and counts integers, not {q_dtype} and {c_dtype}")
    if q_shape[-len(shape):] != shape or len(q_shape) not in (len(shape), len(shape) + 1):
        raise data_error(shown, f"q has shape {q_shape}, but {agent}'s sensors and actions give {shape}")
    if c_shape != q_shape:
        raise data_error(shown, f"counts has shape {c_shape}, but q has {q_shape}")
    if len(q_shape) == len(shape) + 1:
        if q_shape[0] == 0:
            raise data_error(shown, "the table holds no runs (its leading axis is empty)")
        if q_shape[0] > limits.max_runs:
            raise data_error(shown, f"the table holds {q_shape[0]} runs, above the limit max_runs = {limits.max_runs}",
                        how_to_raise("max_runs"))
    size = math.prod(q_shape) * (q_dtype.itemsize + c_dtype.itemsize)
    if size > limits.max_memory:
        raise data_error(shown, f"the table takes {size} bytes, above the limit max_memory = {limits.max_memory}",
                    how_to_raise("max_memory"))
    q = read_member(archive, "q.npy", q_shape, q_dtype, shown).astype(np.float64, copy=False)
    counts = read_member(archive, "counts.npy", c_shape, c_dtype, shown)
    if not np.all(np.isfinite(q)):
        raise data_error(shown, "q holds values that are not finite")
    if q.size and float(np.max(np.abs(q))) > FLOAT_LIMIT:
        raise data_error(shown, f"q holds values beyond +-{FLOAT_LIMIT:g}, which overflow when averaged")
    if (counts < 0).any():
        raise data_error(shown, "counts holds negative values")
    if counts.size and int(counts.max()) > 2**53:
        raise data_error(shown, "counts holds values above 2^53, which are not exact as weights")
    return Table(q, counts.astype(np.int64, copy=False), agent, sensors, alphabets, actions, meta)
