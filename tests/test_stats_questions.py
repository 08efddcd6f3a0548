"""Team experiments pair by seed, and rule transfer's margin and minimum support as settings."""

import json
import re

import numpy as np
import pytest

from semiotics.cli import main
from semiotics.errors import SemioticsError
from semiotics.learning.compare import TEAM_STREAM, compare_runs, load_runs
from semiotics.model import load
from semiotics.model.formatting import format_model
from tests.conftest import ROOT

TEAMS = ROOT / "examples" / "questions_teams.sign"
QUESTIONS = ROOT / "examples" / "questions.sign"


@pytest.fixture(scope="module")
def teams(tmp_path_factory):
    out = tmp_path_factory.mktemp("teams")
    for name in ("team2", "team2_s1000", "team3_s1000"):
        assert main(["team", str(TEAMS), "-e", name, "--runs", "3", "--steps", "3000", "--out", str(out), "-q"]) == 0
    return out


def test_team_folders_record_their_pairing_and_compare_pairs_them(teams):
    metrics = json.loads((teams / "team2_s1000" / "metrics.json").read_text())
    assert metrics["pairing"]["arms"]["typeb_0"] == {"seed": 65, "stream": TEAM_STREAM, "runs": [0, 2]}
    assert metrics["pairing"]["paired"] == [["typea_0", "typeb_0"]]
    shared, alone = load_runs(teams / "team2_s1000", "typeb_0"), load_runs(teams / "team2", "typeb_0")
    assert shared.keys == alone.keys == ((65, TEAM_STREAM, 0), (65, TEAM_STREAM, 1), (65, TEAM_STREAM, 2))
    c = compare_runs(shared, alone)
    assert c.paired and "3 pairs" in c.pairing
    # the paired difference is the mean of the run-by-run differences
    by_hand = shared.curves.sum(axis=1) - alone.curves.sum(axis=1)
    assert c.differences["area"].mean == pytest.approx(by_hand.mean())
    # a team of three pairs with a team of two on its runs (the same children of the master seed)
    assert compare_runs(load_runs(teams / "team3_s1000", "typeb_1"), alone).paired
    # the first episode is learned before the first share point: the jumpstarts agree run by run
    assert np.array_equal(shared.curves[:, 0], alone.curves[:, 0])


def test_team_folders_on_other_seeds_do_not_pair(teams, tmp_path):
    assert main(["team", str(TEAMS), "-e", "team2", "--runs", "3", "--steps", "3000", "--seed", "7",
                 "--out", str(tmp_path), "-q"]) == 0
    c = compare_runs(load_runs(tmp_path / "team2", "typeb_0"), load_runs(teams / "team2", "typeb_0"))
    assert not c.paired and "share no seeds" in c.pairing


def _rules_model(setting: str):
    text = QUESTIONS.read_text(encoding="utf-8").replace("transfer rules 20 margin 0.1;", f"transfer {setting};")
    return load(text, name="q.sign")


def test_rule_settings_parse_and_print_back():
    model = load(QUESTIONS)
    assert model.experiment("rules_m01").rule_margin == 0.1 and model.experiment("rules_m01").rule_support is None
    assert model.experiment("rules_s100").rule_support == 100 and model.experiment("rules_s100").rule_margin == 1.0
    assert model.experiment("rules_default").rules == 20
    again = load(format_model(model), name="again.sign")
    for name in ("rules_default", "rules_m01", "rules_m10", "rules_s100", "rules_s10000"):
        assert again.experiment(name).rule_margin == model.experiment(name).rule_margin
        assert again.experiment(name).rule_support == model.experiment(name).rule_support
    spec = _rules_model("rules margin 2.5 support 7").experiment("rules_m01")
    assert (spec.rules, spec.rule_margin, spec.rule_support) == (20, 2.5, 7)


@pytest.mark.parametrize("setting, message", [
    ("rules 5 margin 0", "'margin' must be > 0"),
    ("rules 5 margin -1", "'margin' must be > 0"),
    ("rules 5 support 0", "'support' needs K >= 1"),
    ("rules 5 support 1.5", "takes an integer"),
    ("rules 5 margin", "'margin' needs a value"),
    ("rules 5 margin 1 margin 2", "'margin' is given twice"),
    ("rules 5 colour 2", "not with 'colour'"),
])
def test_bad_rule_settings_are_refused_with_their_position(setting, message):
    with pytest.raises(SemioticsError, match=message) as info:
        _rules_model(setting)
    text = str(info.value)
    assert text.startswith("q.sign:") and "^" in text


def test_the_margin_and_support_reach_the_rule_transfer(monkeypatch):
    import semiotics.learning.experiments.plan as plan
    from semiotics.learning.experiment import run_experiment

    seen = []
    real = plan.rules_transfer

    def spy(*args, **kwargs):
        seen.append((kwargs["margin"], kwargs["min_support"]))
        return real(*args, **kwargs)

    monkeypatch.setattr(plan, "rules_transfer", spy)
    model = _rules_model("rules 4 margin 3 support 50")
    run_experiment(model, "rules_m01", runs=2, steps=2000, episode=500)
    assert seen == [(3.0, 50), (3.0, 50)]
    # and the support changes which rules are kept: a support above every visit keeps none
    result = run_experiment(_rules_model("rules 4 support 1000000"), "rules_m01", runs=2, steps=2000, episode=500)
    assert result.metrics["rules"]["kept"] == [0, 0]


def test_the_explanations_script_prints_its_counts(capsys, monkeypatch):
    import runpy
    import sys

    monkeypatch.setattr(sys, "argv", ["questions_explanations.py", "--runs", "2", "--steps", "4000"])
    runpy.run_path(str(ROOT / "examples" / "questions_explanations.py"), run_name="__main__")
    text = capsys.readouterr().out
    assert "2 runs x 4,000 steps" in text and "of the table's 81" in text
    assert "every run's visit counts sum to [4000]" in text
    for arm in ("source", "target", "baseline"):
        line = next(x for x in text.splitlines() if x.strip().startswith(f"{arm} ") and "into walls" in x)
        into, eps, greedy = (float(v) for v in re.findall(r"(?:walls|epsilon|greedy) (-?[\d.]+)%", line))
        assert 0 <= eps <= into and greedy == pytest.approx(into - eps, abs=0.11)


def test_the_report_script_writes_the_team_and_rule_sections(tmp_path, capsys, monkeypatch):
    import runpy
    import sys

    out, docs = tmp_path / "out", tmp_path / "docs"
    argv = ["team", str(TEAMS), "--runs", "2", "--steps", "1000", "--out", str(out / "teams"), "-q"]
    for n in (2, 3, 4):
        argv += ["-e", f"team{n}", "-e", f"team{n}_s1000", "-e", f"team{n}_s10000"]
    assert main(argv) == 0
    argv = ["run", str(QUESTIONS), "--runs", "3", "--steps", "1000", "--episode", "500", "--out", str(out / "rules"),
            "-q"]
    for name in ("rules_default", "rules_m01", "rules_s100"):
        argv += ["--experiment", name]
    assert main(argv) == 0
    monkeypatch.setattr(sys, "argv", ["questions_report.py", str(out), str(docs)])
    monkeypatch.setenv("RESAMPLES", "200")
    runpy.run_path(str(ROOT / "examples" / "questions_report.py"), run_name="__main__")
    text = capsys.readouterr().out
    assert "TOST at +/-2,000" in text and "Holm's p across the 18 tests" in text
    assert "| rules_m01 | margin 0.1 | 3 |" in text and "Bonferroni" in text
    assert (docs / "questions_teams.png").read_bytes().startswith(b"\x89PNG")
    assert (docs / "questions_rules.png").read_bytes().startswith(b"\x89PNG")
