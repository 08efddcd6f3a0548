import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
DATA = Path(__file__).resolve().parent / "data"
PAPER = ROOT / "examples" / "paper.sign"

# Fixtures under tests/data include the examples ("../../examples/paper.sign"): outside
# their folder, so the examples folder is named as an include path (as --include-path does).
os.environ["SEMIOTICS_INCLUDE_PATH"] = os.pathsep.join(
    p for p in (os.environ.get("SEMIOTICS_INCLUDE_PATH", ""), str(ROOT / "examples")) if p)


@pytest.fixture(scope="session")
def paper_model():
    from semiotics import load

    return load(PAPER)


def train_agent(model, agent, learner, world, *, steps, runs=1, seed=0, episode=1000, initial_table=None, jobs=1):
    """``train`` by the names in a model (the tests' shorthand)."""
    from semiotics.learning.train import Budget, train
    from semiotics.logic.inference import evaluate
    from semiotics.worlds.observe import build_observer

    observer = build_observer(evaluate(model), agent, model.world(world))
    return train(observer, model.learner(learner), Budget(steps, runs, episode), seed, initial_table, jobs=jobs)
