"""Files: atomic output (a file is written whole or not at all), and source text decoded with positions."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import IO

from semiotics.errors import ConfigurationError, SignSyntaxError
from semiotics.positions import Position, Source

__all__ = ["atomic_write", "atomic_write_text", "atomic_write_bytes", "decode_source", "ensure_directory",
           "cannot_write"]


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


def decode_source(data: bytes, file: str) -> str:
    """The UTF-8 text of a source file; a decoding error becomes ``FILE:LINE:COL``.

    Raises
    ------
    SignSyntaxError
        At the line and column (in characters) of the first byte that is not
        UTF-8, with the line shown (bad bytes replaced) and a caret under it.

    Examples
    --------
    >>> decode_source(b"sign a { }\\nsign \\xff { }", "x.sign")
    Traceback (most recent call last):
    ...
    semiotics.errors.SignSyntaxError: x.sign:2:6: error: the file is not UTF-8 text: byte 0xff cannot start a character
        sign \ufffd { }
             ^
    save the file as UTF-8
    """
    if data.startswith(b"\xef\xbb\xbf"):  # a byte-order mark, as some editors write: not text
        data = data[3:]
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as err:
        before = data[: err.start].decode("utf-8")  # valid up to the bad byte
        line = before.count("\n") + 1
        column = len(before) - (before.rfind("\n") + 1) + 1
        text = data.decode("utf-8", errors="replace")
        reason = err.reason.replace("invalid start byte", "cannot start a character")
        raise SignSyntaxError(
            f"the file is not UTF-8 text: byte 0x{data[err.start]:02x} {reason}",
            Position(file, line, column, Source(file, text)),
            "save the file as UTF-8",
        ) from None
