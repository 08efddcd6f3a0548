"""Every snippet of README.md and the docs runs as written (see tests/docs_snippets.py).

Each page's blocks run in order in one temporary folder that holds copies of
``examples/``, ``tests/data/`` and ``benchmarks/`` (so paths read as from the
repository's root, and outputs land in the temporary folder): ``python``
blocks share one namespace per page; ``semiotics ...`` lines of ``console``
blocks run in this process through ``semiotics.cli.main``, other lines in a
shell. Blocks that need an optional extra (gymnasium, pettingzoo, dask) are
skipped when it is not installed.
"""

from __future__ import annotations

import contextlib
import importlib.util
import io
import os
import re
import shlex
import shutil
import subprocess
import sys

import pytest

from semiotics.cli import main
from tests.conftest import ROOT
from tests.docs_snippets import blocks, commands

PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]
EXTRAS = {"gymnasium": "gymnasium", "pettingzoo": "pettingzoo", "dask": "distributed", "distributed": "distributed",
          "unified_planning": "unified_planning"}


def _missing_extra(text: str) -> str | None:
    for word, module in EXTRAS.items():
        if re.search(rf"\b{word}\b", text) and importlib.util.find_spec(module) is None:
            return module
    if re.search(r"--workers|--scheduler", text) and importlib.util.find_spec("distributed") is None:
        return "distributed"
    return None


def _run_command(line: str, where: str) -> tuple[int, str]:
    argv = shlex.split(line)
    if argv[0] == "semiotics":
        out, err = io.StringIO(), io.StringIO()
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                status = main(argv[1:])
            except SystemExit as stop:  # argparse: --help, bad usage
                status = int(stop.code or 0)
        return status, out.getvalue() + err.getvalue()
    done = subprocess.run(line, shell=True, capture_output=True, text=True, timeout=300,
                          env={**os.environ, "PYTHON": sys.executable})
    return done.returncode, done.stdout + done.stderr


def _page_id(page):
    return str(page.relative_to(ROOT))


RUNNABLE = [p for p in PAGES if any(b.language in ("python", "console") and not b.skipped for b in blocks(p))]


def test_the_docs_have_runnable_snippets():
    assert ROOT / "README.md" in RUNNABLE
    assert len(RUNNABLE) >= 5


def run_page(page, folder, monkeypatch) -> list[str]:
    """Run one page's blocks in order in ``folder``; return why blocks were skipped (a missing extra)."""
    for name in ("examples", "tests/data", "benchmarks"):
        shutil.copytree(ROOT / name, folder / name)
    monkeypatch.chdir(folder)
    monkeypatch.setenv("MPLBACKEND", "Agg")
    namespace: dict = {"__name__": "__main__"}
    skipped = []
    for block in blocks(page):
        if block.skipped or block.language not in ("python", "console"):
            continue
        extra = _missing_extra(block.body)
        if extra:
            skipped.append(f"{block.where} needs {extra}")
            continue
        if block.language == "python":
            try:
                exec(compile(block.body, block.where, "exec"), namespace)
            except ModuleNotFoundError as error:  # an extra imported further down (semiotics.worlds.envs.gym...)
                if (error.name or "").split(".")[0] not in EXTRAS.values():
                    raise
                skipped.append(f"{block.where} needs {error.name}")
                break  # later blocks may build on this one
            continue
        lines = commands(block)
        assert lines, f"{block.where}: a console block with no '$ ' line (mark it 'text' if it only shows output)"
        expected = int(block.option("exit") or 0)
        for index, line in enumerate(lines):
            status, output = _run_command(line, block.where)
            want = expected if index == len(lines) - 1 else 0
            assert status == want, f"{block.where}: '{line}' exited {status}, not {want}:\n{output[-3000:]}"
    return skipped


@pytest.mark.parametrize("page", RUNNABLE, ids=_page_id)
def test_page_snippets_run(page, tmp_path, monkeypatch):
    skipped = run_page(page, tmp_path, monkeypatch)
    if skipped:
        pytest.skip("; ".join(skipped))


def test_a_page_needing_a_missing_extra_is_skipped_not_failed(tmp_path, monkeypatch):
    """With only the 'test' extra (the README's test command), the env pages skip cleanly."""
    for name in ("gymnasium", "pettingzoo"):
        monkeypatch.setitem(sys.modules, name, None)  # importing it raises ModuleNotFoundError
    for name in [m for m in sys.modules if m.startswith(("semiotics.worlds.envs.gym", "semiotics.worlds.envs.parallel",
                                                          "semiotics.worlds.envs.vector"))]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name in ("gymnasium", "pettingzoo") else _find_spec(name, *a))
    skipped = run_page(ROOT / "docs" / "howto" / "envs.md", tmp_path, monkeypatch)
    assert skipped and all("needs" in s for s in skipped)


_find_spec = importlib.util.find_spec


SHOWN_FILES = [b for p in PAGES for b in blocks(p) if b.option("title") and b.language != "text"]


@pytest.mark.parametrize("block", SHOWN_FILES, ids=lambda b: b.where)
def test_a_file_shown_in_full_is_the_file(block):
    path = ROOT / block.option("title")
    assert path.is_file(), f"{block.where}: {block.option('title')} does not exist"
    assert block.body == path.read_text(encoding="utf-8"), f"{block.where}: differs from {path.name}"
