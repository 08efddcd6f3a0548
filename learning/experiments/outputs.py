"""An experiment's results and its outputs in ``OUT/NAME/``.

:func:`finish` turns the completed runs into an :class:`ExperimentResult`
(curves and metrics) and :func:`write_outputs` writes ``curves.csv``
(``arm,run,episode,food``), ``metrics.json``, ``config.json``, ``curves.png``
and, with saved tables, ``tables/ARM.npz``, with saved transitions
``transitions/ARM.transitions.npz`` (one file per learning arm, every run in
it; a team experiment's arms are its members), each file atomically.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from semiotics.files import atomic_write_bytes, atomic_write_text, output_directory
from semiotics.learning.compare import pairing_record, team_pairing_record
from semiotics.learning.experiments.plan import TeamPlan, team_metrics, team_title
from semiotics.learning.experiments.provenance import plain
from semiotics.learning.metrics import arm_metrics, compare_arms
from semiotics.learning.plots import curves_png, experiment_title
from semiotics.learning.tables import save_table
from semiotics.learning.transition_files import save_transitions
from semiotics.learning.transitions import Transitions, describe, from_run_rows
from semiotics.model.specs import ExperimentSpec, TeamSpec

__all__ = ["ExperimentResult", "finish", "write_outputs", "curves_csv", "title_of", "check_output_folders"]


@dataclass(frozen=True, eq=False)
class ExperimentResult:
    """An experiment's curves and metrics.

    ``curves[arm, run, episode]`` is food per episode; an arm with fewer runs
    (a shared source) is padded with NaN.
    """

    spec: ExperimentSpec | TeamSpec
    arms: tuple[str, ...]
    curves: np.ndarray
    metrics: dict[str, Any]
    config: dict[str, Any]
    tables: dict[str, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)
    transitions: dict[str, Transitions] = field(default_factory=dict)

    def arm(self, name: str) -> np.ndarray:
        """The curves of one arm, NaN-padded runs and episodes dropped: (runs, episodes)."""
        return _trimmed(self.curves[self.arms.index(name)])


def _trimmed(data: np.ndarray) -> np.ndarray:
    """Curves (runs, episodes) without the all-NaN runs and episodes of padding."""
    data = data[~np.isnan(data).all(axis=1)]
    return data[:, ~np.isnan(data).all(axis=0)]


def _transitions(arms: tuple[str, ...], plan: Any, done: dict[int, dict[str, np.ndarray]],
                 runs: int) -> dict[str, Transitions]:
    """Each arm's transitions over every run, from the run files' rows (arms whose run files hold them)."""
    return {arm: from_run_rows([done[i][f"transitions_{arm}"] for i in range(runs)], describe(plan.observer(arm)))
            for arm in arms if f"transitions_{arm}" in done[0]}


def finish(spec: Any, arms: tuple[str, ...], plan: Any, done: dict[int, dict[str, np.ndarray]],
           config: dict[str, Any], directory: Path | None, save_tables: bool,
           save_transitions: bool = False) -> ExperimentResult:
    """The result of an experiment whose runs are all ``done`` (its outputs written in ``directory``, if any)."""
    transitions = _transitions(arms, plan, done, spec.runs) if save_transitions else {}
    if isinstance(plan, TeamPlan):
        curves = plan.curves(done)
        team = {**team_metrics(arms, curves), "pairing": team_pairing_record(spec.seed, arms, spec.runs)}
        result = ExperimentResult(spec, arms, curves, team, config, plan.tables(done) if save_tables else {},
                                  transitions)
        if directory is not None:
            write_outputs(result, directory, plan)
        return result
    if "source" in arms and spec.sources != "per-run":
        plan.fixed_source(save_transitions)  # its curves (recomputed identically after a resume)
        if plan.source_transitions is not None and save_transitions:
            transitions["source"] = plan.source_transitions
    # The source may learn for another budget (source_steps): its curves are NaN past their end.
    episodes = max(len(data) for data in done[0].values() if data.ndim == 1)
    source_runs = len(plan.shared[2]) if "source" in arms and plan.shared is not None else 0
    if source_runs and plan.shared is not None:
        episodes = max(episodes, plan.shared[2].shape[1])
    curves = np.full((len(arms), max(spec.runs, source_runs), episodes), np.nan)
    for a, arm in enumerate(arms):
        if arm == "source" and plan.shared is not None:
            shared_curves = plan.shared[2]
            curves[a, : len(shared_curves), : shared_curves.shape[1]] = shared_curves
            continue
        for i in range(spec.runs):
            curve = done[i][f"curve_{arm}"]
            curves[a, i, : len(curve)] = curve
    result_arms = {arm: _trimmed(curves[i]) for i, arm in enumerate(arms)}
    metrics: dict[str, Any] = {"target_vs_baseline": compare_arms(result_arms["target"], result_arms["baseline"])}
    threshold = metrics["target_vs_baseline"]["threshold"]
    for arm in arms:
        if arm not in ("target", "baseline"):
            metrics[arm] = {k: v.as_dict() for k, v in arm_metrics(result_arms[arm], threshold).items()}
            if arm != "source":
                metrics[f"{arm}_vs_baseline"] = compare_arms(result_arms[arm], result_arms["baseline"],
                                                             paired=False)  # another seed stream

    metrics["pairing"] = pairing_record(spec.seed, arms, tuple(a for a in arms if a not in ("source", "target", "baseline")),
                                        spec.runs, len(result_arms["source"]) if "source" in result_arms else 0)
    if spec.transfer == "rules":  # how many of the source's rules reached the target, per run
        kept_dropped = np.stack([done[i]["rules_kept_dropped"] for i in range(spec.runs)])
        metrics["rules"] = {"kept": kept_dropped[:, 0].tolist(), "dropped": kept_dropped[:, 1].tolist(),
                            "mean_kept": float(kept_dropped[:, 0].mean()),
                            "mean_dropped": float(kept_dropped[:, 1].mean())}
    tables: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    if save_tables:
        for arm in arms:
            if f"q_{arm}" in done[0]:
                tables[arm] = (np.stack([done[i][f"q_{arm}"] for i in range(spec.runs)]),
                               np.stack([done[i][f"counts_{arm}"] for i in range(spec.runs)]))
        if plan.shared is not None:
            tables["source"] = (plan.shared[0], plan.shared[1])
    result = ExperimentResult(spec, arms, curves, metrics, config, tables, transitions)
    if directory is not None:
        write_outputs(result, directory, plan)
    return result


def curves_csv(result: ExperimentResult) -> str:
    """``arm,run,episode,food`` rows (episodes 1-based)."""
    lines = ["arm,run,episode,food"]
    for a, arm in enumerate(result.arms):
        data = result.curves[a]
        for run in range(data.shape[0]):
            if np.isnan(data[run]).all():
                continue
            lines.extend(f"{arm},{run},{e + 1},{int(v)}" for e, v in enumerate(data[run]) if not np.isnan(v))
    return "\n".join(lines) + "\n"


def write_outputs(result: ExperimentResult, directory: Path, plan: Any) -> None:
    """``curves.csv``, ``metrics.json``, ``config.json``, ``curves.png`` (and ``tables/``, ``transitions/``)
    in ``directory``."""
    output_directory(directory.parent, directory.name)
    for arm, recorded in result.transitions.items():
        output_directory(directory, "transitions")
        save_transitions(directory / "transitions" / f"{arm}.transitions.npz", recorded,
                         extra={"experiment": result.spec.name, "arm": arm})
    atomic_write_text(directory / "curves.csv", curves_csv(result))
    atomic_write_text(directory / "metrics.json", json.dumps(result.metrics, indent=2, sort_keys=True) + "\n")
    atomic_write_text(directory / "config.json", json.dumps(result.config, indent=2, sort_keys=True) + "\n")
    spec = result.spec
    if isinstance(spec, TeamSpec):
        atomic_write_bytes(directory / "curves.png", curves_png(result.arms, result.curves, team_title(spec),
                                                                spec.episode, palette=result.config.get("palette")))
        for arm, (q, counts) in result.tables.items():
            obs = plan.observer(arm)
            output_directory(directory, "tables")
            save_table(directory / "tables" / f"{arm}.npz", q, counts, agent=obs.agent, sensors=obs.sensors,
                       alphabets=tuple(a for _, a in obs.axes), actions=obs.actions.names,
                       extra={"experiment": spec.name, "arm": arm})
        return
    atomic_write_bytes(directory / "curves.png", curves_png(result.arms, result.curves, title_of(result),
                                                            smooth=spec.smooth))
    for arm, (q, counts) in result.tables.items():
        if arm not in ("source", "target", "baseline"):
            continue
        output_directory(directory, "tables")
        agent = spec.source.agent if arm == "source" else spec.target.agent
        obs = plan.source_obs if arm == "source" else plan.target_obs
        save_table(directory / "tables" / f"{arm}.npz", q, counts, agent=agent, sensors=obs.sensors,
                   alphabets=tuple(a for _, a in obs.axes), actions=obs.actions.names,
                   extra={"experiment": spec.name, "arm": arm})


def check_output_folders(directory: Path, save_tables: bool, save_transitions: bool) -> None:
    """Refuse, before any run, a ``tables/`` or ``transitions/`` folder to be written that is a symbolic link or
    a file (:func:`write_outputs` would refuse it after the runs).

    Raises
    ------
    ConfigurationError
        Naming the folder.
    """
    from semiotics.errors import ConfigurationError

    for wanted, name in ((save_tables, "tables"), (save_transitions, "transitions")):
        folder = directory / name
        if wanted and folder.is_symlink():
            raise ConfigurationError(f"'{folder}' is a symbolic link; the project never writes through one",
                                     None, "remove the link (or give another --out)")
        if wanted and folder.exists() and not folder.is_dir():
            raise ConfigurationError(f"'{folder}' is not a folder", None, "remove it (or give another --out)")


def title_of(result: ExperimentResult) -> str:
    """The plot title: the experiment's name and settings (as ``semiotics plot`` redraws it)."""
    return experiment_title(plain(result.spec))
