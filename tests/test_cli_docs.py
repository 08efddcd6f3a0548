"""The install page shows its commands (tests/test_readme.py runs them, in a copy of the examples).

A block whose info string is ``console skip`` shows installs and is not run.
"""

from __future__ import annotations

import re

from tests.conftest import ROOT

PAGES = ("docs/howto/install.md",)


def _commands(page: str) -> list[str]:
    text = (ROOT / page).read_text(encoding="utf-8")
    blocks = re.findall(r"^```console\n(.*?)^```", text, flags=re.S | re.M)
    return [line[2:] for block in blocks for line in block.splitlines() if line.startswith("$ ")]


def test_the_pages_show_commands():
    assert len(_commands("docs/howto/install.md")) >= 6
    text = (ROOT / "docs/howto/install.md").read_text(encoding="utf-8")
    assert "```console skip\n$ pip install ." in text  # installs shown, not run
