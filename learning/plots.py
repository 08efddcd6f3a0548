"""Learning curves: food per episode, mean line with a shaded 95% band."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
from scipy import stats

from semiotics.errors import DataError
from semiotics.limits import current_limits, how_to_raise
from semiotics.positions import Position

__all__ = ["curves_png", "read_curves_csv", "overlay_png", "ARM_COLOURS"]

ARM_COLOURS = {"source": "#1f77b4", "target": "#d62728", "baseline": "#7f7f7f"}


def _band(data: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    data = data[~np.isnan(data).all(axis=1)]
    mean = data.mean(axis=0)
    n = data.shape[0]
    if n < 2:
        return mean, mean, mean
    half = stats.t.ppf(0.975, n - 1) * data.std(axis=0, ddof=1) / np.sqrt(n)
    return mean, mean - half, mean + half


def _plot(ax, label: str, data: np.ndarray, colour: str | None, style: str = "-") -> None:  # type: ignore[no-untyped-def]
    mean, low, high = _band(data)
    x = np.arange(1, len(mean) + 1)
    n = int((~np.isnan(data).all(axis=1)).sum())
    (line,) = ax.plot(x, mean, style, color=colour, label=f"{label} (n={n})", linewidth=1.6)
    ax.fill_between(x, low, high, color=line.get_color(), alpha=0.2, linewidth=0)


def _finish(fig, ax, title: str, xlabel: str, legend_size: int) -> bytes:  # type: ignore[no-untyped-def]
    from semiotics.figures import figure_png

    ax.set_xlabel(xlabel)
    ax.set_ylabel("food gathered per episode")
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right", fontsize=legend_size)
    return figure_png(fig)


def curves_png(arms: Sequence[str], curves: np.ndarray, title: str, episode: int | None = None) -> bytes:
    """Food per episode for every arm: mean over runs, shaded 95% t interval."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(9, 5.2))
    for i, arm in enumerate(arms):
        _plot(ax, arm, curves[i], ARM_COLOURS.get(arm))
    return _finish(fig, ax, title, "episode" + (f" ({episode} steps)" if episode else ""), 8)


def read_curves_csv(path: str | Path) -> tuple[tuple[str, ...], np.ndarray]:
    """Read ``curves.csv`` back into (arms, curves[arm, run, episode])."""
    path = Path(path)
    shown = str(path)
    limits = current_limits()
    if path.exists() and not path.is_file():
        raise DataError("cannot read curves: not a regular file", Position(shown, 0, 0))
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except OSError as err:
        raise DataError(f"cannot read curves: {err.strerror or err}", Position(shown, 0, 0)) from None
    except UnicodeDecodeError:
        raise DataError("cannot read curves: not UTF-8 text", Position(shown, 0, 0)) from None
    if not lines or lines[0].strip() != "arm,run,episode,food":
        raise DataError("not a curves file: the first line must be 'arm,run,episode,food'", Position(shown, 1, 1))
    rows: dict[str, dict[int, dict[int, float]]] = {}
    for number, line in enumerate(lines[1:], start=2):
        parts = line.split(",")
        try:
            arm, run, episode, food = parts[0], int(parts[1]), int(parts[2]), float(parts[3])
            if len(parts) != 4 or not 0 <= run < limits.max_runs or not 1 <= episode <= limits.max_episodes \
                    or not np.isfinite(food):
                raise ValueError
        except (ValueError, IndexError):
            raise DataError(f"bad row {line[:80]!r}: expected ARM,RUN,EPISODE,FOOD (run and episode within the "
                            "limits, food a finite number)", Position(shown, number, 1)) from None
        rows.setdefault(arm, {}).setdefault(run, {})[episode] = food
    if not rows:
        raise DataError("the curves file holds no rows, only its header", Position(shown, 1, 1),
                        "the experiment wrote no runs; run it again")
    arms = tuple(rows)
    runs = max(max(r) for r in rows.values()) + 1
    episodes = max(max(e) for r in rows.values() for e in r.values())
    if len(arms) * runs * episodes * 8 > limits.max_memory:
        raise DataError(f"the curves of {len(arms)} arms x {runs} runs x {episodes} episodes are above the limit "
                        "max_memory", Position(shown, 0, 0), how_to_raise("max_memory"))
    curves = np.full((len(arms), runs, episodes), np.nan)
    for a, arm in enumerate(arms):
        for run, values in rows[arm].items():
            for e, v in values.items():
                curves[a, run, e - 1] = v
    return arms, curves


def overlay_png(named: Sequence[tuple[str, Sequence[str], np.ndarray]], title: str) -> bytes:
    """Several experiments' arms on one plot; one line style per experiment."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    styles = ["-", "--", ":", "-."]
    fig, ax = plt.subplots(figsize=(9, 5.2))
    for k, (name, arms, curves) in enumerate(named):
        for i, arm in enumerate(arms):
            _plot(ax, f"{name}: {arm}", curves[i], ARM_COLOURS.get(arm), styles[k % len(styles)])
    return _finish(fig, ax, title, "episode", 7)
