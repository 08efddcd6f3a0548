"""``semiotics experience``: a saved table as facts, or as rules (personal meaning)."""

from __future__ import annotations

import argparse
import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

from semiotics.cli.options import natural_int, output_option, unit_interval
from semiotics.cli.output import Command, out, table, write_output
from semiotics.errors import ConfigurationError, UsageError

if TYPE_CHECKING:
    from semiotics.learning.experience import Experience

__all__ = ["COMMANDS"]


_RULES_ONLY = ("max_rules", "min_support", "sign", "target", "plot")


def _args(p: argparse.ArgumentParser) -> None:
    p.add_argument("file", metavar="FILE", help="the .sign file (with the files it includes)")
    p.add_argument("form", choices=("facts", "rules", "confirm"),
                   help="facts: value/visits/greedy/state_reads facts of the visited entries; "
                        "rules: an ordered rule list predicting the greedy action; "
                        "confirm (with --transitions): each dynamics rule's precision on the recorded steps")
    p.add_argument("--agent", required=True, metavar="AGENT", help="the agent sign")
    p.add_argument("--table", metavar="T.npz", help="a saved table of AGENT")
    p.add_argument("--transitions", metavar="T.transitions.npz",
                   help="instead of a table, AGENT's recorded transitions (train(..., record_transitions=True)): "
                        "facts: transition/observed_reward facts; rules: induced dynamics rules")
    p.add_argument("--run", type=natural_int, metavar="K",
                   help="which run of a table with several (default 0); of transitions (default: every run)")
    p.add_argument("--world", metavar="NAME", help="the world of a problem-space agent (default: the file's first)")
    p.add_argument("--team", action="store_true",
                   help="with --transitions: the signs' dynamics among teammates (transitions of a team experiment)")
    output_option(p, "OUT.sign", "the .sign file written (default: standard output)")
    rules = p.add_argument_group("rules only")
    rules.add_argument("--max-rules", type=natural_int, metavar="N",
                       help="at most N rules before the default (default 20)")
    rules.add_argument("--min-support", type=natural_int, metavar="K",
                       help="the fewest visits a rule covers (default: 1%% of the visits)")
    rules.add_argument("--sign", metavar="NAME", help="the name of the agent sign written (default: AGENT_rules)")
    rules.add_argument("--target", metavar="AGENT",
                       help="also translate the rules into AGENT's sensors and count the dropped ones")
    rules.add_argument("--mapping", metavar="RELATION",
                       help="with --target: by_name (default), by_cell or a relation")
    rules.add_argument("--actions", choices=("by_name", "by_move"),
                       help="with --target: how actions correspond (default by_name)")
    rules.add_argument("--plot", metavar="OUT.png", help="draw fidelity against the number of rules")
    rules.add_argument("--min-precision", type=unit_interval, metavar="P",
                       help="with --transitions: the lowest precision of a rule (default 0.99); below it the "
                            "learned distribution is kept instead")


def _check_form(args: argparse.Namespace) -> None:
    """Options of the rules form are refused with ``facts``; ``--mapping/--actions`` need ``--target``."""
    if (args.table is None) == (args.transitions is None):
        raise UsageError("give either --table or --transitions", None,
                                 "--table T.npz for a learned table, --transitions T.transitions.npz for steps")
    if args.form == "confirm" and args.transitions is None:
        raise UsageError("confirm checks the signs' dynamics rules on recorded steps: give --transitions")
    if args.team and args.transitions is None:
        raise UsageError("--team applies with --transitions only")
    if args.transitions is not None:
        given = [f"--{name.replace('_', '-')}" for name in ("target", "mapping", "actions", "plot")
                 if getattr(args, name) is not None]
        if args.team and args.form == "facts":
            given.append("--team")
        if args.form in ("facts", "confirm"):
            given += [f"--{name.replace('_', '-')}" for name in ("max_rules", "min_support", "sign", "min_precision")
                      if getattr(args, name) is not None]
        if given:
            raise UsageError(f"{', '.join(given)} do not apply to transitions {args.form}")
    elif args.min_precision is not None:
        raise UsageError("--min-precision applies with --transitions only")
    if args.form in ("facts", "confirm"):
        given = [f"--{name.replace('_', '-')}" for name in (*_RULES_ONLY, "mapping", "actions")
                 if getattr(args, name) is not None]
        if given:
            raise UsageError(f"{', '.join(given)} apply to the rules form only", None,
                                     "write 'rules' instead of 'facts'")
    elif args.target is None and (args.mapping is not None or args.actions is not None):
        raise UsageError("--mapping and --actions apply with --target only")
    args.max_rules = 20 if args.max_rules is None else args.max_rules
    args.mapping = args.mapping or "by_name"
    args.actions = args.actions or "by_name"


def _load(args: argparse.Namespace) -> tuple[Any, Experience, str]:
    from semiotics.learning.experience import table_experience
    from semiotics.logic.inference import evaluate
    from semiotics.model import load

    _check_form(args)
    if args.plot and Path(args.plot).suffix.lower() != ".png":
        raise ConfigurationError(f"cannot draw '{args.plot}': --plot must end in .png")
    model = load(Path(args.file))
    interpretation = evaluate(model)
    world = model.world(args.world) if args.world else None
    exp, label = table_experience(interpretation, args.agent, args.table, args.run, world)
    return interpretation, exp, label


def include_lines(file: str, output: str | None) -> tuple[str, str | None]:
    """The include of the model a rules file needs, and the folder to name with ``--include-path``.

    The loader follows includes within the including file's folder tree, or
    under the ``--include-path`` folders. Written within the source's folder
    tree the include is relative and needs nothing; written elsewhere it names
    the source file alone, and the header states the include path it needs.

    Examples
    --------
    >>> print(*include_lines("examples/paper.sign", "examples/rules.sign"), end="")
    include "paper.sign"
     None
    >>> text, folder = include_lines("examples/paper.sign", "results/rules.sign")
    >>> print(text.replace(folder, "DIR"), end="")
    # paper.sign lies in DIR: load this file with --include-path DIR
    # (or SEMIOTICS_INCLUDE_PATH=DIR)
    include "paper.sign"
    """
    source = Path(file).resolve()
    base = Path(output).resolve().parent if output and output != "-" else Path.cwd()
    if source.parent == base or base in source.parents:
        return f'include "{_quoted(os.path.relpath(source, base))}"\n', None
    folder = str(source.parent)
    if any(ord(c) < 32 for c in folder):
        raise ConfigurationError(f"cannot name the folder of {file!r} in a comment: it holds control characters")
    return (f"# {source.name} lies in {folder}: load this file with --include-path {folder}\n"
            f"# (or SEMIOTICS_INCLUDE_PATH={folder})\n"
            f'include "{_quoted(source.name)}"\n'), folder


def _quoted(path: str) -> str:
    return path.replace("\\", "\\\\").replace('"', '\\"')


def _transitions(args: argparse.Namespace) -> int:
    from semiotics.learning.experience import render_facts
    from semiotics.learning.transition_files import load_transitions
    from semiotics.learning.transition_rules import (
        induce_transition_rules,
        render_distributions,
        render_transition_rules,
        transition_facts,
    )
    from semiotics.logic.inference import evaluate
    from semiotics.model import load
    from semiotics.network.meaning import agent_meaning
    from semiotics.positions import Position

    model = load(Path(args.file))
    interpretation = evaluate(model)
    meaning = agent_meaning(interpretation, args.agent, model.world(args.world) if args.world else None)
    recorded = load_transitions(args.transitions)
    where = Position(args.transitions, 0, 0)
    if (recorded.agent, recorded.sensors, recorded.alphabets, recorded.actions) != (
            args.agent, tuple(a.sensor for a in meaning.axes), tuple(a.alphabet for a in meaning.axes),
            meaning.actions.names):
        from semiotics.errors import DataError

        raise DataError(f"the transitions are of {recorded.agent} ({', '.join(recorded.sensors)}), which differs "
                        f"from {args.agent} ({', '.join(a.sensor for a in meaning.axes)}) in sensors, alphabets "
                        "or actions", where)
    label = args.transitions
    if args.run is not None:
        recorded = recorded.of_run(args.run)
        label = f"{label}, run {args.run}"
    if args.form == "facts":
        facts = transition_facts(recorded, tuple(a.labels for a in meaning.axes))
        header = (f"transitions of {recorded.agent} from {label}: {recorded.steps} steps, "
                  f"{sum(1 for f in facts if f.predicate == 'transition')} distinct transitions\n"
                  f"include this file next to {Path(args.file).name}")
        write_output(args.output, render_facts(facts, header))
        if args.output and args.output != "-":
            out(f"wrote {len(facts)} facts ({recorded.steps} steps) to {args.output}\n")
        return 0
    from semiotics.learning.transition_rules import reconcile
    from semiotics.network.dynamics import agent_dynamics

    if args.form == "confirm":
        dynamics = agent_dynamics(interpretation, args.agent, model.world(args.world) if args.world else None,
                                  team=args.team)
        write_output(args.output, _confirmation(dynamics, recorded, label))
        return 0
    learned = induce_transition_rules(recorded, max_rules=20 if args.max_rules is None else args.max_rules,
                                      min_support=args.min_support,
                                      min_precision=0.99 if args.min_precision is None else args.min_precision)
    dynamics = agent_dynamics(interpretation, args.agent, model.world(args.world) if args.world else None,
                              team=args.team)
    learned, agreements = reconcile(learned, recorded, dynamics)
    sign = args.sign or f"{recorded.agent}_transitions"
    n_rules = sum(len(x.rules) for x in learned.lists)
    dropped = sum(g.dropped for g in agreements)
    header = (f"transition rules of {recorded.agent} from {label}: {n_rules} rules over {recorded.steps} steps\n"
              f"({dropped} induced rules dropped: they contradict the signs' dynamics in some state);\n"
              "each rule's support (steps it covers) and precision (share of them it predicts right),\n"
              "then, where no rule applies, the learned distribution of the next reading (next_chance)")
    include, folder = include_lines(args.file, args.output)
    text = (include + "\n" + render_transition_rules(learned, sign, None, header) + "\n"
            + render_distributions(learned))
    rows = [(learned.actions[x.action], learned.sensors[x.sensor] if x.sensor >= 0 else "reward", str(len(x.rules)),
             f"{g.derived}/{g.extends}/{g.dropped}",
             f"{(x.steps - x.rest_steps) / x.steps:.4f}" if x.steps else "-",
             f"{g.confirmed}/{g.determined}")
            for x, g in zip(learned.lists, agreements, strict=True)]
    summary = table(rows, ("action", "predicts", "rules", "derived/extends/dropped", "covered", "signs confirmed"))
    summary += ("derived: the signs predict the same in every state of the rule; extends: it also predicts where "
                "the signs leave the reading unknown;\ncovered: share of the steps the rules cover; signs confirmed: "
                "steps where the signs' prediction came true / steps where they make one\n")
    write_output(args.output, text)
    if args.output and args.output != "-":
        out(summary)
    else:
        out("".join(f"# {line}\n" for line in summary.splitlines()))
        if folder is not None:
            out(f"{args.output} includes {Path(args.file).name}: load it with --include-path {folder}\n")
    return 0


def _confirmation(dynamics: Any, recorded: Any, label: str) -> str:
    """The table of ``confirm``: per dynamics rule, the recorded steps it predicted and how many agreed."""
    from semiotics.network.dynamics import rule_records

    records = rule_records(dynamics, recorded.state, recorded.action, recorded.next, recorded.reward,
                           recorded.count)
    rows = [(r.where, str(r.rule.head), "signs" if r.framework else "file", f"{r.steps}", f"{r.agreed}",
             f"{r.precision:.4f}" if r.steps else "-", f"{r.right}/{r.readings}", f"{r.missed_on_food}")
            for r in records]
    silent = sum(1 for r in records if not r.steps)
    text = (f"dynamics rules of {dynamics.agent} in {dynamics.world.name}"
            f"{' with teammates' if dynamics.team else ''} on the {recorded.steps} steps of {label}\n")
    text += table(rows, ("rule", "head", "from", "steps", "agreed", "precision", "readings right", "missed on food"))
    text += (f"steps: recorded steps in which the rule predicted something ({silent} rules never fired);\n"
             "agreed: steps in which all it predicted came true; readings right: its predicted readings\n"
             "(and rewards) that came true; missed on food: missed steps that paid a reward (the eaten food\n"
             "re-appears on a random empty cell, perhaps in view: with one agent the world draws nothing else);\n"
             "from: signs, the framework's rules (semiotics/logic/dynamics.sign); file, the agent's own\n")
    return text


def _experience(args: argparse.Namespace) -> int:
    from semiotics.learning.experience import experience_facts, induce_rules, render_facts, render_rules

    if args.transitions is not None or args.table is None:
        _check_form(args)
        return _transitions(args)
    interpretation, exp, label = _load(args)
    if args.form == "facts":
        facts = experience_facts(exp)
        states = int((exp.weights > 0).sum())
        header = (f"experience of {exp.agent} from {label}: {states} visited states, "
                  f"{sum(1 for f in facts if f.predicate == 'value')} visited entries\n"
                  f"include this file next to {Path(args.file).name}")
        write_output(args.output, render_facts(facts, header))
        if args.output and args.output != "-":
            out(f"wrote {len(facts)} facts ({states} visited states) to {args.output}\n")
        return 0
    rules = induce_rules(exp, args.max_rules, args.min_support)
    sign = args.sign or f"{exp.agent}_rules"
    header = (f"rules of {exp.agent} from {label}: {len(rules.rules)} rules and a default over {rules.visits} visits,\n"
              f"fidelity {rules.fidelity[-1]:.4f} (visit-weighted agreement with the greedy action)")
    include, folder = include_lines(args.file, args.output)
    text = include + "\n" + render_rules(rules, sign, exp.agent, header)
    rows = [(k, f"{r.support}", f"{r.accuracy:.4f}", f"{rules.fidelity[k]:.4f}")
            for k, r in enumerate(rules.rules, start=1)]
    summary = table([(0, "-", "-", f"{rules.fidelity[0]:.4f}"), *rows], ("rules", "support", "accuracy", "fidelity"))
    if args.target:
        from semiotics.learning.experience import translate_rules
        from semiotics.network.mapping import build_mapping

        mapping = build_mapping(interpretation, exp.agent, args.target, mapping=args.mapping,
                                unmatched="broadcast", actions=args.actions)
        kept, dropped = translate_rules(rules, mapping)
        summary += f"into {args.target}: {len(kept)} rules kept, {dropped} dropped (a sensor or action without a partner)\n"
    if args.plot:
        # The table's file name, not its path: a figure made from a temporary folder shows no temporary path.
        shown = f"{Path(args.table).name}, run {args.run or 0}"
        write_output(args.plot, _fidelity_png(rules.fidelity, f"{exp.agent}: fidelity of the rule list ({shown})"))
    if args.output and args.output != "-":
        write_output(args.output, text)
        out(summary)
        if folder is not None:
            out(f"{args.output} includes {Path(args.file).name}: load it with --include-path {folder}\n")
    else:
        out(text)
        if args.target:
            out("# " + summary.splitlines()[-1] + "\n")
    return 0


def _fidelity_png(fidelity: tuple[float, ...], title: str) -> bytes:
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator

    from semiotics.figures import figure_png

    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(range(len(fidelity)), fidelity, marker="o")
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))  # a count of rules takes whole numbers
    ax.set_xlabel("rules (before the default)")
    ax.set_ylabel("fidelity (visit-weighted)")
    ax.set_ylim(0, 1)
    ax.grid(alpha=0.3)
    ax.set_title(title, fontsize=9)
    return figure_png(fig)


COMMANDS = (
    Command("experience", "a saved table as facts (value, visits, greedy, state_reads) or as ordered meaning rules "
                          "predicting the greedy action, with their fidelity", _args, _experience),
)
