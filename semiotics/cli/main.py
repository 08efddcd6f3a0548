"""The ``semiotics`` command line: one table of commands.

Every command is a thin call into the library. User errors print
``FILE:LINE:COL: error: ...`` with the source line and a caret, and exit 1;
bad usage exits 2; no Python traceback is shown for either.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from semiotics.cli import (
    compare_commands,
    dynamics_commands,
    experience_commands,
    learning_commands,
    logic_commands,
    model_commands,
    plan_commands,
    team_commands,
)
from semiotics.cli.options import load_options
from semiotics.cli.output import Command, check_destinations
from semiotics.errors import SemioticsError, UsageError
from semiotics.limits import Limits, use_limits
from semiotics.version import package_version

__all__ = ["main", "build_parser", "parse_arguments", "COMMANDS"]

#: Every command, in the order ``semiotics --help`` lists them.
COMMANDS: tuple[Command, ...] = (*model_commands.COMMANDS, *logic_commands.COMMANDS, *learning_commands.COMMANDS,
                                 *experience_commands.COMMANDS, *team_commands.COMMANDS,
                                 *dynamics_commands.COMMANDS, *plan_commands.COMMANDS, *compare_commands.COMMANDS)



class _Version(argparse.Action):
    """``--version``: the distribution's metadata is read only when asked for."""

    def __call__(self, parser: argparse.ArgumentParser, namespace: argparse.Namespace, values: object,
                 option_string: str | None = None) -> None:
        sys.stdout.write(f"semiotics {package_version()}\n")
        parser.exit()


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every command (``semiotics --help`` and the reference pages)."""
    parser = argparse.ArgumentParser(
        prog="semiotics",
        description="Sign-based world models: parse, query, infer, and run transfer and team experiments.",
        epilog="Options and positionals mix in any order after COMMAND; 'semiotics COMMAND --help' "
               "lists a command's options.",
    )
    parser.add_argument("--version", action=_Version, nargs=0, help="show the version and exit")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for cmd in COMMANDS:
        # argparse %-formats help texts: a literal % must be doubled.
        p = sub.add_parser(cmd.name, help=cmd.help.replace("%", "%%"), description=cmd.help.replace("%", "%%"))
        cmd.arguments(p)
        if cmd.reads_sign:
            load_options(p)
        p.set_defaults(handler=cmd.handler)
    return parser


def _command_parser(parser: argparse.ArgumentParser, name: str) -> argparse.ArgumentParser:
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    chosen = sub.choices[name]
    assert isinstance(chosen, argparse.ArgumentParser)
    return chosen


def parse_arguments(argv: Sequence[str] | None = None) -> argparse.Namespace:
    """The command line parsed: one grammar for every command.

    After the command's name, options and positionals mix in any order (the
    positionals keep their order); an error prints the command's own usage and
    exits 2.

    Examples
    --------
    >>> args = parse_arguments(["query", "examples/paper.sign", "--include-path", "lib", "bump(?s, ?a)"])
    >>> args.command, args.file, args.atom, args.include_path
    ('query', 'examples/paper.sign', 'bump(?s, ?a)', ['lib'])
    """
    words = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    name = next((w for w in words if not w.startswith("-")), None)
    if name is None or name not in {c.name for c in COMMANDS} or words.index(name) != 0:
        return parser.parse_args(words)  # --help, --version, a missing or unknown command
    args = _command_parser(parser, name).parse_intermixed_args(words[1:])
    args.command = name
    return args


def _limits(args: argparse.Namespace) -> Limits:
    limits = Limits.from_environment()
    include = tuple(getattr(args, "include_path", ()) or ())  # absent for plot and report
    return limits.with_values(max_facts=getattr(args, "max_facts", None),
                              max_seconds=getattr(args, "max_seconds", None),
                              include_path=(*limits.include_path, *include) if include else None)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit status (0, 1 bad input, 2 bad usage)."""
    args = parse_arguments(argv)
    try:
        with use_limits(_limits(args)):
            check_destinations(args)
            return int(args.handler(args))
    except UsageError as err:  # bad usage found after parsing: the command's usage line, exit 2
        command = _command_parser(build_parser(), args.command)
        sys.stderr.write(command.format_usage() + f"{command.prog}: error: {err.message}\n")
        return 2
    except SemioticsError as err:
        sys.stderr.write(err.render() + "\n")
        return 1
    except BrokenPipeError:
        return 0
    except OSError as err:  # a destination or source the library did not name: still one line
        where = f"{err.filename}: " if getattr(err, "filename", None) else ""
        sys.stderr.write(f"error: {where}{err.strerror or err}\n")
        return 1
    except MemoryError:
        sys.stderr.write("error: out of memory; lower the sizes, or the limits (see semiotics.limits)\n")
        return 1
    except KeyboardInterrupt:
        sys.stderr.write("interrupted\n")
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
