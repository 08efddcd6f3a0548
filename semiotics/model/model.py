"""The model of a ``.sign`` file: its signs, facts, rules, queries and blocks."""

from __future__ import annotations

import os
import re
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

from semiotics.errors import ConfigurationError, SignReferenceError
from semiotics.grammar.syntax import Clause, Query
from semiotics.limits import collector_paused
from semiotics.model.given import Clauses, Facts
from semiotics.model.loader import build_model_parts, read_source, read_statements
from semiotics.model.settings import did_you_mean
from semiotics.model.specs import ExperimentSpec, LearnerSpec, Sign, TeamSpec, WorldSpec

__all__ = ["Model", "load"]


@dataclass(frozen=True)
class Model:
    """Everything a ``.sign`` file (and its includes) says, validated.

    Build one with :func:`load`. Two models are equal when they say the same
    thing, wherever it was written.

    Attributes
    ----------
    signs
        Every sign, in declaration order.
    clauses
        The file's own facts and rules, in order (sign blocks excluded); runs
        of plain facts are held column by column until read one by one.
    queries, worlds, learners, experiments
        The statements and blocks of the file, in order.
    facts
        Every extensional fact: those the signs stand for, then the file's.
    files
        The files read, the main one first.
    """

    signs: tuple[Sign, ...]
    clauses: Clauses
    queries: tuple[Query, ...]
    worlds: tuple[WorldSpec, ...]
    learners: tuple[LearnerSpec, ...]
    experiments: tuple[ExperimentSpec, ...]
    facts: Facts = field(compare=False, repr=False)
    files: tuple[str, ...] = field(default=(), compare=False)
    teams: tuple[TeamSpec, ...] = ()

    # ---- look-ups -------------------------------------------------------
    @cached_property
    def _signs_by_name(self) -> dict[str, Sign]:
        return {s.name: s for s in self.signs}

    def find_sign(self, name: str) -> Sign | None:
        """The sign called ``name``, or None when there is none."""
        return self._signs_by_name.get(name)

    @property
    def rules(self) -> tuple[Clause, ...]:
        """The file's rules (clauses with a body)."""
        return self.clauses.rules

    def sign(self, name: str) -> Sign:
        """The sign called ``name``.

        Raises
        ------
        SignReferenceError
            When there is none (the closest name is suggested).
        """
        try:
            return self._signs_by_name[name]
        except KeyError:
            raise SignReferenceError(
                f"unknown sign '{name}'", None, did_you_mean(name, self._signs_by_name)
            ) from None

    def signs_of_kind(self, kind: str) -> tuple[Sign, ...]:
        """The signs of one kind (object, sensor, agent, action), in order."""
        return tuple(s for s in self.signs if s.kind == kind)

    def agent(self, name: str) -> Sign:
        """The agent sign called ``name`` (an error for any other kind)."""
        sign = self.sign(name)
        if sign.kind != "agent":
            agents = [s.name for s in self.signs_of_kind("agent")]
            raise SignReferenceError(
                f"'{name}' is not an agent (it is {'an' if sign.kind[0] in 'aeiou' else 'a'} {sign.kind} sign)",
                None,
                "agents: " + ", ".join(agents) if agents else None,
            )
        return sign

    def _named(self, items: tuple[Any, ...], name: str, what: str) -> Any:
        for item in items:
            if item.name == name:
                return item
        names = [i.name for i in items]
        raise SignReferenceError(
            f"unknown {what} '{name}'",
            None,
            did_you_mean(name, names) or (f"{what}s: " + ", ".join(names) if names else f"the file has no {what}"),
        )

    def world(self, name: str) -> WorldSpec:
        """The world block called ``name``."""
        return self._named(self.worlds, name, "world")  # type: ignore[no-any-return]

    def learner(self, name: str) -> LearnerSpec:
        """The learner block called ``name``."""
        return self._named(self.learners, name, "learner")  # type: ignore[no-any-return]

    def experiment(self, name: str) -> ExperimentSpec:
        """The experiment block called ``name``."""
        return self._named(self.experiments, name, "experiment")  # type: ignore[no-any-return]

    def team(self, name: str) -> TeamSpec:
        """The team experiment (an experiment block with agent lines) called ``name``."""
        return self._named(self.teams, name, "team experiment")  # type: ignore[no-any-return]

    def summary(self) -> dict[str, int]:
        """Counts of what the file holds, as ``semiotics check`` prints them."""
        return {
            "signs": len(self.signs),
            "sensors": len(self.signs_of_kind("sensor")),
            "agents": len(self.signs_of_kind("agent")),
            "facts": len(self.facts),
            "rules": len(self.rules),
            "queries": len(self.queries),
            "worlds": len(self.worlds),
            "learners": len(self.learners),
            "experiments": len(self.experiments),
        } | ({"team experiments": len(self.teams)} if self.teams else {})



def _looks_like_path(value: str) -> bool:
    """A one-line string with no character a statement needs, that has a file's shape."""
    text = value.strip()
    if not text or "\n" in text or any(c in text for c in '{}()"#;'):
        return False
    return text.endswith(".sign") or "/" in text or "\\" in text or re.search(r"\.[A-Za-z0-9]+$", text) is not None


def load(path_or_text: str | os.PathLike[str], *, name: str | None = None) -> Model:
    """Parse, resolve includes, validate and build a model.

    Parameters
    ----------
    path_or_text
        A path (``os.PathLike``, or a one-line string ending in ``.sign``) or
        the text itself. Includes in a text resolve from the working directory.
        A string that looks like a path to another kind of file (``"x.txt"``)
        is an error rather than text: pass a ``Path`` to read such a file.
    name
        The file name used in messages for a text (default ``<string>``).

    Returns
    -------
    Model

    Raises
    ------
    SemioticsError
        A subclass for each kind of problem; :class:`~semiotics.errors.ErrorGroup`
        when several were found.
    ConfigurationError
        For a string that looks like a path but does not end in ``.sign``.

    Examples
    --------
    >>> model = load('sign S1 { percept cell(0, 0) }  sign b { percept S1 }')
    >>> [s.kind for s in model.signs]
    ['sensor', 'agent']
    >>> [str(f) for f in model.facts if f.predicate == "slot"]
    ['slot(b, S1, 0)']
    """
    if not isinstance(path_or_text, os.PathLike) and _looks_like_path(str(path_or_text)) \
            and not str(path_or_text).strip().endswith(".sign"):
        raise ConfigurationError(
            f"'{path_or_text}' looks like a path, but not to a .sign file; it was not read as text",
            None, "pass a pathlib.Path to read a file with another name, or the statements themselves")
    with collector_paused():  # a node per term, all kept: see collector_paused
        if isinstance(path_or_text, os.PathLike) or _looks_like_path(str(path_or_text)):
            path = Path(path_or_text)
            text = read_source(path, os.fspath(path_or_text))
            statements, files = read_statements(
                text, os.fspath(path_or_text), path.resolve().parent, (path.resolve(),)
            )
        else:
            statements, files = read_statements(str(path_or_text), name or "<string>")
        parts = build_model_parts(statements)
    return Model(files=tuple(files), **parts)  # type: ignore[arg-type]
