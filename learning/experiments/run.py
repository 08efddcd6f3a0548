"""The one runner of transfer and team experiments: resolve, check, plan, run in batches, keep, finish.

:func:`run_experiment` runs one experiment of either kind: it resolves the
settings and overrides, checks everything a run compiles before anything is
written (:func:`~semiotics.learning.validation.validate_experiment`), refuses
to write over results of other settings, locks the output folder, builds the
plan once (:mod:`~semiotics.learning.experiments.plan`), then computes the
runs in batches. Each finished run is saved at once under ``DIR/NAME/runs/``
(atomically; :mod:`~semiotics.learning.experiments.checkpoints`), so an
interrupted experiment keeps them and ``resume=True`` completes the rest with
results identical to an uninterrupted run. The outputs are written by
:mod:`~semiotics.learning.experiments.outputs`.

A runner that schedules runs itself (a sweep) uses :func:`open_runs`,
:func:`run_range` and :func:`save_run`; :func:`check_experiments` checks the
experiments a command selects, all before any is run.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures.process import BrokenProcessPool
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from semiotics.errors import ConfigurationError, SemioticsError
from semiotics.learning.budget import check_budget, check_team_budget
from semiotics.learning.experiments.checkpoints import (
    checkpoint_secret,
    lock_folder,
    prepare_runs,
    save_run,
    write_run,
)
from semiotics.learning.experiments.outputs import ExperimentResult, check_output_folders, finish
from semiotics.learning.experiments.plan import TeamPlan, arm_names, make_plan
from semiotics.learning.experiments.provenance import (
    checkpoint_key,
    experiment_config,
    refuse_other_settings,
    settings_differences,
)
from semiotics.learning.validation import raise_all, validate_experiment
from semiotics.limits import INT64_MAX, current_limits
from semiotics.logic.inference import evaluate
from semiotics.model.settings import check_limit
from semiotics.model.specs import ExperimentSpec, TeamSpec

if TYPE_CHECKING:
    from semiotics.model import Model

__all__ = ["run_experiment", "resolve_experiment", "validate_experiment", "ExperimentResult",
           "ExperimentInterrupted", "OVERRIDABLE", "run_range", "open_runs", "save_run", "Overrides",
           "run_team_experiment", "check_folder", "experiment_spec", "interpretation_of", "refuse_other_settings",
           "settings_differences", "check_experiments", "run_experiments", "planned_steps", "Progress"]

#: Overrides of any block's settings: ``{"KIND.NAME.SETTING": value}`` or ``["KIND.NAME.SETTING=VALUE"]``.
Overrides = Mapping[str, Any] | Sequence[str]

#: Settings a caller (or the CLI) may override.
OVERRIDABLE = ("runs", "steps", "seed", "episode")


class ExperimentInterrupted(SemioticsError):
    """Raised when an experiment is interrupted (Ctrl-C) after saving the
    completed runs; ``resume=True`` completes it."""

    def __init__(self, name: str, done: int, total: int, where: Path | None, cause: str = "interrupted") -> None:
        place = f" in {where}" if where is not None else ""
        super().__init__(
            f"experiment '{name}' stopped ({cause}): {done} of {total} runs completed and kept{place}",
            None,
            "run it again with --resume to complete the rest (results identical to an uninterrupted run)"
            if where is not None else "give an output directory to keep completed runs",
        )
        self.done, self.total = done, total

def experiment_spec(model: Model, name: str) -> ExperimentSpec | TeamSpec:
    """The transfer or team experiment called ``name``.

    Examples
    --------
    >>> from semiotics import load
    >>> type(experiment_spec(load("examples/team.sign"), "pair")).__name__
    'TeamSpec'
    """
    if name in {t.name for t in model.teams}:
        return model.team(name)
    return model.experiment(name)


def resolve_experiment(model: Model, name: str, **overrides: Any) -> Any:
    """The experiment ``name`` (transfer or team) with the overrides :data:`OVERRIDABLE` applied
    (None keeps the file's value).

    Raises
    ------
    ConfigurationError
        For an unknown override or a value out of range.
    """
    spec = experiment_spec(model, name)
    unknown = set(overrides) - set(OVERRIDABLE)
    if unknown:
        raise ConfigurationError(f"cannot override {', '.join(sorted(unknown))}; overridable: {', '.join(OVERRIDABLE)}")
    clean = {k: v for k, v in overrides.items() if v is not None}
    for key, value in clean.items():
        if not isinstance(value, (int, np.integer)) or value < (0 if key == "seed" else 1):
            raise ConfigurationError(f"{key} must be {'>= 0' if key == 'seed' else 'positive'}, not {value!r}")
        if key == "seed" and value > INT64_MAX:
            raise ConfigurationError(f"seed must fit in 64 bits, not {value}")
        if key in ("steps", "runs"):
            check_limit(key, int(value), f"max_{key}")
    resolved = replace(spec, **clean)
    if isinstance(resolved, TeamSpec):
        check_team_budget(resolved)
    else:
        check_budget(resolved)
    return resolved


def run_experiment(
    model: Model,
    name: str,
    *,
    out: str | Path | None = None,
    jobs: int = 1,
    resume: bool = False,
    save_tables: bool = False,
    save_transitions: bool = False,
    progress: Callable[[int, int], None] | None = None,
    on_steps: Callable[[int], None] | None = None,
    batch: int | None = None,
    strict: bool = False,
    warn: Callable[[str], None] | None = None,
    overrides: Overrides | None = None,
    force: bool = False,
    **settings: Any,
) -> ExperimentResult:
    """Run one experiment of the model; optionally write its outputs to ``out/NAME``.

    Parameters
    ----------
    model, name
        The model and the experiment block's name.
    out
        A directory; ``out/NAME`` receives ``curves.csv``, ``metrics.json``,
        ``curves.png``, ``config.json`` (and ``tables/`` with ``save_tables``,
        ``transitions/`` with ``save_transitions``); completed runs are kept
        under ``out/NAME/runs/`` as they finish.
    jobs
        Worker processes (results do not depend on it).
    save_transitions
        Record every learning arm's transitions (every run's counted (state,
        action, next state, reward) steps; the curves and tables are the same
        either way) into ``ExperimentResult.transitions`` and, with ``out``,
        ``out/NAME/transitions/ARM.transitions.npz``
        (:mod:`~semiotics.learning.transition_files`). Run files keep each
        run's rows, so a resumed experiment's transitions equal an
        uninterrupted one's.
    resume
        Keep the completed runs found in ``out/NAME/runs/`` and compute the rest.
        Each run file is checked (its run index, seed, the experiment's key and
        its arrays); one that fails is reported through ``warn`` (default: a
        Python warning) and computed again.
    strict
        Refuse (a :class:`~semiotics.errors.DataError`) a run file that fails
        the checks instead of computing it again.
    progress
        Called with (runs done, runs in all), at the start and after each batch of runs.
    on_steps
        Called with the env-steps of every arm's runs as they finish (for a
        progress bar's rate and remaining time).
    overrides
        Any setting of any block: ``{"learner.greedy.alpha": 0.3}`` or
        ``["learner.greedy.alpha=0.3"]`` (see :mod:`semiotics.model.overrides`);
        recorded in ``config.json``.
    force
        Replace the results of other settings found in ``out/NAME`` (without
        it they are refused: :func:`refuse_other_settings`).
    settings
        ``runs``, ``steps``, ``seed``, ``episode`` (None keeps the file's).

    Raises
    ------
    SemioticsError
        Whatever :func:`~semiotics.learning.validation.validate_experiment`
        finds, before anything is trained or written.
    ExperimentInterrupted
        On Ctrl-C, after keeping the completed runs.
    ConfigurationError
        For a limit passed (before any work), an output folder that cannot be
        written or that another process is writing (it is locked while the
        experiment runs).
    DataError
        With ``resume``: run files without their key, or (``strict``) a run
        file that fails its checks.
    """
    model, spec, config = _prepared(model, name, overrides, settings)
    # Everything is compiled (and a bad file refused) before any directory is made.
    interpretation = interpretation_of(model)
    validate_experiment(interpretation, spec)
    arms = arm_names(spec)
    directory = Path(out) / spec.name if out is not None else None
    runs_dir = directory / "runs" if directory is not None else None
    key = checkpoint_key(config, save_tables, save_transitions)
    if directory is not None:
        refuse_other_settings(directory, config, key, force=force, resume=resume)
        checkpoint_secret()  # (a bad secret is refused before any run, not when the first run file is signed)
    lock = lock_folder(directory) if directory is not None else None
    try:
        if directory is not None:
            check_output_folders(directory, save_tables, save_transitions)
        plan = make_plan(model, spec, jobs, interpretation, batch)
        plan.on_steps = on_steps
        if isinstance(plan, TeamPlan):  # a worker computes a slice of runs as run_range does
            plan.task = (run_range, model, spec.name, settings)
        done = prepare_runs(spec, plan, runs_dir, key, resume, strict, save_tables, warn, save_transitions)
        size = batch or max(4 * jobs, 8)
        if jobs > 1:
            from semiotics.learning.train import process_pool

            plan.pool = process_pool(min(jobs, spec.runs))
        try:
            return _run_batches(spec, arms, plan, done, config, directory, runs_dir, size,
                                (save_tables, save_transitions), progress, key)
        finally:
            if plan.pool is not None:
                plan.pool.shutdown(cancel_futures=True)
    finally:
        if lock is not None:
            lock.close()

# ---- pieces for a runner that schedules runs itself (sweeps) --------------------------------

def interpretation_of(model: Model) -> Any:
    """The model's interpretation (without provenance, which no run needs), once per model and fact
    budget: the checks before a run, the run itself and its workers' plans share it (and the observers
    built from it)."""
    return _interpretation(model, current_limits().max_facts)


@functools.lru_cache(maxsize=4)
def _interpretation(model: Model, max_facts: int) -> Any:
    return evaluate(model, provenance=False, max_facts=max_facts)


def _prepared(model: Model, name: str, overrides: Overrides | None,
              settings: dict[str, Any]) -> tuple[Model, ExperimentSpec, dict[str, Any]]:
    """The model with its overrides, the experiment's spec and its config."""
    from semiotics.model.overrides import apply_overrides, override_text

    if overrides:
        model = apply_overrides(model, overrides)
    spec = resolve_experiment(model, name, **settings)
    config = experiment_config(model, spec)
    if overrides:
        config["overrides"] = (
            {k: override_text(v) for k, v in overrides.items()} if isinstance(overrides, Mapping)
            else dict(text.partition("=")[::2] for text in overrides))
    return model, spec, config


def open_runs(model: Model, name: str, out: str | Path, *, resume: bool = False, save_tables: bool = False,
              overrides: Overrides | None = None, force: bool = False, save_transitions: bool = False,
              **settings: Any) -> tuple[Path, dict[int, dict[str, np.ndarray]]]:
    """Prepare ``out/NAME/runs/`` as :func:`run_experiment` does; return it and the completed runs
    (with ``resume``). Files saved there with :func:`save_run` are picked up by
    ``run_experiment(..., resume=True)``, which then only computes what is missing."""
    _, spec, config = _prepared(model, name, overrides, settings)
    runs_dir = Path(out) / spec.name / "runs"
    key = checkpoint_key(config, save_tables, save_transitions)
    refuse_other_settings(runs_dir.parent, config, key, force=force, resume=resume)  # before anything is removed
    plan = _cached_plan(model, name, _override_texts(overrides), tuple(sorted(settings.items())))
    # The run files found are verified as run_experiment's are (damaged or foreign ones computed again).
    return runs_dir, prepare_runs(spec, plan, runs_dir, key, resume, False, save_tables, None, save_transitions)


def check_folder(model: Model, name: str, out: str | Path, *, resume: bool = False, save_tables: bool = False,
                 overrides: Overrides | None = None, force: bool = False, save_transitions: bool = False,
                 **settings: Any) -> None:
    """Refuse, as :func:`run_experiment` would, to replace results of other settings in ``out/NAME``
    (a sweep checks every cell before it opens any)."""
    _, spec, config = _prepared(model, name, overrides, settings)
    refuse_other_settings(Path(out) / spec.name, config, checkpoint_key(config, save_tables, save_transitions),
                          force=force, resume=resume)


def _override_texts(overrides: Overrides | None) -> tuple[str, ...]:
    """Overrides as ``KIND.NAME.SETTING=VALUE`` texts (hashable, for the plan cache)."""
    from semiotics.model.overrides import override_text

    if not overrides:
        return ()
    if isinstance(overrides, Mapping):
        return tuple(f"{k}={override_text(v)}" for k, v in overrides.items())
    return tuple(overrides)


@functools.lru_cache(maxsize=64)  # a plan is small (~35 kB); a worker sees the cells in any order
def _cached_plan(model: Model, name: str, overrides: tuple[str, ...], settings: tuple[tuple[str, Any], ...]) -> Any:
    model, spec, _ = _prepared(model, name, list(overrides), dict(settings))
    interpretation = interpretation_of(model)
    validate_experiment(interpretation, spec)
    return make_plan(model, spec, 1, interpretation)


def run_range(model: Model, name: str, start: int, stop: int, *, overrides: Overrides | None = None,
              save_tables: bool = False, save_transitions: bool = False,
              **settings: Any) -> list[dict[str, np.ndarray]]:
    """Runs ``start..stop-1`` of one experiment, every arm, in this process.

    Each run depends only on the file, the settings and its index, so runs
    computed apart (by processes, by cluster workers, before and after a
    resume) equal those of one :func:`run_experiment`. Returns one dict per
    run, as the checkpoint files hold it (``curve_ARM``, and the tables with
    ``save_tables``, the transitions' rows with ``save_transitions``). The plan (observers, mapping, a shared source) is kept
    for the next call with the same arguments.
    """
    plan = _cached_plan(model, name, _override_texts(overrides), tuple(sorted(settings.items())))
    if not 0 <= start < stop <= plan.spec.runs:
        raise ConfigurationError(f"runs {start}..{stop - 1} are not runs of experiment '{name}' "
                                 f"(it has {plan.spec.runs})")
    return plan.batch(start, stop, save_tables, save_transitions)


def _contiguous_prefix(indexes: list[int]) -> list[int]:
    """The leading run of consecutive indexes: a batch is a slice of runs, and
    a gap (runs completed before a resume) starts a new batch.

    Examples
    --------
    >>> _contiguous_prefix([4, 5, 7, 8])
    [4, 5]
    """
    out = indexes[:1]
    for i in indexes[1:]:
        if i != out[-1] + 1:
            break
        out.append(i)
    return out


def _run_batches(spec: ExperimentSpec | TeamSpec, arms: tuple[str, ...], plan: Any,
                 done: dict[int, dict[str, np.ndarray]], config: dict[str, Any], directory: Path | None,
                 runs_dir: Path | None, size: int, keep: tuple[bool, bool],
                 progress: Callable[[int, int], None] | None, key: str) -> ExperimentResult:
    save_tables, save_transitions = keep
    todo = [i for i in range(spec.runs) if i not in done]
    if progress:
        progress(len(done), spec.runs)
    try:
        start = 0
        while start < len(todo):
            chunk = _contiguous_prefix(todo[start:start + size])
            results = plan.batch(chunk[0], chunk[-1] + 1, save_tables, save_transitions)
            for i, data in zip(chunk, results, strict=True):
                done[i] = data
                if runs_dir is not None:
                    write_run(runs_dir / f"run_{i:05d}.npz", data, i, spec.seed, key)
            start += len(chunk)
            if progress:
                progress(len(done), spec.runs)
    except KeyboardInterrupt:
        raise ExperimentInterrupted(spec.name, len(done), spec.runs, directory) from None
    except BrokenProcessPool:
        # Ctrl-C reaches the workers too; or a worker was killed (out of memory, say).
        raise ExperimentInterrupted(spec.name, len(done), spec.runs, directory,
                                    "a worker process ended") from None
    return finish(spec, arms, plan, done, config, directory, save_tables, save_transitions)

def run_team_experiment(model: Model, name: str, out: str | Path | None = None, *, runs: int | None = None,
                        steps: int | None = None, seed: int | None = None, **options: Any) -> ExperimentResult:
    """Run the team experiment ``name``: :func:`run_experiment` for a team experiment (kept for one release;
    ``run_experiment`` runs every kind, with the same options).

    Examples
    --------
    >>> from semiotics import load
    >>> result = run_team_experiment(load("examples/team.sign"), "share1000", runs=2, steps=3000)
    >>> result.arms, result.curves.shape
    (('typea_0', 'typeb_0'), (2, 2, 3))
    """
    model.team(name)  # a team experiment, or the error naming the team experiments
    return run_experiment(model, name, out=out, runs=runs, steps=steps, seed=seed, **options)


# ---- what a command runs: several experiments, checked together, with progress --------------

class Progress(Protocol):
    """What :func:`run_experiments` reports as it goes (a command's progress bars or lines)."""

    def start(self, name: str, runs: int) -> None:
        """Experiment ``name`` (of ``runs`` runs) starts."""

    def runs(self, done: int, total: int) -> None:
        """Runs of the current experiment done."""

    def steps(self, n: int) -> None:
        """``n`` more env-steps done."""

    def finished(self, name: str, where: str) -> None:
        """Experiment ``name`` finished; its outputs are in ``where``."""


def planned_steps(spec: ExperimentSpec | TeamSpec) -> int:
    """The env-steps an experiment takes: every per-run arm, and the sources trained once (a team: its runs).

    Examples
    --------
    >>> from semiotics import load
    >>> planned_steps(resolve_experiment(load("examples/team.sign"), "pair", runs=2, steps=3000))
    6000
    """
    if isinstance(spec, TeamSpec):  # one world per run
        return int(spec.runs * spec.steps)
    per_run = 2 + len(spec.compare) + (1 if spec.source.table is None and spec.sources == "per-run" else 0)
    fixed = 0
    if spec.source.table is None and spec.sources != "per-run":
        fixed = 1 if spec.sources == "shared" else spec.aggregate
    return int((per_run * spec.runs + fixed) * spec.steps)


def check_experiments(model: Model, names: Sequence[str], *, out: str | Path | None = None,
                      overrides: Overrides | None = None, **settings: Any) -> dict[str, ExperimentSpec | TeamSpec]:
    """Check every experiment of ``names`` as :func:`run_experiment` would, all before any is run; return their
    resolved specs.

    The overrides are applied and checked first; then every experiment is
    compiled against one interpretation (shared with the runs that follow, so
    each observer is built once) and every problem found is raised at once;
    then the output folder ``out`` is made (an unwritable place fails here).

    Raises
    ------
    SemioticsError
        Every problem found (an :class:`~semiotics.errors.ErrorGroup` for several).

    Examples
    --------
    >>> from semiotics import load
    >>> list(check_experiments(load("examples/team.sign"), ["pair"], runs=2))
    ['pair']
    """
    from semiotics.files import ensure_directory
    from semiotics.model.overrides import apply_overrides

    checked = apply_overrides(model, overrides) if overrides else model
    interpretation = interpretation_of(checked)
    specs: dict[str, ExperimentSpec | TeamSpec] = {}
    errors: list[SemioticsError] = []
    for name in names:
        try:
            specs[name] = resolve_experiment(checked, name, **settings)
            validate_experiment(interpretation, specs[name])
        except SemioticsError as err:
            errors.append(err)
    raise_all(errors)
    if out is not None:
        try:
            ensure_directory(out)
        except ConfigurationError as err:
            raise ConfigurationError(f"{err.message} (cannot make the output directory)") from None
    return specs


def run_experiments(model: Model, specs: Mapping[str, ExperimentSpec | TeamSpec], *, out: str | Path,
                    progress: Progress | None = None, **options: Any) -> dict[str, ExperimentResult]:
    """Run the experiments checked by :func:`check_experiments` (``specs``) one after the other into ``out``,
    each by :func:`run_experiment` with ``options`` (the same overrides and settings as the check), reporting
    to ``progress``.

    Raises
    ------
    ExperimentInterrupted
        On Ctrl-C, after keeping the completed runs of the experiment it stopped.
    """
    results: dict[str, ExperimentResult] = {}
    for name, spec in specs.items():
        if progress is not None:
            progress.start(name, spec.runs)
        results[name] = run_experiment(model, name, out=out, progress=progress.runs if progress else None,
                                       on_steps=progress.steps if progress else None, **options)
        if progress is not None:
            progress.finished(name, str(Path(out) / name))
    return results
