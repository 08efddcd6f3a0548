"""A sweep's grid (``--grid KIND.NAME.SETTING=V1,V2,...``) and its result."""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from semiotics.errors import ConfigurationError
from semiotics.model.overrides import OverridePosition, parse_override

if TYPE_CHECKING:
    from semiotics.learning.experiment import ExperimentResult

__all__ = ["Grid", "parse_grid", "SweepResult"]


@dataclass(frozen=True)
class Grid:
    """Swept settings (``KIND.NAME.SETTING``) and the value texts of each."""

    keys: tuple[str, ...]
    values: tuple[tuple[str, ...], ...]

    def cells(self) -> list[dict[str, str]]:
        """Every combination of values, the first setting outermost.

        Examples
        --------
        >>> grid = parse_grid(["learner.greedy.alpha=0.1,0.3", "world.paper.food=25,50"])
        >>> [tuple(c.values()) for c in grid.cells()]
        [('0.1', '25'), ('0.1', '50'), ('0.3', '25'), ('0.3', '50')]
        """
        return [dict(zip(self.keys, combo, strict=True)) for combo in itertools.product(*self.values)]


def _split_values(text: str) -> list[str]:
    """Split at commas outside parentheses: ``uniform(0, 1),zeros`` is two values."""
    values, depth, start = [], 0, 0
    for i, char in enumerate(text):
        depth += {"(": 1, ")": -1}.get(char, 0)
        if char == "," and depth == 0:
            values.append(text[start:i])
            start = i + 1
    values.append(text[start:])
    return [v.strip() for v in values]


def parse_grid(texts: Sequence[str]) -> Grid:
    """Read ``--grid KIND.NAME.SETTING=V1,V2,...`` options (values split at top-level commas).

    Raises
    ------
    ConfigurationError
        For a malformed option, an empty value or a setting swept twice.
    """
    keys: list[str] = []
    values: list[tuple[str, ...]] = []
    for text in texts:
        override = parse_override(text, "--grid ")
        items = _split_values(override.value)
        shown = f"--grid {text}"
        if any(not item for item in items):
            raise ConfigurationError("a grid's values are separated by single commas; one is empty",
                                     OverridePosition(shown, 1, len(shown) - len(override.value) + 1))
        if override.key in keys:
            raise ConfigurationError(f"'{override.key}' is swept twice", OverridePosition(shown, 1, 8))
        if len(set(items)) != len(items):
            raise ConfigurationError(f"'{override.key}' lists a value twice",
                                     OverridePosition(shown, 1, len(shown) - len(override.value) + 1))
        keys.append(override.key)
        values.append(tuple(items))
    if not keys:
        raise ConfigurationError("a sweep needs at least one --grid KIND.NAME.SETTING=V1,V2,...")
    return Grid(tuple(keys), tuple(values))


@dataclass(frozen=True)
class SweepResult:
    """The grid, each cell's overrides and experiment result, and where they were written."""

    grid: Grid
    experiment: str
    cells: tuple[dict[str, str], ...]
    results: tuple[ExperimentResult, ...]
    out: Path
