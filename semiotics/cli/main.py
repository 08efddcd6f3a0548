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
    experience_commands,
    learning_commands,
    logic_commands,
    model_commands,
    team_commands,
)
from semiotics.cli.output import Command
from semiotics.errors import SemioticsError
from semiotics.version import package_version

__all__ = ["main", "build_parser", "COMMANDS"]

#: Every command, in the order ``semiotics --help`` lists them.
COMMANDS: tuple[Command, ...] = (*model_commands.COMMANDS, *logic_commands.COMMANDS, *learning_commands.COMMANDS,
                                 *experience_commands.COMMANDS, *team_commands.COMMANDS)



class _Version(argparse.Action):
    """``--version``: the distribution's metadata is read only when asked for."""

    def __call__(self, parser: argparse.ArgumentParser, namespace: argparse.Namespace, values: object,
                 option_string: str | None = None) -> None:
        sys.stdout.write(f"semiotics {package_version()}\n")
        parser.exit()


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every command."""
    parser = argparse.ArgumentParser(
        prog="semiotics",
        description="Sign-based world models: parse, query, infer, and run transfer experiments.",
    )
    parser.add_argument("--version", action=_Version, nargs=0, help="show the version and exit")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for cmd in COMMANDS:
        # argparse %-formats help texts: a literal % must be doubled.
        p = sub.add_parser(cmd.name, help=cmd.help.replace("%", "%%"), description=cmd.help)
        cmd.arguments(p)
        p.set_defaults(handler=cmd.handler)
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
