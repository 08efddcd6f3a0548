"""From text to a validated :class:`~semiotics.model.Model`.

Resolves includes, builds the signs and blocks, produces the facts each sign
stands for, and checks every reference, reporting all problems at once.
"""

from __future__ import annotations

import os
import stat
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Any

from semiotics.errors import (
    ConfigurationError,
    ErrorGroup,
    LogicError,
    SemioticsError,
    SignReferenceError,
)
from semiotics.files import decode_source
from semiotics.grammar.facts import FactRun
from semiotics.grammar.parser import parse
from semiotics.grammar.syntax import (
    Block,
    CellPercept,
    Clause,
    Const,
    Include,
    Position,
    PositionPercept,
    Query,
    SensorList,
    SignDecl,
    Statement,
    Var,
)
from semiotics.limits import current_limits, how_to_raise
from semiotics.model.given import Clauses, Facts
from semiotics.model.settings import (
    did_you_mean,
    experiment_from_block,
    is_team_block,
    learner_from_block,
    team_from_block,
    world_from_block,
)
from semiotics.model.specs import ExperimentSpec, Fact, LearnerSpec, Sign, TeamSpec, WorldSpec

__all__ = ["read_statements", "read_source", "build_model_parts", "sign_facts", "raise_collected", "check_blocks"]


def _where(pos: Position | None) -> str:
    return str(pos) if pos is not None else "an earlier statement"


def read_source(path: Path, shown: str, position: Position | None = None) -> str:
    """Read one ``.sign`` text defensively: a regular file, within the size limit, UTF-8.

    Devices, FIFOs and folders are refused before anything is read (``/dev/zero``
    would never end); at most the limit plus one byte is read, whatever the file
    claims its size is (files under ``/proc`` claim 0).

    Raises
    ------
    SignReferenceError
        For a missing file or one that is not a regular file.
    ConfigurationError
        For a file larger than the limit ``max_file_bytes``.
    SemioticsError
        For a file that cannot be read.
    SignSyntaxError
        For a file that is not UTF-8 text (at the first bad byte, by
        :func:`semiotics.files.decode_source`).
    """
    limit = current_limits().max_file_bytes
    try:
        info = path.stat()
    except FileNotFoundError:
        raise SignReferenceError(f"{shown}: no such file", position) from None
    except OSError as err:
        raise SemioticsError(f"{shown}: cannot read: {err.strerror or err}", position) from None
    if not stat.S_ISREG(info.st_mode):
        kind = "a folder" if stat.S_ISDIR(info.st_mode) else "not a regular file (a device, FIFO or socket)"
        raise SignReferenceError(f"{shown}: cannot read: {kind}", position, "give a .sign text file")
    try:
        with path.open("rb") as handle:
            data = handle.read(limit + 1)
    except OSError as err:
        raise SemioticsError(f"{shown}: cannot read: {err.strerror or err}", position) from None
    if len(data) > limit:
        raise ConfigurationError(
            f"{shown} is larger than the limit of {limit} bytes for a .sign file", position,
            how_to_raise("max_file_bytes"),
        )
    return decode_source(data, shown)


def _inside(path: Path, folder: Path) -> bool:
    return path == folder or folder in path.parents


#: The longest include name, and the longest part of it between slashes
#: (Linux's PATH_MAX and NAME_MAX: a longer name can name no file).
MAX_INCLUDE_NAME, MAX_INCLUDE_PART = 4095, 255


def check_include_name(statement: Include) -> None:
    """Refuse an include name no file can have, before the file system sees it.

    Raises
    ------
    SignReferenceError
        For a name that is empty, holds a control character (a NUL byte
        included), or is longer than a path or a file name can be.

    Examples
    --------
    >>> from semiotics.grammar.syntax import Include
    >>> check_include_name(Include("lib/common.sign"))
    >>> check_include_name(Include("a" + chr(0) + "b.sign"))
    Traceback (most recent call last):
    ...
    semiotics.errors.SignReferenceError: error: cannot include 'a\\x00b.sign': an include name may not hold the control character '\\x00'
    """
    name = statement.path
    shown = name if len(name) <= 60 else name[:40] + "..." + name[-10:]
    problem = None
    control = next((c for c in name if ord(c) < 32 or ord(c) == 127), None)
    if not name:
        problem = "the name is empty"
    elif control is not None:
        problem = f"an include name may not hold the control character {control!r}"
    elif len(name.encode("utf-8", "surrogatepass")) > MAX_INCLUDE_NAME:
        problem = f"the name is longer than {MAX_INCLUDE_NAME} bytes, the most a path may have"
    elif any(len(part.encode("utf-8", "surrogatepass")) > MAX_INCLUDE_PART for part in name.split("/")):
        problem = f"a part of the name is longer than {MAX_INCLUDE_PART} bytes, the most a file name may have"
    if problem is not None:
        raise SignReferenceError(f"cannot include {shown!r}: {problem}", statement.position,
                                 code="bad-include-name")


def _include_target(statement: Include, here: Path, folders: tuple[Path, ...]) -> Path:
    """Where an include points: a ``.sign`` file in the including file's folder
    tree, or under one of the ``--include-path`` folders (symbolic links resolved)."""
    check_include_name(statement)
    relative = Path(statement.path)
    try:
        return _resolve_include(statement, relative, here, folders)
    except (OSError, ValueError) as err:  # a name the file system refuses (too long a link target, ...)
        reason = getattr(err, "strerror", None) or str(err)
        raise SignReferenceError(f"cannot include '{statement.path}': {reason}", statement.position,
                                 code="bad-include-name") from None


def _resolve_include(statement: Include, relative: Path, here: Path, folders: tuple[Path, ...]) -> Path:
    candidates = [(here / relative).resolve()]
    if not relative.is_absolute():
        candidates += [(folder / relative).resolve() for folder in folders]

    def allowed(path: Path) -> bool:
        return _inside(path, here) or any(_inside(path, f) for f in folders)

    found = [c for c in candidates if allowed(c) and c.exists()]
    if not found and (any(c.exists() for c in candidates) or not any(allowed(c) for c in candidates)):
        where = f"{here} (the including file's folder)" + (" and the --include-path folders" if folders else "")
        raise SignReferenceError(
            f"cannot include '{statement.path}': it lies outside {where}",
            statement.position,
            "an include names a .sign file in the including file's folder or below; "
            "name other folders with --include-path DIR",
        )
    target = found[0] if found else candidates[0]
    if target.suffix != ".sign":
        raise SignReferenceError(
            f"cannot include '{statement.path}': only .sign files can be included", statement.position
        )
    if not found:
        raise SignReferenceError(
            f"cannot include '{statement.path}': no such file ({target})", statement.position
        )
    return target


def read_statements(
    text: str,
    file: str,
    base: Path | None = None,
    stack: tuple[Path, ...] = (),
    include_path: tuple[str | os.PathLike[str], ...] | None = None,
) -> tuple[list[Statement], list[str]]:
    """Parse ``text`` and splice in every included file, in order.

    Each file is read once: a file already included is not included again (a
    diamond of includes reads each file once). Includes are followed with an
    explicit stack, never by recursion, within the limits ``max_include_depth``
    and ``max_includes``. ``stack`` holds the file ``text`` came from, if any;
    ``include_path`` the folders outside the including file's folder that
    includes may name (default: those of the limits in force).

    Returns the statements and the files read (the first one included).

    Raises
    ------
    SignSyntaxError
        For the first syntax error of any file.
    SignReferenceError
        For a missing include file, one outside the allowed folders, not a
        ``.sign`` file, or an include cycle.
    ConfigurationError
        For an include chain or count beyond the limits.
    """
    limits = current_limits()
    folders = tuple(Path(f).resolve() for f in (limits.include_path if include_path is None else include_path))
    here = (base if base is not None else Path.cwd()).resolve()
    statements: list[Statement] = []
    files = [file]
    read_once: set[Path] = set()
    # One frame per file being read: its remaining statements, its folder, the chain of files to it.
    frames: list[tuple[Iterator[Statement], Path, tuple[Path, ...]]] = [
        (iter(parse(text, file, columnar=True).statements), here, stack)
    ]
    while frames:
        pending, folder, chain = frames[-1]
        statement = next(pending, None)
        if statement is None:
            frames.pop()
            if chain:
                read_once.add(chain[-1])
            continue
        if not isinstance(statement, Include):
            statements.append(statement)
            continue
        target = _include_target(statement, folder, folders)
        if target in chain:
            names = " -> ".join(p.name for p in (*chain, target))
            raise SignReferenceError(
                f"include cycle: {names}", statement.position, "remove one of these includes"
            )
        if target in read_once:
            continue
        if len(chain) >= limits.max_include_depth:
            raise ConfigurationError(
                f"includes nested more than {limits.max_include_depth} deep", statement.position,
                how_to_raise("max_include_depth"),
            )
        if len(files) >= limits.max_includes:
            raise ConfigurationError(
                f"more than {limits.max_includes} files included", statement.position,
                how_to_raise("max_includes"),
            )
        shown = os.path.relpath(target) if not os.path.isabs(statement.path) else str(target)
        included = read_source(target, shown, statement.position)
        files.append(shown)
        read_once.add(target)  # a later include of it (not a cycle) adds nothing
        frames.append((iter(parse(included, shown, columnar=True).statements), target.parent, (*chain, target)))
    return statements, files


def _sign_from_decl(decl: SignDecl, errors: list[SemioticsError]) -> Sign:
    label = decl.labels[0] if decl.labels else None
    if len(decl.labels) > 1:
        errors.append(
            ConfigurationError(
                f"sign '{decl.name}' has two names",
                decl.label_positions[1] if len(decl.label_positions) > 1 else decl.position,
            )
        )
    cells = [p for p in decl.percepts if isinstance(p, CellPercept)]
    lists = [p for p in decl.percepts if isinstance(p, SensorList)]
    coordinates = [p for p in decl.percepts if isinstance(p, PositionPercept)]
    meaning = tuple(clause for block in decl.meanings for clause in block)
    kind = "object"
    cell = None
    sensors: tuple[str, ...] = ()
    sensor_positions: tuple[Position | None, ...] = ()
    move = None
    if cells:
        kind = "sensor"
        cell = (cells[0].dx, cells[0].dy)
        reach = current_limits().max_offset
        if max(abs(cell[0]), abs(cell[1])) > reach:
            errors.append(
                ConfigurationError(
                    f"sensor '{decl.name}' looks {max(abs(cell[0]), abs(cell[1]))} cells away, "
                    f"beyond the limit max_offset = {reach}",
                    cells[0].position,
                    how_to_raise("max_offset"),
                )
            )
        if len(cells) > 1:
            errors.append(
                ConfigurationError(f"sensor '{decl.name}' has two cells", cells[1].position)
            )
        if lists or coordinates:
            other = (lists or coordinates)[0]
            errors.append(
                ConfigurationError(
                    f"sign '{decl.name}' mixes a cell percept with an agent's percept",
                    other.position,
                    "a sensor sees one cell; an agent lists sensors or 'position'",
                )
            )
    elif lists or coordinates:
        kind = "agent"
        if lists and coordinates:
            errors.append(
                ConfigurationError(
                    f"agent '{decl.name}' mixes sensors and 'position' in its percept",
                    (coordinates[0] if lists[0] is decl.percepts[0] else lists[0]).position,
                    "a problem-space agent has 'percept position' alone",
                )
            )
        if len(lists) > 1:
            errors.append(
                ConfigurationError(
                    f"agent '{decl.name}' has two percept lists; write one, in state-tuple order",
                    lists[1].position,
                )
            )
        if lists:
            sensors = lists[0].names
            sensor_positions = lists[0].positions
            # One error per agent, at the first repeat (thousands of repeats: one report, in linear time).
            seen: set[str] = set()
            repeats = []
            for i, name in enumerate(sensors):
                if name in seen:
                    repeats.append(i)
                seen.add(name)
            if repeats:
                i = repeats[0]
                where = lists[0].positions[i] if i < len(lists[0].positions) else lists[0].position
                more = f" ({len(repeats) - 1} more repeats follow)" if len(repeats) > 1 else ""
                errors.append(
                    ConfigurationError(
                        f"sensor '{sensors[i]}' appears twice in the percept of '{decl.name}'{more}",
                        where,
                        "each sensor is one axis of the agent's state: list it once",
                    )
                )
    if decl.actions:
        if kind != "object" or len(decl.actions) > 1:
            errors.append(
                ConfigurationError(
                    f"sign '{decl.name}': an action sign has one action and no percept",
                    decl.actions[-1].position,
                )
            )
        action = decl.actions[0]
        if action.kind != "move":
            errors.append(
                ConfigurationError(
                    f"unknown action kind '{action.kind}'",
                    action.position,
                    did_you_mean(action.kind, ["move"]) or "the action kind is 'move'",
                )
            )
        kind = "action"
        move = (action.dx, action.dy)
        if max(abs(action.dx), abs(action.dy)) > current_limits().max_offset:
            errors.append(
                ConfigurationError(
                    f"action '{decl.name}' moves beyond the limit max_offset = {current_limits().max_offset}",
                    action.position,
                    how_to_raise("max_offset"),
                )
            )
    return Sign(
        decl.name,
        kind,
        label,
        decl.parent,
        cell,
        sensors,
        bool(coordinates) and not lists,
        meaning,
        move,
        decl.position,
        sensor_positions,
    )


def sign_facts(signs: Iterable[Sign]) -> list[Fact]:
    """The facts each sign stands for (documented in the README).

    Examples
    --------
    >>> from semiotics.model.specs import Sign
    >>> [str(f) for f in sign_facts([Sign("S1", "sensor", cell=(0, 0))])]
    ['sign(S1)', 'sensor(S1)', 'cell(S1, 0, 0)']
    """
    facts: list[Fact] = []
    for sign in signs:
        pos = sign.position
        facts.append(Fact("sign", (sign.name,), pos))
        if sign.label is not None:
            facts.append(Fact("name", (sign.name, sign.label), pos))
        if sign.kind == "object":
            facts.append(Fact("object_sign", (sign.name,), pos))
        elif sign.kind == "sensor" and sign.cell is not None:
            facts.append(Fact("sensor", (sign.name,), pos))
            facts.append(Fact("cell", (sign.name, sign.cell[0], sign.cell[1]), pos))
        elif sign.kind == "agent":
            facts.append(Fact("agent_sign", (sign.name,), pos))
            if sign.coordinates:
                facts.append(Fact("coordinates", (sign.name,), pos))
            for i, sensor in enumerate(sign.sensors):
                where = sign.sensor_position(sensor)
                facts.append(Fact("percept", (sign.name, sensor), where))
                facts.append(Fact("slot", (sign.name, sensor, i), where))
        elif sign.kind == "action" and sign.move is not None:
            facts.append(Fact("action_sign", (sign.name,), pos))
            facts.append(Fact("move", (sign.name, sign.move[0], sign.move[1]), pos))
        if sign.parent is not None:
            facts.append(Fact("is_a", (sign.name, sign.parent), pos))
    return facts


def _check_signs(signs: dict[str, Sign], errors: list[SemioticsError]) -> None:
    for sign in signs.values():
        if sign.kind != "agent":
            continue
        for name in sign.sensors:
            other = signs.get(name)
            if other is None:
                errors.append(
                    SignReferenceError(
                        f"unknown sign '{name}' in the percept of '{sign.name}'",
                        sign.sensor_position(name),
                        did_you_mean(name, [s.name for s in signs.values() if s.kind == "sensor"]),
                    )
                )
            elif other.kind != "sensor":
                errors.append(
                    SignReferenceError(
                        f"'{name}' in the percept of '{sign.name}' is not a sensor (it is an {other.kind} sign)",
                        sign.sensor_position(name),
                        "a sensor is a sign with 'percept cell(DX, DY)'",
                    )
                )


def _check_world(world: WorldSpec, signs: dict[str, Sign], errors: list[SemioticsError]) -> None:
    objects = [s.name for s in signs.values() if s.kind == "object"]
    roles = [("food_sign", world.food_sign, world.food > 0), ("empty_sign", world.empty_sign, True),
             ("interior", world.interior, world.interior is not None)]
    for setting, name, needed in roles:
        if not needed or name is None:
            continue
        sign = signs.get(name)
        if sign is None or sign.kind != "object":
            errors.append(
                SignReferenceError(
                    f"world '{world.name}': '{setting}' names '{name}', which is not an object sign",
                    world.position,
                    did_you_mean(name, objects) or f"declare it: sign {name} {{ name \"...\" }}",
                )
            )
    border = signs.get(world.border)
    if border is None:
        errors.append(
            SignReferenceError(
                f"world '{world.name}': the border sign '{world.border}' is not declared",
                world.position,
                did_you_mean(world.border, objects)
                or f"declare it (sign {world.border} {{ name \"#\" }}) or set 'border' to an object sign",
            )
        )
    elif border.kind != "object":
        errors.append(
            SignReferenceError(
                f"world '{world.name}': the border '{world.border}' is not an object sign (it is an {border.kind} sign)",
                world.position,
            )
        )
    cells = world.width * world.height
    if world.obstacles >= cells:
        errors.append(
            ConfigurationError(
                f"world '{world.name}' has {cells} cells, too few for {world.obstacles} obstacles and the agent",
                world.position,
            )
        )
    elif world.food > cells - world.obstacles - 1:
        errors.append(
            ConfigurationError(
                f"world '{world.name}' is too small for its food: {world.food} items, "
                f"but only {cells - world.obstacles - 1} cells are free besides the agent's",
                world.position,
                "make the world larger or the food fewer",
            )
        )


def _check_team(spec: TeamSpec, signs: dict[str, Sign], worlds: dict[str, WorldSpec],
                learners: dict[str, LearnerSpec], errors: list[SemioticsError]) -> None:
    """A team experiment's names, each error at the line that wrote it."""
    if spec.world not in worlds:
        errors.append(SignReferenceError(f"experiment '{spec.name}' names unknown world '{spec.world}'",
                                         spec.position, did_you_mean(spec.world, worlds)))
    agents = [s.name for s in signs.values() if s.kind == "agent"]
    for arm in spec.agents:
        sign = signs.get(arm.agent)
        if sign is None or sign.kind != "agent":
            errors.append(SignReferenceError(
                f"experiment '{spec.name}' names unknown agent '{arm.agent}'" if sign is None
                else f"experiment '{spec.name}': '{arm.agent}' is not an agent (it is an {sign.kind} sign)",
                arm.position, did_you_mean(arm.agent, agents)))
        if arm.learner not in learners:
            errors.append(SignReferenceError(f"experiment '{spec.name}' names unknown learner '{arm.learner}'",
                                             arm.position, did_you_mean(arm.learner, learners)))
    world = worlds.get(spec.world)
    members = sum(arm.count for arm in spec.agents)
    if world is not None and members + world.food > world.width * world.height - world.obstacles:
        errors.append(ConfigurationError(
            f"experiment '{spec.name}': {members} agents and {world.food} food items do not fit in world "
            f"'{world.name}' ({world.width * world.height - world.obstacles} free cells)",
            spec.agents[-1].position if spec.agents else spec.position))


def _check_experiment(
    spec: ExperimentSpec,
    signs: dict[str, Sign],
    worlds: dict[str, WorldSpec],
    learners: dict[str, LearnerSpec],
    errors: list[SemioticsError],
) -> None:
    if spec.world not in worlds:
        errors.append(
            SignReferenceError(
                f"experiment '{spec.name}' names unknown world '{spec.world}'",
                spec.position,
                did_you_mean(spec.world, worlds),
            )
        )
    agents = [s.name for s in signs.values() if s.kind == "agent"]
    for arm in (spec.source, spec.target, *spec.compare):
        sign = signs.get(arm.agent)
        if sign is None or sign.kind != "agent":
            errors.append(
                SignReferenceError(
                    f"experiment '{spec.name}' names unknown agent '{arm.agent}'"
                    if sign is None
                    else f"experiment '{spec.name}': '{arm.agent}' is not an agent (it is an {sign.kind} sign)",
                    arm.position,
                    did_you_mean(arm.agent, agents),
                )
            )
        if arm.learner not in learners:
            errors.append(
                SignReferenceError(
                    f"experiment '{spec.name}' names unknown learner '{arm.learner}'",
                    arm.position,
                    did_you_mean(arm.learner, learners),
                )
            )


#: What sign_facts emits for each sign: the signs' structure, which only sign
#: declarations give (the observer, the tables and the logic read one truth).
STRUCTURAL_PREDICATES = frozenset({
    "sign", "name", "object_sign", "sensor", "cell", "agent_sign", "coordinates", "percept", "slot",
    "action_sign", "move",
})


def _structural(predicate: str, what: str, position: Position | None) -> LogicError:
    return LogicError(
        f"'{predicate}' describes the signs' structure and comes only from sign declarations: "
        f"a {what} cannot add to it",
        position,
        f"declare the sign instead (e.g. sign typeB {{ percept S1, S2 }} for percept facts); "
        f"or give your relation another name than {predicate}",
        code="structural-predicate",
    )


def _check_run(run: FactRun, errors: list[SemioticsError]) -> None:
    """The checks of :func:`_check_clause` for a run's facts (ground), in the order written."""
    found = [(where.line, where.column, predicate, where) for predicate in run.columns
             if predicate in STRUCTURAL_PREDICATES for where in run.positions(predicate)]
    errors.extend(_structural(predicate, "fact", where) for _, _, predicate, where in sorted(found))


def _check_clause(clause: Clause, errors: list[SemioticsError]) -> None:
    predicate = clause.head.predicate
    if predicate in STRUCTURAL_PREDICATES:
        what = "fact" if clause.is_fact else "rule"
        errors.append(_structural(predicate, what, clause.head.position or clause.position))
        return
    if not clause.body:
        if any(type(a) is Var for a in clause.head.args):
            errors.append(
                LogicError(
                    f"a fact cannot have variables: '{next(a for a in clause.head.args if isinstance(a, Var))}' in {clause.head}",
                    clause.head.position,
                    "write a constant, or give the clause a body that binds it",
                    code="fact-with-variables",
                )
            )


def _check_model_source(learner: LearnerSpec, signs: dict[str, Sign], errors: list[SemioticsError]) -> None:
    """``model from AGENT`` names an agent sign of the file."""
    if learner.model != "from" or learner.model_source is None:
        return
    sign = signs.get(learner.model_source)
    if sign is None or sign.kind != "agent":
        errors.append(SignReferenceError(
            f"learner '{learner.name}' plans with the model of unknown agent '{learner.model_source}'" if sign is None
            else f"learner '{learner.name}': '{learner.model_source}' is not an agent (it is an {sign.kind} sign)",
            learner.position,
            did_you_mean(learner.model_source, {s.name for s in signs.values() if s.kind == "agent"}),
        ))


def raise_collected(errors: list[SemioticsError]) -> None:
    """Raise the one error, or an :class:`ErrorGroup` of several."""
    if len(errors) == 1:
        raise errors[0]
    if errors:
        raise ErrorGroup(errors)


def check_blocks(model: Any, *, worlds: Iterable[str] = (), experiments: Iterable[str] = ()) -> list[SemioticsError]:
    """The reference checks of loading, for some world and experiment blocks of
    a model (after their settings changed): the problems found, none raised."""
    errors: list[SemioticsError] = []
    signs = {s.name: s for s in model.signs}
    for name in worlds:
        _check_world(model.world(name), signs, errors)
    for name in experiments:
        _check_experiment(model.experiment(name), signs, {w.name: w for w in model.worlds},
                          {s.name: s for s in model.learners}, errors)
    return errors


def build_model_parts(statements: list[Statement]) -> dict[str, object]:
    """Build and validate everything a model holds; raise every problem found."""
    errors: list[SemioticsError] = []
    signs: dict[str, Sign] = {}
    clauses: list[Clause | FactRun] = []
    queries: list[Query] = []
    worlds: dict[str, WorldSpec] = {}
    learners: dict[str, LearnerSpec] = {}
    experiments: dict[str, ExperimentSpec] = {}
    teams: dict[str, TeamSpec] = {}
    first_block: dict[tuple[str, str], Position | None] = {}
    for statement in statements:
        if isinstance(statement, SignDecl):
            if statement.name in signs:
                errors.append(
                    SignReferenceError(
                        f"sign '{statement.name}' is defined twice (first at {_where(signs[statement.name].position)})",
                        statement.position,
                    )
                )
                continue
            signs[statement.name] = _sign_from_decl(statement, errors)
        elif isinstance(statement, Clause):
            _check_clause(statement, errors)
            clauses.append(statement)
        elif isinstance(statement, FactRun):
            _check_run(statement, errors)
            clauses.append(statement)
        elif isinstance(statement, Query):
            queries.append(statement)
        elif isinstance(statement, Block):
            key = (statement.kind, statement.name)
            if key in first_block:
                errors.append(
                    SignReferenceError(
                        f"{statement.kind} '{statement.name}' is defined twice (first at {_where(first_block[key])})",
                        statement.name_position or statement.position,
                    )
                )
                continue
            first_block[key] = statement.position
            if statement.kind == "world":
                worlds[statement.name] = world_from_block(statement, errors)
            elif statement.kind == "learner":
                learners[statement.name] = learner_from_block(statement, errors)
            elif is_team_block(statement):
                team = team_from_block(statement, errors)
                if team is not None:
                    teams[statement.name] = team
            else:
                spec = experiment_from_block(statement, errors)
                if spec is not None:
                    experiments[statement.name] = spec
    _check_signs(signs, errors)
    for world in worlds.values():
        _check_world(world, signs, errors)
    for experiment in experiments.values():
        _check_experiment(experiment, signs, worlds, learners, errors)
    for team in teams.values():
        _check_team(team, signs, worlds, learners, errors)
    for learner in learners.values():
        _check_model_source(learner, signs, errors)
    raise_collected(errors)
    facts: list[tuple[Fact, ...] | FactRun] = [tuple(sign_facts(signs.values()))]
    for clause in clauses:
        if isinstance(clause, FactRun):
            facts.append(clause)
        elif clause.is_fact:
            args = tuple(arg.value for arg in clause.head.args if isinstance(arg, Const))
            facts.append((Fact(clause.head.predicate, args, clause.head.position),))
    return {
        "signs": tuple(signs.values()),
        "clauses": Clauses(clauses),
        "queries": tuple(queries),
        "worlds": tuple(worlds.values()),
        "learners": tuple(learners.values()),
        "experiments": tuple(experiments.values()),
        "teams": tuple(teams.values()),
        "facts": Facts(facts),
    }
