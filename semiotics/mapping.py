"""The correspondence between two agents' state descriptions.

A :class:`Mapping` says, for each sensor (axis) of the target agent, which
sensor of the source agent it corresponds to, and for each source sensor
whether it is *free* (no target partner). A target state then *generates* the
source states that agree with it on every corresponding sensor (``s_b ⊆ s_a``
in the paper), and a transfer can be an array operation: move the matched
source axes into the target's order and reduce over the free ones.

Correspondences and alphabets come from the inference engine: the relations
``corresponds(?ta, ?t, ?sa, ?s)`` and ``reads(?sensor, ?object)`` (defined in
the prelude, extensible by the file's rules).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from grammar.errors import ConfigurationError, LogicError
from grammar.syntax import Text

if TYPE_CHECKING:
    from semiotics.inference import Interpretation
    from semiotics.model import Model

__all__ = ["Axis", "Mapping", "build_mapping", "alphabet"]


@dataclass(frozen=True)
class Axis:
    """One sensor of an agent: a table axis, and the readings along it."""

    sensor: str
    alphabet: tuple[str, ...]
    labels: tuple[str, ...]

    @property
    def size(self) -> int:
        return len(self.alphabet)


@dataclass(frozen=True)
class Mapping:
    """How the states of a target agent generate states of a source agent.

    Attributes
    ----------
    source, target
        The agents' names.
    source_axes, target_axes
        The sensors of each agent in percept order, with their alphabets.
    target_to_source
        For each target axis, the index of its source axis.
    source_to_target
        For each source axis, the index of its target axis, or None when it is free.

    Examples
    --------
    >>> from semiotics import load
    >>> m = load("examples/paper.sign").mapping("typeA", "typeB")
    >>> m.target_shape, m.source_size
    ((1, 3, 3, 3, 3), 6561)
    >>> m.count(("@", "F", "0", "0", "0"))
    81
    >>> next(iter(m.generates(("@", "F", "0", "0", "0"))))
    ('agent', 'food', 'empty', 'empty', 'empty', 'food', 'food', 'food', 'food')
    """

    source: str
    target: str
    source_axes: tuple[Axis, ...]
    target_axes: tuple[Axis, ...]
    target_to_source: tuple[int, ...]
    source_to_target: tuple[int | None, ...]

    # ---- shapes ------------------------------------------------------------
    @property
    def source_shape(self) -> tuple[int, ...]:
        return tuple(a.size for a in self.source_axes)

    @property
    def target_shape(self) -> tuple[int, ...]:
        return tuple(a.size for a in self.target_axes)

    @property
    def source_size(self) -> int:
        return math.prod(self.source_shape)

    @property
    def target_size(self) -> int:
        return math.prod(self.target_shape)

    @property
    def free_source_axes(self) -> tuple[int, ...]:
        """Source axes with no target partner (reduced over in a transfer)."""
        return tuple(i for i, t in enumerate(self.source_to_target) if t is None)

    # ---- states --------------------------------------------------------------
    def _reading(self, axis: Axis, value: Any, where: str) -> int:
        text = value.value if isinstance(value, Text) else str(value)
        if text in axis.alphabet:
            return axis.alphabet.index(text)
        if text in axis.labels:
            return axis.labels.index(text)
        shown = ", ".join(f"{n} ({lab})" if lab != n else n for n, lab in zip(axis.alphabet, axis.labels, strict=True))
        raise ConfigurationError(f"{where}: sensor {axis.sensor} cannot read '{text}'", None,
                                 f"it reads: {shown}")

    def target_index(self, state: Sequence[Any] | str) -> tuple[int, ...]:
        """Reading indexes of a target state given by sign names or paper labels
        (a tuple, or a comma-separated string such as ``"@,F,0,0,0"``)."""
        values = [v.strip() for v in state.split(",")] if isinstance(state, str) else list(state)
        if len(values) != len(self.target_axes):
            raise ConfigurationError(
                f"a state of {self.target} has {len(self.target_axes)} readings "
                f"({', '.join(a.sensor for a in self.target_axes)}), not {len(values)}"
            )
        return tuple(self._reading(axis, v, f"state of {self.target}") for axis, v in zip(self.target_axes, values, strict=True))

    def target_states(self) -> Iterator[tuple[str, ...]]:
        """Every target state (sign names), in C order of the target table."""
        for index in itertools.product(*(range(a.size) for a in self.target_axes)):
            yield tuple(a.alphabet[i] for a, i in zip(self.target_axes, index, strict=True))

    def generates(self, target_state: Sequence[Any] | str) -> Iterator[tuple[str, ...]]:
        """The source states a target state generates, in C order of the source table."""
        index = self.target_index(target_state)
        choices: list[Sequence[int]] = []
        for axis, partner in zip(self.source_axes, self.source_to_target, strict=True):
            choices.append(range(axis.size) if partner is None else (index[partner],))
        for source_index in itertools.product(*choices):
            yield tuple(a.alphabet[i] for a, i in zip(self.source_axes, source_index, strict=True))

    def count(self, target_state: Sequence[Any] | str) -> int:
        """How many source states ``target_state`` generates, without enumerating."""
        self.target_index(target_state)
        return math.prod(self.source_axes[i].size for i in self.free_source_axes)

    def labels(self, state: Sequence[str], agent: str = "source") -> tuple[str, ...]:
        """A state written with the paper's labels (``@``, ``F``, ``#``, ``0``)."""
        axes = self.source_axes if agent == "source" else self.target_axes
        return tuple(a.labels[a.alphabet.index(v)] for a, v in zip(axes, state, strict=True))

    # ---- tensor form -----------------------------------------------------------
    def source_permutation(self) -> tuple[int, ...]:
        """Source axes reordered as (matched axes in target order, then free axes).

        ``numpy.transpose(source_table_without_action_axis, perm)`` then has the
        target's shape followed by the free axes, so a reduction over the
        trailing free axes gives a target-shaped table.
        """
        return tuple(self.target_to_source) + self.free_source_axes


def alphabet(model: Model, interpretation: Interpretation, sensor: str) -> Axis:
    """The readings of one sensor (``reads``), in declaration order of the signs."""
    order = {s.name: i for i, s in enumerate(model.signs)}
    readings = [row[1] for row in interpretation.facts("reads") if row[0] == sensor]
    names = sorted((str(r) for r in readings), key=lambda n: (order.get(n, len(order)), n))
    if not names:
        raise LogicError(
            f"sensor '{sensor}' reads nothing: no 'reads({sensor}, ?object)' fact holds",
            model.sign(sensor).position,
            "declare object signs, or add reads rules",
        )
    labels = []
    for name in names:
        sign = model._signs_by_name.get(name)
        labels.append(sign.label.value if sign is not None and sign.label is not None else name)
    return Axis(sensor, tuple(names), tuple(labels))


def build_mapping(model: Model, source: str, target: str, interpretation: Interpretation | None = None) -> Mapping:
    """Derive the mapping from ``corresponds`` and ``reads``.

    Raises
    ------
    LogicError
        When a target sensor has no source partner (the paper requires the
        target's description to be a subset of the source's), or two, or when
        matched sensors read different alphabets.
    SignReferenceError
        When either name is not an agent.
    """
    from semiotics.inference import evaluate

    source_sign, target_sign = model.agent(source), model.agent(target)
    for sign in (source_sign, target_sign):
        if sign.coordinates:
            raise LogicError(
                f"'{sign.name}' is a problem-space agent (percept position): it has no sensors to match",
                sign.position,
            )
    interpretation = interpretation or evaluate(model)
    pairs = interpretation.query(f"corresponds({target}, ?t, {source}, ?s)")
    partners: dict[str, list[str]] = {}
    for pair in pairs:
        partners.setdefault(str(pair["t"]), []).append(str(pair["s"]))
    source_axes = tuple(alphabet(model, interpretation, s) for s in source_sign.sensors)
    target_axes = tuple(alphabet(model, interpretation, s) for s in target_sign.sensors)
    target_to_source: list[int] = []
    for axis in target_axes:
        found = [s for s in partners.get(axis.sensor, []) if s in source_sign.sensors]
        if not found:
            raise LogicError(
                f"target sensor '{axis.sensor}' of '{target}' has no corresponding sensor in '{source}'",
                target_sign.sensor_position(axis.sensor),
                f"the paper's transfer needs the target's sensors to be a subset of the source's; "
                f"'{source}' has {', '.join(source_sign.sensors)}",
            )
        if len(found) > 1:
            raise LogicError(
                f"target sensor '{axis.sensor}' of '{target}' corresponds to several sensors of "
                f"'{source}': {', '.join(sorted(found))}",
                target_sign.sensor_position(axis.sensor),
            )
        index = source_sign.sensors.index(found[0])
        if source_axes[index].alphabet != axis.alphabet:
            raise LogicError(
                f"sensors '{axis.sensor}' and '{found[0]}' correspond but read different objects "
                f"({', '.join(axis.alphabet)} vs {', '.join(source_axes[index].alphabet)})",
                target_sign.sensor_position(axis.sensor),
            )
        target_to_source.append(index)
    if len(set(target_to_source)) != len(target_to_source):
        raise LogicError(f"two sensors of '{target}' correspond to one sensor of '{source}'",
                         target_sign.position)
    source_to_target: list[int | None] = [None] * len(source_axes)
    for t, s in enumerate(target_to_source):
        source_to_target[s] = t
    return Mapping(source, target, source_axes, target_axes, tuple(target_to_source), tuple(source_to_target))
