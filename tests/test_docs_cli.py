"""The documentation against the code: the generated CLI reference, the commands README and docs
name, the settings and error codes the reference lists, and the site's navigation."""

from __future__ import annotations

import argparse
import contextlib
import importlib.util
import io
import re
import shlex

import pytest

from semiotics.cli import build_parser, main
from semiotics.errors import SemioticsError
from semiotics.model import settings
from tests.conftest import PAPER, ROOT
from tests.docs_snippets import blocks, commands

DOCS = ROOT / "docs"


def _gen_cli():
    spec = importlib.util.spec_from_file_location("gen_cli", DOCS / "gen_cli.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _subparsers() -> dict[str, argparse.ArgumentParser]:
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(sub.choices)


def _options(parser: argparse.ArgumentParser) -> set[str]:
    """A command's options, its own subcommands' included (``experience ... rules --max-rules``)."""
    found = {o for a in parser._actions for o in a.option_strings}
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for nested in action.choices.values():
                found |= _options(nested)
    return found


def test_the_cli_page_is_generated_from_the_parser():
    page = (DOCS / "reference" / "cli.md").read_text(encoding="utf-8")
    gen = _gen_cli()
    assert gen.MARKER in page
    assert "docs/gen_cli.py" in (ROOT / "mkdocs.yml").read_text(encoding="utf-8")
    text = gen.render_commands()
    for name, sub in _subparsers().items():
        section = text.split(f"## `semiotics {name}`\n", 1)[1].split("\n## ", 1)[0]
        for option in _options(sub) - {"-h", "--help"}:
            assert re.search(rf"`{re.escape(option)}[ `]", section), f"{name}: {option} is not on the page"
        for action in sub._actions:
            if not action.option_strings:
                assert f"`{action.metavar or action.dest}`".replace("|", "\\|") in section
        assert sub.format_usage().split()[2] in section  # the usage line


def test_the_grammar_page_shows_the_grammar_file():
    gen = _gen_cli()
    assert gen.GRAMMAR_MARKER in (DOCS / "reference" / "language.md").read_text(encoding="utf-8")
    assert (ROOT / "grammar" / "sign.lark").read_text(encoding="utf-8").strip() in gen.render_grammar()


def test_fence_words_are_dropped_from_the_site():
    gen = _gen_cli()
    text = '```console skip\n$ x\n```\n```console exit=1\n$ y\n```\n```sign title="a.sign"\nz\n```\n'
    assert gen.FENCE_INFO.sub(gen._plain_fence, text) == (
        '```console\n$ x\n```\n```console\n$ y\n```\n```text title="a.sign"\nz\n```\n')


def _named_commands(text: str) -> list[str]:
    """Every ``semiotics COMMAND ...`` a text names: console lines and inline code."""
    found = [line for line in re.findall(r"`(semiotics [a-z][^`]*)`", text)]
    found += [line for line in re.findall(r"^\$ (semiotics [^\n]*)$", text, flags=re.M)]
    return found


def _check_command(line: str, subparsers: dict[str, argparse.ArgumentParser]) -> list[str]:
    words = shlex.split(line.replace("...", ""))
    if len(words) < 2 or words[1].startswith("-"):
        return []
    if words[1] not in subparsers:
        return [f"'{line}': no command '{words[1]}'"]
    known = _options(subparsers[words[1]])
    named = {w.split("=", 1)[0] for w in words[2:] if re.fullmatch(r"--?[a-z][a-z-]*(=.*)?", w)}
    return [f"'{line}': 'semiotics {words[1]}' has no option {o}" for o in sorted(named - known)]


def test_the_readme_names_only_commands_and_options_that_exist():
    subparsers = _subparsers()
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    lines = _named_commands(text)
    assert len(lines) >= 4
    problems = [p for line in lines for p in _check_command(line, subparsers)]
    assert not problems, problems


@pytest.mark.parametrize("page", sorted(DOCS.rglob("*.md")), ids=lambda p: str(p.relative_to(ROOT)))
def test_console_blocks_name_only_commands_and_options_that_exist(page):
    subparsers = _subparsers()
    lines = [c for b in blocks(page) if b.language == "console" for c in commands(b) if c.startswith("semiotics ")]
    problems = [p for line in lines for p in _check_command(line, subparsers)]
    assert not problems, problems


def test_the_readme_is_short_and_cites_the_paper():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    assert len(text.splitlines()) <= 150
    assert 'pip install -e ".[test]" && python -m pytest' in text
    assert "Agent-Space Transfer Learning for Sign-Based World Model" in text and "Rovbo" in text
    assert "PAPER-NOTES" not in text and "shared/" not in text
    for target in re.findall(r"\]\(((?:docs/|[A-Z]+\.md)[^)#]*)", text):
        assert (ROOT / target).exists(), f"README links to {target}, which does not exist"


def test_the_settings_page_lists_every_setting():
    page = (DOCS / "reference" / "settings.md").read_text(encoding="utf-8")
    for table in (settings.WORLD_SETTINGS, settings.LEARNER_SETTINGS, settings.EXPERIMENT_SETTINGS,
                  settings.TEAM_SETTINGS):
        for key in table:
            assert re.search(rf"`{key}[ `]", page), f"setting '{key}' is not listed"


def _error_classes(cls=SemioticsError):
    for sub in cls.__subclasses__():
        yield sub
        yield from _error_classes(sub)


def test_the_reference_lists_every_error_code():
    pages = "".join(p.read_text(encoding="utf-8") for p in (DOCS / "reference").glob("*.md"))
    codes = {c.default_code for c in _error_classes()}
    for folder in ("semiotics", "grammar", "worlds", "learning"):
        for path in (ROOT / folder).rglob("*.py"):
            codes |= set(re.findall(r'code="([a-z][a-z-]*)"', path.read_text(encoding="utf-8")))
    missing = sorted(c for c in codes if f"`{c}`" not in pages)
    assert not missing, f"error codes not in docs/reference/: {missing}"


def test_every_page_is_in_the_navigation_and_every_entry_exists():
    nav = re.findall(r":\s+(\S+\.md)\s*$", (ROOT / "mkdocs.yml").read_text(encoding="utf-8"), flags=re.M)
    pages = {str(p.relative_to(DOCS)) for p in DOCS.rglob("*.md")}
    assert sorted(set(nav) - pages) == [], "navigation entries without a page"
    assert sorted(pages - set(nav)) == [], "pages missing from the navigation"


@pytest.fixture(scope="module")
def saved_table(tmp_path_factory):
    out = tmp_path_factory.mktemp("shared-options")
    assert main(["run", str(PAPER), "--experiment", "fig4", "--runs", "1", "--steps", "1000", "--out", str(out),
                 "--save-tables", "-q"]) == 0
    return out


SHARED_CASES = {
    "check": [], "graph": ["-o", "{W}/g.json"], "signs": [], "format": [], "query": [],
    "generates": ["--source", "typeA", "--target", "typeB", "--count"],
    "mapping": ["--source", "typeA", "--target", "typeB"], "render": ["--world", "paper"],
    "run": ["--experiment", "fig4", "--runs", "1", "--steps", "1000", "--out", "{W}/run", "-q"],
    "transfer": ["--source", "typeA", "--target", "typeB", "--table", "{W}/fig4/tables/source.npz",
                 "-o", "{W}/t.npz"],
    "dynamics": ["--agent", "typeB"],
    "pddl": ["--agent", "xy", "--task", "collect:2", "-o", "{W}/pddl"],
    "plan": ["--agent", "xy", "--task", "collect:2"],
    "experience": ["--agent", "typeA", "--table", "{W}/fig4/tables/source.npz", "facts"],
    "meaning": ["--agent", "typeA"],
    "sweep": ["-e", "fig4", "--grid", "learner.greedy.alpha=0.1", "--runs", "1", "--set",
              "experiment.fig4.steps=1000", "-o", "{W}/sweep", "-q"],
    "team": ["-e", "pair", "--runs", "1", "--steps", "1000", "-o", "{W}/team", "-q"],
}
#: The file each command reads (the paper's, unless it has no experiment of that kind).
SHARED_FILES = {"team": ROOT / "examples" / "team.sign"}


@pytest.mark.parametrize("command", sorted(n for n, p in _subparsers().items() if _options(p) & {"--include-path"}))
def test_the_shared_options_run_on_every_command_that_takes_them(command, saved_table):
    """--include-path and --max-facts, on each command whose reference lists them (see test_cli_contract)."""
    assert command in SHARED_CASES, f"add a case for '{command}'"
    argv = [command, str(SHARED_FILES.get(command, PAPER)), *(a.replace("{W}", str(saved_table)) for a in SHARED_CASES[command]),
            "--include-path", str(ROOT / "examples")]
    if "--max-facts" in _options(_subparsers()[command]):
        argv += ["--max-facts", "1000000", "--max-seconds", "60"]
    with contextlib.redirect_stdout(io.StringIO()):
        assert main(argv) == 0


def test_no_page_cites_files_the_reader_does_not_have():
    for page in [ROOT / "README.md", ROOT / "CONTRIBUTING.md", *DOCS.rglob("*.md")]:
        text = page.read_text(encoding="utf-8")
        assert "PAPER-NOTES" not in text and "STYLE.md" not in text, page
        assert "cell_K" not in text, f"{page}: sweep cells are cell_000, cell_001, ..."


def test_the_readme_shows_what_semiotics_run_prints(tmp_path, monkeypatch, capsys):
    """The output block after the README's example is the command's real output (same file, same seed)."""
    readme = blocks(ROOT / "README.md")
    index = next(i for i, b in enumerate(readme) if b.language == "console" and not b.skipped
                 and "semiotics run" in b.body)
    line = next(c for c in commands(readme[index]) if c.startswith("semiotics run"))
    shown = readme[index + 1]
    assert shown.language == "text"
    monkeypatch.chdir(ROOT)
    argv = shlex.split(line)[1:]
    out_dir = argv[argv.index("--out") + 1]
    argv[argv.index("--out") + 1] = str(tmp_path / "out")
    assert main(argv) == 0
    printed = capsys.readouterr().out.replace(str(tmp_path / "out"), out_dir)
    assert printed.split() == shown.body.split()
