"""What every command shares: writing to standard output or a file, tables, warnings."""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from semiotics.errors import ConfigurationError, SemioticsError
from semiotics.files import atomic_write_bytes

__all__ = ["Command", "out", "write_output", "check_destinations", "table", "warning"]

Handler = Callable[[argparse.Namespace], int]


@dataclass(frozen=True)
class Command:
    """One row of the command table: its name, help, arguments and handler.

    ``reads_sign`` says the command reads .sign files: it then takes the load
    options (``--include-path``, ``--max-facts``; see :mod:`semiotics.cli.options`).
    """

    name: str
    help: str
    arguments: Callable[[argparse.ArgumentParser], None]
    handler: Handler
    reads_sign: bool = True


def out(text: str) -> None:
    """Write ``text`` to standard output."""
    sys.stdout.write(text)


def write_output(path: str | None, data: bytes | str) -> None:
    """Write ``data`` to ``path`` atomically, or to standard output for None or ``-``."""
    if path is None or path == "-":
        if isinstance(data, bytes):
            sys.stdout.buffer.write(data)
        else:
            out(data)
        return
    try:
        atomic_write_bytes(path, data.encode("utf-8") if isinstance(data, str) else data)
    except OSError as err:
        raise ConfigurationError(f"cannot write '{path}': {err.strerror or err}") from None


#: The arguments that name files a command reads, and those that name files it writes.
_INPUTS = ("file", "files", "table", "transitions", "dirs")
_OUTPUTS = ("output", "plot")
#: The files of an experiment folder (an input of ``plot`` and ``report``) a destination may not be.
_FOLDER_INPUTS = ("curves.csv", "config.json", "metrics.json")


def check_destinations(args: argparse.Namespace) -> None:
    """Refuse, before any work, a destination (``-o``, ``--plot``) that is one of the
    command's inputs (the same file by device and inode, even with ``--force``), or
    that exists and ``--force`` was not given: nothing a user made is replaced
    without being asked.

    Examples
    --------
    >>> check_destinations(argparse.Namespace(file="examples/paper.sign", output="-"))
    >>> check_destinations(argparse.Namespace(file="examples/paper.sign", output="examples/paper.sign", force=True))
    Traceback (most recent call last):
    ...
    semiotics.errors.ConfigurationError: error: cannot write 'examples/paper.sign': it is an input of the command (FILE); not replaced
    write the output elsewhere
    """
    inputs: list[tuple[str, str]] = []
    for name in _INPUTS:
        value = getattr(args, name, None)
        for path in [value] if isinstance(value, str) else list(value or ()):
            inputs.append((name, path))
            if name == "dirs":
                inputs += [(name, os.path.join(path, f)) for f in _FOLDER_INPUTS]
    for name in _OUTPUTS:
        destination = getattr(args, name, None)
        if not isinstance(destination, str) or destination == "-":
            continue
        try:
            found = os.stat(destination)
        except OSError:
            if not os.path.islink(destination):
                continue  # nothing there (a dangling link is replaced by the rename, never written through)
            found = None
        for kind, path in inputs:
            try:
                same = found is not None and os.path.samestat(found, os.stat(path))
            except OSError:
                continue
            if same:
                raise ConfigurationError(f"cannot write '{destination}': it is an input of the command "
                                         f"({kind.upper().rstrip('S')}); not replaced", None,
                                         "write the output elsewhere")
        if not getattr(args, "force", False):
            flag = "-o" if name == "output" else "--" + name
            raise ConfigurationError(f"'{destination}' exists; not replaced", None,
                                     f"give --force to replace it, or another {flag}")


def table(rows: Sequence[Sequence[object]], header: Sequence[str]) -> str:
    """A plain text table with aligned columns.

    Examples
    --------
    >>> print(table([("a", 1)], ("name", "n")), end="")
    name  n
    ----  -
    a     1
    """
    cells = [[str(c) for c in header]] + [[str(c) for c in row] for row in rows]
    widths = [max(len(row[i]) for row in cells) for i in range(len(header))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(row, widths, strict=False)).rstrip() for row in cells]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines) + "\n"


def warning(message: str, position: Any, hint: str | None) -> str:
    """A warning report, laid out as an error's (``FILE:LINE:COL: warning: ...``)."""
    report = SemioticsError(message, position, hint).render().replace(": error: ", ": warning: ", 1)
    return report + "\n"
