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

import numpy as np

from semiotics.errors import ConfigurationError, LogicError
from semiotics.grammar.syntax import Text
from semiotics.network.actions import Actions, agent_actions

if TYPE_CHECKING:
    from semiotics.logic.inference import Interpretation

__all__ = ["Axis", "Mapping", "build_mapping", "alphabet", "relation_name", "check_relation", "RELATIONS",
           "ACTION_RELATIONS"]


@dataclass(frozen=True)
class Axis:
    """One sensor of an agent: a table axis, and the readings along it."""

    sensor: str
    alphabet: tuple[str, ...]
    labels: tuple[str, ...]

    @property
    def size(self) -> int:
        return len(self.alphabet)


@dataclass(frozen=True, eq=False)
class Mapping:
    """How the states of a target agent generate states of a source agent.

    Attributes
    ----------
    source, target
        The agents' names.
    source_axes, target_axes
        The sensors of each agent in percept order, with their alphabets.
    target_to_source
        For each target axis, the index of its source axis, or None for a
        target sensor with no partner (allowed with ``unmatched="broadcast"``:
        the target's value does not depend on that sensor).
    source_to_target
        For each source axis, the index of its target axis, or None when it is free.
    value_maps
        For each matched target axis, a boolean matrix (target readings x
        source readings): which source readings a target reading generates
        (``reading_corresponds``); None for an unmatched axis.
    source_actions, target_actions
        Each agent's actions, in table order.
    action_map
        Boolean (target actions x source actions), from ``action_corresponds``
        (or ``action_corresponds_by_move``); a target action with no source
        partner has a row of False (it keeps its initial values in a transfer).
    relation
        The correspondence relation the sensors were matched with.

    Examples
    --------
    >>> from semiotics import load
    >>> from semiotics.logic import evaluate
    >>> m = build_mapping(evaluate(load("examples/paper.sign")), "typeA", "typeB")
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
    target_to_source: tuple[int | None, ...]
    source_to_target: tuple[int | None, ...]
    source_actions: Actions
    target_actions: Actions
    action_map: np.ndarray
    value_maps: tuple[np.ndarray | None, ...] = ()
    relation: str = "corresponds"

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
        for source_index in itertools.product(*self._choices(target_state)):
            yield tuple(a.alphabet[i] for a, i in zip(self.source_axes, source_index, strict=True))

    def _choices(self, target_state: Sequence[Any] | str) -> list[Sequence[int]]:
        index = self.target_index(target_state)
        choices: list[Sequence[int]] = []
        for axis, partner in zip(self.source_axes, self.source_to_target, strict=True):
            if partner is None:
                choices.append(range(axis.size))
            else:
                matrix = self.value_map(partner)
                choices.append(tuple(int(i) for i in np.flatnonzero(matrix[index[partner]])))
        return choices

    def value_map(self, target_axis: int) -> np.ndarray:
        """The reading relation of a matched target axis (identity when not given)."""
        if self.value_maps and self.value_maps[target_axis] is not None:
            return self.value_maps[target_axis]  # type: ignore[return-value]
        return np.eye(self.target_axes[target_axis].size, dtype=bool)

    def count(self, target_state: Sequence[Any] | str) -> int:
        """How many source states ``target_state`` generates, without enumerating."""
        return math.prod(len(c) for c in self._choices(target_state))

    @property
    def unmatched_target_axes(self) -> tuple[int, ...]:
        """Target axes with no source partner (their readings are broadcast)."""
        return tuple(k for k, s in enumerate(self.target_to_source) if s is None)

    # ---- tensor form -----------------------------------------------------------
    def source_permutation(self) -> tuple[int, ...]:
        """Source axes reordered as (matched axes in target order, then free axes).

        ``numpy.transpose(source_table_without_action_axis, perm)`` then has the
        target's shape followed by the free axes, so a reduction over the
        trailing free axes gives a target-shaped table. Only for a plain mapping.
        """
        if self.unmatched_target_axes:
            raise LogicError("a mapping with unmatched target sensors has no source permutation")
        return tuple(int(s) for s in self.target_to_source if s is not None) + self.free_source_axes

    def describe(self) -> str:
        """Axis by axis, in words (``semiotics mapping``)."""
        lines = [f"mapping {self.source} -> {self.target} by {self.relation}: "
                 f"{self.target_size} target states, {self.source_size} source states"]
        for k, axis in enumerate(self.target_axes):
            partner = self.target_to_source[k]
            if partner is None:
                lines.append(f"  target {axis.sensor}: no source sensor (broadcast over {', '.join(axis.labels)})")
                continue
            source = self.source_axes[partner]
            matrix = self.value_map(k)
            pairs = []
            for i, label in enumerate(axis.labels):
                generated = [source.labels[j] for j in np.flatnonzero(matrix[i])]
                pairs.append(f"{label}->{'|'.join(generated) if generated else '(none)'}")
            lines.append(f"  target {axis.sensor} <- source {source.sensor}: {', '.join(pairs)}")
        free = [self.source_axes[j].sensor for j in self.free_source_axes]
        lines.append(f"  free source sensors (averaged over): {', '.join(free) if free else 'none'}")
        same = self.source_actions == self.target_actions and np.array_equal(
            self.action_map, np.eye(len(self.target_actions), dtype=bool))
        if not same:
            for i, name in enumerate(self.target_actions.names):
                partners = [self.source_actions.names[j] for j in np.flatnonzero(self.action_map[i])]
                lines.append(f"  target action {name} <- source {'|'.join(partners) if partners else '(none: initial values)'}")
        return "\n".join(lines)


def alphabet(interpretation: Interpretation, sensor: str) -> Axis:
    """The readings of one sensor (``reads``), in declaration order of the signs."""
    model = interpretation.require_model()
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
        sign = model.find_sign(name)
        labels.append(sign.label.value if sign is not None and sign.label is not None else name)
    return Axis(sensor, tuple(names), tuple(labels))


RELATIONS = {"by_name": "corresponds", "by_cell": "corresponds_by_cell"}
ACTION_RELATIONS = {"by_name": "action_corresponds", "by_move": "action_corresponds_by_move"}


def relation_name(mapping: str, table: dict[str, str] = RELATIONS) -> str:
    """The relation a mapping kind stands for (a kind, or a relation's own name)."""
    return table.get(mapping, mapping)


def check_relation(interpretation: Interpretation, mapping: str, table: dict[str, str] = RELATIONS,
                   arity: int = 4) -> str:
    """The relation of a mapping kind, once it is known to be defined with ``arity`` arguments.

    Raises
    ------
    SignReferenceError
        When no fact or rule defines the relation (the kinds are listed).
    LogicError
        When it has another arity.
    """
    from semiotics.errors import SignReferenceError

    relation = relation_name(mapping, table)
    found = interpretation.arities.get(relation)
    kinds = ", ".join(table)
    if found is None:
        raise SignReferenceError(f"unknown correspondence '{mapping}': no fact or rule defines '{relation}'",
                                 None, f"give {kinds}, or the name of a {arity}-ary relation of the file")
    if found != arity:
        raise LogicError(f"'{relation}' has {found} arguments; a correspondence has {arity}", None,
                         f"give {kinds}, or the name of a {arity}-ary relation of the file")
    return relation


def _action_map(interpretation: Interpretation, relation: str, source: Actions, target: Actions) -> np.ndarray:
    matrix = np.zeros((len(target), len(source)), dtype=bool)
    for t_name, s_name in interpretation.facts(relation):
        if str(t_name) in target.names and str(s_name) in source.names:
            matrix[target.index(str(t_name)), source.index(str(s_name))] = True
    return matrix


def _value_map(interpretation: Interpretation, target: Axis, source: Axis, where: Any) -> np.ndarray:
    holds = {(str(t), str(s)) for t, s in interpretation.facts("reading_corresponds")}
    matrix = np.array([[(tv, sv) in holds for sv in source.alphabet] for tv in target.alphabet], dtype=bool)
    for i, row in enumerate(matrix):
        if not row.any():
            raise LogicError(
                f"target reading '{target.alphabet[i]}' of sensor {target.sensor} generates no reading of "
                f"source sensor {source.sensor} ({', '.join(source.alphabet)})",
                where,
                "relate them with is_a facts or reading_corresponds rules",
            )
    return matrix


def build_mapping(interpretation: Interpretation, source: str, target: str, *,
                  mapping: str = "by_name", unmatched: str = "error", actions: str = "by_name") -> Mapping:
    """Derive the mapping from the correspondence rules of a model's interpretation.

    Parameters
    ----------
    interpretation
        The model's interpretation (:func:`semiotics.logic.evaluate`), shared
        with the observers and the other mappings of an experiment.
    source, target
        The agents' names.
    mapping
        ``by_name`` (the paper: the same sensor sign), ``by_cell`` (sensors
        looking at the same cell), or the name of a 4-ary relation of the file.
    unmatched
        ``error`` (the paper's subset requirement) or ``broadcast`` (a target
        sensor with no partner: the target's value is the source's value for
        the matched part).
    actions
        ``by_name`` or ``by_move`` (``action_corresponds`` relations).

    Raises
    ------
    LogicError
        When a target sensor has no source partner (and ``unmatched`` is
        ``error``), or two, or a target reading generates no source reading.
    SignReferenceError
        When either name is not an agent, or the relation is unknown.
    """
    if unmatched not in ("error", "broadcast"):
        raise ConfigurationError(f"unmatched must be error or broadcast, not '{unmatched}'")
    model = interpretation.require_model()
    source_sign, target_sign = model.agent(source), model.agent(target)
    for sign in (source_sign, target_sign):
        if sign.coordinates:
            raise LogicError(
                f"'{sign.name}' is a problem-space agent (percept position): it has no sensors to match",
                sign.position,
            )
    relation = check_relation(interpretation, mapping)
    check_relation(interpretation, actions, ACTION_RELATIONS, 2)
    pairs = interpretation.query(f"{relation}({target}, ?t, {source}, ?s)")
    partners: dict[str, list[str]] = {}
    for pair in pairs:
        partners.setdefault(str(pair["t"]), []).append(str(pair["s"]))
    source_axes = tuple(alphabet(interpretation, s) for s in source_sign.sensors)
    target_axes = tuple(alphabet(interpretation, s) for s in target_sign.sensors)
    target_to_source: list[int | None] = []
    missing: list[str] = []
    for axis in target_axes:
        where = target_sign.sensor_position(axis.sensor)
        found = sorted({s for s in partners.get(axis.sensor, []) if s in source_sign.sensors})
        if not found:
            target_to_source.append(None)
            if unmatched == "error":
                missing.append(axis.sensor)
            continue
        if len(found) > 1:
            raise LogicError(
                f"target sensor '{axis.sensor}' of '{target}' corresponds to several sensors of "
                f"'{source}': {', '.join(found)}",
                where,
                "correspondences must be one-to-one: each target sensor has at most one source partner",
            )
        target_to_source.append(source_sign.sensors.index(found[0]))
    if missing:
        listed = (f"'{missing[0]}'" if len(missing) == 1 else
                  ", ".join(f"'{m}' ({target_sign.sensor_position(m)})" for m in missing))
        raise LogicError(
            f"target sensor{'s' * (len(missing) > 1)} {listed} of '{target}' "
            f"{'have' if len(missing) > 1 else 'has'} no corresponding sensor in '{source}'",
            target_sign.sensor_position(missing[0]),
            f"the paper's transfer needs the target's sensors to be a subset of the source's; "
            f"'{source}' has {', '.join(source_sign.sensors)} (or set 'unmatched broadcast')",
        )
    for s in sorted({s for s in target_to_source if s is not None}):
        sharing = [t.sensor for t, p in zip(target_axes, target_to_source, strict=True) if p == s]
        if len(sharing) > 1:
            raise LogicError(
                f"target sensors {' and '.join(repr(t) for t in sharing)} of '{target}' both correspond to "
                f"sensor '{source_sign.sensors[s]}' of '{source}'",
                target_sign.sensor_position(sharing[1]),
                "correspondences must be one-to-one: each source sensor has at most one target partner",
            )
    value_maps = [None if s is None else
                  _value_map(interpretation, axis, source_axes[s], target_sign.sensor_position(axis.sensor))
                  for axis, s in zip(target_axes, target_to_source, strict=True)]
    source_to_target: list[int | None] = [None] * len(source_axes)
    for t, partner in enumerate(target_to_source):
        if partner is not None:
            source_to_target[partner] = t
    source_actions, target_actions = agent_actions(interpretation, source), agent_actions(interpretation, target)
    action_map = _action_map(interpretation, relation_name(actions, ACTION_RELATIONS), source_actions, target_actions)
    if not action_map.any():
        raise LogicError(f"no action of '{target}' corresponds to an action of '{source}' under "
                         f"{relation_name(actions, ACTION_RELATIONS)}", target_sign.position,
                         "try 'actions by_move', or add action_corresponds facts")
    return Mapping(source, target, source_axes, target_axes, tuple(target_to_source), tuple(source_to_target),
                   source_actions, target_actions, action_map, tuple(value_maps), relation)
