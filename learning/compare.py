"""Comparing two sets of runs: paired by their seeds when they share them, unpaired otherwise.

A set of runs is one arm of one experiment's output folder (``curves.csv``
and ``config.json``), or of every replicate under it (``DIR/rep_K/NAME/``,
see :mod:`semiotics.learning.replicate`), pooled run by run. Each run is
known by its key: the experiment's master seed, the seed stream of its arm
(0 the source, 1 the target and the baseline, 2 + j the j-th ``compare``
arm; :data:`TEAM_STREAM` every member of a team experiment, whose run ``i``
is the ``i``-th child of the master seed) and its index in that stream. Two runs with one key saw the same world
draws and started from the same initial table, so two sets that share keys
are compared pair by pair (on the shared keys only); sets that share none are
compared as independent samples. The result says which.

For each metric (:data:`METRICS`), the difference A - B has a t interval
(paired, or Welch's) and a percentile bootstrap interval (resampling pairs, or
each sample on its own; seeded, so deterministic); the probability that a run
of A beats a run of B on one metric has a two-sample (stratified) bootstrap
interval (rliable); with an equivalence bound, two one-sided t tests (TOST)
give a verdict. ``semiotics report`` prints the same statistics, computed by
the same functions (:func:`semiotics.learning.metrics.compare_arms`), for the
target against the baseline of one folder.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from semiotics.errors import ConfigurationError, DataError
from semiotics.learning.metrics import (
    Difference,
    Equivalence,
    Summary,
    difference,
    equivalence,
    probability_of_improvement,
    run_values,
)
from semiotics.positions import Position

__all__ = ["RunSet", "Comparison", "METRICS", "load_runs", "compare_runs", "pair_keys", "LOWER_IS_BETTER",
           "pairing_record", "team_pairing_record", "parse_operand", "TEAM_STREAM"]

#: Metric names as the command line gives them, and the per-run metric of each.
METRICS = {"jumpstart": "jumpstart", "asymptote": "asymptote", "area": "total", "threshold": "time_to_threshold"}

#: Metrics where a smaller value is better (the probability of improvement counts A < B).
LOWER_IS_BETTER = ("threshold",)

_REPLICATE = re.compile(r"rep_(\d{1,6})")

Key = tuple[int, int, int]  # (master seed, seed stream, run index)

#: The seed stream of a team experiment's members: run ``i`` of a team of master seed ``S`` is the ``i``-th
#: child of ``SeedSequence(S)`` (not a phase of it, as a transfer experiment's arms are), so two team
#: experiments of one seed pair run by run (the same worlds until their members' actions differ).
TEAM_STREAM = -1


@dataclass(frozen=True)
class RunSet:
    """The curves of one arm (runs, episodes), each run's key, and where they came from."""

    label: str
    curves: np.ndarray
    keys: tuple[Key, ...] | None
    world: str

    @property
    def runs(self) -> int:
        return int(self.curves.shape[0])


@dataclass(frozen=True)
class Comparison:
    """A against B: every metric's difference, P(A beats B) and, if asked, a TOST verdict."""

    a: str
    b: str
    paired: bool
    pairing: str
    n_a: int
    n_b: int
    threshold: float
    differences: dict[str, Difference]
    means: dict[str, tuple[float, float]]
    improvement_metric: str
    improvement: Summary
    equivalence_metric: str
    equivalence: Equivalence | None

    def as_dict(self) -> dict[str, Any]:
        return {"a": self.a, "b": self.b, "paired": self.paired, "pairing": self.pairing, "n_a": self.n_a,
                "n_b": self.n_b, "threshold": self.threshold,
                "differences": {k: v.as_dict() for k, v in self.differences.items()},
                "means": {k: list(v) for k, v in self.means.items()},
                "probability_of_improvement": {"metric": self.improvement_metric, **self.improvement.as_dict()},
                "equivalence": None if self.equivalence is None
                else {"metric": self.equivalence_metric, **self.equivalence.as_dict()}}


def _stream(arm: str, experiment: dict[str, Any], kind: str = "transfer") -> int | None:
    """The seed stream of an arm (see :mod:`semiotics.learning.experiments.plan`), None if unknown."""
    if kind == "team":
        return TEAM_STREAM
    if arm == "source":
        return 0
    if arm in ("target", "baseline"):
        return 1
    for j, extra in enumerate(experiment.get("compare") or []):
        if isinstance(extra, dict) and f"{extra.get('agent')}_{extra.get('learner')}" == arm:
            return 2 + j
    return None


def _regular(path: Path) -> None:
    if path.is_symlink():
        raise DataError("refusing to read through a symbolic link", Position(str(path), 0, 0))
    if not path.is_file():
        raise DataError("not found (an experiment's output folder holds curves.csv and config.json)",
                        Position(str(path), 0, 0))


def _read_config(path: Path) -> dict[str, Any]:
    _regular(path)
    try:
        config = json.loads(path.read_text(encoding="utf-8"))
        experiment = config["experiment"]
        seed = int(config["seeds"]["seed"])
        if not isinstance(experiment, dict) or not isinstance(experiment.get("name"), str) or seed < 0:
            raise TypeError("no experiment")
    except OSError as err:
        raise DataError(f"cannot read: {err.strerror or err}", Position(str(path), 0, 0)) from None
    except (ValueError, KeyError, TypeError, RecursionError) as err:
        raise DataError(f"not the config.json of an experiment ({type(err).__name__})",
                        Position(str(path), 0, 0)) from None
    return dict(config)


def _one_folder(directory: Path, arm: str) -> RunSet:
    from semiotics.learning.plots import read_curves_csv

    _regular(directory / "curves.csv")
    arms, curves = read_curves_csv(directory / "curves.csv")
    if arm not in arms:
        raise ConfigurationError(f"{directory}: no arm '{arm}'", None, f"its arms: {', '.join(arms)}")
    data = curves[arms.index(arm)]
    kept = ~np.isnan(data).all(axis=1)
    data = data[kept][:, ~np.isnan(data[kept]).all(axis=0)]
    if np.isnan(data).any():
        raise DataError(f"arm '{arm}' has runs of different lengths", Position(str(directory / "curves.csv"), 0, 0))
    config = _read_config(directory / "config.json")
    stream = _stream(arm, config["experiment"], str(config.get("kind", "transfer")))
    seed = int(config["seeds"]["seed"])
    keys = None if stream is None else tuple((seed, stream, int(i)) for i in np.flatnonzero(kept))
    world = json.dumps(config.get("world"), sort_keys=True)
    return RunSet(f"{directory}:{arm}", data, keys, world)


def _replicates(directory: Path) -> list[Path]:
    """The experiment folders of the replicates under ``directory`` (``rep_K/NAME``), in order of K."""
    found = []
    for child in directory.iterdir() if directory.is_dir() else ():
        match = _REPLICATE.fullmatch(child.name)
        if match and child.is_dir() and not child.is_symlink():
            inner = [p for p in child.iterdir() if p.is_dir() and not p.is_symlink() and (p / "curves.csv").exists()]
            if len(inner) != 1:
                raise DataError(f"{child}: a replicate folder holds one experiment folder, found {len(inner)}")
            found.append((int(match.group(1)), inner[0]))
    return [p for _, p in sorted(found)]


def load_runs(directory: str | Path, arm: str = "target") -> RunSet:
    """One arm's runs from an experiment's output folder, or pooled over the replicates under it.

    Raises
    ------
    DataError
        For a missing, linked or malformed ``curves.csv`` / ``config.json``.
    ConfigurationError
        For an arm the folder does not hold.
    """
    directory = Path(directory)
    if directory.is_symlink():
        raise DataError("refusing to read through a symbolic link", Position(str(directory), 0, 0))
    reps = _replicates(directory)
    if not reps:
        return _one_folder(directory, arm)
    sets = [_one_folder(p, arm) for p in reps]
    episodes = {s.curves.shape[1] for s in sets}
    if len(episodes) != 1:
        raise DataError(f"{directory}: the replicates have different numbers of episodes ({sorted(episodes)})")
    keys: tuple[Key, ...] | None = None
    if all(s.keys is not None for s in sets):
        keys = tuple(k for s in sets for k in (s.keys or ()))
        if len(set(keys)) != len(keys):
            raise DataError(f"{directory}: two replicates share a master seed; they are not replicates")
    return RunSet(f"{directory}:{arm}", np.concatenate([s.curves for s in sets]), keys, sets[0].world)


def parse_operand(text: str) -> tuple[str, str]:
    """``DIR[:ARM]`` as (DIR, ARM); the arm defaults to ``target``.

    Examples
    --------
    >>> parse_operand("results/fig4:baseline")
    ('results/fig4', 'baseline')
    >>> parse_operand("results/fig4")
    ('results/fig4', 'target')
    """
    head, sep, tail = text.rpartition(":")
    if sep and tail and "/" not in tail and head:
        return head, tail
    return text, "target"


def pair_keys(a: tuple[Key, ...] | None, b: tuple[Key, ...] | None) -> tuple[np.ndarray, np.ndarray] | None:
    """The indexes of the runs of A and of B that share a key, in key order; None if they share none.

    Examples
    --------
    >>> pair_keys(((4, 1, 0), (4, 1, 1), (4, 1, 2)), ((4, 1, 2), (4, 1, 1), (9, 1, 0)))
    (array([1, 2]), array([1, 0]))
    >>> pair_keys(((4, 1, 0),), ((5, 1, 0),)) is None
    True
    """
    if a is None or b is None:
        return None
    where_b = {k: j for j, k in enumerate(b)}
    shared = sorted(set(a) & set(where_b))
    if not shared:
        return None
    where_a = {k: i for i, k in enumerate(a)}
    return np.array([where_a[k] for k in shared]), np.array([where_b[k] for k in shared])


def compare_runs(a: RunSet, b: RunSet, *, paired: bool | None = None, improvement: str = "area",
                 equivalence_bound: float | None = None, equivalence_metric: str | None = None,
                 threshold_fraction: float = 0.9, window: int = 5, resamples: int = 2000,
                 seed: int = 0) -> Comparison:
    """Every metric of A against B; paired on their shared seeds unless ``paired=False``.

    ``paired=None`` pairs when the two share run keys; ``paired=True`` refuses
    sets that share none. The threshold of ``threshold`` (time to threshold) is
    ``threshold_fraction`` of B's mean asymptote.

    Examples
    --------
    >>> a = RunSet("a", np.array([[3.0, 4], [5, 6], [4, 4]]), ((1, 1, 0), (1, 1, 1), (1, 1, 2)), "w")
    >>> b = RunSet("b", np.array([[1.0, 4], [2, 6], [3, 4]]), ((1, 1, 0), (1, 1, 1), (1, 1, 2)), "w")
    >>> c = compare_runs(a, b)
    >>> c.paired, round(c.differences["jumpstart"].mean, 3), round(c.differences["jumpstart"].ci_low, 3)
    (True, 2.0, -0.484)
    """
    for name in (improvement, equivalence_metric or improvement):
        if name not in METRICS:
            raise ConfigurationError(f"unknown metric '{name}'", None, f"metrics: {', '.join(METRICS)}")
    if a.curves.shape[1] != b.curves.shape[1]:
        raise ConfigurationError(f"{a.label} has {a.curves.shape[1]} episodes per run and {b.label} "
                                 f"{b.curves.shape[1]}: the metrics would not measure the same thing")
    pairs = pair_keys(a.keys, b.keys) if paired is not False else None
    if paired is True and pairs is None:
        raise ConfigurationError(f"{a.label} and {b.label} share no seeds: they cannot be paired",
                                 None, "compare them unpaired (drop --paired)")
    if pairs is not None:
        ia, ib = pairs
        left = (a.runs - len(ia)) + (b.runs - len(ib))
        worlds = "" if a.world == b.world else "; the two worlds' settings differ"
        how = (f"paired by seed: {len(ia)} pairs of runs with the same master seed, seed stream and run index"
               + (f" ({left} runs without a partner left out)" if left else "") + worlds)
        curves_a, curves_b = a.curves[ia], b.curves[ib]
    else:
        reason = ("no seeds recorded" if a.keys is None or b.keys is None
                  else "asked for" if paired is False else "they share no seeds")
        how = f"unpaired ({reason}): two independent samples of {a.runs} and {b.runs} runs"
        curves_a, curves_b = a.curves, b.curves
    is_paired = pairs is not None
    tail = max(1, int(round(curves_b.shape[1] * 0.1)))
    threshold = threshold_fraction * float(curves_b[:, -tail:].mean())
    va, vb = run_values(curves_a, threshold, window), run_values(curves_b, threshold, window)
    diffs = {name: difference(va[key], vb[key], paired=is_paired, resamples=resamples, seed=seed)
             for name, key in METRICS.items()}
    means = {name: (float(va[key].mean()), float(vb[key].mean())) for name, key in METRICS.items()}
    key = METRICS[improvement]
    sign = -1.0 if improvement in LOWER_IS_BETTER else 1.0
    p = probability_of_improvement(sign * va[key], sign * vb[key], resamples=resamples, seed=seed)
    tost = None
    tost_metric = equivalence_metric or improvement
    if equivalence_bound is not None:
        tkey = METRICS[tost_metric]
        tost = equivalence(va[tkey], vb[tkey], equivalence_bound, paired=is_paired)
    return Comparison(a.label, b.label, is_paired, how, len(curves_a), len(curves_b), threshold, diffs, means,
                      improvement, p, tost_metric, tost)


def pairing_record(seed: int, arms: tuple[str, ...], compare_arms: tuple[str, ...], runs: int,
                   source_runs: int) -> dict[str, Any]:
    """Which arms share which runs, for ``metrics.json``: each arm's seed stream and run keys.

    Examples
    --------
    >>> record = pairing_record(4, ("source", "target", "baseline"), (), 30, 30)
    >>> record["paired"]
    [['target', 'baseline']]
    >>> record["arms"]["target"]
    {'seed': 4, 'stream': 1, 'runs': [0, 29]}
    """
    streams = {"source": 0, "target": 1, "baseline": 1, **{arm: 2 + j for j, arm in enumerate(compare_arms)}}
    record: dict[str, Any] = {"key": "a run is (master seed, seed stream, run index); arms of one stream share "
                                     "their runs' worlds and initial tables and are compared pair by pair",
                              "arms": {}, "paired": []}
    groups: dict[int, list[str]] = {}
    for arm in arms:
        if arm not in streams:
            continue
        count = source_runs if arm == "source" else runs
        record["arms"][arm] = {"seed": seed, "stream": streams[arm], "runs": [0, count - 1]}
        groups.setdefault(streams[arm], []).append(arm)
    record["paired"] = [group for group in groups.values() if len(group) > 1]
    return record


def team_pairing_record(seed: int, arms: tuple[str, ...], runs: int) -> dict[str, Any]:
    """Which runs a team experiment's members share, for its ``metrics.json``: every member, one stream.

    Two team experiments with one master seed (``share every 1000`` and
    ``share every 10000``, say) share these keys too, so ``semiotics compare``
    pairs their members run by run.

    Examples
    --------
    >>> record = team_pairing_record(13, ("typea_0", "typeb_0"), 30)
    >>> record["arms"]["typeb_0"], record["paired"]
    ({'seed': 13, 'stream': -1, 'runs': [0, 29]}, [['typea_0', 'typeb_0']])
    """
    return {"key": "a run is (master seed, seed stream, run index); every member of a team experiment is in "
                   f"stream {TEAM_STREAM} (run i: the i-th child of the master seed), so team experiments of one "
                   "master seed pair run by run",
            "arms": {arm: {"seed": seed, "stream": TEAM_STREAM, "runs": [0, runs - 1]} for arm in arms},
            "paired": [list(arms)] if len(arms) > 1 else []}
