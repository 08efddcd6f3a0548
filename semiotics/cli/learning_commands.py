"""Commands of the learning layer, registered with :mod:`semiotics.cli`."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from semiotics.cli.format import metric_text
from semiotics.cli.options import (
    budget_options,
    experiment_options,
    int_range,
    natural_int,
    output_option,
    overrides_option,
    positive_int,
    quiet_option,
    save_transitions_option,
    seed_option,
)
from semiotics.cli.output import Command, out, table, write_output
from semiotics.cli.progress_lines import ProgressLines, SweepLines
from semiotics.errors import ConfigurationError, DataError, UsageError

__all__ = ["COMMANDS"]


def _render_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("file", metavar="FILE", help="the .sign file (with the files it includes)")
    p.add_argument("--world", required=True, metavar="NAME")
    p.add_argument("--agent", metavar="NAME", help="the agent (default: the first agent sign)")
    p.add_argument("--table", metavar="T.npz", help="act greedily from this saved table (default: random actions)")
    p.add_argument("--steps", type=natural_int, metavar="N",
                   help="steps to act: frames of a .gif (default 300), or before a .png (default 0)")
    seed_option(p, "world and action seed")
    p.add_argument("--view", action="store_true", help="draw the agent-space state the agent senses (the paper's Fig. 3)")
    p.add_argument("--run", type=natural_int, metavar="K", help="which run of a table holding several (required then)")
    p.add_argument("--fps", type=positive_int, metavar="N", help="frames per second of a .gif (default 10)")
    output_option(p, "OUT", ".png or .gif (default: text on standard output)")


_MAX_FRAMES = 10_000  # frames of a rendered GIF, each kept in memory until it is encoded
def _render_options(args: argparse.Namespace) -> str:
    """The output's suffix, once every option is known to apply to it."""
    suffix = Path(args.output).suffix.lower() if args.output else ""
    if args.output and suffix not in (".png", ".gif"):
        raise ConfigurationError(f"cannot draw '{args.output}': the output must end in .png or .gif",
                                 None, "supported extensions: .png, .gif (no -o: text on standard output)")
    if args.view and suffix != ".png":
        where = "a .gif" if suffix == ".gif" else "text output"
        raise ConfigurationError(f"--view draws one state as a picture; it does not apply to {where}",
                                 None, "give -o OUT.png")
    if args.fps is not None and suffix != ".gif":
        raise ConfigurationError("--fps applies to a .gif only", None, "give -o OUT.gif")
    if args.run is not None and args.table is None:
        raise ConfigurationError("--run picks a run of a saved table: give --table T.npz")
    return suffix


def _table_run(table: Any, run: int | None, path: str) -> Any:
    """The q table of one run: a table holding several runs needs ``--run K``."""
    if table.runs is None:
        if run not in (None, 0):
            raise ConfigurationError(f"{path} holds one table; --run {run} does not apply")
        return table.q
    if run is None:
        raise ConfigurationError(f"{path} holds {table.runs} runs' tables: choose one with --run K",
                                 None, f"K from 0 to {table.runs - 1}")
    if not 0 <= run < table.runs:
        raise ConfigurationError(f"--run {run} is out of range: {path} holds runs 0 to {table.runs - 1}")
    return table.q[run]


def _label(model: object, name: str) -> str:
    sign = model.sign(name)  # type: ignore[attr-defined]
    return sign.label.value if sign.label is not None else name


def _render(args: argparse.Namespace) -> int:
    from semiotics.learning.tables import load_table
    from semiotics.model import load
    from semiotics.worlds.render import animation_gif, render_text, rollout_frames, state_png, world_png
    from semiotics.worlds.sensing import build_observer

    suffix = _render_options(args)
    model = load(Path(args.file))
    world_spec = model.world(args.world)
    agents = model.signs_of_kind("agent")
    if args.agent is None and not agents:
        raise ConfigurationError(f"{args.file} declares no agent sign")
    agent = args.agent or agents[0].name
    from semiotics.logic.inference import evaluate

    observer = build_observer(evaluate(model), agent, world_spec)
    q = None
    if args.table:
        q = _table_run(load_table(args.table, observer), args.run, args.table).reshape(observer.n_states, -1)
    steps = args.steps if args.steps is not None else (300 if suffix == ".gif" else 0)
    if suffix == ".gif" and steps > _MAX_FRAMES:
        raise ConfigurationError(f"--steps {steps}: a GIF of more than {_MAX_FRAMES} frames is refused")
    from semiotics.model.settings import check_limit

    check_limit("--steps", steps, "max_steps")
    run = rollout_frames(observer, steps, args.seed, q, frames=suffix == ".gif")
    food = run.food
    policy = "greedy from " + args.table if args.table else "random actions"
    title = f"{args.world}: {agent}, {steps} steps ({policy}), food {food}"
    if suffix == ".gif":
        write_output(args.output, animation_gif(list(run.frames), args.fps or 10, run.captions))
    elif suffix == ".png":
        if args.view:
            if observer.coordinates:
                raise ConfigurationError(f"'{agent}' observes its position, not cells: --view needs a sensing agent")
            readings = observer.readings(observer.index(run.grid, run.agent))
            roles = {world_spec.food_sign: "food", world_spec.empty_sign: "empty",
                     world_spec.border: "obstacle", world_spec.interior_sign: "obstacle"}
            cells = [(model.sign(s).cell or (0, 0), "agent" if model.sign(s).cell == (0, 0) else roles.get(v, "empty"))
                     for s, v in zip(observer.sensors, readings, strict=True)]
            labels = ",".join(_label(model, v) for v in readings)
            write_output(args.output, state_png(cells, f"{agent} state [{labels}]"))
        else:
            write_output(args.output, world_png(run.grid, run.agent, observer.layout, title))
    else:
        out(render_text(run.grid, run.agent, observer.layout, colour=sys.stdout.isatty()) + "\n")
    return 0


# ---- run ---------------------------------------------------------------------------

def _replicates(text: str) -> int:
    """The type of ``--replicate``: from 2 to MAX_REPLICATES (read only when the flag is given)."""
    from semiotics.learning.replicate import MAX_REPLICATES

    return int_range(2, MAX_REPLICATES)(text)


def run_arguments(p: argparse.ArgumentParser, *, replicate: bool = True) -> None:
    """The options of ``run`` (``team`` takes them too, but ``--replicate``, which pools transfer experiments)."""
    p.add_argument("file", nargs="?", metavar="FILE", help="default: the paper's experiments (a copy of examples/paper.sign)")
    experiment_options(p)
    budget_options(p)
    p.add_argument("--jobs", type=positive_int, default=1, metavar="N",
                   help="worker processes (results do not depend on it)")
    p.add_argument("--resume", action="store_true", help="keep completed runs of an interrupted run and do the rest")
    p.add_argument("--force", action="store_true", help="replace results of other settings found in DIR/NAME")
    p.add_argument("--strict", action="store_true", help="with --resume: refuse a damaged or foreign run file instead of computing it again")
    p.add_argument("--force-jobs", action="store_true", help="allow more --jobs than the machine has CPUs")
    p.add_argument("--save-tables", action="store_true", help="also write the final tables to DIR/NAME/tables/")
    save_transitions_option(p)
    overrides_option(p, "change any setting of any world, learner or experiment block (repeatable), "
                        "e.g. --set learner.greedy.alpha=0.3; recorded in config.json")
    if replicate:
        p.add_argument("--replicate", type=_replicates, metavar="N",
                       help="run each transfer experiment under N master seeds into DIR/NAME/rep_K/ and pool them "
                            "run by run (DIR/NAME/metrics.json: pooled and per-replicate figures)")
    quiet_option(p)


class _Progress:
    """Progress bars (tqdm) on standard error: one across every experiment, in env-steps
    (elapsed, remaining, env-steps/s), and one per experiment, in runs."""

    def __init__(self, totals: dict[str, int], enabled: bool, file: Any = None) -> None:
        from tqdm import tqdm

        self.enabled, self.file, self.tqdm = enabled, file if file is not None else sys.stderr, tqdm
        self.overall = tqdm(total=sum(totals.values()), desc="all", unit="step", unit_scale=True,
                            dynamic_ncols=True, file=self.file, disable=not enabled, position=0)
        self.totals = totals
        self.bar: Any = None

    def start(self, name: str, runs: int) -> None:
        self.close_bar()
        self.name = name
        self.bar = self.tqdm(total=runs, desc=name, unit="run", dynamic_ncols=True, file=self.file,
                             disable=not self.enabled, position=1, leave=False)
        self.runs_seen: int | None = None

    def runs(self, done: int, total: int) -> None:
        """Runs of the current experiment done (runs kept by a resume count at once, not in the rate)."""
        if self.runs_seen is None and done:
            per_run = self.totals[self.name] // max(total, 1)
            self.overall.total -= done * per_run
            self.overall.refresh()
        self.runs_seen = done
        self.bar.update(done - self.bar.n)

    def steps(self, n: int) -> None:
        self.overall.update(n)

    def finished(self, name: str, where: str) -> None:
        """The bars show where each experiment's outputs went at the end (in the command's summary)."""

    def close_bar(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None

    def close(self) -> None:
        self.close_bar()
        self.overall.close()


def _default_file() -> Path:
    from importlib import resources

    return Path(str(resources.files("semiotics").joinpath("data").joinpath("paper.sign")))


def _run(args: argparse.Namespace) -> int:
    from semiotics.learning.budget import check_jobs
    from semiotics.learning.experiments.run import (
        ExperimentInterrupted,
        check_experiments,
        planned_steps,
        run_experiments,
    )
    from semiotics.model import load

    if args.strict and not args.resume:
        raise UsageError("--strict applies to --resume (it refuses a damaged run file instead of computing it "
                         "again); without --resume no run file is read")
    check_jobs(args.jobs, args.force_jobs)
    path = Path(args.file) if args.file else _default_file()
    model = load(path)
    teams = [t.name for t in model.teams]
    if getattr(args, "only_teams", False):  # 'semiotics team': an alias of run, for team experiments
        names = args.experiment or teams
        if not names:
            raise ConfigurationError(f"{path} has no team experiments (experiment blocks with agent lines)")
        for name in names:
            model.team(name)
    names = args.experiment or [e.name for e in model.experiments] + teams
    if not names:
        raise ConfigurationError(f"{path} has no experiment blocks")
    settings = {"runs": args.runs, "steps": args.steps, "seed": args.seed, "episode": args.episode}
    # Every selected experiment is compiled before any is trained: a bad one stops the run at once.
    if getattr(args, "replicate", None) is not None and any(name in teams for name in names):
        raise ConfigurationError("--replicate pools transfer experiments; "
                                 f"{', '.join(n for n in names if n in teams)} is a team experiment",
                                 None, "name the transfer experiments with -e NAME")
    if getattr(args, "replicate", None) is not None and args.save_transitions:
        raise ConfigurationError("--save-transitions does not apply with --replicate", None,
                                 "record transitions in a run without --replicate")
    specs = check_experiments(model, names, out=args.out, overrides=args.overrides or None, **settings)
    if getattr(args, "replicate", None) is not None:
        return _replicated(model, names, args, settings)
    show = not args.quiet and sys.stderr.isatty()
    totals = {name: planned_steps(spec) for name, spec in specs.items()}
    # A terminal: bars; otherwise plain lines (a pipe, a CI log, nohup); --quiet: neither.
    bars: Any = _Progress(totals, show) if show or args.quiet else ProgressLines(totals, sys.stderr)
    try:
        results = run_experiments(model, specs, out=args.out, progress=bars, jobs=args.jobs, resume=args.resume,
                                  save_tables=args.save_tables, save_transitions=args.save_transitions,
                                  strict=args.strict, warn=_warn,
                                  overrides=args.overrides or None, force=args.force, **settings)
    except ExperimentInterrupted as err:
        bars.close()
        sys.stderr.write("\n" + err.render() + "\n")
        return 130
    finally:
        bars.close()
    rows, team_rows = [], []
    for name, result in results.items():
        if name in teams:
            for arm, m in result.metrics["arms"].items():
                team_rows.append((name, arm, metric_text(m["jumpstart"]), metric_text(m["asymptote"]),
                                  metric_text(m["total"], 0)))
        else:
            rows.append(_summary_row(name, result.metrics["target_vs_baseline"]))
    if not args.quiet:
        if rows:
            out(table(rows, ("experiment", "jump T", "jump B", "asym T", "asym B", "ratio", "P(T>B)")))
            out("jump: jumpstart, asym: asymptote, ratio: transfer ratio, P(T>B): P(target run beats a\n"
                "baseline run); T target, B baseline; mean ± half-width of the 95% t interval over runs\n"
                "(P(T>B): of its 95% two-sample bootstrap interval)\n"
                "(more in 'semiotics report')\n")
        if team_rows:
            out(table(team_rows, ("experiment", "agent", "jumpstart", "asymptote", "total food")))
            out("team experiments: food per episode of each agent; mean [95% t interval over runs]\n")
        out(f"outputs in {args.out}/\n")
    return 0


def _replicated(model: Any, names: list[str], args: argparse.Namespace, overrides: dict[str, Any]) -> int:
    """``run --replicate N``: each experiment under N master seeds, pooled (semiotics.learning.replicate)."""
    from semiotics.learning.replicate import run_replicates

    rows = []
    for name in names:
        def started(k: int, n: int, name: str = name) -> None:
            if not args.quiet:
                sys.stderr.write(f"{name}: replicate {k + 1} of {n}\n")
        done = run_replicates(model, name, args.out, args.replicate, jobs=args.jobs, resume=args.resume,
                              overrides=args.overrides or None, on_replicate=started, **overrides)
        for k, rep in enumerate(done.metrics["replicates"]):
            rows.append(_summary_row(f"{name} rep {k}", {**rep, "target": {}, "baseline": {}}, headline=True))
        rows.append(_summary_row(f"{name} pooled", done.metrics["target_vs_baseline"]))
    if not args.quiet:
        out(table(rows, ("experiment", "jump T", "jump B", "asym T", "asym B", "ratio", "P(T>B)")))
        out("per replicate (its master seed) and pooled run by run; mean ± half-width of the 95% t interval\n"
            "(P(T>B): of the two-sample bootstrap interval); 'semiotics compare' pairs the pooled runs by seed\n"
            f"outputs in {args.out}/NAME/rep_K/ and {args.out}/NAME/metrics.json\n")
    return 0


def _warn(message: str) -> None:
    sys.stderr.write(f"warning: {message}\n")


def _summary_row(name: str, m: dict[str, Any], headline: bool = False) -> tuple[str, ...]:
    shown = name if len(name) <= 24 else name[:23] + "~"
    if headline:  # one replicate's figures (semiotics.learning.replicate): means only for the arms
        return (shown, f"{m['jumpstart_target']:.1f}", f"{m['jumpstart_baseline']:.1f}", f"{m['asymptote_target']:.1f}",
                f"{m['asymptote_baseline']:.1f}", metric_text(m["transfer_ratio"], 3, "pm"),
                metric_text(m["probability_of_improvement"], 2, "pm"))
    return (shown, metric_text(m["target"]["jumpstart"], form="pm"), metric_text(m["baseline"]["jumpstart"], form="pm"),
            metric_text(m["target"]["asymptote"], form="pm"), metric_text(m["baseline"]["asymptote"], form="pm"),
            metric_text(m["transfer_ratio"], 3, "pm"), metric_text(m["probability_of_improvement"], 2, "pm"))


# ---- sweep ----------------------------------------------------------------------------

def _sweep_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("file", metavar="FILE", help="the .sign file (with the files it includes)")
    experiment_options(p, out="sweep", multiple=False, required=True)
    p.add_argument("--grid", action="append", required=True, metavar="KIND.NAME.SETTING=V1,V2,...",
                   help="a swept setting and its values (repeatable: the cells are every combination)")
    overrides_option(p, "a setting changed in every cell (repeatable)")
    p.add_argument("--runs", type=positive_int, metavar="N", help="runs per cell (default: the experiment's)")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--jobs", type=positive_int, default=1, metavar="N",
                       help="local worker processes, no Dask (default 1)")
    where.add_argument("--workers", type=positive_int, metavar="N",
                       help="a Dask LocalCluster of N single-threaded workers")
    where.add_argument("--scheduler", metavar="ADDRESS", help="attach to a running Dask cluster (tcp://HOST:PORT)")
    p.add_argument("--resume", action="store_true", help="keep the runs of an interrupted sweep and do the rest")
    p.add_argument("--force", action="store_true", help="replace the cells' results of other settings found in DIR")
    quiet_option(p)


def _sweep(args: argparse.Namespace) -> int:
    from semiotics.learning.budget import check_jobs
    from semiotics.learning.experiments.run import ExperimentInterrupted, experiment_spec
    from semiotics.learning.experiments.sweep.run import parse_grid, run_sweep, sweep_client
    from semiotics.model import load

    check_jobs(args.jobs)  # local processes, as for run
    grid = parse_grid(args.grid)
    model = load(Path(args.file))
    experiment_spec(model, args.experiment)  # a transfer or a team experiment
    if args.overrides:
        from semiotics.model.overrides import apply_overrides

        model = apply_overrides(model, args.overrides)
    with sweep_client(args.workers, args.scheduler) as client:
        # A terminal: a bar; otherwise plain lines; --quiet: neither.
        bar: Any = (_SweepBar(not args.quiet) if args.quiet or sys.stderr.isatty() else SweepLines(sys.stderr))
        try:
            result = run_sweep(model, args.experiment, grid, args.out, runs=args.runs, jobs=args.jobs,
                               client=client, resume=args.resume, progress=bar, force=args.force)
        except ExperimentInterrupted as err:
            bar.close()
            sys.stderr.write("\n" + err.render() + "\n")
            return 130
        finally:
            bar.close()
    if not args.quiet:
        from semiotics.learning.experiments.sweep.outputs import cell_summary

        rows = []
        team = "arms" in result.results[0].metrics
        for k, (cell, cell_result) in enumerate(zip(result.cells, result.results, strict=True)):
            s = cell_summary(cell_result)
            if team:  # a team experiment: each agent's total food
                rows.append((k, *cell.values(), *(metric_text(s[f"total_{arm}"], 0) for arm in cell_result.arms)))
            else:
                rows.append((k, *cell.values(), metric_text(s["transfer_ratio"], 3), metric_text(s["jumpstart_target"]),
                             metric_text(s["jumpstart_baseline"]), metric_text(s["p_improvement"], 2)))
        header = ((*(f"total {arm}" for arm in result.results[0].arms),) if team else
                  ("transfer ratio", "jumpstart target", "jumpstart baseline", "P(target > baseline)"))
        out(table(rows, ("cell", *grid.keys, *header)))
        # A team sweep draws no plots (they show transfer ratios): say only what was written.
        written = "sweep.csv, summary.csv and sweep.json" if team else "sweep.csv, summary.csv, sweep.json and plots"
        out(f"(means with 95% t intervals over runs; {written} in {args.out}/)\n")
    return 0


class _SweepBar:
    """The sweep's progress bar (tqdm, on standard error): runs, cells, env-steps/s, elapsed, remaining."""

    def __init__(self, enabled: bool) -> None:
        self.enabled = enabled
        self.bar: Any = None

    def __call__(self, done: int, total: int, cells_done: int, cells: int, steps: float) -> None:
        if not self.enabled:
            return
        import time

        from tqdm import tqdm

        if self.bar is None:
            self.bar = tqdm(total=total, initial=done, unit="run", desc="sweep", file=sys.stderr, dynamic_ncols=True)
            self.start = time.perf_counter()
        self.bar.update(done - self.bar.n)
        rate = steps / max(time.perf_counter() - self.start, 1e-9)
        self.bar.set_postfix_str(f"cells {cells_done}/{cells}, {rate / 1e6:.1f}M env-steps/s", refresh=False)
        self.bar.refresh()

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None


# ---- plot ----------------------------------------------------------------------------

def _plot_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("dirs", nargs="+", metavar="DIR/NAME", help="experiment output directories")
    output_option(p, "OUT.png", "default: DIR/NAME/curves.png for one directory")
    p.add_argument("--smooth", type=positive_int, metavar="N",
                   help="moving average over N episodes (default: the experiment's smooth setting, else 1)")


def _plot(args: argparse.Namespace) -> int:
    from semiotics.files import read_output_json
    from semiotics.learning.plots import curves_png, experiment_title, overlay_png, read_curves_csv

    if args.output and args.output != "-" and Path(args.output).suffix.lower() != ".png":
        raise ConfigurationError(f"cannot draw '{args.output}': plot writes a .png", None,
                                 "supported extensions: .png")
    loaded = []
    palette: list[str] = []  # a team's members (config.json): each agent keeps its colour in every figure
    smooth = args.smooth
    for d in args.dirs:
        directory = Path(d)
        arms, curves = read_curves_csv(directory / "curves.csv")
        title = directory.name
        config_path = directory / "config.json"
        if config_path.is_file() or config_path.is_symlink():
            try:
                config = read_output_json(config_path)
                experiment = config["experiment"]  # type: ignore[index]
                palette += [str(name) for name in config.get("palette", ())]  # type: ignore[attr-defined]
                title = experiment_title(experiment)
                if smooth is None and len(args.dirs) == 1:
                    smooth = experiment.get("smooth", 1)
                    if isinstance(smooth, bool) or not isinstance(smooth, int) or not 1 <= smooth <= 10_000:
                        raise TypeError("smooth")
            except (DataError, ValueError, KeyError, TypeError, AttributeError):
                title = f"{directory.name} (config.json unreadable: settings not shown)"
                smooth = None
        loaded.append((directory.name, arms, curves, title))
    if len(loaded) == 1:
        name, arms, curves, title = loaded[0]
        destination = args.output or str(Path(args.dirs[0]) / "curves.png")
        write_output(destination, curves_png(arms, curves, title, smooth=smooth or 1, palette=palette))
        out(f"{destination}: curves of {', '.join(arms)}\n")
    else:
        if not args.output:
            raise ConfigurationError("overlaying several experiments needs -o OUT.png")
        write_output(args.output, overlay_png([(n, a, c) for n, a, c, _ in loaded],
                                               " vs ".join(n for n, *_ in loaded), smooth=smooth or 1,
                                               palette=palette))
        out(f"{args.output}: curves of {', '.join(n for n, *_ in loaded)}\n")
    return 0


# ---- transfer --------------------------------------------------------------------------

def _transfer_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("file", metavar="FILE", help="the .sign file (with the files it includes)")
    p.add_argument("--source", required=True, metavar="AGENT", help="the source agent sign")
    p.add_argument("--target", required=True, metavar="AGENT", help="the target agent sign")
    p.add_argument("--table", required=True, metavar="IN.npz", help="the source's saved table")
    p.add_argument("--method", choices=("average", "weighted"), default="average")
    p.add_argument("--world", metavar="NAME", help="the world the agents see (default: the file's first)")
    p.add_argument("--learner", metavar="NAME", help="initial values of unexperienced entries from this learner's init (default zeros)")
    seed_option(p, "seed of those initial values")
    output_option(p, "OUT.npz", "the target's table written", required=True)


def _transfer(args: argparse.Namespace) -> int:
    import numpy as np

    from semiotics.learning.tables import save_table
    from semiotics.learning.transfer import transfer_saved_table
    from semiotics.logic.inference import evaluate
    from semiotics.model import load

    if Path(args.output).suffix.lower() != ".npz":
        raise ConfigurationError(f"cannot write '{args.output}': a table is an .npz file", None,
                                 "supported extensions: .npz")
    model = load(Path(args.file))
    if not model.worlds and args.world is None:
        raise ConfigurationError(f"{args.file} has no world block; the agents' alphabets need one")
    world = model.world(args.world) if args.world else model.worlds[0]
    learner = model.learner(args.learner) if args.learner else None
    result, target = transfer_saved_table(evaluate(model), args.source, args.target, world, args.table,
                                          args.method, learner, args.seed)
    save_table(args.output, result, np.zeros(result.shape, dtype=np.int64), agent=args.target,
               sensors=target.sensors, alphabets=tuple(a for _, a in target.axes), actions=target.actions.names,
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
    """Raise TypeError or KeyError unless ``metrics`` (one ``X_vs_baseline``
    entry) has every number the report prints."""
    def number(value: object) -> None:
        if not isinstance(value, (int, float)) or isinstance(value, bool):
            raise TypeError(f"{value!r} is not a number")

    def summary(s: object) -> None:
        if not isinstance(s, dict):
            raise TypeError(f"{type(s).__name__} is not a metric summary")
        for k in ("mean", "ci_low", "ci_high", "boot_low", "boot_high", "iqm"):
            number(s[k])

    if not isinstance(metrics, dict):
        raise TypeError("a comparison is not an object")
    number(metrics["threshold"])
    for arm in ("target", "baseline"):
        for key, _ in _REPORT_ROWS:
            summary(metrics[arm][key])
    summary(metrics["transfer_ratio"])
    summary(metrics["probability_of_improvement"])


def _report_rows(metrics: dict[str, Any]) -> tuple[list[str], list[list[str]]]:
    """The header and rows of one experiment: target, baseline, then each ``compare`` arm."""
    if not isinstance(metrics, dict):
        raise TypeError("the metrics are not an object")
    main = metrics["target_vs_baseline"]
    _check_metrics(main)
    extra = sorted(k[: -len("_vs_baseline")] for k in metrics if k.endswith("_vs_baseline") and k != "target_vs_baseline")
    for arm in extra:
        _check_metrics(metrics[f"{arm}_vs_baseline"])
    header = ["metric", "target", "baseline", *extra]
    rows = [[label, metric_text(main["target"][key], form="detail"), metric_text(main["baseline"][key], form="detail"),
             *(metric_text(metrics[f"{arm}_vs_baseline"]["target"][key], form="detail") for arm in extra)]
            for key, label in _REPORT_ROWS]
    rows.append(["transfer ratio (vs baseline)", metric_text(main["transfer_ratio"], 3, "detail"), "",
                 *(metric_text(metrics[f"{arm}_vs_baseline"]["transfer_ratio"], 3, "detail") for arm in extra)])
    rows.append(["P(run beats a baseline run)", metric_text(main["probability_of_improvement"], 2, "detail"), "",
                 *(metric_text(metrics[f"{arm}_vs_baseline"]["probability_of_improvement"], 2, "detail") for arm in extra)])
    return header, rows


def _report(args: argparse.Namespace) -> int:
    from semiotics.cli.output import out
    from semiotics.files import read_output_json

    for d in args.dirs:
        path = Path(d) / "metrics.json"
        try:
            metrics: Any = read_output_json(path)
            header, rows = _report_rows(metrics)
            threshold = metrics["target_vs_baseline"]["threshold"]
        except OSError as err:
            raise ConfigurationError(f"cannot read {path}: {err.strerror or err}") from None
        except (ValueError, KeyError, TypeError, RecursionError) as err:
            raise DataError(f"{path}: not the metrics of an experiment "
                            f"({type(err).__name__}: {str(err)[:100]})") from None
        name = Path(d).name
        caption = ("mean [95% t interval] (boot: 95% percentile bootstrap of runs; IQM: rliable); transfer "
                   "ratio: delta-method t interval, bootstrap of pairs; P: two-sample stratified bootstrap")
        differences = _difference_rows(metrics["target_vs_baseline"])
        diff_header = ["target - baseline (paired by seed)", "mean [95% paired t]", "bootstrap of pairs"]
        if args.format == "markdown":
            out(f"**{name}** (threshold {threshold:.1f} food/episode)\n\n"
                f"| {' | '.join(header)} |\n|{'---|' * len(header)}\n")
            out("".join(f"| {' | '.join(row)} |\n" for row in rows) + f"\n{caption}\n\n")
            if differences:
                out(f"| {' | '.join(diff_header)} |\n|{'---|' * 3}\n"
                    + "".join(f"| {' | '.join(row)} |\n" for row in differences) + "\n")
        else:
            out(f"{name}\n" + table(rows, header) + caption + "\n\n")
            if differences:
                out(table(differences, diff_header) + "\n")
    return 0


def _difference_rows(main: dict[str, Any]) -> list[list[str]]:
    """Target minus baseline of each metric, paired run by run (metrics.json's ``difference``; older
    files without it give no rows)."""
    found = main.get("difference")
    if not isinstance(found, dict):
        return []
    rows = []
    for key, label in _REPORT_ROWS:
        d = found.get(key)
        if not isinstance(d, dict) or not all(isinstance(d.get(k), (int, float)) for k in
                                              ("mean", "ci_low", "ci_high", "boot_low", "boot_high")):
            continue
        rows.append([label, f"{d['mean']:+.1f} [{d['ci_low']:+.1f}, {d['ci_high']:+.1f}]",
                     f"[{d['boot_low']:+.1f}, {d['boot_high']:+.1f}]"])
    return rows

COMMANDS = (
    Command("render", "draw a world (text, png) or animate an agent in it (gif)", _render_args, _render),
    Command("run", "run experiments, transfer and team: curves.csv, metrics.json, curves.png, config.json per "
                   "experiment", run_arguments, _run),
    Command("sweep", "a grid of overrides, each cell a full experiment, run by run (locally or on Dask): "
                     "sweep.csv, summary.csv, sweep.json, and plots of a transfer experiment", _sweep_args, _sweep),
    Command("plot", "redraw an experiment's curves from curves.csv, or overlay several experiments", _plot_args, _plot,
            reads_sign=False),
    Command("transfer", "transfer a saved source table to a target agent (Eq. 5 or 6)", _transfer_args, _transfer),
    Command("report", "metric tables (mean, 95% t and bootstrap intervals, IQM) from experiments' metrics.json", _report_args, _report,
            reads_sign=False),
)
