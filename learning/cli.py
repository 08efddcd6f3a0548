"""Commands of the learning layer, registered with :mod:`semiotics.cli`."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from grammar.errors import ConfigurationError
from semiotics.cli import _out, _write_output, command

__all__: list[str] = []


def _render_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("file", metavar="FILE")
    p.add_argument("--world", required=True, metavar="NAME")
    p.add_argument("--agent", metavar="NAME", help="the agent (default: the first agent sign)")
    p.add_argument("--table", metavar="T.npz", help="act greedily from this saved table (default: random actions)")
    p.add_argument("--steps", type=int, help="steps to act: frames of a .gif (default 300), or before a .png (default 0)")
    p.add_argument("--seed", type=int, default=0, help="world and action seed (default 0)")
    p.add_argument("--view", action="store_true", help="draw the agent-space state the agent senses (the paper's Fig. 3)")
    p.add_argument("--fps", type=int, default=10)
    p.add_argument("-o", "--output", metavar="OUT", help=".png or .gif (default: text on standard output)")


def _label(model: object, name: str) -> str:
    sign = model.sign(name)  # type: ignore[attr-defined]
    return sign.label.value if sign.label is not None else name


@command("render", "draw a world (text, png) or animate an agent in it (gif)", _render_args)
def _render(args: argparse.Namespace) -> int:
    from learning.tables import load_table
    from semiotics.model import load
    from worlds.foraging import ForagingWorld
    from worlds.observe import build_observer
    from worlds.render import animation_gif, render_text, rgb_array, state_png, world_png
    from worlds.rng import PyStream

    model = load(Path(args.file))
    world_spec = model.world(args.world)
    agents = model.signs_of_kind("agent")
    if args.agent is None and not agents:
        raise ConfigurationError(f"{args.file} declares no agent sign")
    agent = args.agent or agents[0].name
    observer = build_observer(model, agent, world_spec)
    if args.seed < 0 or (args.steps is not None and args.steps < 0) or args.fps <= 0:
        raise ConfigurationError("--seed and --steps must be >= 0 and --fps > 0")
    suffix = Path(args.output).suffix.lower() if args.output else ""
    if args.output and suffix not in (".png", ".gif"):
        raise ConfigurationError(f"cannot draw '{args.output}': the output must end in .png or .gif")
    q = None
    if args.table:
        table = load_table(args.table, observer)
        q = table.q if table.runs is None else table.q[0]
        q = q.reshape(observer.n_states, -1)
    world = ForagingWorld(observer.layout, PyStream(args.seed))
    chooser = PyStream(args.seed + 1)
    steps = args.steps if args.steps is not None else (300 if suffix == ".gif" else 0)
    frames = [rgb_array(world.grid, world.agent, observer.layout)] if suffix == ".gif" else []
    food = 0
    for _ in range(steps):
        if q is not None:
            action = int(np.argmax(q[observer.index(world.grid, world.agent)]))
        else:
            action = chooser.integer(5)
        food += world.step(action)
        if suffix == ".gif":
            frames.append(rgb_array(world.grid, world.agent, observer.layout))
    policy = "greedy from " + args.table if args.table else "random actions"
    title = f"{args.world}: {agent}, {steps} steps ({policy}), food {food}"
    if suffix == ".gif":
        _write_output(args.output, animation_gif(frames, args.fps))
    elif suffix == ".png":
        if args.view:
            if observer.coordinates:
                raise ConfigurationError(f"'{agent}' observes its position, not cells: --view needs a sensing agent")
            readings = observer.readings(observer.index(world.grid, world.agent))
            roles = {world_spec.food_sign: "food", world_spec.empty_sign: "empty",
                     world_spec.border: "obstacle", world_spec.interior_sign: "obstacle"}
            cells = [(model.sign(s).cell or (0, 0), "agent" if model.sign(s).cell == (0, 0) else roles.get(v, "empty"))
                     for s, v in zip(observer.sensors, readings, strict=True)]
            labels = ",".join(_label(model, v) for v in readings)
            _write_output(args.output, state_png(cells, f"{agent} state [{labels}]"))
        else:
            _write_output(args.output, world_png(world.grid, world.agent, observer.layout, title))
    else:
        _out(render_text(world.grid, world.agent, observer.layout, colour=sys.stdout.isatty()) + "\n")
    return 0
