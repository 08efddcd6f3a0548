"""Turn ``world``, ``learner`` and ``experiment`` blocks into specifications.

Each block kind has a table of settings: how to read the values, and the
checks they must pass. Unknown settings get the closest valid name suggested.
"""

from __future__ import annotations

import difflib
from collections.abc import Callable
from dataclasses import replace
from typing import Any

from semiotics.errors import ConfigurationError, SemioticsError
from semiotics.grammar.syntax import Block, Call, Const, Setting, SettingValue, Text, Word
from semiotics.limits import FLOAT_LIMIT, current_limits, how_to_raise
from semiotics.model.specs import (
    ArmSpec,
    ExperimentSpec,
    InitSpec,
    LearnerSpec,
    TeamArmSpec,
    TeamSpec,
    WorldSpec,
)
from semiotics.positions import Position

__all__ = [
    "world_from_block",
    "learner_from_block",
    "experiment_from_block",
    "team_from_block",
    "is_team_block",
    "TEAM_SETTINGS",
    "WORLD_SETTINGS",
    "LEARNER_SETTINGS",
    "EXPERIMENT_SETTINGS",
    "closest",
    "check_limit",
    "check_episodes",
]


def closest(word: str, choices: list[str] | tuple[str, ...] | set[str]) -> str | None:
    """The choice closest to ``word``, or None when nothing is close.

    Examples
    --------
    >>> closest("epsilom", ["epsilon", "alpha"])
    'epsilon'
    """
    found = difflib.get_close_matches(word, list(choices), n=1, cutoff=0.6)
    return found[0] if found else None


def did_you_mean(word: str, choices: Any) -> str | None:
    best = closest(word, choices)
    return f"did you mean '{best}'?" if best else None


def _pos(item: SettingValue | Setting) -> Position | None:
    return item.position


def _number(setting: Setting, index: int = 0, what: str = "a number") -> float:
    value = _one(setting, index, what)
    if isinstance(value, Const) and isinstance(value.value, (int, float)):
        return float(value.value)
    raise ConfigurationError(
        f"'{setting.key}' takes {what}, not {value}", _pos(value)
    )


def _integer(setting: Setting, index: int = 0) -> int:
    value = _one(setting, index, "an integer")
    if isinstance(value, Const) and isinstance(value.value, int):
        return value.value
    raise ConfigurationError(f"'{setting.key}' takes an integer, not {value}", _pos(value))


def _one(setting: Setting, index: int, what: str) -> SettingValue:
    if index >= len(setting.values):
        raise ConfigurationError(f"'{setting.key}' needs {what}", setting.position)
    return setting.values[index]


def _word(setting: Setting, index: int = 0, what: str = "a name") -> str:
    value = _one(setting, index, what)
    if isinstance(value, Const) and isinstance(value.value, str):
        return value.value
    if isinstance(value, Word):
        return value.text
    raise ConfigurationError(f"'{setting.key}' takes {what}, not {value}", _pos(value))


def _arity(setting: Setting, count: int, usage: str) -> None:
    if len(setting.values) != count:
        at = setting.values[count] if len(setting.values) > count else setting
        raise ConfigurationError(
            f"'{setting.key}' takes {count} value{'s' if count != 1 else ''}: {usage}",
            _pos(at),
        )


def _single_word(setting: Setting, what: str) -> str:
    _arity(setting, 1, what)
    return _word(setting, 0, what)


def _choice(setting: Setting, choices: tuple[str, ...]) -> str:
    _arity(setting, 1, " | ".join(choices))
    word = _word(setting, 0, "one of " + ", ".join(choices))
    if word not in choices:
        raise ConfigurationError(
            f"'{setting.key}' must be one of {', '.join(choices)}, not '{word}'",
            _pos(setting.values[0]),
            did_you_mean(word, choices),
        )
    return word


def _in_range(setting: Setting, low: float, high: float, *, open_low: bool = False) -> float:
    _arity(setting, 1, "a number")
    value = _number(setting)
    if (value <= low if open_low else value < low) or value > high:
        interval = f"({low:g}, {high:g}]" if open_low else f"[{low:g}, {high:g}]"
        if high == float("inf"):
            interval = f"> {low:g}" if open_low else f">= {low:g}"
        else:
            interval = f"in {interval}"
        raise ConfigurationError(
            f"'{setting.key}' must be {interval}, not {value:g}", _pos(setting.values[0])
        )
    return value


def _positive(setting: Setting, limit: str | None = None) -> int:
    _arity(setting, 1, "a positive integer")
    value = _integer(setting)
    if value <= 0:
        raise ConfigurationError(
            f"'{setting.key}' must be positive, not {value}", _pos(setting.values[0])
        )
    if limit is not None:
        check_limit(setting.key, value, limit, _pos(setting.values[0]))
    return value


def check_limit(what: str, value: int, limit: str, position: Position | None = None) -> None:
    """Raise when ``value`` is above the limit called ``limit`` (see :mod:`semiotics.limits`).

    Examples
    --------
    >>> check_limit("runs", 10, "max_runs")
    >>> check_limit("runs", 10**9, "max_runs")
    Traceback (most recent call last):
    ...
    semiotics.errors.ConfigurationError: error: 'runs' 1000000000 is above the limit max_runs = 100000
    raise the limit with SEMIOTICS_MAX_RUNS=N
    """
    bound = getattr(current_limits(), limit)
    if value > bound:
        raise ConfigurationError(
            f"'{what}' {value} is above the limit {limit} = {bound}", position, how_to_raise(limit)
        )


def _non_negative(setting: Setting) -> int:
    _arity(setting, 1, "an integer >= 0")
    value = _integer(setting)
    if value < 0:
        raise ConfigurationError(
            f"'{setting.key}' must be >= 0, not {value}", _pos(setting.values[0])
        )
    return value


# ---- world ---------------------------------------------------------------------

def _size(setting: Setting) -> dict[str, Any]:
    values = setting.values
    ok = (
        len(values) == 3
        and isinstance(values[1], Const)
        and values[1].value == "x"
    )
    if not ok:
        raise ConfigurationError(
            "'size' is written WIDTH x HEIGHT, e.g. 'size 15 x 15'", setting.position
        )
    width, height = _integer(setting, 0), _integer(setting, 2)
    for value, item in ((width, values[0]), (height, values[2])):
        if value <= 0:
            raise ConfigurationError(f"the world size must be positive, not {value}", _pos(item))
    # The border adds a ring of cells; the sensors' reach is checked with the agents.
    check_limit("size", (width + 2) * (height + 2), "max_grid_cells", setting.position)
    return {"width": width, "height": height}


WORLD_SETTINGS: dict[str, Callable[[Setting], dict[str, Any]]] = {
    "size": _size,
    "border": lambda s: {"border": _single_word(s, "a sign name")},
    "food": lambda s: {"food": _non_negative(s)},
    "obstacles": lambda s: {"obstacles": _non_negative(s)},
    "interior": lambda s: {"interior": _single_word(s, "a sign name")},
    "food_sign": lambda s: {"food_sign": _single_word(s, "a sign name")},
    "empty_sign": lambda s: {"empty_sign": _single_word(s, "a sign name")},
}


# ---- learner -------------------------------------------------------------------

def _init(setting: Setting) -> dict[str, Any]:
    _arity(setting, 1, "uniform(LOW, HIGH), zeros or constant(VALUE)")
    value = setting.values[0]
    if isinstance(value, Const) and value.value == "zeros":
        return {"init": InitSpec("zeros", 0.0, 0.0)}
    if isinstance(value, Call) and value.function in ("uniform", "constant"):
        numbers = []
        for arg in value.args:
            if not (isinstance(arg, Const) and isinstance(arg.value, (int, float))):
                raise ConfigurationError(f"'{value.function}' takes numbers, not {arg}", _pos(arg))
            if abs(arg.value) > FLOAT_LIMIT:
                # Larger values overflow in the updates and averages of the tables.
                raise ConfigurationError(
                    f"'{value.function}' takes values within +-{FLOAT_LIMIT:g}, not {arg.value:g}", _pos(arg)
                )
            numbers.append(float(arg.value))
        if value.function == "uniform":
            if len(numbers) != 2:
                raise ConfigurationError("'uniform' takes two numbers: uniform(LOW, HIGH)", _pos(value))
            if not numbers[0] < numbers[1]:
                raise ConfigurationError(
                    f"'uniform' needs LOW < HIGH, not uniform({numbers[0]:g}, {numbers[1]:g})",
                    _pos(value),
                )
            return {"init": InitSpec("uniform", numbers[0], numbers[1])}
        if len(numbers) != 1:
            raise ConfigurationError("'constant' takes one number: constant(VALUE)", _pos(value))
        return {"init": InitSpec("constant", numbers[0], numbers[0])}
    raise ConfigurationError(
        f"'init' must be uniform(LOW, HIGH), zeros or constant(VALUE), not {value}",
        _pos(value),
        did_you_mean(str(getattr(value, "function", value)), ["uniform", "zeros", "constant"]),
    )


#: The deepest lookahead and the most Dyna backups per step a learner may ask for.
MAX_LOOKAHEAD = 3
MAX_DYNA = 100


def _plan(setting: Setting) -> dict[str, Any]:
    """``plan lookahead D``, ``plan dyna K`` or ``plan lookahead D dyna K``."""
    usage = "lookahead D, dyna K or lookahead D dyna K"
    values = setting.values
    if not values or len(values) % 2:
        raise ConfigurationError(f"'plan' is written {usage}", setting.position)
    out: dict[str, Any] = {}
    bounds = {"lookahead": (1, MAX_LOOKAHEAD), "dyna": (0, MAX_DYNA)}
    for k in range(0, len(values), 2):
        word = _word(setting, k, usage)
        if word not in bounds:
            raise ConfigurationError(f"'plan' takes lookahead or dyna, not '{word}'", _pos(values[k]),
                                     did_you_mean(word, tuple(bounds)))
        if word in out:
            raise ConfigurationError(f"'plan' names {word} twice", _pos(values[k]))
        n = _integer(setting, k + 1)
        low, high = bounds[word]
        if not low <= n <= high:
            raise ConfigurationError(f"'plan {word}' must be in {low}..{high}, not {n}", _pos(values[k + 1]))
        out[word] = n
    return out


def _model(setting: Setting) -> dict[str, Any]:
    """``model signs | experience | both | from AGENT``."""
    usage = "signs, experience, both or from AGENT"
    word = _word(setting, 0, usage)
    if word == "from":
        _arity(setting, 2, "from AGENT")
        return {"model": "from", "model_source": _word(setting, 1, "an agent name")}
    _arity(setting, 1, usage)
    if word not in ("signs", "experience", "both"):
        raise ConfigurationError(f"'model' must be {usage}, not '{word}'", _pos(setting.values[0]),
                                 did_you_mean(word, ("signs", "experience", "both", "from")))
    return {"model": word}


LEARNER_SETTINGS: dict[str, Callable[[Setting], dict[str, Any]]] = {
    "policy": lambda s: {"policy": _choice(s, ("argmax", "softmax"))},
    "epsilon": lambda s: {"epsilon": _in_range(s, 0.0, 1.0)},
    "alpha": lambda s: {"alpha": _in_range(s, 0.0, 1.0)},
    "gamma": lambda s: {"gamma": _in_range(s, 0.0, 1.0)},
    "temperature": lambda s: {"temperature": _in_range(s, 0.0, float("inf"), open_low=True)},
    "init": _init,
    "update": lambda s: {"update": _choice(s, ("qlearning", "sarsa"))},
    "plan": _plan,
    "model": _model,
}


# ---- experiment ----------------------------------------------------------------

def _arm(setting: Setting) -> ArmSpec:
    usage = "AGENT with LEARNER [from \"table.npz\"]"
    values = setting.values
    if len(values) not in (3, 5) or not (isinstance(values[1], Const) and values[1].value == "with"):
        raise ConfigurationError(f"'{setting.key}' is written {usage}", setting.position)
    agent, learner = _word(setting, 0, "an agent name"), _word(setting, 2, "a learner name")
    table = None
    if len(values) == 5:
        if not (isinstance(values[3], Const) and values[3].value == "from"):
            raise ConfigurationError(f"'{setting.key}' is written {usage}", _pos(values[3]))
        path = values[4]
        if not (isinstance(path, Const) and isinstance(path.value, Text)):
            raise ConfigurationError("the table after 'from' is a quoted path", _pos(path))
        table = path.value.value
    return ArmSpec(agent, learner, table, setting.position)


def _sources(setting: Setting) -> dict[str, Any]:
    usage = "per-run, shared or aggregate K"
    word = _word(setting, 0, usage)
    if word in ("per-run", "shared"):
        _arity(setting, 1, usage)
        return {"sources": word, "aggregate": 1}
    if word == "aggregate":
        _arity(setting, 2, "aggregate K")
        k = _integer(setting, 1)
        if k <= 0:
            raise ConfigurationError(f"'aggregate' needs K >= 1, not {k}", _pos(setting.values[1]))
        check_limit("aggregate", k, "max_runs", _pos(setting.values[1]))
        return {"sources": "aggregate", "aggregate": k}
    raise ConfigurationError(
        f"'sources' must be {usage}, not '{word}'",
        _pos(setting.values[0]),
        did_you_mean(word, ["per-run", "shared", "aggregate"]),
    )


def _transfer(setting: Setting) -> dict[str, Any]:
    """``transfer average``, ``transfer weighted`` or ``transfer rules [N] [margin M] [support K]``."""
    usage = "rules [N] [margin M] [support K]"
    if not (setting.values and _word(setting, 0, "average, weighted or rules [N]") == "rules"):
        return {"transfer": _choice(setting, ("average", "weighted", "rules"))}
    out: dict[str, Any] = {"transfer": "rules"}
    i = 1
    value = setting.values[1] if len(setting.values) > 1 else None
    if isinstance(value, Const) and isinstance(value.value, (int, float)):
        n = _integer(setting, 1)
        if n < 0:
            raise ConfigurationError(f"'rules' needs N >= 0, not {n}", _pos(setting.values[1]))
        out["rules"] = n
        i = 2
    while i < len(setting.values):
        word = _word(setting, i, usage)
        if word in ("margin", "support") and f"rule_{word}" in out:
            raise ConfigurationError(f"'transfer' is written {usage}: '{word}' is given twice", _pos(setting.values[i]))
        if word not in ("margin", "support"):
            raise ConfigurationError(f"'transfer' is written {usage}, not with '{word}'", _pos(setting.values[i]),
                                     did_you_mean(word, ["margin", "support"]))
        if i + 1 >= len(setting.values):
            raise ConfigurationError(f"'{word}' needs a value: {usage}", _pos(setting.values[i]))
        at = _pos(setting.values[i + 1])
        if word == "margin":  # the preferred action's lead over the row's largest permitted value
            m = _number(setting, i + 1, "a number")
            if not 0 < m <= FLOAT_LIMIT:
                raise ConfigurationError(f"'margin' must be > 0 and at most {FLOAT_LIMIT:g}, not {m:g}", at)
            out["rule_margin"] = m
        else:  # the fewest source visits a rule must cover
            k = _integer(setting, i + 1)
            if k < 1:
                raise ConfigurationError(f"'support' needs K >= 1 (visits), not {k}", at)
            check_limit("support", k, "max_steps", at)
            out["rule_support"] = k
        i += 2
    return out


EXPERIMENT_SETTINGS: dict[str, Callable[[Setting], dict[str, Any]]] = {
    "world": lambda s: {"world": _single_word(s, "a world name")},
    "source": lambda s: {"source": _arm(s)},
    "target": lambda s: {"target": _arm(s)},
    "compare": lambda s: {"compare": _arm(s)},
    "transfer": lambda s: _transfer(s),
    "steps": lambda s: {"steps": _positive(s, "max_steps")},
    "source_steps": lambda s: {"source_steps": _positive(s, "max_steps")},
    "runs": lambda s: {"runs": _positive(s, "max_runs")},
    "episode": lambda s: {"episode": _positive(s)},
    "seed": lambda s: {"seed": _non_negative(s)},
    "sources": _sources,
    "mapping": lambda s: {"mapping": _single_word(s, "by_name, by_cell or a relation's name")},
    "unmatched": lambda s: {"unmatched": _choice(s, ("error", "broadcast"))},
    "symmetry": lambda s: {"symmetry": _choice(s, ("none", "rotations", "reflections", "dihedral"))},
    "actions": lambda s: {"actions": _choice(s, ("by_name", "by_move"))},
    "counting": lambda s: {"counting": _choice(s, ("visited", "nonzero"))},
    "meaning": lambda s: {"meaning": _choice(s, ("on", "off"))},
    "smooth": lambda s: {"smooth": _positive(s)},
}

_REPEATABLE = {"compare"}


def _line(setting: Setting) -> str:
    return str(setting.position.line) if setting.position else "?"


def _collect(
    block: Block,
    table: dict[str, Callable[[Setting], dict[str, Any]]],
    errors: list[SemioticsError],
) -> dict[str, Any]:
    values: dict[str, Any] = {}
    seen: dict[str, Setting] = {}
    for setting in block.settings:
        if setting.key not in table:
            errors.append(
                ConfigurationError(
                    f"unknown {block.kind} setting '{setting.key}'",
                    setting.position,
                    did_you_mean(setting.key, table) or "valid settings: " + ", ".join(table),
                )
            )
            continue
        if setting.key in seen and setting.key not in _REPEATABLE:
            errors.append(
                ConfigurationError(
                    f"'{setting.key}' is set twice in {block.kind} '{block.name}' "
                    f"(first at line {_line(seen[setting.key])})",
                    setting.position,
                )
            )
            continue
        seen[setting.key] = setting
        try:
            parsed = table[setting.key](setting)
        except ConfigurationError as err:
            errors.append(err)
            continue
        for key, value in parsed.items():
            if setting.key in _REPEATABLE:
                values.setdefault(key, []).append(value)
            else:
                values[key] = value
    return values


def world_from_block(block: Block, errors: list[SemioticsError]) -> WorldSpec:
    """Read a ``world`` block; problems are appended to ``errors``."""
    values = _collect(block, WORLD_SETTINGS, errors)
    return WorldSpec(block.name, position=block.position, **values)


def learner_from_block(block: Block, errors: list[SemioticsError]) -> LearnerSpec:
    """Read a ``learner`` block; problems are appended to ``errors``.

    A softmax learner's ``epsilon`` defaults to 0 (the paper's softmax has none).
    """
    values = _collect(block, LEARNER_SETTINGS, errors)
    spec = LearnerSpec(block.name, position=block.position, **values)
    if spec.policy == "softmax" and "epsilon" not in values:
        spec = replace(spec, epsilon=0.0)
    return spec


def experiment_from_block(
    block: Block, errors: list[SemioticsError]
) -> ExperimentSpec | None:
    """Read an ``experiment`` block; None when a required setting is missing."""
    values = _collect(block, EXPERIMENT_SETTINGS, errors)
    missing = [key for key in ("world", "source", "target") if key not in values]
    if missing:
        errors.append(
            ConfigurationError(
                f"experiment '{block.name}' needs {' and '.join(repr(m) for m in missing)}",
                block.name_position or block.position,
            )
        )
        return None
    if "compare" in values:
        values["compare"] = tuple(values["compare"])
    spec = ExperimentSpec(block.name, position=block.position, **values)
    try:
        check_episodes(spec.steps, spec.episode, block.name_position or block.position)
    except ConfigurationError as err:
        errors.append(err)
    return spec


def check_episodes(steps: int, episode: int, position: Position | None = None) -> None:
    """Raise when ``steps`` make more episodes of ``episode`` steps than the limit."""
    episodes = -(-steps // episode)
    bound = current_limits().max_episodes
    if episodes > bound:
        raise ConfigurationError(
            f"{steps} steps in episodes of {episode} make {episodes} episodes, above the limit "
            f"max_episodes = {bound}", position, "make the episodes longer, or " + how_to_raise("max_episodes"),
        )


# ---- team experiment (an experiment block with agent lines) -----------------------

def _team_arm(setting: Setting) -> TeamArmSpec:
    usage = "agent AGENT with LEARNER [x COUNT]"
    values = setting.values
    if len(values) not in (3, 5) or not (isinstance(values[1], Const) and values[1].value == "with"):
        raise ConfigurationError(f"'agent' is written {usage}", setting.position)
    agent, learner = _word(setting, 0, "an agent name"), _word(setting, 2, "a learner name")
    count = 1
    if len(values) == 5:
        if not (isinstance(values[3], Const) and values[3].value == "x"):
            raise ConfigurationError(f"'agent' is written {usage}", _pos(values[3]))
        count_value = values[4]
        if not (isinstance(count_value, Const) and isinstance(count_value.value, int)
                and not isinstance(count_value.value, bool)) or count_value.value <= 0:
            raise ConfigurationError(f"the count after 'x' must be a positive integer, not {count_value}",
                                     _pos(count_value))
        count = count_value.value
    return TeamArmSpec(agent, learner, count, setting.position)


def _share(setting: Setting) -> dict[str, Any]:
    usage = "share every STEPS"
    values = setting.values
    if len(values) != 2 or not (isinstance(values[0], Const) and values[0].value == "every"):
        raise ConfigurationError(f"'share' is written {usage}", setting.position)
    steps = _integer(setting, 1)
    if steps <= 0:
        raise ConfigurationError(f"'share every' needs a positive number of steps, not {steps}",
                                 _pos(values[1]))
    return {"share": steps}


TEAM_SETTINGS: dict[str, Callable[[Setting], dict[str, Any]]] = {
    "world": lambda s: {"world": _single_word(s, "a world name")},
    "agent": lambda s: {"agents": _team_arm(s)},
    "share": _share,
    "steps": lambda s: {"steps": _positive(s, "max_steps")},
    "runs": lambda s: {"runs": _positive(s, "max_runs")},
    "episode": lambda s: {"episode": _positive(s)},
    "seed": lambda s: {"seed": _non_negative(s)},
    "meaning": lambda s: {"meaning": _choice(s, ("on", "off"))},
}


def is_team_block(block: Block) -> bool:
    """An experiment block with ``agent`` lines is a team experiment."""
    return block.kind == "experiment" and any(s.key == "agent" for s in block.settings)


def team_from_block(block: Block, errors: list[SemioticsError]) -> TeamSpec | None:
    """Read a team experiment block; None when its world is missing."""
    values: dict[str, Any] = {}
    arms: list[TeamArmSpec] = []
    seen: dict[str, Setting] = {}
    for setting in block.settings:
        if setting.key not in TEAM_SETTINGS:
            hint = did_you_mean(setting.key, TEAM_SETTINGS) or "valid settings: " + ", ".join(TEAM_SETTINGS)
            errors.append(ConfigurationError(f"unknown setting '{setting.key}' in team experiment '{block.name}' "
                                             "(an experiment with agent lines)", setting.position, hint))
            continue
        if setting.key in seen and setting.key != "agent":
            errors.append(ConfigurationError(
                f"'{setting.key}' is set twice in experiment '{block.name}' (first at line {_line(seen[setting.key])})",
                setting.position))
            continue
        seen[setting.key] = setting
        try:
            parsed = TEAM_SETTINGS[setting.key](setting)
        except ConfigurationError as err:
            errors.append(err)
            continue
        if setting.key == "agent":
            arms.append(parsed["agents"])
        else:
            values.update(parsed)
    if "world" not in values:
        errors.append(ConfigurationError(f"experiment '{block.name}' needs 'world'",
                                         block.name_position or block.position))
        return None
    team = TeamSpec(block.name, agents=tuple(arms), position=block.position, **values)
    try:
        check_episodes(team.steps, team.episode, block.name_position or block.position)
    except ConfigurationError as err:
        errors.append(err)
    return team
