"""Files: atomic output (a file is written whole or not at all), and source text decoded with positions."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import IO

from semiotics.errors import SignSyntaxError
from semiotics.positions import Position, Source

__all__ = ["atomic_write", "atomic_write_text", "atomic_write_bytes", "decode_source"]


def atomic_write(path: str | os.PathLike[str], write: Callable[[IO[bytes]], None]) -> None:
    """Call ``write`` on a temporary file beside ``path``, then rename it over ``path``.

    If ``write`` raises, ``path`` is left as it was and the temporary file is removed.
    """
    target = Path(path)
    directory = target.parent if str(target.parent) else Path(".")
    directory.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=directory)
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)
    try:
        with os.fdopen(fd, "wb") as handle:
            write(handle)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, target)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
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
