"""Personal meaning: tables as facts and rules, and transfer through rules."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest

from semiotics import load
from semiotics.cli.main import main
from semiotics.learning.experience import (
    TargetRule,
    experience,
    experience_facts,
    induce_rules,
    render_rules,
    rule_start,
    rules_transfer,
    translate_rules,
)
from semiotics.learning.tables import save_result
from semiotics.learning.train import Budget, train
from semiotics.logic import evaluate
from semiotics.network.mapping import Axis, build_mapping
from semiotics.network.meaning import agent_meaning
from semiotics.worlds.sensing import build_observer

ROOT = Path(__file__).resolve().parent.parent
PAPER = ROOT / "examples" / "paper.sign"
EXPERIENCE = ROOT / "examples" / "experience.sign"


@pytest.fixture(scope="module")
def typea_table(tmp_path_factory: pytest.TempPathFactory) -> Path:
    model = load(PAPER)
    observer = build_observer(evaluate(model), "typeA", model.world("paper"))
    result = train(observer, model.learner("greedy"), Budget(steps=30_000, runs=2), seed=3, jobs=1)
    path = tmp_path_factory.mktemp("experience") / "typeA.npz"
    save_result(path, result)
    return path


def _table(path: Path, run: int) -> tuple[np.ndarray, np.ndarray]:
    with np.load(path, allow_pickle=False) as archive:
        return archive["q"][run].reshape(-1, 5), archive["counts"][run].reshape(-1, 5)


def _wrapper(tmp_path: Path, facts: Path, extra: str = "") -> Path:
    wrapper = tmp_path / "with_facts.sign"
    wrapper.write_text(f'include "{PAPER}"\ninclude "{facts.name}"\n{extra}')
    return wrapper


def test_facts_round_trip(typea_table: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "facts.sign"
    assert main(["experience", str(PAPER), "--agent", "typeA", "--table", str(typea_table), "--run", "1",
                 "facts", "-o", str(out)]) == 0
    interpretation = evaluate(load(_wrapper(tmp_path, out)))
    meaning = agent_meaning(interpretation, "typeA")
    q, counts = _table(typea_table, 1)
    names = meaning.actions.names
    values = {(meaning.state_index(row["s"].value), names.index(row["a"])): row["v"]
              for row in interpretation.query("value(typeA, ?s, ?a, ?v)")}
    visits = {(meaning.state_index(row["s"].value), names.index(row["a"])): row["n"]
              for row in interpretation.query("visits(typeA, ?s, ?a, ?n)")}
    expected = {(int(s), int(a)) for s, a in zip(*np.nonzero(counts > 0), strict=True)}
    assert set(values) == expected and set(visits) == expected
    assert all(values[k] == q[k] for k in expected)  # floats exactly, through repr
    assert all(visits[k] == counts[k] for k in expected)
    reads = interpretation.query('state_reads(?s, S3, ?o)')
    visited = np.flatnonzero(counts.sum(axis=1) > 0)
    assert len(reads) == len(visited)
    for row in reads:
        index = meaning.state_index(row["s"].value)
        assert meaning.state_facts(index)[2].args[1] == row["o"]


def test_query_greedy_into_visible_obstacle(typea_table: Path, tmp_path: Path,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "facts.sign"
    assert main(["experience", str(PAPER), "--agent", "typeA", "--table", str(typea_table),
                 "facts", "-o", str(out)]) == 0
    rule = ("bump(?s, ?a) :- greedy(typeA, ?s, ?a), action(?a, ?dx, ?dy), cell(?x, ?dx, ?dy), "
            "state_reads(?s, ?x, obstacle).\n")
    wrapper = _wrapper(tmp_path, out, rule)
    capsys.readouterr()
    assert main(["query", str(wrapper), "bump(?s, ?a)", "--json"]) == 0
    import json

    answers = json.loads(capsys.readouterr().out)
    found = {(a["s"].strip('"'), a["a"]) for a in (answers[0] if isinstance(answers, list) else answers)["answers"]}
    # the same, counted directly from the table
    q, counts = _table(typea_table, 0)
    meaning = agent_meaning(evaluate(load(PAPER)), "typeA")
    moves = {"left": (-1, 0), "right": (1, 0), "up": (0, -1), "down": (0, 1), "stay": (0, 0)}
    cells = {(0, 0): 0, (0, -1): 1, (1, 0): 2, (0, 1): 3, (-1, 0): 4, (-1, -1): 5, (1, -1): 6, (1, 1): 7, (-1, 1): 8}
    direct = set()
    for s in np.flatnonzero(counts.sum(axis=1) > 0):
        a = meaning.actions.names[int(np.argmax(q[s]))]
        label = meaning.labels(int(s))
        if label.split(",")[cells[moves[a]]] == "#":
            direct.add((label, a))
    assert found == direct and direct  # a 30k-step argmax table still walks into some walls


def _random_case(seed: int) -> tuple[object, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    k = int(rng.integers(1, 5))
    axes = tuple(Axis(f"S{i}", tuple(f"o{j}" for j in range(int(rng.integers(1, 4)))),
                      tuple(f"o{j}" for j in range(3))) for i in range(k))
    n_actions = int(rng.integers(2, 5))
    shape = (*(a.size for a in axes), n_actions)
    q = rng.integers(0, 4, size=shape).astype(float)  # many ties
    counts = rng.integers(0, 4, size=shape) * (rng.random(shape) < 0.6)
    return experience("r", axes, tuple(f"a{i}" for i in range(n_actions)), q, counts), q, counts


@pytest.mark.parametrize("criterion", ["accuracy", "correct"])
@pytest.mark.parametrize("seed", range(30))
def test_rules_against_brute_force(seed: int, criterion: str) -> None:
    exp, q, counts = _random_case(seed)
    rules = induce_rules(exp, max_rules=int(seed % 5), min_support=int(seed % 3),  # type: ignore[arg-type]
                         criterion=criterion)
    n = int(np.prod(q.shape[:-1]))
    q2, c2 = q.reshape(n, -1), counts.reshape(n, -1)
    states = list(itertools.product(*(range(a.size) for a in exp.axes)))  # type: ignore[attr-defined]
    total = int(c2.sum())
    decided = [None] * n
    for rank, rule in enumerate(rules.rules):
        support = correct = 0
        for s, readings in enumerate(states):
            if decided[s] is None and all(readings[k] == r for k, r in rule.conditions):
                decided[s] = rank
                w = int(c2[s].sum())
                support += w
                best = max(range(q2.shape[1]), key=lambda a, s=s: (q2[s, a], -a))  # first of the largest
                correct += w * (best == rule.action)
        assert (support, correct) == (rule.support, rule.correct)
        assert rule.support >= max(1, int(seed % 3))
    predicted = rules.predict()
    agree = sum(int(c2[s].sum()) for s in range(n) if int(np.argmax(q2[s])) == predicted[s])
    assert rules.fidelity[-1] == pytest.approx(agree / total if total else 1.0)
    assert len(rules.fidelity) == len(rules.rules) + 1


def test_rules_load_as_a_meaning(typea_table: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "rules.sign"
    plot = tmp_path / "fidelity.png"
    assert main(["experience", str(PAPER), "--agent", "typeA", "--table", str(typea_table), "rules",
                 "--max-rules", "6", "--plot", str(plot), "-o", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "fidelity" in printed and plot.read_bytes()[:4] == b"\x89PNG"
    text = out.read_text()
    assert text.count("prefer(") == 7 and "# rule 1: support" in text
    meaning = agent_meaning(evaluate(load(out)), "typeA_rules")
    q, counts = _table(typea_table, 0)
    axes = meaning.axes
    rules = induce_rules(experience("typeA", axes, meaning.actions.names, q.reshape(*meaning.shape, 5),
                                    counts.reshape(*meaning.shape, 5)), 6)
    predicted = rules.predict()
    prefer = np.stack([meaning.holds(f"prefer({a})").reshape(-1) for a in meaning.actions.names], axis=1)
    assert (prefer.sum(axis=1) == 1).all()  # exactly one preference in every state
    assert (prefer.argmax(axis=1) == predicted).all()
    capsys.readouterr()
    assert main(["meaning", str(out), "--agent", "typeA_rules", "--state", meaning.labels(0)]) == 0
    assert f"prefer({meaning.actions.names[predicted[0]]})" in capsys.readouterr().out


def test_rules_load_into_a_smaller_agent() -> None:
    """Rules over the cross load into typeB, and evaluate in all its states."""
    axes = (Axis("S1", ("agent",), ("@",)), Axis("S2", ("food", "obstacle", "empty"), ("F", "#", "0")))
    q = np.zeros((1, 3, 5))
    q[0, 0, 2] = 1.0
    exp = experience("typeB", axes, ("left", "right", "up", "down", "stay"), q, np.ones((1, 3, 5), dtype=int))
    text = PAPER.read_text() + render_rules(induce_rules(exp, 3), "learnedB", "typeB")
    meaning = agent_meaning(evaluate(load(text)), "learnedB")
    up = meaning.holds("prefer(up)")
    assert up[0, 0].all() and not up[0, 1:].any()


def test_translate_and_start() -> None:
    interpretation = evaluate(load(EXPERIENCE))
    mapping = build_mapping(interpretation, "typeA", "typeC", unmatched="broadcast")
    axes = mapping.source_axes
    rng = np.random.default_rng(0)
    q = rng.random((*mapping.source_shape, 5))
    counts = rng.integers(0, 3, size=q.shape)
    rules = induce_rules(experience("typeA", axes, mapping.source_actions.names, q, counts), 15, 1)
    kept, dropped = translate_rules(rules, mapping)
    uses_corner = sum(any(axes[k].sensor in ("S6", "S7", "S8", "S9") for k, _ in r.conditions) for r in rules.rules)
    assert dropped == uses_corner and len(kept) + dropped == len(rules.rules)
    initial = rng.random((*mapping.target_shape, 5))
    start = rule_start(kept, initial).reshape(-1, 5)
    flat = initial.reshape(-1, 5)
    readings = np.indices(mapping.target_shape).reshape(len(mapping.target_shape), -1).T
    for s in range(0, flat.shape[0], 37):
        first = next((r for r in kept if all(readings[s, t] in v for t, v in r.conditions)), None)
        if first is None:
            assert (start[s] == flat[s]).all()
        else:
            assert start[s, first.action] == flat[s].max() + 1.0 and int(np.argmax(start[s])) == first.action
    again, n_kept, n_dropped = rules_transfer(q, counts, mapping, 15, initial, min_support=1)
    assert again.shape == initial.shape and (n_kept, n_dropped) == (len(kept), dropped)
    assert np.array_equal(again, rule_start(kept, initial))


def test_translate_by_move_drops_diagonals() -> None:
    interpretation = evaluate(load(EXPERIENCE))
    mapping = build_mapping(interpretation, "king", "compass", actions="by_move")
    axes = mapping.source_axes
    q = np.zeros((*mapping.source_shape, 9))
    q[..., 5] = 1.0  # upleft everywhere but where S2 reads food: up
    q[:, 0, ..., 5] = 0.0
    q[:, 0, ..., 2] = 1.0
    rules = induce_rules(experience("king", axes, mapping.source_actions.names, q, np.ones_like(q, dtype=int)), 5)
    kept, dropped = translate_rules(rules, mapping)
    assert [r.action for r in kept] == [mapping.target_actions.index("north")] * len(kept) and kept
    assert dropped == sum(mapping.source_actions.names[r.action] != "up" for r in rules.rules)
    assert rule_start((TargetRule(((1, (0,)),), 2),), np.zeros((1, 3, 3, 3, 3, 4)))[0, 0, 0, 0, 0, 2] == 1.0


@pytest.mark.parametrize("args, message", [
    (["--agent", "typeB", "--table", "{T}", "facts"], "the table is for typeA"),
    (["--agent", "typeA", "--table", "{T}", "--run", "5", "facts"], "holds runs 0..1"),
    (["--agent", "typeA", "--table", "{T}", "rules", "--plot", "x.gif"], "--plot must end in .png"),
    (["--agent", "typeA", "--table", "missing.npz", "facts"], "no such table file"),
])
def test_experience_errors(typea_table: Path, args: list[str], message: str,
                           capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["experience", str(PAPER)] + [a.replace("{T}", str(typea_table)) for a in args]
    assert main(argv) == 1
    err = capsys.readouterr().err
    assert "error:" in err and message in err and "Traceback" not in err


@pytest.mark.parametrize("args, message", [
    (["--agent", "typeA", "--table", "{T}", "rules", "--max-rules", "-1"], "argument --max-rules: must be >= 0, not -1"),
    (["--agent", "typeA", "--table", "{T}", "--run", "-2", "facts"], "argument --run: must be >= 0, not -2"),
])
def test_experience_usage_errors(typea_table: Path, args: list[str], message: str,
                                 capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["experience", str(PAPER)] + [a.replace("{T}", str(typea_table)) for a in args]
    with pytest.raises(SystemExit) as info:  # bad usage: the command's own usage line, status 2
        main(argv)
    err = capsys.readouterr().err
    assert info.value.code == 2 and err.startswith("usage: semiotics experience") and message in err


def test_rules_options_are_refused_with_facts(typea_table: Path, capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["experience", str(PAPER), "facts", "--agent", "typeA", "--table", str(typea_table), "--max-rules", "3"]
    assert main(argv) == 2  # bad usage, the command's usage line
    err = capsys.readouterr().err
    assert err.startswith("usage: semiotics experience") and "--max-rules apply to the rules form only" in err


def test_transfer_rules_setting() -> None:
    model = load(EXPERIENCE)
    assert model.experiment("fig4_rules_3").transfer == "rules" and model.experiment("fig4_rules_3").rules == 3
    assert model.experiment("fig4_average").transfer == "average"
    text = EXPERIENCE.read_text()
    plain = load(text.replace("transfer rules 1;", "transfer rules;", 1))
    assert plain.experiment("fig4_rules_1").rules == 20
    from semiotics.errors import SemioticsError

    for bad in ("transfer rules -1", "transfer rules x", "transfer rules 3 4", "transfer rule"):
        with pytest.raises(SemioticsError):
            load(text.replace("transfer rules 1;", f"{bad};", 1))


def test_experience_example_runs(tmp_path: Path) -> None:
    """The example with a tiny budget; the rules arm differs from the average arm, the baselines agree."""
    from semiotics.learning.experiment import run_experiment

    model = load(EXPERIENCE)
    rules = run_experiment(model, "nonsubset_rules", runs=2, steps=3000, out=None)
    average = run_experiment(model, "nonsubset_average", runs=2, steps=3000, out=None)
    assert np.array_equal(rules.arm("baseline"), average.arm("baseline"))
    assert np.array_equal(rules.arm("source"), average.arm("source"))
    king = run_experiment(model, "king_rules", runs=1, steps=3000, out=None)
    assert king.arm("target").shape == (1, 3)
    counted = rules.metrics["rules"]
    assert len(counted["kept"]) == 2 and all(k + d <= 20 for k, d in zip(counted["kept"], counted["dropped"], strict=True))


def test_format_keeps_transfer_rules(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    target = tmp_path / "formatted.sign"
    assert main(["format", str(EXPERIENCE), "-o", str(target)]) == 0
    assert "transfer rules 3" in target.read_text()
    assert load(target) == load(EXPERIENCE)


def test_table_experience_in_python(typea_table: Path) -> None:
    from semiotics.learning.experience import table_experience

    exp, label = table_experience(evaluate(load(PAPER)), "typeA", typea_table, 1)
    q, counts = _table(typea_table, 1)
    assert label.endswith("run 1") and np.array_equal(exp.q, q) and np.array_equal(exp.counts, counts)


def test_rules_of_a_problem_space_agent() -> None:
    """Rules of the xy agent are written over at(X, Y) and evaluate as predicted."""
    model = load(PAPER)
    interpretation = evaluate(model)
    meaning = agent_meaning(interpretation, "xy")
    rng = np.random.default_rng(1)
    q = rng.random((*meaning.shape, 5))
    q[3, :, 1] += 2.0  # column x = 3: right
    counts = rng.integers(0, 3, size=q.shape)
    rules = induce_rules(experience("xy", meaning.axes, meaning.actions.names, q, counts), 4, 1)
    text = PAPER.read_text() + render_rules(rules, "learned_xy", "xy")
    assert "at(3, ?y)" in text
    learned = agent_meaning(evaluate(load(text)), "learned_xy")
    prefer = np.stack([learned.holds(f"prefer({a})").reshape(-1) for a in learned.actions.names], axis=1)
    assert (prefer.sum(axis=1) == 1).all() and (prefer.argmax(axis=1) == rules.predict()).all()


def test_empty_table_gives_only_the_default() -> None:
    axes = (Axis("S2", ("food", "empty"), ("F", "0")),)
    exp = experience("a", axes, ("up", "stay"), np.zeros((2, 2)), np.zeros((2, 2), dtype=int))
    rules = induce_rules(exp, 5)
    assert rules.rules == () and rules.fidelity == (1.0,) and experience_facts(exp) == []
    assert "prefer(up)." in render_rules(rules, "b", None)


def test_rules_written_in_another_folder_load_there(typea_table: Path, tmp_path: Path) -> None:
    """The rules file names the include path it needs; every command takes it, from any folder."""
    import os
    import subprocess
    import sys

    elsewhere = tmp_path / "other" / "dir"
    elsewhere.mkdir(parents=True)
    env = {k: v for k, v in os.environ.items() if k != "SEMIOTICS_INCLUDE_PATH"}  # as a user's shell

    def cli(*argv: str) -> subprocess.CompletedProcess[str]:
        return subprocess.run([sys.executable, "-m", "semiotics", *argv], capture_output=True, text=True,
                              cwd=elsewhere, env=env)

    made = cli("experience", str(PAPER), "rules", "--agent", "typeA", "--table", str(typea_table),
               "--max-rules", "3", "-o", "OUT.sign")
    assert made.returncode == 0, made.stderr
    folder = str(PAPER.resolve().parent)
    assert f"load it with --include-path {folder}" in made.stdout
    text = (elsewhere / "OUT.sign").read_text()
    assert f"--include-path {folder}\n" in text and 'include "paper.sign"' in text
    refused = cli("check", "OUT.sign")
    assert refused.returncode == 1 and "cannot include 'paper.sign'" in refused.stderr
    for argv in (("check", "OUT.sign", "--include-path", folder),
                 ("meaning", "--include-path", folder, "OUT.sign", "--agent", "typeA_rules", "--state",
                  "@,F,0,0,0,0,0,0,0")):
        loaded = cli(*argv)
        assert loaded.returncode == 0, loaded.stderr
    assert "prefer(" in loaded.stdout
    next_to = cli("experience", str(PAPER), "rules", "--agent", "typeA", "--table", str(typea_table),
                  "--max-rules", "3", "-o", str(tmp_path / "paper_rules.sign"))
    assert next_to.returncode == 0
