from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
DATA = Path(__file__).resolve().parent / "data"
PAPER = ROOT / "examples" / "paper.sign"


@pytest.fixture(scope="session")
def paper_model():
    from semiotics import load

    return load(PAPER)
