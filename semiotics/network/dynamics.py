"""The dynamics of an agent sign: what each action does, in every state.

For each (state, action) pair of an agent the framework provides
``observes(SENSOR, OBJECT)`` (the readings before the step; ``at(X, Y)`` for
a problem-space agent) and ``does(ACTION)``; the rules derive
``next(SENSOR, OBJECT)``, what the sensor reads after the step, and
``reward(V)``. The rules are those of ``semiotics/logic/dynamics.sign``, which
state the foraging world's step from the signs and the world block, joined
by the agent's own ``next``/``reward`` rules (written in its ``meaning``,
inherited as meanings are). A sensor with no ``next`` atom in a pair is
*unknown* there; two readings for one sensor, or a reading outside its
alphabet, is an error naming the state and action.

The pairs are evaluated lifted, as the meaning is (:func:`~semiotics.logic.lifted.evaluate_lifted`):
one evaluation of the rules per action over the bit arrays of all states,
never one per pair.
"""

from __future__ import annotations

import functools
import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from importlib import resources
from typing import TYPE_CHECKING, Any

import numpy as np

from semiotics.errors import ConfigurationError, LogicError
from semiotics.grammar.parser import parse
from semiotics.grammar.syntax import Atom, Clause, Const
from semiotics.limits import check_meaning_states, check_table_entries
from semiotics.model.specs import Fact, WorldSpec
from semiotics.network.actions import Actions, agent_actions
from semiotics.network.mapping import Axis, alphabet
from semiotics.network.meaning import (
    Meaning,
    body_predicates,
    check_predicates,
    lift_rules,
    meaning_rules,
    state_relations,
)

if TYPE_CHECKING:
    from semiotics.logic.inference import Interpretation, Proof

__all__ = ["Dynamics", "agent_dynamics", "dynamics_rules", "world_facts", "DYNAMICS_NAME", "MAX_OUTCOMES",
           "check_dynamics", "RuleRecord", "rule_records",
           "dynamics_predicates", "CHECK_PAIRS"]

DYNAMICS_NAME = "dynamics.sign"
#: The most next states :meth:`Dynamics.successors` enumerates for one pair.
MAX_OUTCOMES = 1_000_000
#: The most (state, action) pairs ``semiotics check`` evaluates for one agent's summary line.
CHECK_PAIRS = 1_000_000
#: Predicates the framework provides in each (state, action) pair.
PAIR_PREDICATES = ("observes", "at", "does")


@functools.lru_cache(maxsize=1)
def dynamics_rules() -> tuple[Clause, ...]:
    """The framework's dynamics rules (``semiotics/logic/dynamics.sign``)."""
    text = resources.files("semiotics.logic").joinpath(DYNAMICS_NAME).read_text("utf-8")
    return tuple(s for s in parse(text, DYNAMICS_NAME).statements if isinstance(s, Clause))


def dynamics_predicates() -> frozenset[str]:
    """The predicates the framework's dynamics rules define (a meaning rule may join them)."""
    return frozenset(r.head.predicate for r in dynamics_rules())


def _split(rules: Sequence[Clause]) -> tuple[tuple[Clause, ...], tuple[Clause, ...]]:
    """(static rules, per-pair rules): a rule is per pair when it reads a
    per-pair predicate or one such a rule derives."""
    lifted = set(PAIR_PREDICATES)
    pair: list[Clause] = []
    changed = True
    while changed:
        changed = False
        for rule in rules:
            if rule in pair:
                continue
            if body_predicates(rule) & lifted:
                pair.append(rule)
                lifted.add(rule.head.predicate)
                changed = True
    return tuple(r for r in rules if r not in pair), tuple(r for r in rules if r in pair)


def world_facts(agent: str, world: WorldSpec, team: bool = False) -> tuple[Fact, ...]:
    """The facts the framework adds when it models ``agent`` in ``world``,
    with teammates when ``team`` (see ``dynamics.sign``).

    Examples
    --------
    >>> from semiotics.model.specs import WorldSpec
    >>> [str(f) for f in world_facts("typeB", WorldSpec("w", 5, 4, food=2))][:3]
    ['dynamics_agent(typeB)', 'dynamics_world(w)', 'world_size(5, 4)']
    """
    where = world.position
    facts = [Fact("dynamics_agent", (agent,), where), Fact("dynamics_world", (world.name,), where),
             Fact("world_size", (world.width, world.height), where),
             Fact("world_obstacles", (world.obstacles,), where),
             Fact("world_shows", ("empty", world.empty_sign), where),
             Fact("world_shows", ("border", world.border), where)]
    if world.obstacles:
        facts.append(Fact("world_shows", ("interior", world.interior_sign), where))
    if world.food:
        facts.append(Fact("world_shows", ("food", world.food_sign), where))
    if team:
        facts.append(Fact("team_world", (), where))
    return tuple(facts)


@dataclass(frozen=True, eq=False)
class Dynamics:
    """What an agent's model predicts for every state and action.

    Attributes
    ----------
    agent, world
        The agent sign's name and the world block it is modelled in.
    team
        True when the agent is modelled with teammates in the world.
    axes
        The agent's state axes, as in its table.
    actions
        The agent's actions, as on its table's action axis.
    next
        ``next[state, action, k]``: the reading index sensor ``k`` is predicted
        to show after the step, or -1 where the model does not determine it
        (int16, shape (n_states, n_actions, n_sensors)).
    reward
        ``reward[state, action]``: the predicted reward, NaN where unknown.
    rules
        The per-pair rules that were evaluated (the framework's and the agent's).
    interpretation
        The model's facts with the framework's static dynamics rules and the
        world's facts, against which the per-pair rules were joined.
    """

    agent: str
    world: WorldSpec
    team: bool
    axes: tuple[Axis, ...]
    actions: Actions
    next: np.ndarray
    reward: np.ndarray
    rules: tuple[Clause, ...]
    interpretation: Any

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(a.size for a in self.axes)

    @property
    def n_states(self) -> int:
        return math.prod(self.shape)

    @property
    def _states(self) -> Meaning:
        return Meaning(self.agent, self.axes, self.actions, {}, (), self.interpretation)

    def state_index(self, state: Any) -> int:
        """The flat index of a state (readings as ``"@,F,0,0,0"``, a tuple, or an index)."""
        return self._states.state_index(state)

    def labels(self, index: int) -> str:
        """A state in paper labels, such as ``@,#,#,#,#``."""
        return self._states.labels(index)

    def action_index(self, action: str | int) -> int:
        """The index of an action (its name, or its index)."""
        if isinstance(action, (int, np.integer)):
            if not 0 <= int(action) < len(self.actions):
                raise ConfigurationError(f"action index {action} is outside 0..{len(self.actions) - 1}")
            return int(action)
        if action not in self.actions.names:
            raise ConfigurationError(f"'{action}' is not an action of '{self.agent}'", None,
                                     "its actions: " + ", ".join(self.actions.names))
        return self.actions.index(action)

    def predict(self, state: Any, action: str | int) -> tuple[tuple[str | None, ...], float | None]:
        """The predicted readings (sign names, None where unknown) and reward (None where unknown)."""
        s, a = self.state_index(state), self.action_index(action)
        readings = tuple(None if int(j) < 0 else axis.alphabet[int(j)]
                         for axis, j in zip(self.axes, self.next[s, a], strict=True))
        r = float(self.reward[s, a])
        return readings, None if math.isnan(r) else r

    def pair_facts(self, state: Any, action: str | int) -> tuple[Fact, ...]:
        """The facts the framework provides in one (state, action) pair."""
        a = self.action_index(action)
        return (*self._states.state_facts(state), Fact("does", (self.actions.names[a],)))

    def explain(self, state: Any, action: str | int, atom: str | Atom) -> Proof:
        """The proof of ``atom`` (such as ``next(S2, food)`` or ``reward(1)``) in one
        pair, citing the rules' positions (one engine run over that pair's facts)."""
        from semiotics.logic.inference import evaluate

        model = self.interpretation.require_model()
        static, _ = _split(dynamics_rules())
        single = evaluate(model, clauses=(*static, *self.rules),
                          facts=(*world_facts(self.agent, self.world, self.team), *self.pair_facts(state, action)))
        return single.explain(atom)

    def successors(self, state: Any, action: str | int,
                   prior: Mapping[str, Mapping[str, float]] | None = None) -> dict[int, float]:
        """The distribution over next states: next state index -> probability.

        Each unknown reading is drawn independently from ``prior[sensor]``
        (reading -> weight; default uniform over the sensor's alphabet).
        """
        s, a = self.state_index(state), self.action_index(action)
        choices: list[list[tuple[int, float]]] = []
        for k, axis in enumerate(self.axes):
            j = int(self.next[s, a, k])
            if j >= 0:
                choices.append([(j, 1.0)])
                continue
            weights = (prior or {}).get(axis.sensor)
            if weights is None:
                choices.append([(i, 1.0 / axis.size) for i in range(axis.size)])
                continue
            unknown = sorted(set(weights) - set(axis.alphabet) - set(axis.labels))
            if unknown:
                raise ConfigurationError(f"the prior of sensor {axis.sensor} names '{unknown[0]}', which it cannot read")
            total = float(sum(weights.values()))
            if not total > 0 or any(not (w >= 0) for w in weights.values()):
                raise ConfigurationError(f"the prior of sensor {axis.sensor} needs non-negative weights with a "
                                         "positive sum")
            row = [(axis.alphabet.index(v) if v in axis.alphabet else axis.labels.index(v), float(w) / total)
                   for v, w in weights.items() if w > 0]
            choices.append(sorted(row))
        count = math.prod(len(c) for c in choices)
        if count > MAX_OUTCOMES:
            raise ConfigurationError(f"{count:,} next states for one pair; the limit is {MAX_OUTCOMES:,}", None,
                                     "give priors that rule readings out")
        strides = [math.prod(self.shape[k + 1:]) for k in range(len(self.shape))]
        out: dict[int, float] = {}
        for combo in itertools.product(*choices):
            index = sum(j * stride for (j, _), stride in zip(combo, strides, strict=True))
            out[index] = out.get(index, 0.0) + math.prod(p for _, p in combo)
        return out

    def summary(self) -> list[tuple[str, float, float]]:
        """Per action: (name, mean number of sensors determined, share of states with a known reward)."""
        known = self.next >= 0
        return [(name, float(known[:, a, :].sum(axis=-1).mean()), float((~np.isnan(self.reward[:, a])).mean()))
                for a, name in enumerate(self.actions.names)]

    def summary_line(self) -> str:
        """The one-line summary ``semiotics check`` prints."""
        rows = self.summary()
        parts = ", ".join(f"{name} {mean:.2f}" for name, mean, _ in rows)
        shares = {f"{share:.0%}" for _, _, share in rows}
        rewards = (f"{shares.pop()} of states for every action" if len(shares) == 1
                   else ", ".join(f"{name} {share:.0%}" for name, _, share in rows))
        line = (f"  dynamics of {self.agent} in {self.world.name}{' with teammates' if self.team else ''}: "
                f"{self.n_states} states x {len(self.actions)} actions; sensors determined (mean of "
                f"{len(self.axes)}) {parts}; reward known {rewards}")
        if self.axes and self.axes[0].sensor == "x":
            line += " (a problem-space agent observes no food: its reward is unknown but for staying)"
        return line + "\n"


def _first_rule(rules: Sequence[Clause], predicate: str, *key: Any) -> Clause | None:
    """The first rule whose head can derive ``predicate(*key)`` (constants
    compared; a shorter ``key`` compares only its first arguments)."""
    for rule in rules:
        head = rule.head.args
        if rule.head.predicate != predicate or len(head) < len(key):
            continue
        if all(not isinstance(t, Const) or t.value == v for t, v in zip(head, key, strict=False)):
            return rule
    return None


def agent_dynamics(interpretation: Interpretation, agent: str, world: WorldSpec | str | None = None, *,
                   team: bool = False) -> Dynamics:
    """Evaluate ``agent``'s dynamics in ``world`` (default: the file's first world),
    alone or, with ``team``, among teammates (a teammate blocks as an obstacle does).

    Raises
    ------
    LogicError
        For a pair where a sensor gets two readings, or one outside its
        alphabet (naming the state and action), two rewards in one pair,
        and the errors of the meaning's rules.
    ConfigurationError
        For a file without a world block, an unknown world, or sizes over the limits.

    Examples
    --------
    >>> from semiotics import load
    >>> from semiotics.logic import evaluate
    >>> d = agent_dynamics(evaluate(load(open("examples/paper.sign").read())), "typeB")
    >>> d.predict("@,F,0,0,0", "up")   # S2 saw food: eaten; S4 sees the cell left
    (('agent', None, None, 'empty', None), 1.0)
    >>> d.predict("@,#,0,0,0", "up")   # blocked: nothing changes
    (('agent', 'obstacle', 'empty', 'empty', 'empty'), 0.0)
    """
    from semiotics.logic.datalog import compile_program
    from semiotics.logic.inference import evaluate

    model = interpretation.require_model()
    sign = model.agent(agent)
    if world is None or isinstance(world, str):
        if not model.worlds:
            raise ConfigurationError(f"the dynamics of '{agent}' need a world block (the world's signs and size)",
                                     sign.position)
        spec = model.worlds[0] if world is None else model.world(world)
    else:
        spec = world
    actions = agent_actions(interpretation, agent)
    axes: tuple[Axis, ...]
    if sign.coordinates:
        axes = (Axis("x", tuple(str(x) for x in range(spec.width)), tuple(str(x) for x in range(spec.width))),
                Axis("y", tuple(str(y) for y in range(spec.height)), tuple(str(y) for y in range(spec.height))))
    else:
        axes = tuple(alphabet(interpretation, s) for s in sign.sensors)
    n = math.prod(a.size for a in axes)
    check_table_entries(agent, (*[a.size for a in axes], len(actions)), sign.position)
    check_meaning_states(agent, tuple(a.size for a in axes), sign.position)
    static, framework = _split(dynamics_rules())
    own = meaning_rules(interpretation, agent)
    check_predicates(own, interpretation, agent)
    reserved = {r.head.predicate for r in static} | {r.head.predicate for r in framework} - {"next", "reward"}
    for rule in own:
        if rule.head.predicate in reserved:
            raise LogicError(f"'{rule.head.predicate}' is a predicate of the framework's dynamics rules; "
                             "give the meaning's relation its own name", rule.head.position or rule.position)
    rules = (*framework, *own)
    blame = (*own, *framework)  # errors point at the file's rules first
    combined = evaluate(model, clauses=static, facts=world_facts(agent, spec, team), provenance=False)
    program = compile_program(rules)
    next_index = np.full((n, len(actions), len(axes)), -1, dtype=np.int16)
    reward = np.full((n, len(actions)), np.nan)
    sensors = {axis.sensor: k for k, axis in enumerate(axes)}
    where = sign.position
    for a, name in enumerate(actions.names):
        relations = state_relations(combined, sign, axes, where)
        relations["does"] = {(name,): np.ones(n, dtype=bool)}
        lift_rules(program, combined, relations, n, agent, rules)
        labels = Meaning(agent, axes, actions, {}, (), combined).labels
        for key, states in relations.get("next", {}).items():
            if len(key) != 2:
                raise LogicError("'next' takes two arguments, a sensor and a reading",
                                 _position(_first_rule(blame, "next")))
            sensor, value = str(key[0]), key[1]
            first = int(np.argmax(states))
            if not states.any():
                continue
            if sensor not in sensors:
                raise LogicError(f"next({sensor}, {value}): '{agent}' has no sensor '{sensor}' "
                                 f"(in state {labels(first)}, action {name})", _position(_first_rule(blame, "next")),
                                 f"its sensors: {', '.join(a.sensor for a in axes)}")
            k = sensors[sensor]
            axis = axes[k]
            if str(value) not in axis.alphabet:
                raise LogicError(f"next({sensor}, {value}): sensor {sensor} cannot read '{value}' "
                                 f"(in state {labels(first)}, action {name})",
                                 _position(_first_rule(blame, "next", sensor, value)),
                                 f"it reads: {', '.join(axis.alphabet)}")
            j = axis.alphabet.index(str(value))
            column = next_index[:, a, k]
            clash = states & (column >= 0) & (column != j)
            if clash.any():
                s = int(np.argmax(clash))
                other = axis.alphabet[int(column[s])]
                raise LogicError(f"sensor {sensor} is predicted to read both {other} and {value} after action "
                                 f"{name} in state {labels(s)}", _position(_first_rule(blame, "next", sensor, value)),
                                 "explain both atoms with: semiotics dynamics FILE --agent "
                                 f"{agent} --state \"{labels(s)}\" --action {name} --explain")
            column[states] = j
        for key, states in relations.get("reward", {}).items():
            if len(key) != 1 or isinstance(key[0], str):
                raise LogicError("'reward' takes one argument, a number", _position(_first_rule(blame, "reward")))
            value = float(key[0])
            column = reward[:, a]
            clash = states & ~np.isnan(column) & (column != value)
            if clash.any():
                s = int(np.argmax(clash))
                raise LogicError(f"the reward is predicted to be both {column[s]:g} and {value:g} after action "
                                 f"{name} in state {labels(s)}", _position(_first_rule(blame, "reward")))
            column[states] = value
    return Dynamics(agent, spec, team, axes, actions, next_index, reward, rules, combined)


@dataclass(frozen=True)
class RuleRecord:
    """What one dynamics rule (a ``next`` or ``reward`` head) predicted on experienced steps, and how often it was
    right: ``steps`` counts the steps in which the rule derived a reading (or the reward), ``agreed`` those of
    them in which every reading it derived came true; ``readings`` and ``right`` count the derived atoms
    themselves (the reward is one; a rule such as "a blocked move changes nothing" derives several readings
    per step). ``missed_on_food`` counts the steps it missed that paid a reward: with one agent the world
    draws only then (the eaten food re-appears on a random empty cell, perhaps in view), so there alone
    may a rule of the framework miss."""

    rule: Clause
    framework: bool
    steps: int
    agreed: int
    readings: int
    right: int
    missed_on_food: int

    @property
    def precision(self) -> float:
        """``agreed / steps`` (NaN for a rule that never fired on the steps)."""
        return self.agreed / self.steps if self.steps else math.nan

    @property
    def where(self) -> str:
        """The rule's position, ``FILE:LINE:COL``."""
        at = self.rule.head.position or self.rule.position
        return f"{at.file}:{at.line}:{at.column}" if at is not None else "?"


_HIT = "dynamics_rule_fires"  # the head a rule is evaluated under alone (its relation starts empty)


def rule_records(dynamics: Dynamics, state: np.ndarray, action: np.ndarray, next_state: np.ndarray,
                 reward: np.ndarray, count: np.ndarray) -> tuple[RuleRecord, ...]:
    """Per ``next``/``reward`` rule of ``dynamics`` (the framework's, then the agent's own, in order), what it
    predicted on experienced steps and how often it was right.

    The steps are rows: flat ``state`` and ``next_state`` indexes, ``action`` indexes, ``reward`` (0 or 1)
    and ``count`` (how many steps the row stands for). Each action's pairs are evaluated lifted as
    :func:`agent_dynamics` does; then each rule's body alone, over that fixpoint, gives the states in
    which the rule itself fires (a reading derived by two rules counts for both), in bulk, never one
    proof per pair.

    Examples
    --------
    >>> from semiotics import load
    >>> from semiotics.logic import evaluate
    >>> d = agent_dynamics(evaluate(load(open("examples/paper.sign").read())), "typeB")
    >>> s = d.state_index("@,#,0,0,0")   # three steps up, blocked: nothing changed
    >>> steps = [np.array([v]) for v in (s, d.action_index("up"), s, 0, 3)]
    >>> [(r.where, r.steps, r.agreed, r.readings) for r in rule_records(d, *steps) if r.steps]
    [('dynamics.sign:71:1', 3, 3, 15), ('dynamics.sign:73:1', 3, 3, 3), ('dynamics.sign:78:1', 3, 3, 3)]
    """
    from semiotics.logic.datalog import compile_program

    model = dynamics.interpretation.require_model()
    sign = model.agent(dynamics.agent)
    axes, n = dynamics.axes, dynamics.n_states
    rows = [np.asarray(x, dtype=np.int64) for x in (state, action, next_state, reward, count)]
    state, action, next_state, reward, count = rows
    after = np.stack(np.unravel_index(next_state, dynamics.shape), axis=1) if len(axes) else \
        np.zeros((len(next_state), 0), dtype=np.int64)
    sensors = {axis.sensor: k for k, axis in enumerate(axes)}
    framework = set(_split(dynamics_rules())[1])
    heads = [r for r in dynamics.rules if r.head.predicate in ("next", "reward")]
    alone = [replace(r, head=replace(r.head, predicate=_HIT)) for r in heads]
    programs = [compile_program((r,)) for r in alone]
    program = compile_program(dynamics.rules)
    tallies = np.zeros((len(heads), 5), dtype=np.int64)  # steps, agreed, readings, right, missed on food
    for a, name in enumerate(dynamics.actions.names):
        mine = action == a
        if not mine.any():
            continue
        s_a, after_a, reward_a, count_a = state[mine], after[mine], reward[mine], count[mine]
        relations = state_relations(dynamics.interpretation, sign, axes, sign.position)
        relations["does"] = {(name,): np.ones(n, dtype=bool)}
        lift_rules(program, dynamics.interpretation, relations, n, dynamics.agent, dynamics.rules)
        for i, (rule, single) in enumerate(zip(alone, programs, strict=True)):
            fired = dict(relations)
            fired[_HIT] = {}
            lift_rules(single, dynamics.interpretation, fired, n, dynamics.agent, (rule,))
            hit = np.zeros(len(s_a), dtype=bool)
            wrong = np.zeros(len(s_a), dtype=bool)
            for key, states in fired[_HIT].items():
                fires = states[s_a]
                if not fires.any():
                    continue
                if heads[i].head.predicate == "reward":
                    right = np.isclose(reward_a, float(key[0])) if key and not isinstance(key[0], str) else \
                        np.zeros(len(s_a), dtype=bool)
                else:
                    k = sensors.get(str(key[0]), -1) if len(key) == 2 else -1
                    value = str(key[1]) if k >= 0 else None
                    j = axes[k].alphabet.index(value) if k >= 0 and value in axes[k].alphabet else -1
                    right = after_a[:, k] == j if j >= 0 else np.zeros(len(s_a), dtype=bool)
                tallies[i, 2] += int(count_a[fires].sum())
                tallies[i, 3] += int(count_a[fires & right].sum())
                hit |= fires
                wrong |= fires & ~right
            tallies[i, 0] += int(count_a[hit].sum())
            tallies[i, 1] += int(count_a[hit & ~wrong].sum())
            tallies[i, 4] += int(count_a[hit & wrong & (reward_a == 1)].sum())
    return tuple(RuleRecord(rule, rule in framework, *map(int, t)) for rule, t in zip(heads, tallies, strict=True))


def _position(rule: Clause | None) -> Any:
    return None if rule is None else (rule.head.position or rule.position)


def check_dynamics(interpretation: Interpretation) -> list[str]:
    """The dynamics of every agent in the file's first world (errors raise):
    one summary line each (agents with more than :data:`CHECK_PAIRS` pairs are
    named, not evaluated)."""
    model = interpretation.require_model()
    if not model.worlds:
        return []
    lines = []
    for sign in model.signs_of_kind("agent"):
        world = model.worlds[0]
        if sign.coordinates:
            pairs = world.width * world.height * len(agent_actions(interpretation, sign.name))
        else:
            pairs = math.prod(alphabet(interpretation, s).size for s in sign.sensors) * \
                len(agent_actions(interpretation, sign.name))
        if pairs > CHECK_PAIRS:
            lines.append(f"  dynamics of {sign.name} in {world.name}: {pairs:,} (state, action) pairs, not evaluated "
                         f"by check (more than {CHECK_PAIRS:,}); run: semiotics dynamics FILE --agent {sign.name}\n")
            continue
        # a file with team experiments models its agents among teammates
        lines.append(agent_dynamics(interpretation, sign.name, world, team=bool(model.teams)).summary_line())
    return lines
