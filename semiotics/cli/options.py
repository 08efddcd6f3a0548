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

__all__ = [
    "positive_int",
    "natural_int",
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


def _integer(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None


def positive_int(text: str) -> int:
    """An argparse type: an integer >= 1.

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
    """An argparse type: an integer >= 0.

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
    p.add_argument("-o", "--out", default=out, metavar="DIR", help=f"output directory (default: {out})")


def budget_options(p: argparse.ArgumentParser, *, episode: bool = True) -> None:
    """``--runs``, ``--steps``, ``--seed`` (and ``--episode``): overrides of an experiment's own
    settings, checked as the file's settings are (an out-of-range value names the setting)."""
    p.add_argument("--runs", type=int, metavar="N", help="runs per arm (default: the experiment's)")
    p.add_argument("--steps", type=int, metavar="N", help="env-steps per run (default: the experiment's)")
    p.add_argument("--seed", type=int, metavar="N", help="the master seed (default: the experiment's)")
    if episode:
        p.add_argument("--episode", type=int, metavar="N", help="steps per episode (default: the experiment's)")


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
    """``-o/--output FILE``: the one file a command writes."""
    p.add_argument("-o", "--output", metavar=metavar, required=required, help=text)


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
