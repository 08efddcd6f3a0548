"""Commands of the learning layer, registered with :mod:`semiotics.cli`."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from semiotics.cli.output import Command, out, table, write_output
from semiotics.errors import ConfigurationError

__all__ = ["COMMANDS"]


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


_MAX_FRAMES = 10_000  # frames of a rendered GIF, each kept in memory until it is encoded


def _label(model: object, name: str) -> str:
    sign = model.sign(name)  # type: ignore[attr-defined]
    return sign.label.value if sign.label is not None else name


def _render(args: argparse.Namespace) -> int:
    from semiotics.learning.tables import load_table
    from semiotics.model import load
    from semiotics.worlds.foraging import ForagingWorld
    from semiotics.worlds.observe import build_observer
    from semiotics.worlds.render import animation_gif, render_text, rgb_array, state_png, world_png
    from semiotics.worlds.rng import PyStream

    model = load(Path(args.file))
    world_spec = model.world(args.world)
    agents = model.signs_of_kind("agent")
    if args.agent is None and not agents:
        raise ConfigurationError(f"{args.file} declares no agent sign")
    agent = args.agent or agents[0].name
    from semiotics.logic.inference import evaluate

    observer = build_observer(evaluate(model), agent, world_spec)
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
    world = ForagingWorld(observer.layout, PyStream(args.seed), observer.actions.moves)
    chooser = PyStream(args.seed + 1)
    steps = args.steps if args.steps is not None else (300 if suffix == ".gif" else 0)
    if suffix == ".gif" and steps > _MAX_FRAMES:
        raise ConfigurationError(f"--steps {steps}: a GIF of more than {_MAX_FRAMES} frames is refused")
    from semiotics.model.settings import check_limit

    check_limit("--steps", steps, "max_steps")
    frames = [rgb_array(world.grid, world.agent, observer.layout)] if suffix == ".gif" else []
    food = 0
    for _ in range(steps):
        if q is not None:
            action = int(np.argmax(q[observer.index(world.grid, world.agent)]))
        else:
            action = chooser.integer(len(observer.actions))
        food += world.step(action)
        if suffix == ".gif":
            frames.append(rgb_array(world.grid, world.agent, observer.layout))
    policy = "greedy from " + args.table if args.table else "random actions"
    title = f"{args.world}: {agent}, {steps} steps ({policy}), food {food}"
    if suffix == ".gif":
        write_output(args.output, animation_gif(frames, args.fps))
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
            write_output(args.output, state_png(cells, f"{agent} state [{labels}]"))
        else:
            write_output(args.output, world_png(world.grid, world.agent, observer.layout, title))
    else:
        out(render_text(world.grid, world.agent, observer.layout, colour=sys.stdout.isatty()) + "\n")
    return 0


# ---- run ---------------------------------------------------------------------------

def _run_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("file", nargs="?", metavar="FILE", help="default: the paper's experiments (a copy of examples/paper.sign)")
    p.add_argument("--experiment", action="append", metavar="NAME", help="run only these (repeatable; default: all)")
    p.add_argument("--out", default="results", metavar="DIR", help="output directory (default: results)")
    p.add_argument("--runs", type=int, metavar="N")
    p.add_argument("--steps", type=int, metavar="N")
    p.add_argument("--seed", type=int, metavar="N")
    p.add_argument("--episode", type=int, metavar="N")
    p.add_argument("--jobs", type=int, default=1, metavar="N", help="worker processes (results do not depend on it)")
    p.add_argument("--resume", action="store_true", help="keep completed runs of an interrupted run and do the rest")
    p.add_argument("--strict", action="store_true", help="with --resume: refuse a damaged or foreign run file instead of computing it again")
    p.add_argument("--force-jobs", action="store_true", help="allow more --jobs than the machine has CPUs")
    p.add_argument("--save-tables", action="store_true", help="also write the final tables to DIR/NAME/tables/")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress and no summary")


class _Progress:
    """A one-line progress bar on standard error, when it is a terminal."""

    def __init__(self, name: str, steps_per_run: int, arms: int, enabled: bool) -> None:
        import time

        self.name, self.steps, self.arms, self.enabled = name, steps_per_run, arms, enabled
        self.start = time.perf_counter()
        self.first: int | None = None

    def __call__(self, done: int, total: int) -> None:
        import time

        if self.first is None:
            self.first = done
        if not self.enabled:
            return
        elapsed = max(time.perf_counter() - self.start, 1e-9)
        rate = (done - self.first) * self.steps * self.arms / elapsed
        filled = int(30 * done / max(total, 1))
        sys.stderr.write(f"\r{self.name:14} [{'#' * filled}{'.' * (30 - filled)}] {done}/{total} runs  "
                         f"{rate / 1e6:6.2f}M steps/s")
        if done == total:
            sys.stderr.write("\n")
        sys.stderr.flush()


def _default_file() -> Path:
    from importlib import resources

    return Path(str(resources.files("semiotics").joinpath("data").joinpath("paper.sign")))


def _run(args: argparse.Namespace) -> int:
    from semiotics.learning.budget import check_jobs
    from semiotics.learning.experiment import ExperimentInterrupted, run_experiment
    from semiotics.model import load

    check_jobs(args.jobs, args.force_jobs)
    path = Path(args.file) if args.file else _default_file()
    model = load(path)
    names = args.experiment or [e.name for e in model.experiments]
    if not names:
        raise ConfigurationError(f"{path} has no experiment blocks")
    for name in names:
        model.experiment(name)  # every name checked before anything runs
    overrides = {"runs": args.runs, "steps": args.steps, "seed": args.seed, "episode": args.episode}
    show = not args.quiet and sys.stderr.isatty()
    rows = []
    for name in names:
        spec = model.experiment(name)
        steps = args.steps or spec.steps
        arms = 2 + len(spec.compare) + (0 if spec.source.table is not None or spec.sources != "per-run" else 1)
        try:
            result = run_experiment(model, name, out=args.out, jobs=args.jobs, resume=args.resume,
                                    save_tables=args.save_tables, progress=_Progress(name, steps, arms, show),
                                    strict=args.strict, warn=_warn, **overrides)
        except ExperimentInterrupted as err:
            sys.stderr.write("\n" + err.render() + "\n")
            return 130
        m = result.metrics["target_vs_baseline"]
        rows.append((name, _ci(m["target"]["jumpstart"]), _ci(m["baseline"]["jumpstart"]),
                     _ci(m["target"]["asymptote"]), _ci(m["baseline"]["asymptote"]),
                     _ci(m["transfer_ratio"], 3), _ci(m["probability_of_improvement"], 2)))
    if not args.quiet:
        from semiotics.cli.output import out, table

        out(table(rows, ("experiment", "jumpstart target", "jumpstart baseline", "asymptote target",
                          "asymptote baseline", "transfer ratio", "P(target > baseline)")))
        out(f"(means with 95% t intervals over runs; outputs in {args.out}/)\n")
    return 0


def _warn(message: str) -> None:
    sys.stderr.write(f"warning: {message}\n")


def _ci(summary: dict[str, float], digits: int = 1) -> str:
    return f"{summary['mean']:.{digits}f} [{summary['ci_low']:.{digits}f}, {summary['ci_high']:.{digits}f}]"


# ---- plot ----------------------------------------------------------------------------

def _plot_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("dirs", nargs="+", metavar="DIR/NAME", help="experiment output directories")
    p.add_argument("-o", "--output", metavar="OUT.png", help="default: DIR/NAME/curves.png for one directory")


def _plot(args: argparse.Namespace) -> int:
    import json

    from semiotics.learning.plots import curves_png, overlay_png, read_curves_csv

    loaded = []
    for d in args.dirs:
        directory = Path(d)
        arms, curves = read_curves_csv(directory / "curves.csv")
        title = directory.name
        config_path = directory / "config.json"
        if config_path.is_file():
            try:
                e = json.loads(config_path.read_text())["experiment"]
                title = (f"{e['name']}: {e['source']['agent']} -> {e['target']['agent']}, transfer {e['transfer']}, "
                         f"sources {e['sources']}\n{e['runs']} runs x {e['steps']:,} steps, episode {e['episode']}")
            except (ValueError, KeyError, TypeError):
                pass
        loaded.append((directory.name, arms, curves, title))
    if len(loaded) == 1:
        name, arms, curves, title = loaded[0]
        destination = args.output or str(Path(args.dirs[0]) / "curves.png")
        write_output(destination, curves_png(arms, curves, title))
    else:
        if not args.output:
            raise ConfigurationError("overlaying several experiments needs -o OUT.png")
        write_output(args.output, overlay_png([(n, a, c) for n, a, c, _ in loaded],
                                               " vs ".join(n for n, *_ in loaded)))
    return 0


# ---- transfer --------------------------------------------------------------------------

def _transfer_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("file", metavar="FILE")
    p.add_argument("--source", required=True, metavar="AGENT")
    p.add_argument("--target", required=True, metavar="AGENT")
    p.add_argument("--table", required=True, metavar="IN.npz", help="the source's saved table")
    p.add_argument("--method", choices=("average", "weighted"), default="average")
    p.add_argument("--world", metavar="NAME", help="the world the agents see (default: the file's first)")
    p.add_argument("--learner", metavar="NAME", help="initial values of unexperienced entries from this learner's init (default zeros)")
    p.add_argument("--seed", type=int, default=0, help="seed of those initial values")
    p.add_argument("-o", "--output", required=True, metavar="OUT.npz")


def _transfer(args: argparse.Namespace) -> int:
    from semiotics.learning.tables import load_table, save_table
    from semiotics.learning.train import initial_tables
    from semiotics.learning.transfer import transfer
    from semiotics.model import load
    from semiotics.worlds.rng import run_seeds

    if args.seed < 0:
        raise ConfigurationError(f"--seed must be >= 0, not {args.seed}")
    model = load(Path(args.file))
    if not model.worlds and args.world is None:
        raise ConfigurationError(f"{args.file} has no world block; the agents' alphabets need one")
    world = model.world(args.world) if args.world else model.worlds[0]
    from semiotics.logic.inference import evaluate
    from semiotics.network.mapping import build_mapping
    from semiotics.worlds.observe import build_observer

    interpretation = evaluate(model)
    source_obs = build_observer(interpretation, args.source, world)
    target_obs = build_observer(interpretation, args.target, world)
    mapping = build_mapping(interpretation, args.source, args.target)
    table = load_table(args.table, source_obs)
    qs = table.q if table.runs is not None else table.q[None]
    cs = table.counts if table.runs is not None else table.counts[None]
    n_actions = len(target_obs.actions)
    shape = (*target_obs.shape, n_actions)
    if args.learner:
        init = initial_tables(model.learner(args.learner), target_obs.n_states, n_actions,
                              run_seeds(args.seed, len(qs)))
        init = init.reshape(len(qs), *shape)
    else:
        init = np.zeros((len(qs), *shape))
    result = np.stack([transfer(q, c, mapping, args.method, init[i]) for i, (q, c) in enumerate(zip(qs, cs, strict=True))])
    if not np.isfinite(result).all():
        from semiotics.errors import DataError
        from semiotics.positions import Position

        raise DataError("the transferred table holds values that are not finite", Position(str(args.table), 0, 0),
                        "the source's values are too large to average")
    counts = np.zeros(result.shape, dtype=np.int64)
    if table.runs is None:
        result, counts = result[0], counts[0]
    save_table(args.output, result, counts, agent=args.target, sensors=target_obs.sensors,
               alphabets=tuple(a for _, a in target_obs.axes), actions=target_obs.actions.names,
               extra={"transferred_from": str(args.table), "method": args.method, "source": args.source})
    out(f"{args.output}: {args.target} table {result.shape} from {args.source} ({args.method})\n")
    return 0


# ---- report --------------------------------------------------------------------------

def _report_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("dirs", nargs="+", metavar="DIR/NAME", help="experiment output directories")
    p.add_argument("--format", choices=("markdown", "text"), default="markdown")


_REPORT_ROWS = (("jumpstart", "jumpstart (food, 1st episode)"), ("asymptote", "asymptote (last 10%)"),
                ("total", "total food"), ("time_to_threshold", "time to threshold (episodes)"))


def _check_metrics(metrics: object) -> None:
    """Raise TypeError or KeyError unless ``metrics`` has every number the report prints."""
    def number(value: object) -> None:
        if not isinstance(value, (int, float)) or isinstance(value, bool):
            raise TypeError(f"{value!r} is not a number")

    def summary(s: object) -> None:
        if not isinstance(s, dict):
            raise TypeError(f"{type(s).__name__} is not a metric summary")
        for k in ("mean", "ci_low", "ci_high", "boot_low", "boot_high", "iqm"):
            number(s[k])

    if not isinstance(metrics, dict):
        raise TypeError("target_vs_baseline is not an object")
    number(metrics["threshold"])
    for arm in ("target", "baseline"):
        for key, _ in _REPORT_ROWS:
            summary(metrics[arm][key])
    summary(metrics["transfer_ratio"])
    summary(metrics["probability_of_improvement"])


def _report(args: argparse.Namespace) -> int:
    import json

    from semiotics.cli.output import out

    for d in args.dirs:
        path = Path(d) / "metrics.json"
        try:
            metrics = json.loads(path.read_text(encoding="utf-8"))["target_vs_baseline"]
            _check_metrics(metrics)
        except (OSError, ValueError, KeyError, TypeError, RecursionError) as err:
            raise ConfigurationError(f"cannot read {path}: not the metrics of an experiment "
                                     f"({type(err).__name__}: {str(err)[:100]})") from None

        def cell(s: dict[str, float], digits: int = 1) -> str:
            return (f"{s['mean']:.{digits}f} [{s['ci_low']:.{digits}f}, {s['ci_high']:.{digits}f}] "
                    f"(boot [{s['boot_low']:.{digits}f}, {s['boot_high']:.{digits}f}], IQM {s['iqm']:.{digits}f})")

        rows = [(label, cell(metrics["target"][key]), cell(metrics["baseline"][key])) for key, label in _REPORT_ROWS]
        rows.append(("transfer ratio", cell(metrics["transfer_ratio"], 3), ""))
        rows.append(("P(target run beats baseline run)", cell(metrics["probability_of_improvement"], 2), ""))
        name = Path(d).name
        if args.format == "markdown":
            out(f"**{name}** (threshold {metrics['threshold']:.1f} food/episode)\n\n"
                 "| metric | target | baseline |\n|---|---|---|\n")
            out("".join(f"| {a} | {b} | {c} |\n" for a, b, c in rows) + "\n")
        else:
            out(f"{name}\n" + table(rows, ("metric", "target", "baseline")) + "\n")
    return 0

COMMANDS = (
    Command("render", "draw a world (text, png) or animate an agent in it (gif)", _render_args, _render),
    Command("run", "run transfer experiments: curves.csv, metrics.json, curves.png, config.json per experiment", _run_args, _run),
    Command("plot", "redraw an experiment's curves from curves.csv, or overlay several experiments", _plot_args, _plot),
    Command("transfer", "transfer a saved source table to a target agent (Eq. 5 or 6)", _transfer_args, _transfer),
    Command("report", "metric tables (mean, 95% t and bootstrap intervals, IQM) from experiments' metrics.json", _report_args, _report),
)
