"""An experiment's completed runs, kept as they finish: ``OUT/NAME/runs/run_NNNNN.npz`` and ``key.txt``.

Each run file holds the run's arrays (``curve_ARM``; ``q_ARM``, ``counts_ARM``
with saved tables; ``transitions_ARM``, the run's (state, action, next state,
reward, count) rows, with saved transitions) and a stamp: its run index, the experiment's seed, the
experiment's key (:func:`~semiotics.learning.experiments.provenance.checkpoint_key`)
and an HMAC-SHA256 of its arrays. On resume every file is checked against all
of them before it is kept (:func:`prepare_runs`). While an experiment runs, its
output folder is locked (:func:`lock_folder`).

The threat model: whoever can write into the output folder (a shared results
folder) must not be able to plant a run file that ``--resume`` keeps. The
experiment's key is no secret (it is a digest of the settings and inputs, and
``key.txt`` sits beside the runs), so the HMAC is keyed by a **secret of the
user**, 32 random bytes in a file of the user's configuration folder
(:func:`checkpoint_secret`; ``SEMIOTICS_CHECKPOINT_SECRET`` names another file),
created readable by its owner only, never through a link. A run file made by
another user, on another machine, or forged with the experiment's key fails
the digest: it is computed again with a warning, or refused with ``--strict``.
Someone who can read your configuration folder can forge your checkpoints;
nobody else can.
"""

from __future__ import annotations

import hashlib
import hmac
import io
import os
import re
import secrets
import shutil
import stat
import warnings
import zipfile
import zlib
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from semiotics.errors import ConfigurationError, DataError
from semiotics.files import (
    atomic_write_bytes,
    atomic_write_text,
    cannot_write,
    open_lock,
    output_directory,
    read_regular,
)
from semiotics.limits import current_limits
from semiotics.positions import Position

__all__ = ["write_run", "load_run", "prepare_runs", "read_key", "save_run", "lock_folder"]


#: Bytes of the user's checkpoint secret.
_SECRET_BYTES = 32
_SECRETS: dict[str, bytes] = {}


def checkpoint_secret() -> bytes:
    """The user's secret that keys the run files' digests (created on first use).

    It is the file ``SEMIOTICS_CHECKPOINT_SECRET`` names, else ``checkpoint.secret``
    in the user's configuration folder (``platformdirs``), outside every output
    folder. It is created with mode 0600 by a rename of a complete file (two
    processes creating it at once agree on one), and read only if it is a
    regular file, not a link, owned by the user and private to them.

    Raises
    ------
    ConfigurationError
        When the file is a link, not a regular file, not the user's, readable by
        others, or of the wrong size.
    """
    path = os.environ.get("SEMIOTICS_CHECKPOINT_SECRET")
    if not path:
        from platformdirs import user_config_dir

        path = os.path.join(user_config_dir("semiotics", appauthor=False), "checkpoint.secret")
    found = _SECRETS.get(path)
    if found is not None:
        return found
    hint = (f"if {path} is a secret this project made, delete it (a new one is made; run files signed "
            "with the old one are computed again); else point SEMIOTICS_CHECKPOINT_SECRET at a private file")
    # Never blocking: a FIFO planted there is refused by the fstat below, not waited on.
    flags = os.O_RDONLY | os.O_NOFOLLOW | getattr(os, "O_CLOEXEC", 0) | getattr(os, "O_NONBLOCK", 0)
    try:
        fd = os.open(path, flags)
    except FileNotFoundError:
        _create_secret(path)
        fd = os.open(path, flags)
    except OSError as err:
        raise ConfigurationError(f"cannot read the checkpoint secret {path}: {err.strerror or err}", None,
                                 hint) from None
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            raise ConfigurationError(f"the checkpoint secret {path} is not a regular file", None, hint)
        if hasattr(os, "getuid") and (info.st_uid != os.getuid() or info.st_mode & 0o077):
            raise ConfigurationError(f"the checkpoint secret {path} is not private to you (owner {info.st_uid}, "
                                     f"mode {stat.S_IMODE(info.st_mode):o})", None, hint)
        try:
            secret = os.read(fd, _SECRET_BYTES + 1)
        except OSError as err:
            raise ConfigurationError(f"cannot read the checkpoint secret {path}: {err.strerror or err}", None,
                                     hint) from None
    finally:
        os.close(fd)
    if len(secret) != _SECRET_BYTES:
        raise ConfigurationError(f"the checkpoint secret {path} holds {len(secret)} bytes, not {_SECRET_BYTES}",
                                 None, hint)
    _SECRETS[path] = secret
    return secret


def _create_secret(path: str) -> None:
    """Write a new secret at ``path``: a private temporary file, linked into place unless one is there."""
    folder = os.path.dirname(path) or "."
    os.makedirs(folder, mode=0o700, exist_ok=True)
    temporary = os.path.join(folder, f".checkpoint.secret.{os.getpid()}.{secrets.token_hex(4)}")
    fd = os.open(temporary, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW, 0o600)
    try:
        os.write(fd, secrets.token_bytes(_SECRET_BYTES))
        os.fsync(fd)
    finally:
        os.close(fd)
    try:
        os.link(temporary, path)  # fails if another process made one first: theirs is kept
    except FileExistsError:
        pass
    finally:
        os.unlink(temporary)


def _digest(key: str, index: int, seed: int, data: Mapping[str, np.ndarray]) -> str:
    """HMAC-SHA256, keyed by the user's secret, of the experiment's key and a run's index, seed and
    arrays (names, dtypes, shapes, bytes).

    Examples
    --------
    >>> a = {"curve_target": np.zeros(3)}
    >>> _digest("k", 0, 4, a) == _digest("k", 0, 4, {"curve_target": np.zeros(3)})
    True
    >>> _digest("k", 0, 4, a) == _digest("k", 0, 4, {"curve_target": np.ones(3)})
    False
    """
    mac = hmac.new(checkpoint_secret(), digestmod=hashlib.sha256)
    mac.update(f"key {key}\nrun {index} seed {seed}\n".encode())
    for name in sorted(data):
        array = np.ascontiguousarray(data[name])
        mac.update(f"{name} {array.dtype.str} {array.shape}\n".encode())
        mac.update(array.tobytes())
    return mac.hexdigest()


def write_run(path: Path, data: dict[str, np.ndarray], index: int, seed: int, key: str) -> None:
    """Save a run's arrays at ``path``, atomically, with its stamp (index, seed, key, keyed digest)."""
    buffer = io.BytesIO()
    # What made the file, checked on --resume: its run, the experiment's seed, the key, and a
    # digest of the arrays keyed by the key (an array rewritten afterwards no longer matches).
    stamp = {"meta_run": np.int64(index), "meta_seed": np.int64(seed), "meta_key": np.array(key),
             "meta_digest": np.array(_digest(key, index, seed, data))}
    np.savez(buffer, **data, **stamp)  # type: ignore[arg-type]
    atomic_write_bytes(path, buffer.getvalue())


def load_run(path: Path, index: int, seed: int, key: str,
              expected: dict[str, tuple[tuple[int, ...], np.dtype[Any]]]) -> dict[str, np.ndarray]:
    """A run file's arrays, after checking it is the run ``index`` of this experiment.

    Raises
    ------
    DataError
        Naming the file: damaged, made by another experiment or run, or holding
        arrays of the wrong names, types, shapes or values.
    """
    def bad(reason: str) -> DataError:
        return DataError(f"{path}: {reason}", Position(str(path), 0, 0))

    names = {*expected, "meta_run", "meta_seed", "meta_key", "meta_digest"}
    try:
        # A regular file, not a link or a FIFO, checked before a byte is read; within the memory limit.
        content = read_regular(path, current_limits().max_memory)
        with np.load(io.BytesIO(content), allow_pickle=False) as archive:
            files = set(archive.files)
            if files != names:
                missing, extra = sorted(names - files), sorted(files - names)
                raise bad("not a run file of this experiment"
                          + (f": missing {', '.join(missing)}" if missing else "")
                          + (f": unexpected {', '.join(extra)}" if extra else ""))
            stamp = (int(archive["meta_run"]), int(archive["meta_seed"]), str(archive["meta_key"]))
            if stamp[2] != key:
                raise bad("made by another experiment or other settings (its key differs)")
            if stamp[:2] != (index, seed):
                raise bad(f"holds run {stamp[0]} of seed {stamp[1]}, not run {index} of seed {seed}")
            data = {}
            for name, (shape, dtype) in expected.items():
                array = archive[name]
                if len(array.shape) != len(shape) or any(e not in (-1, f) for e, f in zip(shape, array.shape, strict=True)):
                    shown = str(shape).replace("-1", "any")
                    raise bad(f"{name} has shape {array.shape}, not {shown}")
                if array.dtype != dtype:
                    raise bad(f"{name} holds {array.dtype}, not {dtype}")
                if not np.all(np.isfinite(array)):
                    raise bad(f"{name} holds values that are not finite")
                if name.startswith(("curve_", "counts_", "transitions_")) and (array < 0).any():
                    raise bad(f"{name} holds negative values")
                data[name] = array
            digest = archive["meta_digest"]
            if digest.dtype.kind != "U" or digest.shape != () or not hmac.compare_digest(
                    str(digest), _digest(key, index, seed, data)):
                raise bad("its arrays do not match its digest (rewritten after it was saved, or saved by another "
                          "user or on another machine)")
            return data
    except DataError:
        raise
    except (OSError, ValueError, TypeError, EOFError, KeyError, zipfile.BadZipFile, zlib.error, RuntimeError) as err:
        raise bad(f"damaged run file ({type(err).__name__}: {str(err)[:120]})") from None


_RUN_FILE = re.compile(r"run_(\d{5})\.npz")


def lock_folder(directory: Path) -> Any:
    """Hold an exclusive lock on the experiment's output folder (one writer at a time).

    Returns the open lock file (closing it releases the lock). Where ``fcntl``
    is missing (Windows) the folder is not locked.

    Raises
    ------
    ConfigurationError
        When the folder cannot be written, or another process holds the lock
        (the error names its process id).
    """
    output_directory(directory.parent, directory.name)  # a real folder, not a link, below --out
    handle = open_lock(directory / ".lock")  # never through a link planted there
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not POSIX
        return handle
    try:
        fcntl.flock(handle.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        handle.seek(0)
        holder = handle.read().strip() or "unknown"
        handle.close()
        raise ConfigurationError(
            f"{directory} is being written by another process (pid {holder})", None,
            "wait for it to finish, or give another --out",
        ) from None
    handle.seek(0)
    handle.truncate()
    handle.write(f"{os.getpid()}\n")
    handle.flush()
    return handle

def prepare_runs(spec: Any, plan: Any, runs_dir: Path | None, key: str, resume: bool, strict: bool,
                 save_tables: bool, warn: Callable[[str], None] | None,
                 save_transitions: bool = False) -> dict[int, dict[str, np.ndarray]]:
    """The completed runs to keep (verified), after preparing ``runs_dir`` for the others.

    Without ``resume`` the folder is emptied. With it, each run file is checked
    (:func:`load_run`, and its transitions' rows as a transitions file's are);
    a file that fails is reported through ``warn`` and computed again, or,
    with ``strict``, refused.
    """
    done: dict[int, dict[str, np.ndarray]] = {}
    if runs_dir is None:
        return done
    stamp = runs_dir / "key.txt"
    if resume and runs_dir.is_dir():
        runs_dir = output_directory(runs_dir.parent, runs_dir.name)  # a link there is refused
        files = sorted(p for p in runs_dir.iterdir() if p.name != "key.txt" and not p.name.startswith("."))
        if not (stamp.exists() or stamp.is_symlink()):
            if files:
                raise DataError(
                    f"{runs_dir} holds {len(files)} run files but no key.txt: what made them cannot be checked",
                    None, f"delete {runs_dir} to start over, or restore its key.txt")
        else:
            found = read_key(stamp)
            if found != key:
                raise ConfigurationError(
                    f"{runs_dir} holds runs made with other settings, another file or other tables; cannot resume",
                    None, "rerun without --resume to start over")
        expected = plan.expected(save_tables, save_transitions)
        report = warn or (lambda message: warnings.warn(message, stacklevel=3))
        for path in files:
            match = _RUN_FILE.fullmatch(path.name)
            try:
                if match is None:
                    raise DataError(f"{path}: not a run file (run files are named run_NNNNN.npz)")
                index = int(match.group(1))
                if index >= spec.runs:
                    continue
                data = load_run(path, index, spec.seed, key, expected)
                _check_transitions(path, data, plan)
                done[index] = data
            except DataError as err:
                if strict:
                    raise DataError(err.message, None, "without --strict it is reported and computed again") from None
                report(f"{err.message}; computed again")
                _remove(path)
    elif runs_dir.exists() or runs_dir.is_symlink():
        _remove(runs_dir)
    output_directory(runs_dir.parent, runs_dir.name)
    atomic_write_text(stamp, key + "\n")
    return done


def _check_transitions(path: Path, data: dict[str, np.ndarray], plan: Any) -> None:
    """Check a run file's transitions rows (``transitions_ARM``) as a saved transitions file's rows are."""
    from semiotics.learning.transition_files import check_rows
    from semiotics.learning.transitions import ROW_COLUMNS

    for name, rows in data.items():
        if name.startswith("transitions_"):
            observer = plan.observer(name[len("transitions_"):])
            columns = {"run": np.zeros(len(rows), dtype=np.int64),
                       **{c: rows[:, j] for j, c in enumerate(ROW_COLUMNS)}}
            try:
                check_rows(str(path), columns, 1, observer.n_states, len(observer.actions))
            except DataError as err:
                raise DataError(f"{path}: {name}: {err.message}", Position(str(path), 0, 0)) from None


def read_key(stamp: Path) -> str:
    """The key in a runs folder's ``key.txt`` (a regular file, not a link or FIFO)."""
    try:
        return read_regular(stamp, 4096).decode("utf-8", errors="replace").strip()
    except OSError as err:
        raise DataError(f"{stamp}: cannot read: {err.strerror or err}") from None


def _remove(path: Path) -> None:
    try:
        if path.is_dir() and not path.is_symlink():
            shutil.rmtree(path)
        else:
            path.unlink()
    except OSError as err:
        raise cannot_write(path, err) from None


def save_run(runs_dir: Path, index: int, data: dict[str, np.ndarray], seed: int) -> None:
    """Keep run ``index`` (as returned by :func:`run_range`) of an experiment of seed ``seed`` in
    ``runs_dir`` (prepared by :func:`~semiotics.learning.experiments.run.open_runs`), atomically, stamped with the key of ``key.txt``."""
    key = read_key(runs_dir / "key.txt")
    write_run(runs_dir / f"run_{index:05d}.npz", data, index, seed, key)
