"""The command line (``semiotics COMMAND ...``): one table of commands, thin calls into the library."""

from semiotics.cli.main import COMMANDS, build_parser, main

__all__ = ["main", "build_parser", "COMMANDS"]
