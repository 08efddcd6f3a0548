"""Resource limits, checked before any work starts.

A hostile or mistaken file can ask for a 9 GiB grid, a table of petabytes, a
rule that derives billions of facts or an include chain thousands of files
long. Every such quantity has a limit here, with a default that fits the
machine; each limit can be raised for one run with an environment variable
``SEMIOTICS_<NAME>`` (``SEMIOTICS_MAX_FACTS=50000000``), and the command line
sets some with flags (``--max-facts``). The errors raised when a limit is
passed say which limit, its value, and how to raise it (:func:`how_to_raise`).

The limits in force are those of :func:`current_limits`; :func:`use_limits`
changes them for a block of code (the command line does this once per
command).
"""

from __future__ import annotations

import contextlib
import contextvars
import gc
import os
from collections.abc import Iterator
from dataclasses import dataclass, fields, replace
from typing import Any

from semiotics.errors import ConfigurationError

__all__ = [
    "Limits",
    "current_limits",
    "use_limits",
    "how_to_raise",
    "machine_memory",
    "check_table_entries",
    "check_meaning_states",
    "Join",
    "check_prelude_joins",
    "INT64_MIN",
    "INT64_MAX",
    "FLOAT_LIMIT",
    "collector_paused",
]

#: The integers a literal may denote: those that fit in 64 bits.
INT64_MIN, INT64_MAX = -(2**63), 2**63 - 1
#: The largest magnitude of a float literal or setting (beyond it, sums overflow).
FLOAT_LIMIT = 1e300

_GIB = 1024**3


def machine_memory() -> int | None:
    """The machine's physical memory in bytes, or None where it cannot be read.

    Examples
    --------
    >>> memory = machine_memory()
    >>> memory is None or memory > 0
    True
    """
    try:
        pages, size = os.sysconf("SC_PHYS_PAGES"), os.sysconf("SC_PAGE_SIZE")
    except (AttributeError, ValueError, OSError):  # pragma: no cover - not POSIX
        return None
    return pages * size if pages > 0 and size > 0 else None


def _default_memory() -> int:
    memory = machine_memory()
    return 8 * _GIB if memory is None else max(memory // 2, 256 * 1024**2)


@dataclass(frozen=True)
class Limits:
    """The limits in force (see the module docstring for how to raise them).

    Attributes
    ----------
    max_facts
        Facts the Datalog engine may hold (given and derived).
    max_rounds
        Rounds of one recursive stratum of rules (a rule that derives one
        new fact per round, such as a counter, stops here).
    max_seconds
        Seconds one evaluation of the rules may take.
    max_expression_depth
        How deeply operators may nest in one arithmetic expression: operators
        bind to the left, so the chain ``?a + ?b + ?c`` nests 2 deep (as
        ``(?a + ?b) + ?c``), and ``- - ?a`` nests 2 deep.
    max_body_literals
        Literals (atoms, negations, comparisons, aggregates) in one rule's
        body, or in one aggregate's body: a plan joins them one after another.
    max_table_entries
        Entries (states x actions) of one agent's Q-table.
    max_memory
        Bytes the tables and worlds of the runs computed at once may take
        (default: half the machine's memory).
    max_meaning_states
        States an agent's meaning is evaluated over (the product of its
        sensors' alphabet sizes, or a problem-space agent's cells): checked
        for every agent by ``check`` and by every command that evaluates a
        meaning. (A Q-table within ``max_table_entries`` with four actions or
        more has a meaning within the default.)
    max_agents, max_actions, max_sensors
        Agent, action and sensor signs of one file (the prelude joins them
        with one another; see also :func:`check_prelude_joins`); ``max_agents``
        also bounds the agents in one world (a team, a PettingZoo env).
    max_grid_cells
        Cells of one world's grid, the border and the sensors' reach included.
    max_offset
        The largest sensor offset ``|dx|``, ``|dy|`` of ``cell(dx, dy)``.
    max_steps, max_runs, max_episodes
        Steps of one run, runs of one experiment (or of one sweep, every cell's
        runs together), episodes of one run.
    max_sweep_cells, max_sweep_steps
        Cells of one sweep's grid, and env-steps of all its runs together.
    max_file_bytes
        Size of one ``.sign`` file.
    max_include_depth, max_includes
        How deeply includes may nest, and how many files one load may read.
    max_nesting
        How deeply parentheses may nest in one statement.
    max_json_bytes, max_json_depth
        Size and nesting of the JSON description saved with a table.
    max_envs
        Worlds of one vector environment.
    include_path
        Folders, besides the including file's own, that ``include`` may name
        (``--include-path``, or ``SEMIOTICS_INCLUDE_PATH`` separated by ``os.pathsep``).
    """

    max_facts: int = 5_000_000
    max_rounds: int = 100_000
    max_seconds: int = 60
    max_expression_depth: int = 100
    max_body_literals: int = 100
    max_table_entries: int = 100_000_000
    max_memory: int = 0  # 0: half the machine's memory (see __post_init__)
    max_meaning_states: int = 25_000_000
    max_agents: int = 500
    max_actions: int = 1_000
    max_sensors: int = 10_000
    max_grid_cells: int = 10_000_000
    max_offset: int = 1_000
    max_steps: int = 10_000_000_000
    max_runs: int = 100_000
    max_episodes: int = 1_000_000
    max_sweep_cells: int = 10_000
    max_sweep_steps: int = 10**12
    max_file_bytes: int = 16 * 1024**2
    max_include_depth: int = 64
    max_includes: int = 1_000
    max_nesting: int = 32
    max_json_bytes: int = 1024**2
    max_json_depth: int = 32
    max_envs: int = 100_000
    include_path: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if self.max_memory == 0:
            object.__setattr__(self, "max_memory", _default_memory())
        for f in fields(self):
            if f.name == "include_path":
                continue
            value = getattr(self, f.name)
            if not isinstance(value, int) or isinstance(value, bool) or value <= 0:
                raise ConfigurationError(
                    f"the limit {f.name} must be a positive integer, not {value!r}",
                    None,
                    f"set it with {_variable(f.name)}=N",
                )

    @classmethod
    def from_environment(cls, environ: dict[str, str] | None = None) -> Limits:
        """The default limits, with those given as ``SEMIOTICS_<NAME>`` variables.

        Examples
        --------
        >>> Limits.from_environment({"SEMIOTICS_MAX_FACTS": "5"}).max_facts
        5
        """
        env = os.environ if environ is None else environ
        values: dict[str, Any] = {}
        for f in fields(cls):
            text = env.get(_variable(f.name))
            if text is None:
                continue
            if f.name == "include_path":
                values[f.name] = tuple(p for p in text.split(os.pathsep) if p)
                continue
            try:
                values[f.name] = int(text.replace("_", ""))
            except ValueError:
                raise ConfigurationError(
                    f"{_variable(f.name)}={text!r} is not an integer", None, "give a positive integer"
                ) from None
        return cls(**values)

    def with_values(self, **values: Any) -> Limits:
        """These limits with some replaced (None leaves a limit as it is)."""
        return replace(self, **{k: v for k, v in values.items() if v is not None})


def _variable(name: str) -> str:
    return "SEMIOTICS_" + name.upper()


#: Command-line flags that set a limit (the others are set by environment variables).
_FLAGS = {"max_facts": "--max-facts", "max_seconds": "--max-seconds"}


def how_to_raise(name: str) -> str:
    """The hint of an error for limit ``name``: how to raise it.

    Examples
    --------
    >>> how_to_raise("max_steps")
    'raise the limit with SEMIOTICS_MAX_STEPS=N'
    >>> how_to_raise("max_facts")
    'raise the limit with --max-facts N (or SEMIOTICS_MAX_FACTS=N)'
    """
    flag = _FLAGS.get(name)
    if flag is not None:
        return f"raise the limit with {flag} N (or {_variable(name)}=N)"
    return f"raise the limit with {_variable(name)}=N"


def check_table_entries(agent: str, shape: tuple[int, ...], position: Any = None) -> None:
    """Raise when a Q-table of ``shape`` (states axes and actions) is above the limit.

    Examples
    --------
    >>> check_table_entries("typeA", (1, 4, 4, 5))
    >>> check_table_entries("big", (4,) * 31 + (5,))
    Traceback (most recent call last):
    ...
    semiotics.errors.ConfigurationError: error: the Q-table of 'big' would have 23058430092136939520 entries (368934881474191032320 bytes with its visit counts), above the limit max_table_entries = 100000000
    raise the limit with SEMIOTICS_MAX_TABLE_ENTRIES=N
    """
    entries = 1
    for size in shape:
        entries *= size
    bound = current_limits().max_table_entries
    if entries > bound:
        raise ConfigurationError(
            f"the Q-table of '{agent}' would have {entries} entries ({16 * entries} bytes with its visit "
            f"counts), above the limit max_table_entries = {bound}",
            position,
            how_to_raise("max_table_entries"),
        )


def check_meaning_states(agent: str, sizes: tuple[int, ...], position: Any = None) -> int:
    """The number of states of ``agent``'s meaning (the product of ``sizes``,
    its axes' sizes); raise when it is above ``max_meaning_states``.

    Every path that evaluates a meaning, ``check`` included, calls this one
    function, so a file ``check`` accepts never fails later on this limit.

    Examples
    --------
    >>> check_meaning_states("typeA", (3,) * 9)
    19683
    >>> check_meaning_states("big", (3,) * 40)
    Traceback (most recent call last):
    ...
    semiotics.errors.ConfigurationError: error: the meaning of 'big' would range over 12157665459056928801 states (3 x 3 x ... x 3, 40 axes), above the limit max_meaning_states = 25000000
    give the agent fewer sensors or smaller alphabets, or raise the limit with SEMIOTICS_MAX_MEANING_STATES=N
    """
    states = 1
    for size in sizes:
        states *= size
    bound = current_limits().max_meaning_states
    if states > bound:
        shown = " x ".join(map(str, sizes)) if len(sizes) <= 6 else f"{sizes[0]} x {sizes[1]} x ... x {sizes[-1]}"
        raise ConfigurationError(
            f"the meaning of '{agent}' would range over {states} states ({shown}, {len(sizes)} axes), "
            f"above the limit max_meaning_states = {bound}",
            position,
            "give the agent fewer sensors or smaller alphabets, or " + how_to_raise("max_meaning_states"),
            code="meaning-states",
        )
    return states


@dataclass(frozen=True)
class Join:
    """One join of the prelude over a file's signs (see :mod:`semiotics.logic.joins`).

    Attributes
    ----------
    relation
        The relation it derives, in words.
    facts
        The facts it derives (exactly, or an upper bound).
    sign
        The sign of the file that makes it large (its position is the error's).
    what
        What is multiplied, in words ("agents and actions").
    """

    relation: str
    facts: int
    sign: Any
    what: str


def check_prelude_joins(counts: dict[str, tuple[int, Any]], joins: list[Join]) -> None:
    """Refuse, before evaluating, a file whose signs the prelude cannot join.

    ``counts`` gives, for ``agents``, ``actions`` and ``sensors``, how many
    signs of that kind the file declares and the first one; each count must be
    within its limit (``max_agents``, ...). The facts all ``joins`` derive
    together must fit in ``max_facts``. The error points at the sign that
    makes the largest join large.

    Examples
    --------
    >>> check_prelude_joins({"agents": (3, None)}, [Join("acts", 15, None, "agents and actions")])
    >>> check_prelude_joins({"agents": (3000, None)}, [])
    Traceback (most recent call last):
    ...
    semiotics.errors.ConfigurationError: error: 3000 agent signs, above the limit max_agents = 500
    the framework's rules join them with one another; raise the limit with SEMIOTICS_MAX_AGENTS=N
    """
    limits = current_limits()
    for kind, (count, first) in counts.items():
        bound = getattr(limits, "max_" + kind)
        if count > bound:
            raise ConfigurationError(
                f"{count} {kind[:-1]} signs, above the limit max_{kind} = {bound}",
                getattr(first, "position", None),
                "the framework's rules join them with one another; " + how_to_raise("max_" + kind),
                code="too-many-signs",
            )
    total = sum(j.facts for j in joins)
    if total > limits.max_facts and joins:
        worst = max(joins, key=lambda j: j.facts)
        name = getattr(worst.sign, "name", None)
        raise ConfigurationError(
            f"the framework's rules would derive about {total} facts from the file's signs, above the limit "
            f"max_facts = {limits.max_facts}: {worst.relation} alone derives {worst.facts}, from the "
            f"{worst.what}" + (f" (such as '{name}')" if name else ""),
            getattr(worst.sign, "position", None),
            "declare fewer of them, or " + how_to_raise("max_facts"),
            code="prelude-joins",
        )


_CURRENT: contextvars.ContextVar[Limits | None] = contextvars.ContextVar("semiotics_limits", default=None)


def current_limits() -> Limits:
    """The limits in force: those of :func:`use_limits`, else the environment's."""
    limits = _CURRENT.get()
    return Limits.from_environment() if limits is None else limits


@contextlib.contextmanager
def use_limits(limits: Limits) -> Iterator[Limits]:
    """Make ``limits`` the limits in force inside the ``with`` block.

    Examples
    --------
    >>> with use_limits(Limits(max_facts=7)):
    ...     current_limits().max_facts
    7
    """
    token = _CURRENT.set(limits)
    try:
        yield limits
    finally:
        _CURRENT.reset(token)


@contextlib.contextmanager
def collector_paused() -> Iterator[None]:
    """Pause the cyclic garbage collector while building many objects that stay.

    Reading a file builds a syntax node per term and evaluation one tuple per
    fact, and keeps them all; the collector would rescan that growing heap
    again and again (it doubled the time of loading 10,000 facts, and of the
    logic benchmark with provenance). Nothing made under it forms reference
    cycles that need collecting meanwhile. Nested uses are fine.
    """
    enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if enabled:
            # What was built survives; hand it to the oldest generation
            # directly rather than letting the next young collection scan it.
            gc.freeze()
            gc.unfreeze()
            gc.enable()
