"""Learning curves: food per episode, mean line with a shaded 95% t band (clipped at zero)."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from semiotics.errors import DataError
from semiotics.files import read_output_text
from semiotics.limits import current_limits, how_to_raise
from semiotics.positions import Position

__all__ = ["curves_png", "read_curves_csv", "overlay_png", "experiment_title", "moving_average", "ARM_COLOURS",
           "EXTRA_COLOURS", "BAND", "curves_figure", "arm_colours"]

#: Settings shown in a title only when they differ from these defaults.
_DEFAULTS = {"mapping": "by_name", "unmatched": "error", "symmetry": "none", "actions": "by_name",
             "counting": "visited", "meaning": "on"}


def experiment_title(e: dict[str, Any]) -> str:
    """A plot title from an experiment's settings, as ``config.json`` records them.

    Examples
    --------
    >>> print(experiment_title({"name": "fig4", "source": {"agent": "typeA", "learner": "greedy"},
    ...     "target": {"agent": "typeB", "learner": "greedy"}, "transfer": "average", "sources": "per-run",
    ...     "aggregate": 1, "runs": 30, "steps": 300000, "episode": 1000, "seed": 4}))
    fig4: typeA with greedy -> typeB with greedy, transfer average, sources per-run
    30 runs x 300,000 steps, episode 1000, seed 4
    """
    sources = f"aggregate {e['aggregate']}" if e["sources"] == "aggregate" else e["sources"]
    extra = "".join(f", {k} {e[k]}" for k, default in _DEFAULTS.items() if e.get(k, default) != default)
    return (f"{e['name']}: {e['source']['agent']} with {e['source']['learner']} -> "
            f"{e['target']['agent']} with {e['target']['learner']}, transfer {e['transfer']}"
            f"{' ' + str(e.get('rules', '')) if e['transfer'] == 'rules' else ''}, sources {sources}"
            f"{extra}\n{e['runs']} runs x {e['steps']:,} steps, episode {e['episode']}, seed {e['seed']}")

ARM_COLOURS = {"source": "#1f77b4", "target": "#d62728", "baseline": "#7f7f7f"}

#: Colours of further arms (``compare``), none of them a fixed arm's.
EXTRA_COLOURS = ("#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#17becf", "#bcbd22")

#: Fewer runs than this get no band: a t interval of two runs is too wide to read.
MIN_BAND_RUNS = 3

BAND = "95% t interval of the mean over runs"


def arm_colours(names: Iterable[str]) -> dict[str, str]:
    """Each arm's colour: ``source``, ``target`` and ``baseline`` their fixed ones; every other arm
    (a ``compare`` arm, a team member) one of :data:`EXTRA_COLOURS`, in the sorted order of the names.

    Pass every name a set of figures shows (a team file's members, say) and each arm keeps its
    colour in all of them.

    Examples
    --------
    >>> colours = arm_colours(["typeb_0", "typea_0", "target"])
    >>> colours["target"] == ARM_COLOURS["target"], colours["typea_0"] == EXTRA_COLOURS[0]
    (True, True)
    """
    colours = {name: ARM_COLOURS[name] for name in names if name in ARM_COLOURS}
    others = sorted({name for name in names if name not in ARM_COLOURS})
    colours.update((name, EXTRA_COLOURS[k % len(EXTRA_COLOURS)]) for k, name in enumerate(others))
    return colours


def moving_average(data: np.ndarray, window: int) -> np.ndarray:
    """The trailing moving average of each row over ``window`` episodes (shorter at the start).

    Examples
    --------
    >>> moving_average(np.array([[0.0, 2.0, 4.0, 6.0]]), 2).tolist()
    [[0.0, 1.0, 3.0, 5.0]]
    """
    if window <= 1:
        return data
    cumulative = np.cumsum(data, axis=-1)
    out = cumulative.copy()
    out[..., window:] = cumulative[..., window:] - cumulative[..., :-window]
    counts = np.minimum(np.arange(1, data.shape[-1] + 1), window)
    return out / counts


def _band(data: np.ndarray) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None]:
    """The mean, and the 95% t band clipped at zero (None below :data:`MIN_BAND_RUNS` runs)."""
    from scipy import stats

    data = data[~np.isnan(data).all(axis=1)]
    mean = data.mean(axis=0)
    n = data.shape[0]
    if n < MIN_BAND_RUNS:
        return mean, None, None
    half = stats.t.ppf(0.975, n - 1) * data.std(axis=0, ddof=1) / np.sqrt(n)
    return mean, np.maximum(mean - half, 0.0), mean + half  # food is never negative


def _plot(ax, label: str, data: np.ndarray, colour: str | None, style: str = "-", smooth: int = 1) -> None:  # type: ignore[no-untyped-def]
    data = data[~np.isnan(data).all(axis=1)]
    mean, low, high = _band(moving_average(data, smooth))
    x = np.arange(1, len(mean) + 1)
    n = data.shape[0]
    note = "" if n >= MIN_BAND_RUNS else ", no band"
    (line,) = ax.plot(x, mean, style, color=colour, label=f"{label} (n={n}{note})", linewidth=1.6)
    if low is not None and high is not None:
        ax.fill_between(x, low, high, color=line.get_color(), alpha=0.2, linewidth=0)


def _finish(fig, ax, title: str, xlabel: str, legend_size: int, smooth: int) -> Any:  # type: ignore[no-untyped-def]
    ax.set_xlabel(xlabel)
    ax.set_ylabel("food gathered per episode" + (f"\n(moving average over {smooth} episodes)" if smooth > 1 else ""))
    ax.set_title(title, fontsize=9)
    ax.set_ylim(bottom=0)
    from matplotlib.ticker import MaxNLocator

    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.grid(alpha=0.3)
    # Outside the axes, so the legend never hides a curve.
    heading = "line: mean over runs\nshaded: 95% t interval\n(clipped at 0; none for n < 3)"
    if smooth > 1:
        heading += f"\nsmoothed: {smooth}-episode\nmoving average"
    legend = ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=legend_size, borderaxespad=0,
                       title=heading, title_fontsize=legend_size)
    legend._legend_box.align = "left"
    fig.tight_layout()
    return fig


def curves_png(arms: Sequence[str], curves: np.ndarray, title: str, episode: int | None = None,
               smooth: int = 1, palette: Iterable[str] | None = None) -> bytes:
    """Food per episode for every arm: mean over runs, shaded 95% t interval (clipped at 0;
    none for fewer than 3 runs), optionally a ``smooth``-episode moving average; colours from
    :func:`arm_colours` over ``palette`` (default: the arms)."""
    from semiotics.figures import figure_png

    return figure_png(curves_figure(arms, curves, title, episode, smooth, palette))


def curves_figure(arms: Sequence[str], curves: np.ndarray, title: str, episode: int | None = None,
                  smooth: int = 1, palette: Iterable[str] | None = None) -> Any:
    """The matplotlib figure :func:`curves_png` draws (legend outside the axes)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(11, 5.2))
    colours = arm_colours([*arms, *(palette or ())])
    for i, arm in enumerate(arms):
        _plot(ax, arm, curves[i], colours[arm], smooth=smooth)
    return _finish(fig, ax, title, "episode" + (f" ({episode} steps)" if episode else ""), 8, smooth)


def read_curves_csv(path: str | Path) -> tuple[tuple[str, ...], np.ndarray]:
    """Read ``curves.csv`` back into (arms, curves[arm, run, episode])."""
    path = Path(path)
    shown = str(path)
    limits = current_limits()
    if path.exists() and not path.is_file():
        raise DataError("cannot read curves: not a regular file", Position(shown, 0, 0))
    try:  # (a regular file, not through a link, never blocking on a FIFO, at most the file limit)
        lines = read_output_text(path).splitlines()
    except DataError as err:
        raise DataError(f"cannot read curves: {err.message.removeprefix('cannot read: ')}",
                        Position(shown, 0, 0)) from None
    if not lines or lines[0].strip() != "arm,run,episode,food":
        raise DataError("not a curves file: the first line must be 'arm,run,episode,food'", Position(shown, 1, 1))
    rows: dict[str, dict[int, dict[int, float]]] = {}
    for number, line in enumerate(lines[1:], start=2):
        parts = line.split(",")
        try:
            arm, run, episode, food = parts[0], int(parts[1]), int(parts[2]), float(parts[3])
            if len(parts) != 4 or not 0 <= run < limits.max_runs or not 1 <= episode <= limits.max_episodes \
                    or not np.isfinite(food) or food < 0:
                raise ValueError
        except (ValueError, IndexError):
            raise DataError(f"bad row {line[:80]!r}: expected ARM,RUN,EPISODE,FOOD (run and episode within the "
                            "limits, food a finite number >= 0)", Position(shown, number, 1)) from None
        rows.setdefault(arm, {}).setdefault(run, {})[episode] = food
    if not rows:
        raise DataError("no curves: the file holds no rows, only its header", Position(shown, 1, 1),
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


def overlay_png(named: Sequence[tuple[str, Sequence[str], np.ndarray]], title: str, smooth: int = 1,
                palette: Iterable[str] | None = None) -> bytes:
    """Several experiments' arms on one plot; one line style per experiment; colours from
    :func:`arm_colours` over the arms and ``palette``."""
    import matplotlib

    from semiotics.figures import figure_png

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    styles = ["-", "--", ":", "-."]
    fig, ax = plt.subplots(figsize=(11, 5.2))
    colours = arm_colours([*(arm for _, arms, _ in named for arm in arms), *(palette or ())])
    for k, (name, arms, curves) in enumerate(named):
        for i, arm in enumerate(arms):
            _plot(ax, f"{name}: {arm}", curves[i], colours[arm], styles[k % len(styles)], smooth)
    return figure_png(_finish(fig, ax, title, "episode", 7, smooth))
