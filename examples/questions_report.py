"""Tables and figures of docs/results/ from the runs of examples/questions.sh.

Usage: python examples/questions_report.py [OUT] [DOCS]
(OUT defaults to results/stats, DOCS to docs/results). Prints Markdown tables
(every interval's method named) and writes the figures into DOCS. Every
comparison goes through semiotics.learning.compare (paired by seed where the
arms share seeds) and semiotics.learning.metrics.
"""

from __future__ import annotations

import csv
import json
import os
import sys
from pathlib import Path

import numpy as np
from scipy import stats

from semiotics.learning.compare import RunSet, compare_runs, load_runs, pair_keys

OUT = Path(sys.argv[1] if len(sys.argv) > 1 else "results/stats")
#: Bootstrap resamples of the team and rule comparisons (the environment variable RESAMPLES; 2000 by default).
RESAMPLES = int(os.environ.get("RESAMPLES", "2000"))
DOCS = Path(sys.argv[2] if len(sys.argv) > 2 else "docs/results")


def fmt(d: dict | object, digits: int = 1) -> str:
    get = d.get if isinstance(d, dict) else lambda k: getattr(d, k)  # type: ignore[union-attr]
    return f"{get('mean'):+.{digits}f} [{get('ci_low'):+.{digits}f}, {get('ci_high'):+.{digits}f}]"


def plain(d: dict | object, digits: int = 2) -> str:
    get = d.get if isinstance(d, dict) else lambda k: getattr(d, k)  # type: ignore[union-attr]
    return f"{get('mean'):.{digits}f} [{get('ci_low'):.{digits}f}, {get('ci_high'):.{digits}f}]"


def replicated(names: tuple[str, ...] = ("fig4", "fig5", "fig6")) -> None:
    FOREST.clear()
    print("## Replicated headline (paired t intervals; ratio: delta-method t; P: two-sample bootstrap)\n")
    print("| experiment | replicate (master seed) | runs | jumpstart gain | area gain | asymptote gain | "
          "transfer ratio | P(target > baseline) |")
    print("|---|---|---|---|---|---|---|---|")
    for name in names:
        folder = OUT / "replicated" / name
        if not (folder / "metrics.json").is_file():
            continue
        m = json.loads((folder / "metrics.json").read_text())
        for k, rep in enumerate(m["replicates"]):
            t = load_runs(folder / f"rep_{k}" / name)
            b = load_runs(folder / f"rep_{k}" / name, "baseline")
            c = compare_runs(t, b)
            print(f"| {name} | {k} ({rep['seed']}) | {rep['runs']} | {fmt(c.differences['jumpstart'])} | "
                  f"{fmt(c.differences['area'], 0)} | {fmt(c.differences['asymptote'])} | "
                  f"{fmt(rep['transfer_ratio'], 3)} | {plain(rep['probability_of_improvement'])} |")
        t, b = load_runs(folder), load_runs(folder, "baseline")
        c = compare_runs(t, b)
        pooled = m["target_vs_baseline"]
        FOREST.append((name, [r["transfer_ratio"] for r in m["replicates"]], pooled["transfer_ratio"]))
        print(f"| **{name} pooled** | all | {c.n_a} | {fmt(c.differences['jumpstart'])} | "
              f"{fmt(c.differences['area'], 0)} | {fmt(c.differences['asymptote'])} | "
              f"{fmt(pooled['transfer_ratio'], 3)} | {plain(pooled['probability_of_improvement'])} |")
    print()


FOREST: list = []


def replicate_figure(png: str = "paper_replicates.png") -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if not FOREST:  # (no replicated runs in OUT)
        return
    fig, axes = plt.subplots(1, len(FOREST), figsize=(4.5 * max(len(FOREST), 1), 3.2), squeeze=False)
    for ax, (name, reps, pooled) in zip(axes[0], FOREST, strict=True):
        rows = [*reps, pooled]
        y = np.arange(len(rows))[::-1]
        means = np.array([r["mean"] for r in rows])
        err = [means - [r["ci_low"] for r in rows], [r["ci_high"] for r in rows] - means]
        ax.errorbar(means, y, xerr=err, fmt="o", capsize=3)
        ax.set_yticks(y, [f"replicate {k}" for k in range(len(reps))] + ["pooled (90 runs)"])
        ax.axvline(0, color="black", linewidth=0.8)
        ax.set_xlabel("transfer ratio (delta-method 95% t)")
        ax.set_title(name, fontsize=10)
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(DOCS / png, dpi=90)
    plt.close(fig)


def good_source() -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from scipy import stats

    print("## What makes a good source (Spearman rank correlation over runs; 95% percentile bootstrap "
          "of runs, 2000 resamples, seed 0)\n")
    print("| experiment | runs | source asymptote vs target jumpstart | source area vs target jumpstart | "
          "source asymptote vs target area gain |")
    print("|---|---|---|---|---|")
    fig, axes = plt.subplots(1, 3, figsize=(13, 4))
    for ax, name in zip(axes, ("fig4", "fig5", "fig6"), strict=True):
        folder = OUT / "replicated" / name
        if not folder.is_dir():
            continue
        source = load_runs(folder, "source").curves
        target, baseline = load_runs(folder).curves, load_runs(folder, "baseline").curves
        tail = max(1, int(round(source.shape[1] * 0.1)))
        s_asym, s_area = source[:, -tail:].mean(axis=1), source.sum(axis=1)
        jump = target[:, 0]
        gain = target.sum(axis=1) - baseline.sum(axis=1)
        cells = []
        for x, y in ((s_asym, jump), (s_area, jump), (s_asym, gain)):
            rho = stats.spearmanr(x, y).statistic
            rng = np.random.default_rng(0)
            picks = rng.integers(0, len(x), (2000, len(x)))
            boots = [stats.spearmanr(x[p], y[p]).statistic for p in picks]
            low, high = np.nanquantile(boots, [0.025, 0.975])
            cells.append(f"{rho:+.2f} [{low:+.2f}, {high:+.2f}]")
        print(f"| {name} | {len(jump)} | " + " | ".join(cells) + " |")
        ax.scatter(s_asym, jump, s=10)
        ax.set_xlabel("source asymptote (food/episode, last 10%)")
        ax.set_ylabel("target jumpstart (food, 1st episode)")
        ax.set_title(f"{name}: {len(jump)} runs (3 replicates)", fontsize=10)
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(DOCS / "questions_source.png", dpi=90)
    plt.close(fig)
    print()


PAIRS = {
    "initial values": [("init_zeros", "init_uniform"), ("init_high", "init_uniform")],
    "SARSA vs Q-learning": [("sarsa_argmax", "qlearning_argmax"), ("sarsa_softmax", "qlearning_softmax")],
    "masks": [("mask_source", "mask_none"), ("mask_target", "mask_none"), ("mask_both", "mask_none")],
}


def questions() -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    base = OUT / "questions"
    if not base.is_dir():
        return
    print("## Transfer gain per experiment (target - baseline, paired by seed; 95% paired t; P: two-sample "
          "bootstrap)\n")
    print("| experiment | runs | jumpstart T | jumpstart B | jumpstart gain | area gain | asymptote gain | "
          "P(T > B, area) |")
    print("|---|---|---|---|---|---|---|---|")
    names = sorted({n for pairs in PAIRS.values() for pair in pairs for n in pair})
    gains = {}
    for name in names:
        if not (base / name).is_dir():
            continue
        c = compare_runs(load_runs(base / name), load_runs(base / name, "baseline"))
        gains[name] = c
        ja, jb = c.means["jumpstart"]
        print(f"| {name} | {c.n_a} | {ja:.1f} | {jb:.1f} | {fmt(c.differences['jumpstart'])} | "
              f"{fmt(c.differences['area'], 0)} | {fmt(c.differences['asymptote'])} | {plain(c.improvement)} |")
    print()
    print("## Between experiments (A - B on the same arm, paired by seed; 95% paired t; bootstrap of pairs)\n")
    print("| question | A | B | arm | jumpstart A - B | area A - B | asymptote A - B | pairing |")
    print("|---|---|---|---|---|---|---|---|")
    fig, axes = plt.subplots(1, len(PAIRS), figsize=(15, 4))
    for ax, (question, pairs) in zip(axes, PAIRS.items(), strict=True):
        labels, means, lows, highs = [], [], [], []
        for a, b in pairs:
            for arm in ("target", "baseline"):
                if not ((base / a).is_dir() and (base / b).is_dir()):
                    continue
                c = compare_runs(load_runs(base / a, arm), load_runs(base / b, arm))
                d = c.differences
                print(f"| {question} | {a} | {b} | {arm} | {fmt(d['jumpstart'])} | {fmt(d['area'], 0)} | "
                      f"{fmt(d['asymptote'])} | {'paired' if c.paired else 'unpaired'} ({c.n_a}) |")
                if arm == "target":
                    labels.append(f"{a} - {b}\n(target area)")
                    means.append(d["area"].mean)
                    lows.append(d["area"].ci_low)
                    highs.append(d["area"].ci_high)
            if a in gains:
                g = gains[a].differences["area"]
                labels.append(f"{a}: target - baseline\n(area)")
                means.append(g.mean)
                lows.append(g.ci_low)
                highs.append(g.ci_high)
        y = np.arange(len(labels))
        ax.errorbar(means, y, xerr=[np.subtract(means, lows), np.subtract(highs, means)], fmt="o", capsize=3)
        ax.axvline(0, color="black", linewidth=0.8)
        ax.set_yticks(y, labels, fontsize=7)
        ax.set_xlabel("difference of food over all episodes (95% paired t)")
        ax.set_title(question, fontsize=10)
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(DOCS / "questions_pairs.png", dpi=90)
    plt.close(fig)
    print()


def sweep_table(name: str, key: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path = OUT / name / "summary.csv"
    if not path.is_file():
        return
    rows = list(csv.DictReader(path.open()))
    print(f"## Sweep {name} ({len(rows)} cells; paired t intervals unadjusted and Bonferroni-adjusted; "
          "flags by the unadjusted interval and by Holm's p across the cells)\n")
    print(f"| {key} | runs | transfer ratio | jumpstart gain | area gain (unadj.) | area gain (Bonferroni) | "
          "p | Holm p | flag | flag Holm |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    xs, means, lows, highs, jm, jl, jh = [], [], [], [], [], [], []
    for r in rows:
        f = float
        print(f"| {r[key]} | {r['runs']} | {f(r['transfer_ratio']):+.3f} [{f(r['transfer_ratio_low']):+.3f}, "
              f"{f(r['transfer_ratio_high']):+.3f}] | {f(r['jumpstart_gain']):+.1f} [{f(r['jumpstart_gain_low']):+.1f}, "
              f"{f(r['jumpstart_gain_high']):+.1f}] | {f(r['area_gain_paired']):+.0f} [{f(r['area_gain_paired_low']):+.0f}, "
              f"{f(r['area_gain_paired_high']):+.0f}] | [{f(r['area_gain_paired_low_bonferroni']):+.0f}, "
              f"{f(r['area_gain_paired_high_bonferroni']):+.0f}] | {f(r['area_gain_paired_p']):.2g} | "
              f"{f(r['area_gain_paired_p_holm']):.2g} | {r['area_gain_paired_flag']} | {r['area_gain_paired_flag_holm']} |")
        xs.append(f(r[key]))
        means.append(f(r["transfer_ratio"]))
        lows.append(f(r["transfer_ratio_low"]))
        highs.append(f(r["transfer_ratio_high"]))
        jm.append(f(r["jumpstart_gain"]))
        jl.append(f(r["jumpstart_gain_low"]))
        jh.append(f(r["jumpstart_gain_high"]))
    print()
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4))
    for ax, m, lo, hi, label in ((left, means, lows, highs, "transfer ratio (delta-method 95% t)"),
                                 (right, jm, jl, jh, "jumpstart gain, paired (95% t)")):
        ax.errorbar(xs, m, yerr=[np.subtract(m, lo), np.subtract(hi, m)], fmt="-o", capsize=3)
        ax.axhline(0, color="black", linewidth=0.8)
        ax.set_xscale("log")
        ax.set_xlabel(key)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    fig.suptitle(f"{name}: 30 runs per cell", fontsize=10)
    fig.tight_layout()
    fig.savefig(DOCS / f"questions_{name}.png", dpi=90)
    plt.close(fig)

#: The equivalence bound of "sharing every 10,000 steps does as well as every 1,000" (food over a run's 100
#: episodes), fixed before the runs: 2,000 food is 20 food per episode, about 6% of a shared typeB's total.
TEAM_BOUND = 2000.0
SIZES = {2: "typeA + typeB", 3: "typeA + 2 typeB", 4: "2 typeA + 2 typeB"}


def _team_mean(folder: Path) -> RunSet:
    """Food per agent per episode of a team (its members' curves averaged), keyed as its members are."""
    config = json.loads(next(iter(sorted(folder.glob("rep_*/*/config.json"))), folder / "config.json").read_text())
    sets = [load_runs(folder, arm) for arm in config["arms"]]
    return RunSet(f"{folder}:team", np.mean([s.curves for s in sets], axis=0), sets[0].keys, sets[0].world)


def teams(where: str = "teams", png: str = "questions_teams.png") -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from semiotics.learning.multiplicity import holm, paired_p

    base = OUT / where
    if not (base / "team2").is_dir():
        return
    replicates = sorted((base / "team2").glob("rep_*"))
    print(f"## {where}: {len(replicates) or 1} master seed(s)\n")
    for k, rep in enumerate(replicates):  # each replicate's every 1,000 - every 10,000, beside the pooled
        cells = []
        for n in SIZES:
            a = load_runs(base / f"team{n}_s1000" / rep.name / f"team{n}_s1000", "typeb_0")
            b = load_runs(base / f"team{n}_s10000" / rep.name / f"team{n}_s10000", "typeb_0")
            ta = _team_mean(base / f"team{n}_s1000" / rep.name / f"team{n}_s1000")
            tb = _team_mean(base / f"team{n}_s10000" / rep.name / f"team{n}_s10000")
            cells.append(f"{n}: typeb_0 {fmt(compare_runs(a, b, resamples=RESAMPLES).differences['area'], 0)}, "
                         f"per agent {fmt(compare_runs(ta, tb, resamples=RESAMPLES).differences['area'], 0)}")
        print(f"- replicate {k} (seed {a.keys[0][0] if a.keys else '?'}), every 1,000 - every 10,000, area, "
              "95% paired t: " + "; ".join(cells))
    print()
    print("## Teams of 2, 3 and 4 (typeb_0 and food per agent; means with 95% t intervals over runs)\n")
    print("| team | sharing | runs | typeb_0 jumpstart | typeb_0 asymptote | typeb_0 area | area per agent |")
    print("|---|---|---|---|---|---|---|")
    arms = {"": "none", "_s1000": "every 1,000", "_s10000": "every 10,000"}
    for n in SIZES:
        for suffix, sharing in arms.items():
            b, t = load_runs(base / f"team{n}{suffix}", "typeb_0"), _team_mean(base / f"team{n}{suffix}")
            tail = max(1, int(round(b.curves.shape[1] * 0.1)))
            cells = [b.curves[:, 0], b.curves[:, -tail:].mean(axis=1), b.curves.sum(axis=1), t.curves.sum(axis=1)]
            shown = []
            for k, v in enumerate(cells):
                half = stats.t.ppf(0.975, len(v) - 1) * v.std(ddof=1) / np.sqrt(len(v))
                digits = 1 if k < 2 else 0
                shown.append(f"{v.mean():.{digits}f} [{v.mean() - half:.{digits}f}, {v.mean() + half:.{digits}f}]")
            print(f"| {n} ({SIZES[n]}) | {sharing} | {b.runs} | " + " | ".join(shown) + " |")
    print()
    print(f"## Teams: paired differences of area (food over 100 episodes; paired by seed, 95% paired t; "
          f"Holm's p across the {3 * len(SIZES) * 2} tests; TOST at +/-{TEAM_BOUND:,.0f} with its 90% paired t "
          "interval)\n")
    print("| team | who | A | B | pairs | A - B (95% paired t) | p | Holm p | TOST 90% interval | equivalent |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    rows, ps = [], []
    for n in SIZES:
        for who in ("typeb_0", "per agent"):
            for a, b in (("_s1000", ""), ("_s10000", ""), ("_s1000", "_s10000")):
                if who == "typeb_0":
                    ra, rb = load_runs(base / f"team{n}{a}", "typeb_0"), load_runs(base / f"team{n}{b}", "typeb_0")
                else:
                    ra, rb = _team_mean(base / f"team{n}{a}"), _team_mean(base / f"team{n}{b}")
                equivalence = TEAM_BOUND if a == "_s1000" and b == "_s10000" else None
                c = compare_runs(ra, rb, equivalence_bound=equivalence, resamples=RESAMPLES)
                assert c.paired
                pa, pb = pair_keys(ra.keys, rb.keys)  # type: ignore[misc]
                ps.append(paired_p(ra.curves[pa].sum(axis=1) - rb.curves[pb].sum(axis=1)))
                rows.append((n, who, arms[a], arms[b], c))
    for (n, who, a, b, c), p, ph in zip(rows, ps, holm(ps), strict=True):
        e = c.equivalence
        tost = "" if e is None else f"[{e.low:+,.0f}, {e.high:+,.0f}] | {'yes' if e.equivalent else 'no'} (p = {e.p_value:.2f})"
        print(f"| {n} | {who} | {a} | {b} | {c.n_a} | {fmt(c.differences['area'], 0)} | {p:.2g} | {ph:.2g} | "
              + (tost or " | ") + " |")
    print()
    fig, (left, right) = plt.subplots(1, 2, figsize=(12, 4))
    for k, (suffix, sharing) in enumerate(arms.items()):
        means, halves = [], []
        for n in SIZES:
            v = load_runs(base / f"team{n}{suffix}", "typeb_0").curves.sum(axis=1)
            means.append(v.mean())
            halves.append(stats.t.ppf(0.975, len(v) - 1) * v.std(ddof=1) / np.sqrt(len(v)))
        left.errorbar(np.array(list(SIZES)) + 0.08 * (k - 1), means, yerr=halves, fmt="-o", capsize=3,
                      label=f"sharing {sharing}")
    left.set_xticks(list(SIZES), [f"{n}: {SIZES[n]}" for n in SIZES], fontsize=8)
    left.set_ylabel("typeb_0: food over 100 episodes (95% t)")
    left.legend(fontsize=8)
    left.grid(alpha=0.3)
    chosen = [(n, who, c) for n, who, a, b, c in rows if c.equivalence is not None]
    y = np.arange(len(chosen))[::-1]
    for yy, (_n, _who, c) in zip(y, chosen, strict=True):
        e = c.equivalence
        right.plot([e.low, e.high], [yy, yy], color="C0", linewidth=3)
        right.plot([c.differences["area"].mean], [yy], "o", color="C0")
    right.axvspan(-TEAM_BOUND, TEAM_BOUND, color="green", alpha=0.12, label=f"bound +/-{TEAM_BOUND:,.0f}")
    right.axvline(0, color="black", linewidth=0.8)
    right.set_yticks(y, [f"team of {n}, {who}" for n, who, _ in chosen], fontsize=8)
    right.set_xlabel("every 1,000 - every 10,000: area (90% paired t, the TOST interval)")
    right.legend(fontsize=8)
    right.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(DOCS / png, dpi=90)
    plt.close(fig)


RULES = {"rules_m01": "margin 0.1", "rules_m10": "margin 10", "rules_s100": "support 100",
         "rules_s10000": "support 10,000"}


def _kept(folder: Path) -> float:
    """The mean number of rules kept per run (over the replicates, when there are)."""
    files = sorted(folder.glob("rep_*/*/metrics.json")) or [folder / "metrics.json"]
    kept = [k for f in files for k in json.loads(f.read_text())["rules"]["kept"]]
    return float(np.mean(kept))


def rules(where: str = "rules", png: str = "questions_rules.png") -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from semiotics.learning.multiplicity import cell_tests

    base = OUT / where
    if not (base / "rules_default" / "curves.csv").is_file():  # (the pooled curves, for replicates)
        return
    print("## Rule transfer: target - baseline per setting (paired by seed; 95% paired t; rules kept: mean "
          "over runs)\n")
    print("| experiment | setting | runs | rules kept | jumpstart gain | area gain | asymptote gain |")
    print("|---|---|---|---|---|---|---|")
    names = ["rules_default", *RULES]
    for name in names:
        if not (base / name).is_dir():
            continue
        c = compare_runs(load_runs(base / name), load_runs(base / name, "baseline"), resamples=RESAMPLES)
        kept = _kept(base / name)
        print(f"| {name} | {RULES.get(name, 'margin 1, support 1% (1,000)')} | {c.n_a} | {kept:.1f} | "
              f"{fmt(c.differences['jumpstart'])} | {fmt(c.differences['area'], 0)} | "
              f"{fmt(c.differences['asymptote'])} |")
    print()
    print("## Rule settings against the default (target - target, paired by seed; 95% paired t, unadjusted "
          "and Bonferroni over the 4 settings; Holm's p)\n")
    print("| setting | pairs | jumpstart A - B | jumpstart Holm p | area A - B (unadj.) | area (Bonferroni) | p | "
          "Holm p | flag Holm |")
    print("|---|---|---|---|---|---|---|---|---|")
    default = load_runs(base / "rules_default")
    present = [n for n in RULES if (base / n).is_dir()]
    comps = [compare_runs(load_runs(base / n), default, resamples=RESAMPLES) for n in present]
    diffs, jumps = [], []
    for name in present:
        a = load_runs(base / name)
        pa, pb = pair_keys(a.keys, default.keys)  # type: ignore[misc]
        diffs.append(a.curves[pa].sum(axis=1) - default.curves[pb].sum(axis=1))
        jumps.append(a.curves[pa, 0] - default.curves[pb, 0])
    tests = cell_tests(diffs)
    for name, c, t, j in zip(present, comps, tests, cell_tests(jumps), strict=True):
        print(f"| {RULES[name]} | {c.n_a} | {fmt(c.differences['jumpstart'])} | {j['p_holm']:.2g} | "
              f"{fmt(c.differences['area'], 0)} | "
              f"[{t['low_bonferroni']:+.0f}, {t['high_bonferroni']:+.0f}] | {t['p']:.2g} | {t['p_holm']:.2g} | "
              f"{t['flag_holm']} |")
    print()
    for name in present:  # each replicate's area difference against the default, beside the pooled one
        reps = sorted((base / name).glob("rep_*"))
        cells = [fmt(compare_runs(load_runs(rep / name), load_runs(base / "rules_default" / rep.name / "rules_default"),
                                  resamples=RESAMPLES).differences["area"], 0) for rep in reps]
        if cells:
            print(f"- {RULES[name]}, area against the default per replicate (95% paired t): " + "; ".join(cells))
    print()
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4))
    for ax, metric, label in ((left, "jumpstart", "jumpstart (food, 1st episode)"),
                              (right, "area", "area (food over 100 episodes)")):
        y = np.arange(len(present))[::-1]
        d = [c.differences[metric] for c in comps]
        m = np.array([x.mean for x in d])
        ax.errorbar(m, y, xerr=[m - [x.ci_low for x in d], [x.ci_high for x in d] - m], fmt="o", capsize=3)
        ax.axvline(0, color="black", linewidth=0.8)
        ax.set_yticks(y, [RULES[n] for n in present], fontsize=8)
        ax.set_xlabel(f"setting - default: {label}\n(paired by seed, 95% paired t)", fontsize=9)
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(DOCS / png, dpi=90)
    plt.close(fig)


def main() -> None:
    DOCS.mkdir(parents=True, exist_ok=True)
    replicated()
    replicate_figure()
    good_source()
    replicated(("fig4_shared", "fig5_aggregate"))
    replicate_figure("paper_replicates_sources.png")
    questions()
    sweep_table("horizon", "experiment.horizon.steps")
    sweep_table("gamma", "learner.greedy.gamma")
    teams()
    teams("teams_rep", "questions_teams_replicated.png")
    rules()
    rules("rules_rep", "questions_rules_replicated.png")


if __name__ == "__main__":
    main()
