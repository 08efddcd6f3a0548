"""``semiotics compare``: two sets of runs, paired by seed when they share seeds (see semiotics.learning.compare)."""

from __future__ import annotations

import argparse
import json
import math
from typing import TYPE_CHECKING

from semiotics.cli.options import int_range, natural_int, positive_float
from semiotics.cli.output import Command, out, table

if TYPE_CHECKING:
    from semiotics.learning.compare import Comparison

__all__ = ["COMMANDS", "comparison_text", "METRIC_CHOICES"]

#: The metrics of semiotics.learning.compare.METRICS (named here: the parser imports no numerics).
METRIC_CHOICES = ("area", "jumpstart", "asymptote", "threshold")


def _compare_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("a", metavar="DIR_A[:ARM]", help="an experiment's output folder (or a folder of replicates); "
                                                   "ARM defaults to target")
    p.add_argument("b", metavar="DIR_B[:ARM]", help="the folder compared with (B in A - B)")
    p.add_argument("--metric", default="area", choices=METRIC_CHOICES,
                   help="the metric of P(A beats B) and of --equivalence: area (default), jumpstart, asymptote, "
                        "threshold")
    p.add_argument("--equivalence", type=positive_float, metavar="DELTA",
                   help="two one-sided t tests: is |A - B| < DELTA on --metric (in its units)?")
    pairing = p.add_mutually_exclusive_group()
    pairing.add_argument("--paired", action="store_true", help="refuse to compare unless the runs pair by seed")
    pairing.add_argument("--unpaired", action="store_true", help="compare as independent samples even if seeds match")
    p.add_argument("--resamples", type=int_range(100, 100_000), default=2000, metavar="N", help="bootstrap resamples (default 2000)")
    p.add_argument("--seed", type=natural_int, default=0, metavar="N", help="bootstrap seed (default 0)")
    p.add_argument("--json", action="store_true", help="print the comparison as JSON")


def _interval(low: float, high: float, digits: int) -> str:
    return f"[{low:+.{digits}f}, {high:+.{digits}f}]" if math.isfinite(low) else "[n/a]"


def comparison_text(c: Comparison, digits: int = 2) -> str:
    """The comparison as plain text: pairing, a table of differences, P(A > B) and TOST."""
    rows = []
    for name, d in c.differences.items():
        mean_a, mean_b = c.means[name]
        rows.append((name, f"{mean_a:.{digits}f}", f"{mean_b:.{digits}f}", f"{d.mean:+.{digits}f}",
                     _interval(d.ci_low, d.ci_high, digits), _interval(d.boot_low, d.boot_high, digits)))
    t_name = "paired t" if c.paired else "Welch t"
    boot = "bootstrap of pairs" if c.paired else "two-sample bootstrap"
    lines = [f"A: {c.a} ({c.n_a} runs)", f"B: {c.b} ({c.n_b} runs)", c.pairing, "",
             table(rows, ("metric", "mean A", "mean B", "A - B", f"95% {t_name}", f"95% {boot}")),
             f"area: food over all episodes; asymptote: mean of the last 10% of episodes; threshold: episodes "
             f"until the 5-episode moving average reaches {c.threshold:.2f} (90% of B's asymptote; lower is "
             "better; never reached counts episodes + 1)", ""]
    from semiotics.learning.compare import LOWER_IS_BETTER

    p = c.improvement
    better = "fewer episodes" if c.improvement_metric in LOWER_IS_BETTER else "more"
    lines.append(f"P(a run of A beats a run of B on {c.improvement_metric}, {better}; ties half): {p.mean:.3f} "
                 f"{_interval(p.ci_low, p.ci_high, 3).replace('+', '')} (95% two-sample stratified bootstrap, "
                 "rliable)")
    if c.equivalence is not None:
        e = c.equivalence
        verdict = "equivalent" if e.equivalent else "not shown equivalent"
        lines.append(f"TOST on {c.equivalence_metric}, bound +/-{e.delta:g}: {verdict} (p = {e.p_value:.4f}; "
                     f"{100 * (1 - 2 * e.alpha):.0f}% {t_name} interval {_interval(e.low, e.high, digits)})")
    return "\n".join(lines) + "\n"



def _compare(args: argparse.Namespace) -> int:
    from semiotics.learning.compare import compare_runs, load_runs, parse_operand

    a = load_runs(*parse_operand(args.a))
    b = load_runs(*parse_operand(args.b))
    paired = True if args.paired else False if args.unpaired else None
    c = compare_runs(a, b, paired=paired, improvement=args.metric, equivalence_bound=args.equivalence,
                     resamples=args.resamples, seed=args.seed)
    if args.json:
        out(json.dumps(c.as_dict(), indent=2, sort_keys=True, default=_plain) + "\n")
    else:
        out(comparison_text(c))
    return 0


def _plain(value: object) -> object:
    import numpy as np

    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    return str(value)


COMMANDS = (
    Command("compare", "A - B of every metric with 95% t and bootstrap intervals, paired by seed when the runs "
                       "share seeds; P(A beats B) with a two-sample bootstrap; TOST with --equivalence",
            _compare_args, _compare, reads_sign=False),
)
