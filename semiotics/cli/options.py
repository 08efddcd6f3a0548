"""What the commands' arguments share: ranged types, option groups, the load options.

One place declares each option that several commands take, so it is spelled,
typed and explained the same way everywhere. A range error is bad usage: the
command's own usage line and exit status 2, before any work starts.

Examples
--------
>>> import argparse
>>> p = argparse.ArgumentParser(prog="semiotics demo")
>>> load_options(p)
>>> experiment_options(p)
>>> args = p.parse_intermixed_args(["-e", "fig4", "--include-path", "lib", "-o", "out"])
>>> args.experiment, args.include_path, args.out, args.max_facts
(['fig4'], ['lib'], 'out', None)
>>> positive_int("3"), natural_int("0")
(3, 0)
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable

__all__ = [
    "positive_int",
    "natural_int",
    "int_range",
    "positive_float",
    "unit_interval",
    "NUMBER_TYPES",
    "path_text",
    "load_options",
    "experiment_options",
    "budget_options",
    "overrides_option",
    "quiet_option",
    "seed_option",
    "output_option",
    "plan_task_options",
    "save_transitions_option",
]


#: The largest integer a flag may give (a seed, a count): 64 bits, as literals.
_INT_MAX = 2**63 - 1


def _integer(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if abs(value) > _INT_MAX:
        raise argparse.ArgumentTypeError(f"{text} does not fit in 64 bits")
    return value


def positive_int(text: str) -> int:
    """An argparse type: an integer >= 1 (and within 64 bits).

    Examples
    --------
    >>> positive_int("0")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: must be positive, not 0
    """
    value = _integer(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be positive, not {value}")
    return value


def natural_int(text: str) -> int:
    """An argparse type: an integer >= 0 (and within 64 bits).

    Examples
    --------
    >>> natural_int("-1")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: must be >= 0, not -1
    """
    value = _integer(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, not {value}")
    return value


def int_range(low: int, high: int) -> Callable[[str], int]:
    """An argparse type: an integer from ``low`` to ``high``.

    Examples
    --------
    >>> int_range(2, 100)("1")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: must be from 2 to 100, not 1
    """
    def ranged(text: str) -> int:
        value = _integer(text)
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"must be from {low} to {high}, not {value}")
        return value
    ranged.__name__ = f"int_range({low}, {high})"  # argparse names the type in its message
    return ranged


def _real(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be a finite number, not {text}")
    return value


def positive_float(text: str) -> float:
    """An argparse type: a finite number > 0.

    Examples
    --------
    >>> positive_float("0.5")
    0.5
    >>> positive_float("nan")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: must be a finite number, not nan
    """
    value = _real(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be positive, not {text}")
    return value


def unit_interval(text: str) -> float:
    """An argparse type: a number in (0, 1] (a proportion that cannot be zero).

    Examples
    --------
    >>> unit_interval("1e999")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: must be a finite number, not 1e999
    """
    value = _real(text)
    if not 0 < value <= 1:
        raise argparse.ArgumentTypeError(f"must be in (0, 1], not {text}")
    return value


def path_text(text: str) -> str:
    """An argparse type: a path that can name a file (not empty, no NUL byte).

    An empty ``-o`` would otherwise write into the current folder.

    Examples
    --------
    >>> path_text("out")
    'out'
    >>> path_text("")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: an empty path names no file
    """
    if not text:
        raise argparse.ArgumentTypeError("an empty path names no file")
    if "\0" in text:
        raise argparse.ArgumentTypeError("a path cannot hold a NUL byte")
    return text


#: The types of numeric options: every numeric flag of every command takes one of them.
NUMBER_TYPES = (positive_int, natural_int, positive_float, unit_interval)


def load_options(p: argparse.ArgumentParser) -> None:
    """``--include-path``, ``--max-facts`` and ``--max-seconds``: every command that reads a .sign file takes them
    (attached by :class:`semiotics.cli.output.Command`'s ``reads_sign`` flag)."""
    group = p.add_argument_group("loading")
    group.add_argument("--include-path", action="append", default=[], metavar="DIR",
                       help="a folder whose .sign files includes may name (repeatable; "
                            "also SEMIOTICS_INCLUDE_PATH)")
    group.add_argument("--max-facts", type=positive_int, metavar="N",
                       help="the most facts the rules may derive (default 5,000,000)")
    group.add_argument("--max-seconds", type=positive_int, metavar="N",
                       help="the most seconds one evaluation of the rules may take (default 60)")


def experiment_options(p: argparse.ArgumentParser, *, out: str = "results", multiple: bool = True,
                       required: bool = False) -> None:
    """``-e/--experiment NAME`` and ``-o/--out DIR``, spelled alike by ``run``, ``sweep`` and ``team``."""
    if multiple:
        p.add_argument("-e", "--experiment", action="append", metavar="NAME", required=required,
                       help="run only these experiment blocks (repeatable; default: all)")
    else:
        p.add_argument("-e", "--experiment", required=required, metavar="NAME", help="the experiment block")
    p.add_argument("-o", "--out", default=out, type=path_text, metavar="DIR", help=f"output directory (default: {out})")


def budget_options(p: argparse.ArgumentParser, *, episode: bool = True) -> None:
    """``--runs``, ``--steps``, ``--seed`` (and ``--episode``): overrides of an experiment's own
    settings. A value no setting can take (0 runs, a negative seed) is bad usage; one above a limit
    (``max_runs``, ``max_steps``) is refused as the file's settings are, naming the limit."""
    p.add_argument("--runs", type=positive_int, metavar="N", help="runs per arm (default: the experiment's)")
    p.add_argument("--steps", type=positive_int, metavar="N", help="env-steps per run (default: the experiment's)")
    p.add_argument("--seed", type=natural_int, metavar="N", help="the master seed (default: the experiment's)")
    if episode:
        p.add_argument("--episode", type=positive_int, metavar="N",
                       help="steps per episode (default: the experiment's)")


def overrides_option(p: argparse.ArgumentParser, text: str) -> None:
    """``--set KIND.NAME.SETTING=VALUE`` (repeatable), into ``args.overrides``."""
    p.add_argument("--set", action="append", default=[], metavar="KIND.NAME.SETTING=VALUE", dest="overrides",
                   help=text)


def quiet_option(p: argparse.ArgumentParser) -> None:
    """``-q/--quiet``."""
    p.add_argument("-q", "--quiet", action="store_true", help="no progress and no summary")


def seed_option(p: argparse.ArgumentParser, text: str) -> None:
    """``--seed N`` (>= 0, default 0) of the commands that draw without an experiment block."""
    p.add_argument("--seed", type=natural_int, default=0, metavar="N", help=f"{text} (default 0)")


def output_option(p: argparse.ArgumentParser, metavar: str, text: str, *, required: bool = False) -> None:
    """``-o/--output FILE``: the one file a command writes, and ``--force`` to replace one that exists
    (see :func:`semiotics.cli.output.check_destinations`)."""
    p.add_argument("-o", "--output", metavar=metavar, type=path_text, required=required, help=text)
    p.add_argument("--force", action="store_true", help=f"replace {metavar} if it exists (never an input of the command)")


def _task(text: str) -> str:
    """An argparse type: a planning task (``collect:K``, ``collect:all``, ``reach:READINGS``)."""
    from semiotics.errors import ConfigurationError
    from semiotics.worlds.tasks import parse_task

    try:
        parse_task(text)
    except ConfigurationError as err:
        raise argparse.ArgumentTypeError(err.message + (f"; {err.hint}" if err.hint else "")) from None
    return text


def plan_task_options(p: argparse.ArgumentParser) -> None:
    """The agent, world, task and model options of ``pddl`` and ``plan``."""
    p.add_argument("file", metavar="FILE", help="a .sign file with the agent and a world block")
    p.add_argument("--agent", required=True, metavar="A", help="the agent sign whose model is planned over")
    p.add_argument("--world", metavar="W", help="the world block (default: the file's first)")
    p.add_argument("--task", required=True, metavar="TASK", type=_task,
                   help="collect:K (the K food items nearest the start; collect:all), for a problem-space agent; "
                        "or reach:READINGS (a state, e.g. reach:@,F,0,0,0)")
    p.add_argument("--from", dest="start", metavar="READINGS",
                   help="the start state (default: the generated world's start; a reach task of an "
                        "agent-space agent needs it)")
    seed_option(p, "the world stream that generates the world (obstacles, start, food)")
    p.add_argument("--unknown", choices=("omit", "any"), default="omit",
                   help="a step with an unknown reading: omit it in that state (plans certain under the "
                        "model), or let it lead to every state the readings allow (default: omit)")


def save_transitions_option(p: argparse.ArgumentParser) -> None:
    """``--save-transitions``: record every learning arm's transitions and write them beside the tables."""
    p.add_argument("--save-transitions", action="store_true",
                   help="also record every learning arm's transitions (state, action, next state, reward, "
                        "counted per run) and write them to DIR/NAME/transitions/ARM.transitions.npz "
                        "(read by 'semiotics experience --transitions')")
