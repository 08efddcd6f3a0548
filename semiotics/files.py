"""Files: atomic output (a file is written whole or not at all), safe reads, and source text decoded with positions.

Inside an output folder (``--out DIR``) the project writes only through
:func:`output_directory` (each folder below ``DIR`` a real folder, never a
symbolic link, so nothing lands outside ``DIR``) and :func:`atomic_write`
(a temporary file created beside the target, then renamed over it: a link
sitting at the target is replaced, never written through). The lock file is
opened by :func:`open_lock` without following links, and every file read
back (checkpoints, their key) by :func:`read_regular`, which refuses links,
FIFOs and devices before reading a byte.
"""

from __future__ import annotations

import errno
import os
import stat
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import IO

from semiotics.errors import ConfigurationError, DataError, SignSyntaxError
from semiotics.positions import Position, Source

__all__ = ["atomic_write", "atomic_write_text", "atomic_write_bytes", "decode_source", "ensure_directory",
           "cannot_write", "output_directory", "open_lock", "read_regular", "regular_file"]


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


def _refuse_link(path: Path) -> ConfigurationError:
    return ConfigurationError(f"'{path}' is a symbolic link; the project never writes through one",
                              None, "remove the link (or give another --out)")


def output_directory(root: str | os.PathLike[str], *parts: str) -> Path:
    """The folder ``root/parts...``, made where missing; each of ``parts`` a real folder.

    ``root`` is the folder the user named (it may itself be a link the user
    made); every folder below it must be a folder, not a symbolic link, so
    that nothing written there lands outside ``root``.

    Raises
    ------
    ConfigurationError
        When a part is a symbolic link or a file, or cannot be made.

    Examples
    --------
    >>> import tempfile
    >>> root = tempfile.mkdtemp()
    >>> output_directory(root, "fig4", "runs").relative_to(root).as_posix()
    'fig4/runs'
    >>> os.symlink(tempfile.gettempdir(), os.path.join(root, "fig5"))
    >>> output_directory(root, "fig5")
    Traceback (most recent call last):
    ...
    semiotics.errors.ConfigurationError: error: '...fig5' is a symbolic link; the project never writes through one
    remove the link (or give another --out)
    """
    folder = Path(root)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        for part in parts:
            folder = folder / part
            try:
                os.mkdir(folder)
            except FileExistsError:
                pass
            info = os.lstat(folder)
            if stat.S_ISLNK(info.st_mode):
                raise _refuse_link(folder)
            if not stat.S_ISDIR(info.st_mode):
                raise NotADirectoryError(errno.ENOTDIR, "Not a directory", str(folder))
    except OSError as err:
        raise cannot_write(folder, err) from None
    return folder


def open_lock(path: str | os.PathLike[str]) -> IO[str]:
    """Open (creating it) the lock file ``path`` for reading and writing, never through a link.

    Raises
    ------
    ConfigurationError
        When ``path`` is a symbolic link, not a regular file (a FIFO, say), or cannot be opened.
    """
    target = Path(path)
    flags = os.O_RDWR | os.O_CREAT | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_NONBLOCK", 0)
    try:
        fd = os.open(target, flags, 0o644)
    except OSError as err:
        if err.errno == errno.ELOOP or target.is_symlink():
            raise _refuse_link(target) from None
        raise cannot_write(target, err) from None
    if not stat.S_ISREG(os.fstat(fd).st_mode):
        os.close(fd)
        raise ConfigurationError(f"'{target}' is not a regular file; it cannot be the folder's lock",
                                 None, "remove it")
    _blocking(fd)
    return os.fdopen(fd, "r+", encoding="utf-8")


def _blocking(fd: int) -> None:
    try:
        os.set_blocking(fd, True)
    except (AttributeError, OSError):  # pragma: no cover - not POSIX
        pass


def regular_file(path: str | os.PathLike[str], *, follow: bool = False) -> os.stat_result:
    """The ``lstat`` (``stat`` with ``follow``) of ``path``, which must be a regular file.

    Raises
    ------
    OSError
        When ``path`` is missing, a link (without ``follow``), a folder, a FIFO
        or a device (``EINVAL`` with a message saying which).
    """
    info = os.stat(path) if follow else os.lstat(path)
    if not stat.S_ISREG(info.st_mode):
        kind = ("a symbolic link" if stat.S_ISLNK(info.st_mode) else "a folder" if stat.S_ISDIR(info.st_mode)
                else "not a regular file (a FIFO, device or socket)")
        raise OSError(errno.EINVAL, f"is {kind}", os.fspath(path))
    return info


def read_regular(path: str | os.PathLike[str], limit: int, *, follow: bool = False) -> bytes:
    """The bytes of the regular file ``path`` (at most ``limit`` of them), never blocking on a FIFO.

    The file is opened without following a link (unless ``follow``) and
    without blocking, then checked with ``fstat`` before a byte is read.

    Raises
    ------
    OSError
        When ``path`` is missing, a link, not a regular file, or larger than ``limit``.

    Examples
    --------
    >>> read_regular("/dev/null", 10)
    Traceback (most recent call last):
    ...
    OSError: [Errno 22] is not a regular file (a FIFO, device or socket): '/dev/null'
    """
    regular_file(path, follow=follow)
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | (0 if follow else getattr(os, "O_NOFOLLOW", 0))
    fd = os.open(path, flags)
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):  # replaced between the lstat and the open
            raise OSError(errno.EINVAL, "is not a regular file", os.fspath(path))
        if info.st_size > limit:
            raise OSError(errno.EFBIG, f"is larger than {limit} bytes", os.fspath(path))
        _blocking(fd)
        # Read what fstat reported (and one byte more, to see a file that grew), never ``limit`` bytes
        # at once: a buffer of the limit's size fails under a memory limit (ulimit -v) for a small file.
        with os.fdopen(fd, "rb", closefd=False) as handle:
            return handle.read(min(limit, info.st_size) + 1)[:limit]
    finally:
        os.close(fd)


def json_depth_ok(text: str, limit: int) -> bool:
    """Whether the brackets of a JSON text nest at most ``limit`` deep (strings skipped).

    Examples
    --------
    >>> json_depth_ok('{"a": [1, "[[["]}', 2), json_depth_ok("[[[1]]]", 2)
    (True, False)
    """
    depth = 0
    in_string = escaped = False
    for ch in text:
        if in_string:
            if escaped:
                escaped = False
            elif ch == "\\":
                escaped = True
            elif ch == '"':
                in_string = False
        elif ch == '"':
            in_string = True
        elif ch in "[{":
            depth += 1
            if depth > limit:
                return False
        elif ch in "]}":
            depth -= 1
    return True


def read_output_text(path: str | os.PathLike[str]) -> str:
    """The text of a file an earlier run wrote (``curves.csv``, ``config.json``, ``metrics.json``):
    a regular file, not read through a link, never blocking on a FIFO, at most the file-size limit.

    Raises
    ------
    DataError
        In one line naming the file.
    """
    from semiotics.limits import current_limits

    shown = os.fspath(path)
    try:
        data = read_regular(path, current_limits().max_file_bytes)
    except OSError as err:
        raise DataError(f"cannot read: {err.strerror or err}", Position(shown, 0, 0)) from None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError:
        raise DataError("cannot read: not UTF-8 text", Position(shown, 0, 0)) from None


def read_output_json(path: str | os.PathLike[str]) -> object:
    """:func:`read_output_text`, parsed as JSON nested at most ``max_json_depth`` deep."""
    import json

    from semiotics.limits import current_limits, how_to_raise

    text = read_output_text(path)
    limit = current_limits().max_json_depth
    if not json_depth_ok(text, limit):
        raise DataError(f"JSON nested more than {limit} deep", Position(os.fspath(path), 0, 0),
                        how_to_raise("max_json_depth"))
    try:
        return json.loads(text)
    except ValueError as err:
        raise DataError(f"not JSON ({str(err)[:80]})", Position(os.fspath(path), 0, 0)) from None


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
        if target.is_dir() and not target.is_symlink():  # a link sitting there is replaced, not followed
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
