"""A counter-based random stream (splitmix64), the same in Python and numba.

Each run owns one 64-bit state; every draw advances it by a constant and
mixes it. The reference implementation and the compiled engine call the same
arithmetic, so given one seed they draw the same numbers, and a run's numbers
do not depend on which process or thread runs it.
"""

from __future__ import annotations

import numpy as np

__all__ = ["MASK", "GOLDEN", "next_state", "mix", "uniform", "randint", "PyStream", "run_seeds", "phase_seed", "child"]

MASK = (1 << 64) - 1
GOLDEN = 0x9E3779B97F4A7C15
_M1 = 0xBF58476D1CE4E5B9
_M2 = 0x94D049BB133111EB
_TO_UNIT = 1.0 / 9007199254740992.0  # 2**-53


def next_state(state: int) -> int:
    """Advance the counter."""
    return (state + GOLDEN) & MASK


def mix(state: int) -> int:
    """splitmix64's output function."""
    z = state
    z = ((z ^ (z >> 30)) * _M1) & MASK
    z = ((z ^ (z >> 27)) * _M2) & MASK
    return z ^ (z >> 31)


def uniform(value: int) -> float:
    """A 64-bit output as a float in [0, 1) (53 bits)."""
    return (value >> 11) * _TO_UNIT


def randint(value: int, n: int) -> int:
    """A 64-bit output as an integer in [0, n) (floor of uniform * n)."""
    return int(uniform(value) * n)


class PyStream:
    """The stream for plain Python code (the reference implementation).

    Examples
    --------
    >>> s = PyStream(42)
    >>> a = s.random(); b = s.integer(5)
    >>> t = PyStream(42)
    >>> (a, b) == (t.random(), t.integer(5))
    True
    """

    __slots__ = ("state",)

    def __init__(self, state: int) -> None:
        self.state = state & MASK

    def random(self) -> float:
        self.state = next_state(self.state)
        return uniform(mix(self.state))

    def integer(self, n: int) -> int:
        self.state = next_state(self.state)
        return randint(mix(self.state), n)


def run_seeds(seed: int | np.random.SeedSequence, runs: int) -> list[np.random.SeedSequence]:
    """One independent SeedSequence per run, spawned from ``seed``."""
    if isinstance(seed, np.random.SeedSequence):
        # A copy: spawning mutates a SeedSequence, and this function must not.
        root = np.random.SeedSequence(seed.entropy, spawn_key=seed.spawn_key, pool_size=seed.pool_size)
    else:
        root = np.random.SeedSequence(seed)
    return list(root.spawn(runs))


def child(seed: np.random.SeedSequence, index: int) -> np.random.SeedSequence:
    """The ``index``-th child of ``seed``, without mutating it (unlike ``spawn``).

    Examples
    --------
    >>> s = np.random.SeedSequence(1)
    >>> child(s, 0).generate_state(1) == child(s, 0).generate_state(1)
    array([ True])
    """
    return np.random.SeedSequence(seed.entropy, spawn_key=(*seed.spawn_key, index), pool_size=seed.pool_size)


def phase_seed(seed: int, *path: int) -> np.random.SeedSequence:
    """The seed of one phase of an experiment, e.g. ``phase_seed(4, 1)``: the
    same (seed, path) always gives the same sequence."""
    return np.random.SeedSequence(seed, spawn_key=tuple(path))
