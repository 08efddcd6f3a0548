"""Write a model back as ``.sign`` text (``semiotics format``).

The output parses to an equal model. Comments are not kept.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from semiotics.model.specs import ExperimentSpec, LearnerSpec, Sign, TeamSpec, WorldSpec

if TYPE_CHECKING:
    from semiotics.model import Model

__all__ = ["format_model", "format_sign"]


def format_sign(sign: Sign) -> str:
    """One sign block.

    Examples
    --------
    >>> print(format_sign(Sign("S2", "sensor", cell=(0, -1))))
    sign S2 { percept cell(0, -1) }
    """
    head = f"sign {sign.name}" + (f" : {sign.parent}" if sign.parent else "")
    parts: list[str] = []
    if sign.label is not None:
        parts.append(f"name {sign.label}")
    if sign.cell is not None:
        parts.append(f"percept cell({sign.cell[0]}, {sign.cell[1]})")
    elif sign.coordinates:
        parts.append("percept position")
    elif sign.sensors:
        parts.append("percept " + ", ".join(sign.sensors))
    if sign.move is not None:
        parts.append(f"action move({sign.move[0]}, {sign.move[1]})")
    if not sign.meaning:
        return f"{head} {{ {' '.join(parts)} }}" if parts else f"{head} {{ }}"
    lines = [f"{head} {{"] + [f"    {p}" for p in parts] + ["    meaning {"]
    lines += [f"        {rule}" for rule in sign.meaning]
    lines += ["    }", "}"]
    return "\n".join(lines)


def _world(world: WorldSpec) -> list[str]:
    return [
        f"size {world.width} x {world.height}",
        f"border {world.border}",
        f"food {world.food}",
        f"obstacles {world.obstacles}",
        f"food_sign {world.food_sign}",
        f"empty_sign {world.empty_sign}",
    ] + ([f"interior {world.interior}"] if world.interior is not None else [])


def _learner(learner: LearnerSpec) -> list[str]:
    return [
        f"policy {learner.policy}",
        f"epsilon {learner.epsilon!r}",
        f"alpha {learner.alpha!r}",
        f"gamma {learner.gamma!r}",
        f"temperature {learner.temperature!r}",
        f"init {learner.init}",
        f"update {learner.update}",
    ] + _plan_lines(learner)


def _plan_lines(learner: LearnerSpec) -> list[str]:
    if not learner.plans:
        return []
    plan = " ".join(f"{key} {n}" for key, n in (("lookahead", learner.lookahead), ("dyna", learner.dyna)) if n)
    model = f"from {learner.model_source}" if learner.model == "from" else learner.model
    return [f"plan {plan}" if plan else "plan dyna 0", f"model {model}"]


def _transfer_line(exp: ExperimentSpec) -> str:
    if exp.transfer != "rules":
        return f"transfer {exp.transfer}"
    line = f"transfer rules {exp.rules}"
    if exp.rule_margin != 1.0:
        line += f" margin {exp.rule_margin!r}"
    if exp.rule_support is not None:
        line += f" support {exp.rule_support}"
    return line


def _experiment(exp: ExperimentSpec) -> list[str]:
    lines = [f"world {exp.world}", f"source {exp.source}", f"target {exp.target}"]
    lines += [f"compare {arm}" for arm in exp.compare]
    sources = f"aggregate {exp.aggregate}" if exp.sources == "aggregate" else exp.sources
    lines += [
        _transfer_line(exp),
        f"steps {exp.steps}",
        f"runs {exp.runs}",
        f"episode {exp.episode}",
        f"seed {exp.seed}",
        f"sources {sources}",
        f"mapping {exp.mapping}",
        f"unmatched {exp.unmatched}",
        f"symmetry {exp.symmetry}",
        f"actions {exp.actions}",
        f"counting {exp.counting}",
        f"meaning {exp.meaning}",
        f"smooth {exp.smooth}",
    ]
    if exp.source_steps is not None:
        lines.append(f"source_steps {exp.source_steps}")
    return lines


def _team(team: TeamSpec) -> list[str]:
    lines = [f"world {team.world}"] + [f"agent {arm}" for arm in team.agents]
    if team.share:
        lines.append(f"share every {team.share}")
    meaning = [f"meaning {team.meaning}"] if team.meaning != "on" else []
    return lines + [f"steps {team.steps}", f"runs {team.runs}", f"episode {team.episode}", f"seed {team.seed}",
                    *meaning]


def _block(kind: str, name: str, settings: list[str]) -> str:
    return "\n".join([f"{kind} {name} {{"] + [f"    {s}" for s in settings] + ["}"])


def format_model(model: Model) -> str:
    """The whole model as text, every setting written out.

    Examples
    --------
    >>> from semiotics import load
    >>> model = load('p(a). q(?x) :- p(?x), not r(?x).')
    >>> print(format_model(model), end="")
    p(a).
    q(?x) :- p(?x), not r(?x).
    >>> load(format_model(model)) == model
    True
    """
    chunks: list[str] = []
    if model.signs:
        chunks.append("\n".join(format_sign(s) for s in model.signs))
    if model.clauses:
        chunks.append("\n".join(str(c) for c in model.clauses))
    if model.queries:
        chunks.append("\n".join(f"query {q.atom}." for q in model.queries))
    for world in model.worlds:
        chunks.append(_block("world", world.name, _world(world)))
    for learner in model.learners:
        chunks.append(_block("learner", learner.name, _learner(learner)))
    for exp in model.experiments:
        chunks.append(_block("experiment", exp.name, _experiment(exp)))
    for team in model.teams:
        chunks.append(_block("experiment", team.name, _team(team)))
    return "\n\n".join(chunks) + "\n"


