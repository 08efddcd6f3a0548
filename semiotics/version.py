"""The package's version, read from the installed distribution's metadata."""

from __future__ import annotations

import functools
from typing import Any

__all__ = ["DISTRIBUTION", "__version__", "package_version", "source_commit"]  # noqa: F822 (module __getattr__)

#: The distribution's name in the package index (the import name is ``semiotics``).
DISTRIBUTION = "semiotic-worlds"


@functools.lru_cache(maxsize=1)
def package_version() -> str:
    """The installed distribution's version ("unknown" for a source tree never installed).

    Read on first use: importing ``importlib.metadata`` costs every start of
    the command line a noticeable share of its time.
    """
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version(DISTRIBUTION)
    except PackageNotFoundError:  # pragma: no cover - a source tree that was never installed
        return "unknown"


def __getattr__(name: str) -> Any:
    if name == "__version__":
        return package_version()
    raise AttributeError(f"module 'semiotics.version' has no attribute '{name}'")


def source_commit() -> str | None:
    """The git commit of the source tree the package runs from, or None.

    None when the package is not run from a git checkout (an installed wheel,
    say) or git is not available. A checkout with uncommitted changes gets a
    ``-dirty`` suffix, so a result never claims a commit it was not made with.
    """
    import subprocess
    from pathlib import Path

    root = Path(__file__).resolve().parent.parent
    if not (root / ".git").exists():
        return None
    try:
        head = subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True, text=True,
                              timeout=10, check=True).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True, timeout=10, check=True).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return None
    return head + ("-dirty" if dirty else "") if head else None
