"""Worker processes that leave the decisions to their parent.

A worker of :func:`worker_pool` ignores Ctrl-C (the terminal sends SIGINT to
the whole process group; the parent decides what an interrupt means, keeps
the completed runs and stops the pool, and idle workers print no
``KeyboardInterrupt`` tracebacks) and dies with its parent: on Linux the
kernel sends it SIGTERM when the parent ends (``prctl(PR_SET_PDEATHSIG)``),
elsewhere a thread checks every second that the parent is still there.
"""

from __future__ import annotations

import ctypes
import os
import signal
import sys
import threading
import time
from concurrent.futures import ProcessPoolExecutor
from typing import Any

__all__ = ["worker_pool", "follow_parent"]

_PR_SET_PDEATHSIG = 1  # from <linux/prctl.h>


def _watch(parent: int, interval: float) -> None:
    while True:
        time.sleep(interval)
        if os.getppid() != parent:
            os._exit(1)


def _death_signal() -> bool:
    """Ask the kernel to end this process with SIGTERM when its parent ends (Linux)."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        return int(libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGTERM), 0, 0, 0)) == 0
    except (OSError, AttributeError):  # pragma: no cover - no prctl
        return False


def follow_parent(parent: int, interval: float = 1.0) -> None:
    """The initializer of every worker: ignore SIGINT, and end when ``parent`` does.

    ``parent`` is the process id of the process that starts the pool; a
    worker whose parent is already gone ends at once.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    watched = _death_signal()
    if os.getppid() != parent:  # the parent ended before the death signal was set
        os._exit(1)
    if not watched:
        threading.Thread(target=_watch, args=(parent, interval), daemon=True).start()


def worker_pool(max_workers: int, mp_context: Any) -> ProcessPoolExecutor:
    """A process pool whose workers ignore SIGINT and die with this process."""
    return ProcessPoolExecutor(max_workers=max_workers, mp_context=mp_context,
                               initializer=follow_parent, initargs=(os.getpid(),))
