"""The package's version, read from the installed distribution's metadata."""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version

__all__ = ["DISTRIBUTION", "__version__", "source_commit"]

#: The distribution's name in the package index (the import name is ``semiotics``).
DISTRIBUTION = "semiotic-worlds"

try:
    __version__ = version(DISTRIBUTION)
except PackageNotFoundError:  # pragma: no cover - a source tree that was never installed
    __version__ = "unknown"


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
