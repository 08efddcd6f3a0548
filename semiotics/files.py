"""Atomic output: a file is either written whole or not at all."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import IO

from semiotics.errors import ConfigurationError

__all__ = ["atomic_write", "atomic_write_text", "atomic_write_bytes", "ensure_directory", "cannot_write"]


def cannot_write(path: str | os.PathLike[str], err: OSError) -> ConfigurationError:
    """The error for a destination that cannot be written, in one line."""
    return ConfigurationError(f"cannot write '{os.fspath(path)}': {err.strerror or err}")


def ensure_directory(path: str | os.PathLike[str]) -> Path:
    """Create the folder ``path`` (and its parents) and check that it can be written in.

    Raises
    ------
    ConfigurationError
        When ``path`` or a parent is a file (``/dev/null``, say), or the folder
        cannot be created or written in.
    """
    folder = Path(path)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        if not folder.is_dir():
            raise NotADirectoryError(20, "Not a directory", str(folder))
        fd, probe = tempfile.mkstemp(prefix=".write-test.", dir=folder)
        os.close(fd)
        os.unlink(probe)
    except OSError as err:
        raise cannot_write(folder, err) from None
    return folder


def atomic_write(path: str | os.PathLike[str], write: Callable[[IO[bytes]], None]) -> None:
    """Call ``write`` on a temporary file beside ``path``, then rename it over ``path``.

    If ``write`` raises, ``path`` is left as it was and the temporary file is removed.

    Raises
    ------
    ConfigurationError
        When ``path`` cannot be written (a read-only folder, a parent that is
        a file, a full disk), in one line naming it.
    """
    target = Path(path)
    directory = target.parent if str(target.parent) else Path(".")
    try:
        directory.mkdir(parents=True, exist_ok=True)
        if target.is_dir():
            raise IsADirectoryError(21, "Is a directory", str(target))
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=directory)
    except OSError as err:
        raise cannot_write(target, err) from None
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)
    try:
        with os.fdopen(fd, "wb") as handle:
            write(handle)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, target)
    except BaseException as err:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        if isinstance(err, OSError):
            raise cannot_write(target, err) from None
        raise


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> None:
    """Write ``data`` to ``path`` atomically."""
    def write(handle: IO[bytes]) -> None:
        handle.write(data)

    atomic_write(path, write)


def atomic_write_text(path: str | os.PathLike[str], text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    atomic_write_bytes(path, text.encode("utf-8"))
