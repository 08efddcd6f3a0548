"""The ``semiotics`` command line.

Every command is a thin call into the library. User errors print
``FILE:LINE:COL: error: ...`` with the source line and a caret, and exit 1;
bad usage exits 2; no Python traceback is shown for either.
"""

from __future__ import annotations

import argparse
import io
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from grammar.errors import ConfigurationError, SemioticsError

__all__ = ["main", "build_parser", "COMMANDS"]

Handler = Callable[[argparse.Namespace], int]
#: name -> (help, add_arguments, handler); later modules register more.
COMMANDS: dict[str, tuple[str, Callable[[argparse.ArgumentParser], None], Handler]] = {}


def command(name: str, help_text: str, arguments: Callable[[argparse.ArgumentParser], None]) -> Callable[[Handler], Handler]:
    def register(handler: Handler) -> Handler:
        COMMANDS[name] = (help_text, arguments, handler)
        return handler
    return register


def _out(text: str) -> None:
    sys.stdout.write(text)


def _write_output(path: str | None, data: bytes | str) -> None:
    from semiotics.files import atomic_write_bytes

    if path is None or path == "-":
        if isinstance(data, bytes):
            sys.stdout.buffer.write(data)
        else:
            _out(data)
        return
    try:
        atomic_write_bytes(path, data.encode("utf-8") if isinstance(data, str) else data)
    except OSError as err:
        raise ConfigurationError(f"cannot write '{path}': {err.strerror or err}") from None


def table(rows: Sequence[Sequence[object]], header: Sequence[str]) -> str:
    """A plain text table with aligned columns.

    Examples
    --------
    >>> print(table([("a", 1)], ("name", "n")), end="")
    name  n
    ----  -
    a     1
    """
    cells = [[str(c) for c in header]] + [[str(c) for c in row] for row in rows]
    widths = [max(len(row[i]) for row in cells) for i in range(len(header))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(row, widths, strict=False)).rstrip() for row in cells]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines) + "\n"


# ---- check ---------------------------------------------------------------------

def _check_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("files", nargs="+", metavar="FILE", help=".sign files to parse and validate")


@command("check", "parse and validate .sign files (rules included); print a summary of each", _check_args)
def _check(args: argparse.Namespace) -> int:
    from semiotics.inference import evaluate, undefined_predicates
    from semiotics.model import load

    status = 0
    for file in args.files:
        try:
            model = load(Path(file))
            evaluate(model, provenance=False)  # safety, stratification, arities
        except SemioticsError as err:
            sys.stderr.write(err.render() + "\n")
            status = 1
            continue
        for name, position, near in undefined_predicates(model):
            hint = f"did you mean '{near}'?" if near else None
            sys.stderr.write(_warning(f"predicate '{name}' is used in a rule but nothing defines it", position, hint))
        counts = ", ".join(f"{n} {k}" for k, n in model.summary().items())
        _out(f"{file}: ok: {counts}\n")
    return status


def _warning(message: str, position: Any, hint: str | None) -> str:
    report = SemioticsError(message, position, hint).render().replace(": error: ", ": warning: ", 1)
    return report + "\n"


# ---- graph ---------------------------------------------------------------------

_GRAPH_FORMATS = ("graphml", "gexf", "json", "dot", "png")


def _graph_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("file", metavar="FILE")
    p.add_argument("--format", choices=_GRAPH_FORMATS, help="default: from -o's extension, else graphml")
    p.add_argument("-o", "--output", metavar="OUT", help="output file (default: standard output)")
    p.add_argument("--derived", action="store_true", help="include the facts the rules derive (dashed)")


def _serialise(graph: Any, fmt: str, title: str) -> bytes | str:
    import networkx as nx

    from semiotics.network import to_dot, to_json

    if fmt == "png":
        from semiotics.draw import network_png

        return network_png(graph, title)
    if fmt == "dot":
        return to_dot(graph)
    if fmt == "json":
        return to_json(graph)
    buffer = io.BytesIO()
    if fmt == "gexf":
        nx.write_gexf(graph, buffer)
    else:
        nx.write_graphml(graph, buffer)
    return buffer.getvalue()


@command("graph", "export the semantic network (graphml, gexf, json, dot or a png picture)", _graph_args)
def _graph(args: argparse.Namespace) -> int:
    from semiotics.model import load

    fmt = args.format
    if fmt is None:
        suffix = Path(args.output).suffix.lstrip(".").lower() if args.output else ""
        fmt = suffix if suffix in _GRAPH_FORMATS else "graphml"
    if fmt == "png" and (args.output is None or args.output == "-") and sys.stdout.isatty():
        raise ConfigurationError("a png goes to a file: add -o OUT.png")
    model = load(Path(args.file))
    graph = model.network
    if args.derived:
        from semiotics.network import add_derived

        graph = add_derived(graph, _derived_facts(model))
    _write_output(args.output, _serialise(graph, fmt, f"semantic network of {args.file}"))
    return 0


def _derived_facts(model: Any) -> list[Any]:
    from semiotics.inference import evaluate

    return list(evaluate(model).derived_facts())


# ---- signs ---------------------------------------------------------------------

def _signs_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("file", metavar="FILE")


@command("signs", "list the signs: kind, paper name and percept", _signs_args)
def _signs(args: argparse.Namespace) -> int:
    from semiotics.model import load

    model = load(Path(args.file))
    rows = []
    for sign in model.signs:
        if sign.cell is not None:
            percept = f"cell({sign.cell[0]}, {sign.cell[1]})"
        elif sign.coordinates:
            percept = "position"
        elif sign.move is not None:
            percept = f"move({sign.move[0]}, {sign.move[1]})"
        else:
            percept = ", ".join(sign.sensors)
        rows.append((sign.name, sign.kind, sign.label or "", percept, sign.parent or ""))
    _out(table(rows, ("sign", "kind", "name", "percept", "is_a")))
    return 0


# ---- format --------------------------------------------------------------------

def _format_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("file", metavar="FILE")
    p.add_argument("-o", "--output", metavar="OUT", help="output file (default: standard output)")


@command("format", "pretty-print a .sign file (every setting written out; comments are not kept)", _format_args)
def _format(args: argparse.Namespace) -> int:
    from semiotics.formatting import format_model
    from semiotics.model import load

    _write_output(args.output, format_model(load(Path(args.file))))
    return 0


# ---- entry point -----------------------------------------------------------------

def _load_plugins() -> None:
    """Import the modules that register the commands of the other layers."""
    import importlib

    for module in ("semiotics.cli_logic", "learning.cli"):
        try:
            importlib.import_module(module)
        except ModuleNotFoundError as err:
            if err.name != module:
                raise


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every registered command."""
    from semiotics import __version__

    _load_plugins()
    parser = argparse.ArgumentParser(
        prog="semiotics",
        description="Sign-based world models: parse, query, infer, and run transfer experiments.",
    )
    parser.add_argument("--version", action="version", version=f"semiotics {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name, (help_text, arguments, handler) in COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        arguments(p)
        p.set_defaults(handler=handler)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit status (0, 1 bad input, 2 bad usage)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.handler(args))
    except SemioticsError as err:
        sys.stderr.write(err.render() + "\n")
        return 1
    except KeyboardInterrupt:
        sys.stderr.write("interrupted\n")
        return 130
    except BrokenPipeError:
        return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
