"""Frozen specifications built from a ``.sign`` file: signs and blocks.

These are the objects passed between layers. Positions never take part in
equality, so a model and its pretty-printed text compare equal.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from semiotics.grammar.syntax import Clause, Text, Value
from semiotics.positions import Position

__all__ = [
    "Sign",
    "TeamArmSpec",
    "TeamSpec",
    "Fact",
    "InitSpec",
    "WorldSpec",
    "LearnerSpec",
    "ArmSpec",
    "ExperimentSpec",
]


@dataclass(frozen=True)
class Sign:
    """A sign ``S = <n, p, m, a>`` as far as the file describes it.

    Attributes
    ----------
    name
        The identifier the file uses (``S1``, ``typeA``, ``food``).
    kind
        ``object`` (no percept), ``sensor`` (percept is one cell), ``agent``
        (percept is a list of sensors or ``position``) or ``action``.
    label
        The sign's name in the paper (``"@"``, ``"F"``), when given.
    parent
        ``sign NAME : PARENT`` gives ``is_a(NAME, PARENT)``.
    cell
        A sensor's cell (dx, dy) relative to the agent; y grows downwards.
    sensors
        An agent's sensors, in state-tuple order.
    coordinates
        True for a problem-space agent (``percept position``).
    meaning
        The rules of the sign's meaning, as written.
    move
        An action sign's move (dx, dy).
    """

    name: str
    kind: str
    label: Text | None = None
    parent: str | None = None
    cell: tuple[int, int] | None = None
    sensors: tuple[str, ...] = ()
    coordinates: bool = False
    meaning: tuple[Clause, ...] = ()
    move: tuple[int, int] | None = None
    position: Position | None = field(default=None, compare=False, repr=False)
    sensor_positions: tuple[Position | None, ...] = field(
        default=(), compare=False, repr=False
    )

    def sensor_position(self, sensor: str) -> Position | None:
        """Where ``sensor`` is written in this agent's percept."""
        for name, pos in zip(self.sensors, self.sensor_positions, strict=False):
            if name == sensor:
                return pos
        return self.position


@dataclass(frozen=True)
class Fact:
    """A ground fact ``predicate(args)`` with the place that produced it."""

    predicate: str
    args: tuple[Value, ...]
    position: Position | None = field(default=None, compare=False, repr=False)

    def __str__(self) -> str:
        from semiotics.grammar.syntax import format_value

        if not self.args:
            return self.predicate
        return f"{self.predicate}({', '.join(format_value(a) for a in self.args)})"


@dataclass(frozen=True)
class InitSpec:
    """How a Q-table starts: ``uniform(low, high)``, ``zeros`` or ``constant(v)``."""

    kind: str = "uniform"
    low: float = 0.0
    high: float = 1.0

    def __str__(self) -> str:
        if self.kind == "uniform":
            return f"uniform({self.low!r}, {self.high!r})"
        if self.kind == "constant":
            return f"constant({self.low!r})"
        return "zeros"


@dataclass(frozen=True)
class WorldSpec:
    """A foraging world (``world NAME { ... }``).

    ``width`` x ``height`` free cells, surrounded by a one-cell ``border`` of
    obstacle signs; ``food`` items, at most one per cell; ``obstacles`` random
    interior obstacle cells (default none) shown as the ``interior`` sign.
    ``food_sign`` and ``empty_sign`` say which object signs a sensor reports
    for food and for an empty cell.
    """

    name: str
    width: int = 15
    height: int = 15
    border: str = "obstacle"
    food: int = 100
    obstacles: int = 0
    interior: str | None = None
    food_sign: str = "food"
    empty_sign: str = "empty"
    position: Position | None = field(default=None, compare=False, repr=False)

    @property
    def interior_sign(self) -> str:
        """The sign of interior obstacles (the border's sign unless set)."""
        return self.interior if self.interior is not None else self.border


@dataclass(frozen=True)
class LearnerSpec:
    """A tabular learner (``learner NAME { ... }``), defaults from the paper.

    ``policy`` is ``argmax`` (epsilon-greedy, ties broken at random) or
    ``softmax`` (Boltzmann with ``temperature``; ``epsilon`` defaults to 0
    there). ``update`` is ``qlearning`` (max backup) or ``sarsa``.
    ``lookahead`` (0: none) and ``dyna`` (0: none) plan with the world model
    ``model`` (``signs``, ``experience``, ``both`` or ``from``, the last with
    ``model_source`` naming the agent whose learned model is used); see
    :mod:`semiotics.learning.planning`.
    """

    name: str
    policy: str = "argmax"
    epsilon: float = 0.05
    alpha: float = 0.1
    gamma: float = 0.9
    temperature: float = 1.0
    init: InitSpec = InitSpec()
    update: str = "qlearning"
    lookahead: int = 0
    dyna: int = 0
    model: str = "signs"
    model_source: str | None = None
    position: Position | None = field(default=None, compare=False, repr=False)

    @property
    def plans(self) -> bool:
        """True when the learner uses its world model (lookahead or Dyna backups)."""
        return self.lookahead > 0 or self.dyna > 0


@dataclass(frozen=True)
class ArmSpec:
    """``AGENT with LEARNER [from "table.npz"]``: one learning agent of an experiment."""

    agent: str
    learner: str
    table: str | None = None
    position: Position | None = field(default=None, compare=False, repr=False)

    def __str__(self) -> str:
        text = f"{self.agent} with {self.learner}"
        if self.table is not None:
            text += f" from {Text(self.table)}"
        return text


@dataclass(frozen=True)
class ExperimentSpec:
    """A transfer experiment (``experiment NAME { ... }``).

    The source learns ``steps``, its table is transferred with ``transfer``,
    the target learns ``steps`` in a fresh world, and a baseline (the target
    agent without transfer) learns ``steps``; averaged over ``runs``, food
    counted per ``episode`` steps. ``mapping`` (``by_name``, ``by_cell`` or a
    relation's name), ``unmatched`` (``error`` or ``broadcast``), ``symmetry``
    (``none``, ``rotations``, ``reflections``, ``dihedral``) and ``actions``
    (``by_name`` or ``by_move``) choose how the source's states and actions
    correspond to the target's. ``smooth`` is the moving-average window (in
    episodes) of the plotted curves; it changes no result.
    ``source_steps`` gives the source its own
    learning budget (default: ``steps``). With ``transfer rules``, ``rules`` is
    the most rules induced, ``rule_margin`` the lead a rule's action gets over
    the row's largest permitted value (``margin M``) and ``rule_support`` the
    fewest source visits a rule must cover (``support K``; None: 1% of the
    visits, at least 1).
    """

    name: str
    world: str
    source: ArmSpec
    target: ArmSpec
    transfer: str = "average"
    steps: int = 100_000
    runs: int = 10
    episode: int = 1000
    seed: int = 0
    sources: str = "per-run"
    aggregate: int = 1
    compare: tuple[ArmSpec, ...] = ()
    mapping: str = "by_name"
    unmatched: str = "error"
    symmetry: str = "none"
    actions: str = "by_name"
    counting: str = "visited"
    meaning: str = "on"
    rules: int = 20
    rule_margin: float = 1.0
    rule_support: int | None = None
    smooth: int = 1
    source_steps: int | None = None
    position: Position | None = field(default=None, compare=False, repr=False)

    @property
    def source_budget(self) -> int:
        """The source's learning steps: ``source_steps``, or ``steps`` when unset."""
        return self.source_steps if self.source_steps is not None else self.steps


@dataclass(frozen=True)
class TeamArmSpec:
    """``agent AGENT with LEARNER [x COUNT]``: COUNT agents of one sign in a team experiment."""

    agent: str
    learner: str
    count: int = 1
    position: Position | None = field(default=None, compare=False, repr=False)

    def __str__(self) -> str:
        return f"{self.agent} with {self.learner} x {self.count}"


@dataclass(frozen=True)
class TeamSpec:
    """A team experiment: an ``experiment`` block with ``agent`` lines.

    Every agent of ``agents`` (expanded by count, in the order written) learns
    in one world per run; with ``share`` > 0 they share experience every
    ``share`` steps (:mod:`semiotics.learning.team`). ``compare`` lines name
    teams of their own (``compare NAME``: another team experiment), run with
    the same seeds, so one figure can set them side by side.
    """

    name: str
    world: str
    agents: tuple[TeamArmSpec, ...]
    share: int = 0
    steps: int = 100_000
    runs: int = 10
    episode: int = 1000
    seed: int = 0
    position: Position | None = field(default=None, compare=False, repr=False)
    meaning: str = "on"  # 'off': the ablation, every action allowed everywhere (as for a transfer experiment)

    def members(self) -> tuple[tuple[str, str], ...]:
        """(agent, learner) of every member, in order."""
        return tuple((arm.agent, arm.learner) for arm in self.agents for _ in range(arm.count))
