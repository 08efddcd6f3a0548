"""The command line's contract: every command, every option it declares, runs.

The list of commands comes from the parser (``semiotics.cli.COMMANDS``), so a
new command without cases here fails :func:`test_every_command_has_cases`; the
options come from the parser too (the reference pages are generated from it),
so an option that no succeeding case runs fails
:func:`test_every_option_runs`. The documented command table (the CLI
reference page, else the README's) lists the same commands. Each case runs the
command on the files of ``examples/`` with a tiny budget and checks its exit
status and its output.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import re
import subprocess
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import pytest

from semiotics.cli import COMMANDS, build_parser, main
from tests.conftest import ROOT

EXAMPLES = ROOT / "examples"
PAPER = str(EXAMPLES / "paper.sign")
TRANSITIONS = str(Path(__file__).resolve().parent / "data" / "typeB.transitions.npz")
BEYOND = str(EXAMPLES / "beyond.sign")
MEANING = str(EXAMPLES / "meaning.sign")
TEAM = str(EXAMPLES / "team.sign")
FIG4 = ("--experiment", "fig4", "--runs", "2", "--steps", "2000", "--episode", "1000")
SWEEP = ("--experiment", "fig4", "--grid", "learner.greedy.alpha=0.1,0.3", "--set", "experiment.fig4.steps=2000",
         "--runs", "2")


@dataclass(frozen=True)
class Case:
    """One command line, its exit status and what its output must hold."""

    argv: tuple[str, ...]
    status: int = 0
    expect: str | Callable[[str, str, Path], bool] = ""
    needs: str | None = None  # an optional module the case needs (skipped without it)

    def check(self, out: str, err: str, work: Path) -> bool:
        if callable(self.expect):
            return self.expect(out, err, work)
        return self.expect in (out if self.status == 0 else err)


def _png(path: str) -> Callable[[str, str, Path], bool]:
    return lambda out, err, work: (work / path).read_bytes().startswith(b"\x89PNG")


def _gif(path: str) -> Callable[[str, str, Path], bool]:
    return lambda out, err, work: (work / path).read_bytes()[:6] in (b"GIF89a", b"GIF87a")


def _json_answers(out: str, err: str, work: Path) -> bool:
    data = json.loads(out)
    return data[0]["query"] == "corresponds(typeB, ?t, typeA, ?s)" and len(data[0]["answers"]) == 5


def _run_outputs(out: str, err: str, work: Path) -> bool:
    d = work / "fresh" / "fig4"
    names = {p.name for p in d.iterdir()}
    return {"curves.csv", "metrics.json", "curves.png", "config.json", "tables"} <= names and "fig4" in out


#: Cases per command: the argv after ``semiotics`` ({W} is the working directory with a run's outputs).
CASES: dict[str, list[Case]] = {
    "check": [
        Case(("check", PAPER, BEYOND), 0, "beyond.sign: ok: 33 signs"),
        Case(("check", "{W}/bad.sign"), 1, "bad.sign:1:6: error: unexpected '{'"),
    ],
    "graph": [
        Case(("graph", PAPER), 0, "<graphml"),
        Case(("graph", PAPER, "--format", "graphml", "-o", "{W}/g.graphml"), 0,
             lambda o, e, w: b"<graphml" in (w / "g.graphml").read_bytes()),
        Case(("graph", PAPER, "--format", "gexf"), 0, "<gexf"),
        Case(("graph", PAPER, "--format", "json"), 0, '"nodes"'),
        Case(("graph", PAPER, "--format", "dot", "--derived"), 0, "corresponds"),
        Case(("graph", PAPER, "-o", "{W}/g.png"), 0, _png("g.png")),
        Case(("graph", PAPER, "--format", "json", "-o", "{W}/bad.sign"), 1, "bad.sign' exists; not replaced"),
        Case(("graph", PAPER, "-o", "{W}/g2.png", "--force"), 0, _png("g2.png")),
        Case(("graph", PAPER, "-o", "{W}/g.svg"), 1, "supported extensions: .graphml, .gexf, .json, .dot, .png"),
    ],
    "signs": [Case(("signs", PAPER), 0, "S1, S2, S3, S4, S5")],
    "query": [
        Case(("query", PAPER), 0, "query shares(typeB, typeA, ?x)."),
        Case(("query", PAPER, "corresponds(typeB, ?t, typeA, ?s)", "--json"), 0, _json_answers),
        Case(("query", PAPER, "corresponds(typeB, S2, typeA, S2)", "--explain"), 0, "by rule"),
        Case(("query", PAPER, "corresponds(typeB, S6, typeA, S6)", "--whynot"), 0, "does not hold"),
        Case(("query", BEYOND, "corresponds(compass, ?t, typeA, ?s)", "--mapping", "by_cell"), 0, "N   S2"),
        Case(("query", BEYOND, "corresponds(compass, ?t, typeA, ?s)", "--explain", "--mapping", "by_cell"), 0,
             "corresponds_by_cell(compass, N, typeA, S2)"),
        Case(("query", PAPER, "action_corresponds(left, ?s)", "--actions", "by_move"), 0, "left"),
        Case(("query", PAPER, "nothere(?x)"), 1, "unknown predicate 'nothere'"),
        Case(("query", PAPER, "corresponds(typeB, ?t, typeA, ?s)", "--mapping", "nothere"), 1,
             "unknown correspondence 'nothere'"),
    ],
    "generates": [
        Case(("generates", PAPER, "--source", "typeA", "--target", "typeB", "--state", "@,F,0,0,0", "--limit", "2"),
             0, "@,F,0,0,0,F,F,F,F\n@,F,0,0,0,F,F,F,#\n"),
        Case(("generates", PAPER, "--source", "typeA", "--target", "typeB", "--state", "@,F,0,0,0", "--count"), 0,
             "81\n"),
        Case(("generates", PAPER, "--source", "typeA", "--target", "typeB", "--count"), 0,
             "81 target states; 6561 source states in all (of 6561)"),
        Case(("generates", BEYOND, "--source", "typeA", "--target", "compass", "--mapping", "by_cell",
              "--actions", "by_move", "--state", "@,F,0,0,0", "--count"), 0, "81\n"),
        Case(("generates", PAPER, "--source", "typeB", "--target", "typeA", "--unmatched", "broadcast",
              "--state", "@,F,0,0,0,0,0,0,0", "--count"), 0, "1\n"),
        Case(("generates", PAPER, "--source", "typeA", "--target", "typeB"), 1, "give --state"),
    ],
    "mapping": [
        Case(("mapping", PAPER, "--source", "typeA", "--target", "typeB"), 0, "free source sensors"),
        Case(("mapping", PAPER, "--source", "typeA", "--target", "typeB", "--explain"), 0, "by rule"),
        Case(("mapping", BEYOND, "--source", "typeA", "--target", "compass", "--mapping", "by_cell",
              "--actions", "by_move"), 0, "by corresponds_by_cell"),
        Case(("mapping", PAPER, "--source", "typeB", "--target", "typeA", "--unmatched", "broadcast"), 0,
             "no source sensor (broadcast"),
        Case(("mapping", PAPER, "--source", "typeB", "--target", "typeA"), 1, "have no corresponding sensor"),
        Case(("mapping", PAPER, "--source", "typeA", "--target", "typeB", "--mapping", "slot"), 1,
             "'slot' has 3 arguments; a correspondence has 4"),
    ],
    "meaning": [
        Case(("meaning", MEANING, "--agent", "carefulB", "--state", "@,#,0,0,0", "--explain"), 0, "cannot"),
        Case(("meaning", MEANING, "--agent", "carefulB", "--world", "paper", "--json"), 0, lambda o, e, w: isinstance(json.loads(o), dict)),
        Case(("meaning", MEANING, "--agent", "carefulB", "--world", "nothere"), 1, "unknown world 'nothere'"),
        Case(("meaning", MEANING, "--agent", "carefulB", "--state", "@,X,0,0,0"), 1, "cannot read 'X'"),
    ],
    "render": [
        Case(("render", PAPER, "--world", "paper"), 0, "#"),
        Case(("render", PAPER, "--world", "paper", "--agent", "typeB", "--steps", "5", "--seed", "3",
              "-o", "{W}/w.png"), 0, _png("w.png")),
        Case(("render", PAPER, "--world", "paper", "--agent", "typeA", "--view", "-o", "{W}/v.png"), 0, _png("v.png")),
        Case(("render", PAPER, "--world", "paper", "--agent", "typeA", "--view", "-o", "{W}/v.png", "--force"), 0,
             _png("v.png")),
        Case(("render", PAPER, "--world", "paper", "--agent", "typeB", "--table", "{W}/results/fig4/tables/target.npz",
              "--run", "1", "--steps", "4", "--fps", "5", "-o", "{W}/a.gif"), 0, _gif("a.gif")),
        Case(("render", PAPER, "--world", "paper", "--agent", "typeB", "--table",
              "{W}/results/fig4/tables/target.npz", "-o", "{W}/b.png"), 1, "choose one with --run K"),
        Case(("render", PAPER, "--world", "paper", "--view"), 1, "--view draws one state"),
        Case(("render", PAPER, "--world", "paper", "--view", "-o", "{W}/v.gif"), 1, "does not apply to a .gif"),
        Case(("render", PAPER, "--world", "paper", "--fps", "5", "-o", "{W}/f.png"), 1, "--fps applies to a .gif"),
        Case(("render", PAPER, "--world", "paper", "-o", "{W}/w.jpg"), 1, "supported extensions: .png, .gif"),
    ],
    "run": [
        Case(("run", PAPER, *FIG4, "--seed", "5", "--out", "{W}/fresh", "--save-tables", "--jobs", "1",
              "--force-jobs"), 0,
             _run_outputs),
        Case(("run", PAPER, *FIG4, "--out", "{W}/results", "--resume", "--strict", "--save-tables", "-q"), 0,
             lambda o, e, w: o == "" and (w / "results" / "fig4" / "metrics.json").is_file()),
        Case(("run", PAPER, "-e", "fig4", "--runs", "2", "--steps", "2000", "-o", "{W}/short", "--quiet"), 0,
             lambda o, e, w: o == "" and (w / "short" / "fig4" / "metrics.json").is_file()),
        Case(("run", PAPER, *FIG4, "--out", "{W}/reps", "--replicate", "2"), 0, "fig4 pooled"),
        Case(("run", PAPER, *FIG4, "--out", "{W}/steps", "--save-transitions", "-q"), 0,
             lambda o, e, w: sorted(p.name for p in (w / "steps" / "fig4" / "transitions").iterdir())
             == ["baseline.transitions.npz", "source.transitions.npz", "target.transitions.npz"]),
        Case(("run", PAPER, "--experiment", "nothere", "--out", "{W}/none"), 1, "unknown experiment 'nothere'"),
        Case(("run", PAPER, *FIG4[:4], "--steps", "1500", "--out", "{W}/none"), 1, "not a whole number of episodes"),
        Case(("run", PAPER, *FIG4, "--out", "{W}/bad.sign/res"), 1, "cannot make the output directory"),
        Case(("run", PAPER, *FIG4, "--set", "learner.greedy.alpha=0.3", "--out", "{W}/set", "-q"), 0,
             lambda o, e, w: '"learner.greedy.alpha": "0.3"' in (w / "set" / "fig4" / "config.json").read_text()),
        Case(("run", PAPER, *FIG4, "--set", "learner.greedy.alpha=0.2", "--out", "{W}/set", "-q"), 1,
             "holds results of other settings (not replaced): learners.greedy.alpha: 0.3 -> 0.2"),
        Case(("run", PAPER, *FIG4, "--set", "learner.greedy.alpha=0.2", "--out", "{W}/set", "--force", "-q"), 0,
             lambda o, e, w: '"learner.greedy.alpha": "0.2"' in (w / "set" / "fig4" / "config.json").read_text()),
        Case(("run", PAPER, *FIG4, "--set", "learner.greedy.alfa=0.3", "--out", "{W}/none"), 1,
             "--set learner.greedy.alfa=0.3: error: unknown setting 'alfa' of learner 'greedy' (did you mean 'alpha'?)"),
    ],
    "sweep": [
        Case(("sweep", PAPER, *SWEEP, "--out", "{W}/sweep", "--jobs", "1", "-q"), 0,
             lambda o, e, w: (w / "sweep" / "summary.csv").is_file() and (w / "sweep" / "sweep.json").is_file()),
        Case(("sweep", PAPER, *SWEEP, "--out", "{W}/sweep", "--resume"), 0, "transfer ratio"),
        Case(("sweep", PAPER, *SWEEP, "--out", "{W}/sweep_workers", "--workers", "1", "-q"), 0,
             lambda o, e, w: (w / "sweep_workers" / "sweep.csv").read_text() == (w / "sweep" / "sweep.csv").read_text(),
             needs="distributed"),
        Case(("sweep", PAPER, "-o", "{W}/sweep_short", "-e", "fig4", "--grid", "learner.greedy.alpha=0.1",
              "--runs", "2", "--set", "experiment.fig4.steps=2000", "--quiet"), 0,
             lambda o, e, w: o == "" and (w / "sweep_short" / "sweep.csv").is_file()),
        Case(("sweep", PAPER, "-o", "{W}/sweep_short", "-e", "fig4", "--grid", "learner.greedy.alpha=0.1",
              "--set", "learner.greedy.gamma=0.8", "--set", "experiment.fig4.steps=2000", "--runs", "2", "--force",
              "-q"), 0,
             lambda o, e, w: (w / "sweep_short" / "sweep.csv").is_file()),
        Case(("sweep", PAPER, *SWEEP, "--out", "{W}/sweep_cluster", "--scheduler", "{S}", "-q"), 0,
             lambda o, e, w: (w / "sweep_cluster" / "sweep.csv").read_text() == (w / "sweep" / "sweep.csv").read_text(),
             needs="distributed"),
        Case(("sweep", PAPER, "--experiment", "fig4", "--grid", "learner.greedy.alfa=0.1", "--out", "{W}/none"), 1,
             "--grid learner.greedy.alfa=0.1: error: unknown setting 'alfa'"),
    ],
    "team": [
        Case(("team", TEAM, "-e", "pair", "--runs", "2", "--steps", "1000", "--seed", "1", "-o", "{W}/team", "-q"), 0,
             lambda o, e, w: (w / "team" / "pair" / "curves.csv").is_file()),
        Case(("team", TEAM, "--experiment", "pair", "--runs", "2", "--steps", "1000", "--out", "{W}/team_long",
              "--quiet"), 0, lambda o, e, w: o == "" and (w / "team_long" / "pair" / "curves.csv").is_file()),
        Case(("team", TEAM, "-e", "nothere", "-o", "{W}/team"), 1, "nothere"),
        Case(("team", TEAM, "-e", "pair", "--runs", "2", "--steps", "1000", "-o", "{W}/team_steps", "--save-transitions",
              "-q"), 0,
             lambda o, e, w: sorted(p.name for p in (w / "team_steps" / "pair" / "transitions").iterdir())
             == ["typea_0.transitions.npz", "typeb_0.transitions.npz"]),
        Case(("team", TEAM, "-e", "pair", "--runs", "2", "--steps", "1000", "--episode", "500", "--jobs", "1", "--save-tables",
              "--set", "experiment.pair.seed=3", "-o", "{W}/team_all", "-q"), 0,
             lambda o, e, w: (w / "team_all" / "pair" / "curves.csv").is_file()),
        Case(("team", TEAM, "-e", "pair", "--runs", "2", "--steps", "1000", "--episode", "500", "--save-tables", "--set", "experiment.pair.seed=3",
              "-o", "{W}/team_all", "--resume", "--strict", "-q"), 0,
             lambda o, e, w: (w / "team_all" / "pair" / "curves.csv").is_file()),
        Case(("team", TEAM, "-e", "pair", "--runs", "2", "--steps", "1000", "--episode", "500", "--jobs", "2", "--force-jobs", "-o", "{W}/team_all", "--force", "-q"), 0,
             lambda o, e, w: '"seed": 3' not in (w / "team_all" / "pair" / "config.json").read_text()),
    ],
    "plot": [
        Case(("plot", "{W}/results/fig4", "-o", "{W}/p.png"), 0, _png("p.png")),
        Case(("plot", "{W}/results/fig4", "-o", "{W}/p.png", "--force"), 0, _png("p.png")),
        Case(("plot", "{W}/results/fig4", "-o", "{W}/results/fig4/curves.csv", "--force"), 1,
             "it is an input of the command (DIR); not replaced"),
        Case(("plot", "{W}/results/fig4", "--smooth", "2"), 0,
             lambda o, e, w: o.startswith(f"{w}/results/fig4/curves.png: curves of source, target, baseline")),
        Case(("plot", "{W}/results/fig4", "--smooth", "0", "-o", "{W}/p0.png"), 2,
             "argument --smooth: must be positive, not 0"),
        Case(("plot", "{W}/results/fig4", "{W}/results/fig4", "-o", "{W}/o.png"), 0, _png("o.png")),
        Case(("plot", "{W}/results/fig4", "-o", "{W}/p.svg"), 1, "supported extensions: .png"),
    ],
    "report": [
        Case(("report", "{W}/results/fig4"), 0, "| metric | target | baseline |"),
        Case(("report", "{W}/results/fig4", "--format", "text"), 0, "transfer ratio"),
        Case(("report", "{W}/results/fig4", "--format", "markdown"), 0, "**fig4**"),
        Case(("report", "{W}/nothere"), 1, "cannot read"),
    ],
    "compare": [
        Case(("compare", "{W}/results/fig4", "{W}/results/fig4:baseline"), 0, "paired by seed: 2 pairs"),
        Case(("compare", "{W}/results/fig4", "{W}/results/fig4:source", "--metric", "jumpstart", "--equivalence", "5",
              "--resamples", "200", "--seed", "1"), 0, "TOST on jumpstart, bound +/-5"),
        Case(("compare", "{W}/results/fig4", "{W}/results/fig4:baseline", "--unpaired", "--json"), 0,
             lambda o, e, w: json.loads(o)["paired"] is False),
        Case(("compare", "{W}/results/fig4", "{W}/results/fig4:baseline", "--paired"), 0, "paired by seed: 2 pairs"),
        Case(("compare", "{W}/results/fig4", "{W}/results/fig4:source", "--paired"), 1, "share no seeds"),
        Case(("compare", "{W}/results/fig4", "{W}/results/fig4:nothere"), 1, "no arm 'nothere'"),
        Case(("compare", "{W}/results/fig4", "{W}/nothere"), 1, "curves.csv: error: not found"),
        Case(("compare", "{W}/results/fig4", "{W}/results/fig4", "--metric", "speed"), 2, "invalid choice"),
    ],
    "transfer": [
        Case(("transfer", PAPER, "--source", "typeA", "--target", "typeB", "--table",
              "{W}/results/fig4/tables/source.npz", "--method", "weighted", "--learner", "greedy", "--seed", "1",
              "--world", "paper", "-o", "{W}/t.npz"), 0, "typeB table (2, 1, 3, 3, 3, 3, 5) from typeA (weighted)"),
        Case(("transfer", PAPER, "--source", "typeA", "--target", "typeB", "--table",
              "{W}/results/fig4/tables/source.npz", "-o", "{W}/t.npz", "--force"), 0, "typeB table"),
        Case(("transfer", PAPER, "--source", "typeA", "--target", "typeB", "--table",
              "{W}/results/fig4/tables/source.npz", "-o", "{W}/results/fig4/tables/source.npz", "--force"), 1,
             "it is an input of the command (TABLE); not replaced"),
        Case(("transfer", PAPER, "--source", "typeA", "--target", "typeB", "--table", "{W}/nothere.npz",
              "-o", "{W}/t2.npz"), 1, "no such table file"),
        Case(("transfer", PAPER, "--source", "typeA", "--target", "typeB", "--table",
              "{W}/results/fig4/tables/source.npz", "-o", "{W}/t.txt"), 1, "supported extensions: .npz"),
    ],
    "experience": [
        Case(("experience", PAPER, "--agent", "typeA", "--table", "{W}/results/fig4/tables/source.npz", "--run", "1",
              "facts"), 0, "value(typeA, "),
        Case(("experience", PAPER, "--agent", "typeA", "--table", "{W}/results/fig4/tables/source.npz",
              "rules", "--max-rules", "3"), 0, "prefer("),
        Case(("experience", PAPER, "rules", "--agent", "typeA", "--table", "{W}/results/fig4/tables/source.npz",
              "--run", "0", "--world", "paper", "--max-rules", "3", "--min-support", "1", "--sign", "mine",
              "--target", "typeB", "--mapping", "by_name", "--actions", "by_name", "--plot", "{W}/fid.png",
              "--output", "{W}/rules.sign"), 0,
             lambda o, e, w: "into typeB:" in o and "sign mine" in (w / "rules.sign").read_text()
             ),
        Case(("experience", PAPER, "rules", "--agent", "typeA", "--table", "{W}/results/fig4/tables/source.npz",
              "--run", "0", "--max-rules", "3", "--plot", "{W}/fid.png", "--output", "{W}/rules.sign", "--force"), 0,
             lambda o, e, w: "prefer(" in (w / "rules.sign").read_text()
             and (w / "fid.png").read_bytes().startswith(b"\x89PNG")),
        Case(("experience", PAPER, "--agent", "typeA", "--table", "{W}/results/fig4/tables/source.npz", "--run", "9",
              "facts"), 1, "run"),
        Case(("experience", PAPER, "confirm", "--agent", "typeB", "--transitions", TRANSITIONS, "--team"), 0,
             "with teammates"),
        Case(("experience", PAPER, "--agent", "typeB", "--transitions", TRANSITIONS, "--run", "1", "facts"), 0,
             "transition(typeB, "),
        Case(("experience", PAPER, "rules", "--agent", "typeB", "--transitions", TRANSITIONS, "--min-precision", "0.95",
              "--max-rules", "4", "--min-support", "2", "--sign", "learned", "--output", "{W}/learned.sign"), 0,
             lambda o, e, w: "signs confirmed" in o and "sign learned" in (w / "learned.sign").read_text()),
        Case(("experience", PAPER, "rules", "--agent", "typeB", "--transitions", TRANSITIONS, "--min-precision", "2"),
             2, "argument --min-precision: must be in (0, 1], not 2"),
        Case(("experience", PAPER, "--agent", "typeA", "--transitions", TRANSITIONS, "facts"), 1,
             "the transitions are of typeB"),
    ],
    "dynamics": [
        Case(("dynamics", PAPER, "--agent", "typeA"), 0, "stay    9.00 of 9"),
        Case(("dynamics", PAPER, "--agent", "typeB", "--max-seconds", "120", "--max-facts", "1000000",
              "--include-path", str(EXAMPLES)), 0, "stay    5.00 of 5"),
        Case(("dynamics", PAPER, "--agent", "typeB", "--world", "paper", "--state", "@,F,0,0,0", "--action", "up",
              "--explain"), 0, "reward(1)  by rule reward(1) :- does(?a)"),
        Case(("dynamics", PAPER, "--agent", "typeB", "--state", "@,#,0,0,0", "--action", "up", "--json"), 0,
             lambda o, e, w: json.loads(o)["next"]["S2"] == "obstacle" and json.loads(o)["reward"] == 0),
        Case(("dynamics", TEAM, "--agent", "typeB", "--team", "--json"), 0,
             lambda o, e, w: json.loads(o)["actions"][0]["sensors_determined"] == 3.5),
        Case(("dynamics", PAPER, "--agent", "typeB", "--state", "@,X,0,0,0", "--action", "up"), 1, "cannot read 'X'"),
        Case(("dynamics", PAPER, "--agent", "typeB", "--state", "@,F,0,0,0", "--action", "jump"), 1,
             "'jump' is not an action of 'typeB'"),
        Case(("dynamics", PAPER, "--agent", "typeB", "--world", "nothere"), 1, "unknown world 'nothere'"),
        Case(("dynamics", PAPER, "--agent", "typeB", "--explain"), 1, "--explain needs --state and --action"),
        Case(("dynamics", "{W}/bad.sign", "--agent", "typeB"), 1, "bad.sign:1:6: error: unexpected '{'"),
    ],
    "pddl": [
        Case(("pddl", PAPER, "--agent", "xy", "--task", "collect:3", "--seed", "1", "-o", "{W}/pddl1"), 0,
             lambda o, e, w: "(:action up" in (w / "pddl1" / "domain.pddl").read_text()
             and "(visited x8_y6)" in (w / "pddl1" / "problem.pddl").read_text()),
        Case(("pddl", PAPER, "--agent", "typeB", "--world", "paper", "--task", "reach:@,F,0,0,0", "--from", "@,0,0,0,0",
              "--unknown", "any", "--out", "{W}/pddl2", "--force", "--max-seconds", "60"), 0,
             "81 states, 5760 transitions, unknown readings: any"),
        Case(("pddl", PAPER, "--agent", "typeB", "--task", "collect:2", "-o", "{W}/pddl3"), 1,
             "a collect task needs a problem-space agent"),
        Case(("pddl", PAPER, "--agent", "xy", "--task", "eat:2", "-o", "{W}/pddl3"), 2, "'eat:2' is not a task"),
        Case(("pddl", "{W}/bad.sign", "--agent", "xy", "--task", "collect:1", "-o", "{W}/pddl3"), 1,
             "bad.sign:1:6: error: unexpected '{'"),
    ],
    "plan": [
        Case(("plan", PAPER, "--agent", "xy", "--task", "collect:3", "--seed", "1", "--search", "astar",
              "--max-nodes", "100000"), 0, "plan length 8 ("),
        Case(("plan", PAPER, "--agent", "typeB", "--task", "reach:@,F,0,0,0", "--from", "@,0,0,0,0", "--unknown", "any",
              "--explain"), 0, "assumed next(S2, food): the model does not know it"),
        Case(("plan", PAPER, "--agent", "xy", "--world", "paper", "--task", "reach:0,0", "--json"), 0,
             lambda o, e, w: json.loads(o)["solved"] and json.loads(o)["length"] == len(json.loads(o)["plan"])),
        Case(("plan", PAPER, "--agent", "xy", "--task", "collect:5", "--max-nodes", "10"), 1, "the node limit"),
        Case(("plan", PAPER, "--agent", "typeB", "--task", "reach:@,F,0,0,0"), 1, "needs a start observation"),
        Case(("plan", PAPER, "--agent", "typeB", "--task", "reach:@,X,0,0,0", "--from", "@,0,0,0,0"), 1,
             "cannot read 'X'"),
        Case(("plan", PAPER, "--agent", "xy", "--task", "collect:1", "--search", "dfs"), 2, "invalid choice"),
    ],
    "format": [
        Case(("format", PAPER), 0, "experiment fig4 {"),
        Case(("format", PAPER, "-o", "{W}/f.sign"), 0, lambda o, e, w: "sign typeA" in (w / "f.sign").read_text()),
        Case(("format", PAPER, "-o", "{W}/f2.sign", "--force"), 0,
             lambda o, e, w: "sign typeA" in (w / "f2.sign").read_text()),
        Case(("format", "{W}/bad.sign", "-o", "{W}/bad.sign", "--force"), 1,
             "it is an input of the command (FILE); not replaced"),
    ],
}


def _parser_commands() -> list[str]:
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return list(sub.choices)


def _documented_commands() -> set[str]:
    """The commands of the command-line reference, as the docs build generates it (docs/gen_cli.py)."""
    spec = importlib.util.spec_from_file_location("gen_cli", ROOT / "docs" / "gen_cli.py")
    assert spec is not None and spec.loader is not None
    gen_cli = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(gen_cli)
    text = gen_cli.render_commands()
    return {m.group(1) for m in re.finditer(r"^#+ `semiotics (\w+)`", text, re.MULTILINE)}


def _command_parsers() -> dict[str, argparse.ArgumentParser]:
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(sub.choices)


#: Options every command that reads .sign files takes: run by test_load_options_everywhere.
LOAD_OPTIONS = ("--include-path", "--max-facts", "--max-seconds")


def _options(command: str) -> list[tuple[str, ...]]:
    """Each option of a command, as its spellings (help and the load options left out)."""
    return [tuple(a.option_strings) for a in _command_parsers()[command]._actions
            if a.option_strings and a.dest != "help" and a.option_strings[0] not in LOAD_OPTIONS]


@pytest.fixture(scope="module")
def work(tmp_path_factory):
    """A directory with one tiny run's outputs (tables saved) and a bad file."""
    w = tmp_path_factory.mktemp("contract")
    (w / "bad.sign").write_text("sign {\n")
    assert main(["run", PAPER, *FIG4, "--out", str(w / "results"), "--save-tables", "-q"]) == 0
    return w


def test_every_command_has_cases():
    assert _parser_commands() == [c.name for c in COMMANDS]
    assert sorted(CASES) == sorted(c.name for c in COMMANDS)


def test_every_command_is_documented():
    assert sorted(_documented_commands()) == sorted(c.name for c in COMMANDS)


@pytest.mark.parametrize("command", [c.name for c in COMMANDS])
def test_every_option_runs(command):
    exercised = {arg for case in CASES[command] if case.status == 0 for arg in case.argv}
    missing = [spellings for spellings in _options(command) if not exercised & set(spellings)]
    assert not missing, f"'semiotics {command}' declares {missing} but no succeeding case runs them"


@pytest.fixture(scope="module")
def scheduler():
    """The address of an in-process Dask cluster ({S} in a case), started only for the cases that use it."""
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None) as cluster:
        yield cluster.scheduler_address


@pytest.mark.parametrize("case", [c for cases in CASES.values() for c in cases], ids=lambda c: " ".join(c.argv)[:70])
def test_case(case, work, capsys, request):
    if case.needs:
        pytest.importorskip(case.needs)
    address = request.getfixturevalue("scheduler") if "{S}" in case.argv else ""
    argv = [a.replace("{W}", str(work)).replace("{S}", address) for a in case.argv]
    try:
        status = main(argv)
    except SystemExit as exit_:
        status = int(exit_.code or 0)
    out, err = capsys.readouterr()
    assert "Traceback" not in err
    assert status == case.status, err
    assert case.check(out, err, work), (out[-2000:], err[-2000:])


@pytest.mark.parametrize("command", [c.name for c in COMMANDS])
def test_every_command_help_exits_0(command, capsys):
    with pytest.raises(SystemExit) as info:
        main([command, "--help"])
    assert info.value.code == 0
    assert capsys.readouterr().out.startswith(f"usage: semiotics {command}")


@pytest.mark.parametrize("flag", ["--help", "-h"])
def test_top_level_help_exits_0(flag):
    proc = subprocess.run([sys.executable, "-m", "semiotics", flag], capture_output=True, text=True, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr
    for command in COMMANDS:
        assert command.name in proc.stdout
