"""Commands over the inference engine: ``query`` and ``generates``."""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any

from semiotics.cli.options import natural_int
from semiotics.cli.output import Command, out, table, warning
from semiotics.errors import ConfigurationError, ErrorGroup, SemioticsError
from semiotics.grammar.syntax import Atom, Const, Text, Var, format_value
from semiotics.model.specs import Fact

__all__ = ["COMMANDS"]


def _show(value: Any) -> str:
    return format_value(value)


def _json_value(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return format_value(value)  # JSON has no infinity or NaN: a string, never invalid JSON
    if isinstance(value, (int, float)):
        return value
    return format_value(value) if isinstance(value, Text) else str(value)


def _instantiate(atom: Atom, answer: dict[str, Any]) -> Atom:
    args = tuple(Const(answer[a.name]) if isinstance(a, Var) and a.name in answer else a for a in atom.args)
    return Atom(atom.predicate, args, atom.position)


def _query_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("file", metavar="FILE", help="the .sign file (with the files it includes)")
    p.add_argument("atom", nargs="?", metavar="ATOM", help="e.g. 'corresponds(typeB, ?t, typeA, ?s)'; default: the file's queries")
    mode = p.add_mutually_exclusive_group()
    mode.add_argument("--explain", action="store_true", help="print a proof tree, with source positions, for each answer")
    mode.add_argument("--whynot", action="store_true", help="for a ground atom that does not hold: which literal of each rule fails")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.add_argument("--mapping", default="by_name", metavar="KIND",
                   help="answer 'corresponds' atoms with this correspondence: by_name (default), by_cell, "
                        "or the name of a 4-ary relation (as generates and mapping)")
    p.add_argument("--actions", choices=("by_name", "by_move"), default="by_name",
                   help="answer 'action_corresponds' atoms with this action correspondence")


def _with_relations(atom: Atom, args: argparse.Namespace, interpretation: Any) -> Atom:
    """``corresponds``/``action_corresponds`` atoms asked through the chosen relations."""
    if (atom.predicate, args.mapping, args.actions) in (("corresponds", "by_name", args.actions),
                                                        ("action_corresponds", args.mapping, "by_name")) \
            or atom.predicate not in ("corresponds", "action_corresponds"):
        return atom  # the default relations: no need to load the mapping stage
    from semiotics.network.mapping import ACTION_RELATIONS, check_relation

    if atom.predicate == "corresponds":
        return Atom(check_relation(interpretation, args.mapping), atom.args, atom.position)
    if atom.predicate == "action_corresponds":
        return Atom(check_relation(interpretation, args.actions, ACTION_RELATIONS, 2), atom.args, atom.position)
    return atom


def _error_entries(err: SemioticsError) -> list[dict[str, Any]]:
    found = err.errors if isinstance(err, ErrorGroup) else [err]
    return [e.as_dict() for e in found]


def _query(args: argparse.Namespace) -> int:
    if not args.json:
        return _answer(args)
    try:
        return _answer(args)
    except SemioticsError as err:
        # --json: the errors as data on standard output (code, message, place,
        # hint); the report for people still goes to standard error.
        out(json.dumps({"errors": _error_entries(err)}, indent=2) + "\n")
        raise


def _answer(args: argparse.Namespace) -> int:
    from semiotics.logic.inference import evaluate, parse_atom
    from semiotics.model import load

    model = load(Path(args.file))
    # Proofs are kept only when they are asked for: a large answer evaluates faster without.
    interpretation = evaluate(model, provenance=args.explain or args.whynot)
    for note in interpretation.warnings:
        sys.stderr.write(warning(note.message, note.position, note.hint))
    atoms = [parse_atom(args.atom)] if args.atom else [q.atom for q in model.queries]
    atoms = [_with_relations(atom, args, interpretation) for atom in atoms]
    if not atoms:
        raise ConfigurationError(f"{args.file} has no query statements; give an ATOM")
    results: list[str] = []  # each query's JSON text
    for atom in atoms:
        if args.whynot:
            report = interpretation.whynot(atom)
            if args.json:
                results.append(json.dumps({"query": str(atom), "holds": report.holds,
                                           "reasons": [{"rule": str(r.rule), "position": str(r.rule.position),
                                                        "literal": r.literal, "explanation": r.explanation}
                                                       for r in report.reasons]}, separators=(",", ":")))
            else:
                out(report.render() + "\n")
            continue
        if args.json and not args.explain:
            results.append(_json_answers(atom, *interpretation.rows(atom)))
            continue
        answers = interpretation.query(atom)
        if args.json:
            entry: dict[str, Any] = {"query": str(atom), "answers": [
                {k: _json_value(v) for k, v in a.items()} for a in answers]}
            entry["proofs"] = [interpretation.explain(_instantiate(atom, a)).render() for a in answers]
            results.append(json.dumps(entry, separators=(",", ":")))
            continue
        out(f"query {atom}.\n")
        if args.explain:
            for answer in answers:
                out(interpretation.explain(_instantiate(atom, answer)).render() + "\n")
            if not answers:
                out("  no answers\n")
            continue
        names = list(dict.fromkeys(atom.named_variables()))
        if not names:
            out("  yes\n" if answers else "  no\n")
        elif not answers:
            out("  no answers\n")
        else:
            out(table([[_show(a[n]) for n in names] for a in answers], [f"?{n}" for n in names]))
    if args.json:
        out("[" + ",\n".join(results) + "]\n")
    return 0


def _json_answers(atom: Atom, names: list[str], rows: list[tuple[Any, ...]]) -> str:
    """One query's answers as compact JSON, one answer a line, in derivation order.

    Each distinct value is encoded once: a large answer repeats few constants.
    """
    encoded: dict[Any, str] = {}

    def value(v: Any) -> str:
        text = encoded.get(v)
        if text is None:
            text = encoded[v] = json.dumps(_json_value(v), allow_nan=False)
        return text

    keys = [json.dumps(n) + ":" for n in names]
    if len(names) == 2:  # the common case, without the inner loop
        k0, k1 = keys
        lines = [f"{{{k0}{value(a)},{k1}{value(b)}}}" for a, b in rows]
    else:
        lines = ["{" + ",".join(k + value(v) for k, v in zip(keys, row, strict=True)) + "}" for row in rows]
    return f'{{"query":{json.dumps(str(atom))},"answers":[\n' + ",\n".join(lines) + "]}"


def _agent_pair(p: argparse.ArgumentParser) -> None:
    p.add_argument("file", metavar="FILE", help="the .sign file (with the files it includes)")
    p.add_argument("--source", required=True, metavar="AGENT", help="the source agent sign")
    p.add_argument("--target", required=True, metavar="AGENT", help="the target agent sign")


def _generates_args(p: argparse.ArgumentParser) -> None:
    _agent_pair(p)
    p.add_argument("--state", metavar="READINGS", help='a target state, e.g. "@,F,0,0,0" (labels or sign names)')
    p.add_argument("--count", action="store_true", help="print how many source states (for every target state without --state)")
    p.add_argument("--limit", type=natural_int, metavar="N", help="print at most N source states")
    _mapping_options(p)


def _mapping_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--mapping", default="by_name", metavar="KIND",
                   help="by_name (default), by_cell, or the name of a 4-ary correspondence relation")
    p.add_argument("--unmatched", choices=("error", "broadcast"), default="error",
                   help="a target sensor with no source partner: an error (default), or broadcast")
    p.add_argument("--actions", choices=("by_name", "by_move"), default="by_name")


def _mapping_of(args: argparse.Namespace) -> Any:
    from semiotics.logic.inference import evaluate
    from semiotics.model import load
    from semiotics.network.mapping import build_mapping

    return build_mapping(evaluate(load(Path(args.file))), args.source, args.target, mapping=args.mapping,
                                         unmatched=args.unmatched, actions=args.actions)


def _labels(axes: Any, state: tuple[str, ...]) -> tuple[str, ...]:
    """A state written with the paper's labels (``@``, ``F``, ``#``, ``0``)."""
    return tuple(a.labels[a.alphabet.index(v)] for a, v in zip(axes, state, strict=True))


def _generates(args: argparse.Namespace) -> int:
    mapping = _mapping_of(args)
    from semiotics.limits import check_table_entries

    # The listings walk every state: agents whose tables are beyond the limit are refused first.
    check_table_entries(args.source, (*mapping.source_shape, len(mapping.source_actions)))
    check_table_entries(args.target, (*mapping.target_shape, len(mapping.target_actions)))
    if args.state is None:
        if not args.count:
            raise ConfigurationError("give --state READINGS, or --count for every target state")
        rows = [(",".join(_labels(mapping.target_axes, s)), mapping.count(s)) for s in mapping.target_states()]
        out(table(rows, (f"{args.target} state", f"{args.source} states")))
        out(f"{len(rows)} target states; {sum(n for _, n in rows)} source states in all "
             f"(of {mapping.source_size})\n")
        return 0
    if args.count:
        out(f"{mapping.count(args.state)}\n")
        return 0
    shown = 0
    for state in mapping.generates(args.state):
        if args.limit is not None and shown >= args.limit:
            # Said on standard error: standard output stays one state per line (flushed first, so that
            # the two streams merged into one keep their order).
            sys.stdout.flush()
            sys.stderr.write(f"... {shown} of {mapping.count(args.state)} source states shown (--limit {args.limit})\n")
            break
        sys.stdout.write(",".join(_labels(mapping.source_axes, state)) + "\n")
        shown += 1
    return 0


def _map_args(p: argparse.ArgumentParser) -> None:
    _agent_pair(p)
    p.add_argument("--explain", action="store_true", help="print the proof of each correspondence")
    _mapping_options(p)


def _mapping(args: argparse.Namespace) -> int:
    from semiotics.logic.inference import evaluate
    from semiotics.model import load

    model = load(Path(args.file))
    interpretation = evaluate(model)
    from semiotics.network.mapping import build_mapping

    mapping = build_mapping(interpretation, args.source, args.target, mapping=args.mapping,
                            unmatched=args.unmatched, actions=args.actions)
    out(mapping.describe() + "\n")
    if args.explain:
        for k, axis in enumerate(mapping.target_axes):
            partner = mapping.target_to_source[k]
            if partner is None:
                continue
            source = mapping.source_axes[partner].sensor
            fact = f"{mapping.relation}({args.target}, {axis.sensor}, {args.source}, {source})"
            out("\n" + interpretation.explain(fact).render() + "\n")
            matrix = mapping.value_map(k)
            for i, reading in enumerate(axis.alphabet):
                for j in matrix[i].nonzero()[0]:
                    other = mapping.source_axes[partner].alphabet[j]
                    if other != reading:
                        out(interpretation.explain(f"reading_corresponds({reading}, {other})").render() + "\n")
    return 0


# ---- meaning ---------------------------------------------------------------------

def _meaning_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("file", metavar="FILE", help="the .sign file (with the files it includes)")
    p.add_argument("--agent", required=True, metavar="AGENT", help="the agent sign")
    p.add_argument("--state", metavar="STATE", help='one state, in paper labels or sign names, e.g. "@,F,0,0,0"')
    p.add_argument("--explain", action="store_true", help="with --state: the proof of each derived atom")
    p.add_argument("--world", metavar="NAME", help="the world of a problem-space agent (default: the file's first)")
    p.add_argument("--json", action="store_true", help="print JSON")


def _meaning(args: argparse.Namespace) -> int:
    from semiotics.logic.inference import evaluate
    from semiotics.model import load
    from semiotics.network.meaning import agent_meaning

    if args.explain and args.state is None:
        raise ConfigurationError("--explain needs --state (proofs are per state)")
    model = load(Path(args.file))
    world = model.world(args.world) if args.world else None
    meaning = agent_meaning(evaluate(model), args.agent, world)
    mask = meaning.mask.reshape(meaning.n_states, len(meaning.actions))
    if args.state is not None:
        index = meaning.state_index(args.state)
        atoms = meaning.atoms(index)
        permitted = [a for a, ok in zip(meaning.actions.names, mask[index], strict=True) if ok]
        if args.json:
            out(json.dumps({"agent": args.agent, "state": meaning.labels(index), "atoms": [str(a) for a in atoms],
                            "permitted": permitted}) + "\n")
            return 0
        out(f"{args.agent} in state {meaning.labels(index)}: permitted {', '.join(permitted)}\n")
        for atom in atoms:
            out(f"  {atom}\n")
            if args.explain:
                proof = meaning.explain(index, str(atom)).render()
                out("".join(f"    {line}\n" for line in proof.splitlines()))
        if not atoms:
            out("  (the meaning derives nothing in this state)\n")
        return 0
    counts = mask.sum(axis=1)
    import numpy as np

    fewest: list[int] = [int(i) for i in np.flatnonzero(counts == counts.min())[:5]] if meaning.n_states else []
    rows = [(str(Fact(p, key)), int(states.sum())) for p, rel in meaning.relations.items()
            for key, states in sorted(rel.items(), key=lambda kv: str(kv[0]))]
    if args.json:
        out(json.dumps({"agent": args.agent, "states": meaning.n_states, "atoms": dict(rows),
                        "fewest_permitted": int(counts.min()) if meaning.n_states else None,
                        "fewest_states": [meaning.labels(int(i)) for i in fewest]}) + "\n")
        return 0
    out(f"meaning of {args.agent}: {len(meaning.rules)} rules over {meaning.n_states} states\n")
    out(table(rows, ("atom", "states")) if rows else "the meaning derives nothing\n")
    if meaning.n_states:
        out(f"fewest permitted actions: {int(counts.min())} of {len(meaning.actions)}, in "
            + ", ".join(meaning.labels(int(i)) for i in fewest) + "\n")
    return 0

COMMANDS = (
    Command("query", "answer queries over the semantic network, with proofs (--explain) or failures (--whynot)", _query_args, _query),
    Command("generates", "list the source states a target state generates (s_b ⊆ s_a)", _generates_args, _generates),
    Command("mapping", "print the axis-by-axis mapping between two agents, and the proofs that derived it", _map_args, _mapping),
    Command("meaning", "evaluate an agent's meaning: the atoms it derives in one state (with proofs), or in how many states each holds", _meaning_args, _meaning),
)
