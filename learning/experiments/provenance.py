"""What made an experiment's results: ``config.json``, the hashes that key its checkpoints, and the refusal
to write over results of other settings.

``config.json`` records the experiment, its world and learners (every
setting), the seeds, the files read and their SHA-256, the tables read and
theirs, and the versions. The checkpoint key (:func:`checkpoint_key`) hashes
what a result depends on (:data:`KEYED`, and whether tables are saved): two
folders with one key hold the same results.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping, Sequence
from dataclasses import fields, is_dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from semiotics.errors import ConfigurationError
from semiotics.files import read_regular
from semiotics.learning.experiments.checkpoints import read_key
from semiotics.learning.experiments.plan import arm_names, member_names
from semiotics.model.specs import ExperimentSpec, TeamSpec
from semiotics.positions import Position

if TYPE_CHECKING:
    from semiotics.model import Model

__all__ = ["experiment_config", "checkpoint_key", "plain", "settings_differences", "refuse_other_settings", "KEYED"]


def _file_hash(model: Model) -> str:
    digest = hashlib.sha256()
    for file in model.files:
        try:
            digest.update(Path(file).read_bytes())
        except OSError:
            digest.update(file.encode())
    return digest.hexdigest()


def _tables_hash(spec: ExperimentSpec | TeamSpec) -> dict[str, str]:
    """The SHA-256 of each table file the experiment reads (a checkpoint's key covers them)."""
    out: dict[str, str] = {}
    if isinstance(spec, TeamSpec):
        return out
    for arm in (spec.source, spec.target, *spec.compare):
        if arm.table is None:
            continue
        digest = hashlib.sha256()
        try:
            with open(arm.table, "rb") as handle:
                for block in iter(lambda: handle.read(1 << 20), b""):  # noqa: B023
                    digest.update(block)
        except OSError as err:
            # validate_experiment (which runs after) reports the file with its position.
            out[arm.table] = f"unreadable: {err.strerror or err}"
            continue
        out[arm.table] = digest.hexdigest()
    return out


def plain(obj: Any) -> Any:
    """A spec as JSON data; a position as ``FILE:LINE:COL`` (never the source text it keeps)."""
    if isinstance(obj, Position):
        return str(obj)
    if is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: plain(getattr(obj, f.name)) for f in fields(obj)}
    if isinstance(obj, (list, tuple)):
        return [plain(x) for x in obj]
    if isinstance(obj, dict):
        return {str(k): plain(v) for k, v in obj.items()}
    if obj is None or isinstance(obj, (bool, int, float, str)):
        return obj
    return str(obj)


def experiment_config(model: Model, spec: ExperimentSpec | TeamSpec) -> dict[str, Any]:
    """The ``config.json`` of an experiment: its settings, seeds, files and their hashes, versions."""
    import platform

    import numba

    from semiotics.version import __version__, source_commit

    if isinstance(spec, TeamSpec):
        learners = [learner for _, learner in spec.members()]
        seeds: dict[str, Any] = {"seed": spec.seed, "runs": [spec.seed]}
        # Colours over every member of the file's team experiments, so an agent keeps its colour in each
        # figure (not part of the checkpoint key).
        palette = [n for team in model.teams for n in member_names([agent for agent, _ in team.members()])]
        kind: dict[str, Any] = {"kind": "team", "arms": list(arm_names(spec)), "palette": palette}
    else:
        learners = [arm.learner for arm in (spec.source, spec.target, *spec.compare)]
        seeds = {"seed": spec.seed, "source": [spec.seed, 0], "target_and_baseline": [spec.seed, 1],
                 "compare": [[spec.seed, 2 + j] for j in range(len(spec.compare))]}
        kind = {"kind": "transfer"}
    return {
        **kind,
        "experiment": plain(spec),
        "world": plain(model.world(spec.world)),
        "learners": {learner: plain(model.learner(learner)) for learner in learners},
        "seeds": seeds,
        "files": list(model.files),
        "file_sha256": _file_hash(model),
        "tables_sha256": _tables_hash(spec),
        "versions": {"semiotics": __version__, "python": platform.python_version(), "numpy": np.__version__,
                     "numba": numba.__version__, "git_commit": source_commit()},
    }


#: What a result depends on, in ``config.json``: two folders with the same of these hold the same results.
KEYED = ("experiment", "world", "learners", "file_sha256", "tables_sha256")


def _flat(obj: Any, prefix: str = "") -> dict[str, Any]:
    """Nested JSON data as ``{"a.b.c": value}`` (positions left out: they move with the file).

    Examples
    --------
    >>> _flat({"learners": {"greedy": {"alpha": 0.1, "position": "x:1:1"}}, "runs": 3})
    {'learners.greedy.alpha': 0.1, 'runs': 3}
    """
    if isinstance(obj, dict):
        out: dict[str, Any] = {}
        for key, value in obj.items():
            if key != "position":
                out.update(_flat(value, f"{prefix}{key}."))
        return out
    return {prefix.rstrip("."): obj}


def settings_differences(old: Mapping[str, Any], new: Mapping[str, Any], keys: Sequence[str] = KEYED) -> list[str]:
    """``setting: old -> new`` for every setting (of ``keys``) in which two ``config.json`` differ.

    Examples
    --------
    >>> settings_differences({"learners": {"greedy": {"alpha": 0.1}}}, {"learners": {"greedy": {"alpha": 0.3}}})
    ['learners.greedy.alpha: 0.1 -> 0.3']
    """
    a = _flat({k: old.get(k) for k in keys})
    b = _flat({k: new.get(k) for k in keys})
    return [f"{k}: {json.dumps(a.get(k))} -> {json.dumps(b.get(k))}" for k in sorted(set(a) | set(b)) if a.get(k) != b.get(k)]


def refuse_other_settings(directory: Path, config: Mapping[str, Any], key: str, *, force: bool, resume: bool,
                          keys: Sequence[str] = KEYED) -> None:
    """Refuse to write over results of other settings in ``directory`` (unless ``force``).

    The folder's ``config.json`` (a finished experiment) is compared with
    ``config``; without one, the key of its ``runs/key.txt`` (an interrupted
    one) with ``key``.

    Raises
    ------
    ConfigurationError
        Naming the settings that differ (at most eight), with the ways out:
        ``--force`` to replace, another ``--out``.
    """
    if force or not (directory.exists() or directory.is_symlink()):
        return
    found = directory / "config.json"
    stamp = directory / "runs" / "key.txt"
    differences: list[str] = []
    if found.exists() or found.is_symlink():
        try:
            old = json.loads(read_regular(found, 64 * 1024**2))
            differences = settings_differences(old if isinstance(old, dict) else {}, config, keys)
        except (OSError, ValueError) as err:
            differences = [f"its config.json cannot be read ({getattr(err, 'strerror', None) or err})"]
    elif stamp.exists() or stamp.is_symlink():
        if read_key(stamp) != key:
            differences = ["its completed runs were made with other settings (runs/key.txt differs)"]
    if not differences:
        return
    shown = "; ".join(differences[:8]) + (f"; and {len(differences) - 8} more" if len(differences) > 8 else "")
    what = "cannot resume" if resume else "not replaced"
    raise ConfigurationError(
        f"{directory} holds results of other settings ({what}): {shown}", None,
        "add --force to replace them, or give another --out (results/<experiment>/ is the default place)")


def checkpoint_key(config: dict[str, Any], save_tables: bool, save_transitions: bool = False) -> str:
    """The SHA-256 of what the results depend on (:data:`KEYED`, and whether run files hold tables and
    transitions)."""
    keyed = [config["experiment"], config["world"], config["learners"], config["file_sha256"],
             config["tables_sha256"], save_tables]
    if save_transitions:  # (the key of a run without them is the one it always was)
        keyed.append("transitions")
    return hashlib.sha256(json.dumps(keyed, sort_keys=True).encode()).hexdigest()
