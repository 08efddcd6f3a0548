"""Personal meaning: an agent's experience as facts and as rules.

The fourth component of a sign is its personal meaning, "the encoded personal
experience of the agent, such as actions associated with the sign". Here a
learned table becomes

- facts about the agent sign (:func:`experience_facts`): ``value(AGENT, STATE,
  ACTION, V)``, ``visits(AGENT, STATE, ACTION, N)`` and ``greedy(AGENT, STATE,
  ACTION)`` for every visited state, and ``state_reads(STATE, SENSOR, OBJECT)``
  for its readings; ``STATE`` is a string in paper labels (``"@,F,0,0,0"``);
- an ordered rule list (:func:`induce_rules`) that predicts the greedy action
  from sensor readings, written as ordinary meaning rules over ``observes``
  (:func:`render_rules`);
- a target table whose preferred actions follow those rules, translated into
  another agent's sensors (:func:`translate_rules`, :func:`rule_start`).

The induction is a sequential covering decision list (Rivest 1987; the
covering loop of CN2, Clark & Niblett 1989): among the visited states not yet
covered, each candidate condition (one ``sensor = reading`` test, or a
conjunction of two on different sensors) is paired with the action that is
greedy in most of the visits it covers; the pair with the highest
visit-weighted accuracy whose support (visits covered) reaches
``min_support`` becomes the next rule (ties: larger support, then fewer
conditions, then the earlier sensor order), and its states are removed. The
loop stops after ``max_rules`` rules, when no candidate has enough support, or
when every visited state is covered; a final default names the action greedy
in most of the remaining visits.
"""

from __future__ import annotations

import itertools
import math
import os
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from semiotics.errors import ConfigurationError, DataError
from semiotics.grammar.syntax import Text
from semiotics.model.specs import Fact
from semiotics.network.mapping import Axis, Mapping
from semiotics.positions import Position

if TYPE_CHECKING:
    from semiotics.logic.inference import Interpretation
    from semiotics.model.specs import WorldSpec

__all__ = ["Experience", "Rule", "RuleList", "experience", "table_experience", "experience_facts", "render_facts", "induce_rules",
           "render_rules", "translate_rules", "rule_start", "rules_transfer", "TargetRule", "RULE_MARGIN"]

#: In a rule transfer, the preferred action's value is set to the row's largest
#: permitted value plus this margin.
RULE_MARGIN = 1.0
#: How the next rule is chosen: the highest visit-weighted accuracy, or the
#: most visits predicted right (the largest covered-and-correct weight).
CRITERIA = ("accuracy", "correct")


@dataclass(frozen=True, eq=False)
class Experience:
    """One table of one agent, flattened over its states.

    Attributes
    ----------
    agent
        The agent sign's name.
    axes
        Its state axes (sensors and readings), in table order.
    actions
        Its action names, in table order.
    q, counts
        (n_states, n_actions) values and visit counts.
    mask
        (n_states, n_actions) permitted actions (all True without a meaning).
    """

    agent: str
    axes: tuple[Axis, ...]
    actions: tuple[str, ...]
    q: np.ndarray
    counts: np.ndarray
    mask: np.ndarray

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(a.size for a in self.axes)

    @property
    def weights(self) -> np.ndarray:
        """Visits of each state (summed over actions)."""
        return self.counts.sum(axis=1)

    @property
    def greedy(self) -> np.ndarray:
        """The greedy action of each state: the largest permitted value, the first on ties."""
        masked = np.where(self.mask, self.q, -np.inf)
        return np.argmax(masked, axis=1)

    def readings(self) -> np.ndarray:
        """(n_states, n_axes) reading indexes of every state, C order."""
        if not self.axes:
            return np.zeros((1, 0), dtype=np.int64)
        grids = np.indices(self.shape).reshape(len(self.axes), -1)
        return grids.T.astype(np.int64)

    def label(self, state: int) -> str:
        """A state in paper labels (``"@,F,0,0,0"``)."""
        index = np.unravel_index(state, self.shape) if self.axes else ()
        return ",".join(axis.labels[int(i)] for axis, i in zip(self.axes, index, strict=True))


def experience(agent: str, axes: tuple[Axis, ...], actions: tuple[str, ...], q: np.ndarray,
               counts: np.ndarray, mask: np.ndarray | None = None) -> Experience:
    """Flatten one table (state axes then actions) into an :class:`Experience`.

    Raises
    ------
    ConfigurationError
        When the arrays' shapes do not fit the axes and actions.
    """
    shape = (*(a.size for a in axes), len(actions))
    if q.shape != shape or counts.shape != shape:
        raise ConfigurationError(f"a table of {agent} has shape {shape}, not {q.shape} (counts {counts.shape})")
    n = math.prod(shape[:-1])
    flat_mask = np.ones((n, len(actions)), dtype=bool) if mask is None else np.asarray(mask, bool).reshape(n, -1)
    return Experience(agent, axes, actions, np.asarray(q, np.float64).reshape(n, -1),
                      np.asarray(counts, np.int64).reshape(n, -1), flat_mask)


def table_experience(interpretation: Interpretation, agent: str, path: str | os.PathLike[str],
                     run: int | None = None, world: WorldSpec | None = None) -> tuple[Experience, str]:
    """One run of a saved table of ``agent`` (checked against the agent sign),
    with its meaning's mask; returns the experience and a description of where
    it came from (``"T.npz, run K"``).

    Raises
    ------
    DataError
        For a damaged table, or one whose agent, sensors, alphabets or actions differ.
    ConfigurationError
        For a run the file does not hold.
    """
    from semiotics.learning.tables import load_table
    from semiotics.network.meaning import agent_meaning

    meaning = agent_meaning(interpretation, agent, world)
    saved = load_table(path)
    where = Position(os.fspath(path), 0, 0)
    sensors = tuple(a.sensor for a in meaning.axes)
    if saved.agent != agent or saved.sensors != sensors:
        raise DataError(f"the table is for {saved.agent} ({', '.join(saved.sensors)}), not for {agent} "
                        f"({', '.join(sensors)})", where)
    if saved.alphabets != tuple(a.alphabet for a in meaning.axes):
        raise DataError(f"the table's alphabets {saved.alphabets} differ from {agent}'s", where)
    if saved.actions != meaning.actions.names:
        raise DataError(f"the table's actions ({', '.join(saved.actions)}) differ from {agent}'s "
                        f"({', '.join(meaning.actions.names)})", where)
    q, counts, label = saved.q, saved.counts, os.fspath(path)
    if saved.runs is None:
        if run not in (None, 0):
            raise ConfigurationError(f"--run {run}: {label} holds one table (run 0)")
    else:
        k = 0 if run is None else run
        if not 0 <= k < saved.runs:
            raise ConfigurationError(f"--run {k}: {label} holds runs 0..{saved.runs - 1}")
        q, counts, label = q[k], counts[k], f"{label}, run {k}"
    return experience(agent, meaning.axes, meaning.actions.names, q, counts, meaning.mask), label


# ---- facts -----------------------------------------------------------------------

def experience_facts(exp: Experience) -> list[Fact]:
    """The visited part of a table as facts about its agent sign.

    Per visited entry ``value(AGENT, STATE, ACTION, V)`` and ``visits(AGENT,
    STATE, ACTION, N)``; per visited state ``greedy(AGENT, STATE, ACTION)`` (the
    largest permitted value of the whole row) and ``state_reads(STATE, SENSOR,
    OBJECT)`` for each sensor.

    Examples
    --------
    >>> import numpy as np
    >>> axes = (Axis("S1", ("agent",), ("@",)), Axis("S2", ("food", "empty"), ("F", "0")))
    >>> q = np.array([[[0.5, 0.25], [0.0, 1.0]]]); n = np.array([[[3, 0], [0, 0]]])
    >>> for fact in experience_facts(experience("a", axes, ("up", "stay"), q, n)):
    ...     print(fact)
    value(a, "@,F", up, 0.5)
    visits(a, "@,F", up, 3)
    greedy(a, "@,F", up)
    state_reads("@,F", S1, agent)
    state_reads("@,F", S2, food)
    """
    facts: list[Fact] = []
    readings = exp.readings()
    greedy = exp.greedy
    for state in np.flatnonzero(exp.weights > 0):
        label = Text(exp.label(int(state)))
        for a in np.flatnonzero(exp.counts[state] > 0):
            facts.append(Fact("value", (exp.agent, label, exp.actions[a], float(exp.q[state, a]))))
            facts.append(Fact("visits", (exp.agent, label, exp.actions[a], int(exp.counts[state, a]))))
        facts.append(Fact("greedy", (exp.agent, label, exp.actions[int(greedy[state])])))
        for axis, r in zip(exp.axes, readings[state], strict=True):
            facts.append(Fact("state_reads", (label, axis.sensor, axis.alphabet[int(r)])))
    return facts


def _constant(value: object) -> str:
    if isinstance(value, Text):
        escaped = value.value.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n").replace("\t", "\\t")
        return f'"{escaped}"'
    if isinstance(value, float):
        return repr(value)  # repr round-trips every finite float, and the grammar reads it
    return str(value)


def render_facts(facts: list[Fact], header: str = "") -> str:
    """The facts as ``.sign`` text (one a line), after ``header`` as comments."""
    lines = [f"# {line}" if line else "#" for line in header.splitlines()]
    lines += [f"{f.predicate}({', '.join(_constant(a) for a in f.args)})." for f in facts]
    return "\n".join(lines) + "\n"


# ---- rules -----------------------------------------------------------------------

@dataclass(frozen=True)
class Rule:
    """One rule of a decision list: ``prefer(action) :- conditions``.

    ``conditions`` are (axis, reading) index pairs; ``support`` the visits of
    the states it decides (matched and not covered by an earlier rule),
    ``correct`` those whose greedy action is ``action``.
    """

    conditions: tuple[tuple[int, int], ...]
    action: int
    support: int
    correct: int

    @property
    def accuracy(self) -> float:
        return self.correct / self.support if self.support else 0.0


@dataclass(frozen=True, eq=False)
class RuleList:
    """An ordered rule list with a final default, and its fidelity.

    ``fidelity[k]`` is the visit-weighted fraction of visited states where the
    first ``k`` rules, followed by the best default for what they leave, give
    the table's greedy action (``k = 0`` is the default alone).
    """

    agent: str
    axes: tuple[Axis, ...]
    actions: tuple[str, ...]
    rules: tuple[Rule, ...]
    default: int
    default_support: int
    default_correct: int
    fidelity: tuple[float, ...]
    visits: int

    def predict(self) -> np.ndarray:
        """The preferred action of every state (first matching rule, else the default)."""
        shape = tuple(a.size for a in self.axes)
        readings = np.indices(shape).reshape(len(shape), -1).T if shape else np.zeros((1, 0), np.int64)
        action = np.full(readings.shape[0], self.default, dtype=np.int64)
        free = np.ones(readings.shape[0], dtype=bool)
        for rule in self.rules:
            match = free.copy()
            for k, r in rule.conditions:
                match &= readings[:, k] == r
            action[match] = rule.action
            free &= ~match
        return action


def _best(tallies: np.ndarray, min_support: int, criterion: str) -> tuple[float, int, int, int] | None:
    """Best (score, support, correct, flat candidate index) of a tally array
    (candidates x actions) whose support reaches ``min_support``: the highest
    accuracy (``criterion="accuracy"``) or the most visits predicted right
    (``"correct"``), ties to the larger support (then the first candidate)."""
    support = tallies.sum(axis=1)
    ok = (support >= max(min_support, 1))
    if not ok.any():
        return None
    correct = tallies.max(axis=1)
    if criterion == "accuracy":
        score = np.where(ok, correct / np.maximum(support, 1), -1.0)
    else:
        score = np.where(ok, correct, -1.0)
    top = score.max()
    tied = np.flatnonzero((score == top) & ok)
    pick = int(tied[np.argmax(support[tied])])  # first of the largest support among the best scores
    return float(top), int(support[pick]), int(correct[pick]), pick


def induce_rules(exp: Experience, max_rules: int = 20, min_support: int | None = None,
                 criterion: str = "accuracy") -> RuleList:
    """Induce a decision list predicting the greedy action from readings.

    Parameters
    ----------
    exp
        The experience (one table).
    max_rules
        At most this many rules before the default.
    min_support
        The fewest visits a rule must cover (default: 1% of all visits, at least 1).

    Examples
    --------
    >>> import numpy as np
    >>> axes = (Axis("S2", ("food", "empty"), ("F", "0")), Axis("S3", ("food", "empty"), ("F", "0")))
    >>> q = np.array([[[1.0, 0.0], [1.0, 0.0]], [[0.0, 1.0], [0.0, 2.0]]])
    >>> n = np.ones((2, 2, 2), dtype=int)
    >>> rules = induce_rules(experience("a", axes, ("up", "right"), q, n), max_rules=3)
    >>> [(r.conditions, r.action, r.support, r.correct) for r in rules.rules], rules.default
    ([(((0, 0),), 0, 4, 4)], 1)
    >>> rules.fidelity
    (0.5, 1.0)
    """
    if max_rules < 0:
        raise ConfigurationError(f"--max-rules must be >= 0, not {max_rules}")
    weights = exp.weights
    visited = np.flatnonzero(weights > 0)
    total = int(weights[visited].sum())
    if min_support is None:
        min_support = max(1, math.ceil(0.01 * total))
    if criterion not in CRITERIA:
        raise ConfigurationError(f"the rule criterion must be one of {', '.join(CRITERIA)}, not '{criterion}'")
    if min_support < 0:
        raise ConfigurationError(f"--min-support must be >= 0, not {min_support}")
    readings = exp.readings()[visited]
    w = weights[visited]
    greedy = exp.greedy[visited]
    n_actions = len(exp.actions)
    sizes = [a.size for a in exp.axes]
    axes = [k for k, s in enumerate(sizes) if s > 1]  # a one-reading sensor tells nothing
    pairs = list(itertools.combinations(axes, 2))
    free = np.ones(len(visited), dtype=bool)
    rules: list[Rule] = []
    fidelity: list[float] = []
    gained = 0

    def tally(keys: np.ndarray, n_keys: int, live: np.ndarray) -> np.ndarray:
        flat = keys[live] * n_actions + greedy[live]
        return np.bincount(flat, weights=w[live], minlength=n_keys * n_actions).reshape(n_keys, n_actions)

    def default_of(live: np.ndarray) -> tuple[int, int, int]:
        per_action = np.bincount(greedy[live], weights=w[live], minlength=n_actions)
        if not live.any():
            per_action = np.bincount(greedy, weights=w, minlength=n_actions)
            return int(np.argmax(per_action)), 0, 0
        a = int(np.argmax(per_action))
        return a, int(per_action.sum()), int(per_action[a])

    while True:
        _, _, best_default = default_of(free)
        fidelity.append((gained + best_default) / total if total else 1.0)
        if len(rules) >= max_rules or best_default == int(w[free].sum()):
            break  # enough rules, or the default is right in every state left
        best: tuple[tuple[float, int, int], tuple[tuple[int, int], ...], int] | None = None
        for cond_axes in [(k,) for k in axes] + pairs:
            if len(cond_axes) == 1:
                keys, n_keys = readings[:, cond_axes[0]], sizes[cond_axes[0]]
            else:
                k1, k2 = cond_axes
                keys, n_keys = readings[:, k1] * sizes[k2] + readings[:, k2], sizes[k1] * sizes[k2]
            found = _best(tally(keys, n_keys, free), min_support, criterion)
            if found is None:
                continue
            accuracy, support, correct, pick = found
            key = (accuracy, support, -len(cond_axes))
            if best is None or key > best[0]:
                values = (pick,) if len(cond_axes) == 1 else divmod(pick, sizes[cond_axes[1]])
                conditions = tuple((int(k), int(v)) for k, v in zip(cond_axes, values, strict=True))
                best = (key, conditions, correct)
        if best is None:
            break
        (_, support, _), conditions, correct = best
        match = free.copy()
        for k, r in conditions:
            match &= readings[:, k] == r
        action = int(np.argmax(np.bincount(greedy[match], weights=w[match], minlength=n_actions)))
        rules.append(Rule(conditions, action, support, correct))
        gained += correct
        free &= ~match
    default, d_support, d_correct = default_of(free)
    return RuleList(exp.agent, exp.axes, exp.actions, tuple(rules), default, d_support, d_correct,
                    tuple(fidelity), total)


def _body(rules: RuleList, conditions: tuple[tuple[int, int], ...]) -> list[str]:
    if [a.sensor for a in rules.axes] == ["x", "y"]:  # a problem-space agent observes at(X, Y)
        given = dict(conditions)
        x, y = (rules.axes[k].alphabet[given[k]] if k in given else f"?{name}" for k, name in ((0, "x"), (1, "y")))
        return [f"at({x}, {y})"]
    return [f"observes({rules.axes[k].sensor}, {rules.axes[k].alphabet[r]})" for k, r in conditions]


def render_rules(rules: RuleList, sign: str, parent: str | None = None, header: str = "") -> str:
    """The rule list as an agent sign whose meaning derives ``prefer(ACTION)``.

    Rule ``k`` is ``prefer(A) :- CONDITIONS, not decided(k-1).``; ``decided(k)``
    holds where one of the first ``k`` rules matched, so in each state exactly
    one ``prefer`` holds: the first matching rule's, else the default's.
    """
    lines = [f"# {line}" if line else "#" for line in header.splitlines()]
    kind = f" : {parent}" if parent else ""
    lines.append(f"sign {sign}{kind} {{")
    coordinates = [a.sensor for a in rules.axes] == ["x", "y"]
    lines.append("    percept position" if coordinates else f"    percept {', '.join(a.sensor for a in rules.axes)}")
    lines.append("    meaning {")
    for k, rule in enumerate(rules.rules, start=1):
        body = _body(rules, rule.conditions)
        lines.append(f"        # rule {k}: support {rule.support} visits, accuracy {rule.accuracy:.4f} "
                     f"({rule.correct} greedy), fidelity with the default {rules.fidelity[k]:.4f}")
        guard = [f"not decided({k - 1})"] if k > 1 else []
        lines.append(f"        prefer({rules.actions[rule.action]}) :- {', '.join(body + guard)}.")
        lines.append(f"        decided({k}) :- {', '.join(body)}.")
        if k > 1:
            lines.append(f"        decided({k}) :- decided({k - 1}).")
    d_acc = rules.default_correct / rules.default_support if rules.default_support else 0.0
    lines.append(f"        # default: support {rules.default_support} visits, accuracy {d_acc:.4f} "
                 f"({rules.default_correct} greedy)")
    if rules.rules:
        lines.append(f"        prefer({rules.actions[rules.default]}) :- not decided({len(rules.rules)}).")
    else:
        lines.append(f"        prefer({rules.actions[rules.default]}).")
    lines.append("    }")
    lines.append("}")
    return "\n".join(lines) + "\n"


# ---- transfer through rules -----------------------------------------------------------

@dataclass(frozen=True)
class TargetRule:
    """A rule in the target's terms: per target axis the readings allowed, and an action."""

    conditions: tuple[tuple[int, tuple[int, ...]], ...]
    action: int


def translate_rules(rules: RuleList, mapping: Mapping) -> tuple[tuple[TargetRule, ...], int]:
    """Translate source rules into the target's sensors and actions.

    A condition on source sensor ``s`` reading ``r`` becomes a condition on
    ``s``'s target partner: the target readings that generate ``r``
    (``reading_corresponds``). A rule is dropped when one of its sensors has no
    target partner, a reading no target reading generates, or its action no
    target action corresponds to (``action_corresponds``); the first
    corresponding target action is taken. Returns the translated rules (in
    order) and the number dropped. The default is not translated: it names no
    reading.
    """
    kept: list[TargetRule] = []
    dropped = 0
    for rule in rules.rules:
        conditions: list[tuple[int, tuple[int, ...]]] = []
        for k, r in rule.conditions:
            t = mapping.source_to_target[k]
            readings = () if t is None else tuple(int(i) for i in np.flatnonzero(mapping.value_map(t)[:, r]))
            if t is None or not readings:
                break
            conditions.append((t, readings))
        actions = np.flatnonzero(mapping.action_map[:, rule.action])
        if len(conditions) < len(rule.conditions) or not actions.size:
            dropped += 1
            continue
        kept.append(TargetRule(tuple(conditions), int(actions[0])))
    return tuple(kept), dropped


def rule_start(rules: tuple[TargetRule, ...], initial: np.ndarray, mask: np.ndarray | None = None,
               margin: float = RULE_MARGIN) -> np.ndarray:
    """The target's starting table: ``initial`` where no rule matches; in each
    state the first matching rule decides, its action's value set to the row's
    largest permitted value plus ``margin`` (a forbidden action is left alone).

    Examples
    --------
    >>> import numpy as np
    >>> start = rule_start((TargetRule(((0, (1,)),), 0),), np.zeros((2, 2)))
    >>> start.tolist()
    [[0.0, 0.0], [1.0, 0.0]]
    """
    shape = initial.shape[:-1]
    n_actions = initial.shape[-1]
    q = np.array(initial, dtype=np.float64).reshape(-1, n_actions)
    allowed = np.ones(q.shape, dtype=bool) if mask is None else np.asarray(mask, bool).reshape(q.shape)
    readings = np.indices(shape).reshape(len(shape), -1).T if shape else np.zeros((1, 0), np.int64)
    free = np.ones(q.shape[0], dtype=bool)
    for rule in rules:
        match = free.copy()
        for axis, values in rule.conditions:
            match &= np.isin(readings[:, axis], values)
        free &= ~match
        match &= allowed[:, rule.action]
        if match.any():
            top = np.where(allowed[match], q[match], -np.inf).max(axis=1)
            q[match, rule.action] = top + margin
    return q.reshape(initial.shape)


def rules_transfer(q: np.ndarray, counts: np.ndarray, mapping: Mapping, max_rules: int, initial: np.ndarray, *,
                   source_mask: np.ndarray | None = None, target_mask: np.ndarray | None = None,
                   margin: float = RULE_MARGIN, min_support: int | None = None,
                   criterion: str = "accuracy") -> tuple[np.ndarray, int, int]:
    """``transfer rules N``: induce at most ``max_rules`` rules from the source's
    table (default minimum support), translate them into the target's sensors
    and actions, and raise each covered state's preferred action above the
    rest of ``initial`` (:func:`rule_start`). Returns the start table and the
    numbers of rules kept and dropped."""
    source = experience(mapping.source, mapping.source_axes, mapping.source_actions.names, q, counts, source_mask)
    kept, dropped = translate_rules(induce_rules(source, max_rules, min_support, criterion), mapping)
    return rule_start(kept, initial, target_mask, margin), len(kept), dropped
