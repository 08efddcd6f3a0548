import atexit
import os
import shutil
import tempfile
from pathlib import Path

import pytest
from hypothesis import settings

ROOT = Path(__file__).resolve().parent.parent
DATA = Path(__file__).resolve().parent / "data"
PAPER = ROOT / "examples" / "paper.sign"

# The checkpoint secret of the tests: a file of their own, not the user's (semiotics.learning.experiments.checkpoints),
# in a folder removed when the test process ends.
if "SEMIOTICS_CHECKPOINT_SECRET" not in os.environ:
    _SECRET_FOLDER = tempfile.mkdtemp(prefix="semiotics-tests-")
    atexit.register(shutil.rmtree, _SECRET_FOLDER, True)
    os.environ["SEMIOTICS_CHECKPOINT_SECRET"] = os.path.join(_SECRET_FOLDER, "checkpoint.secret")

# Hypothesis keeps no example database (it would write .hypothesis/ into the folder the tests run from).
settings.register_profile("semiotics", database=None)
settings.load_profile("semiotics")

# Fixtures under tests/data include the examples ("../../examples/paper.sign"): outside
# their folder, so the examples folder is named as an include path (as --include-path does).
os.environ["SEMIOTICS_INCLUDE_PATH"] = os.pathsep.join(
    p for p in (os.environ.get("SEMIOTICS_INCLUDE_PATH", ""), str(ROOT / "examples")) if p)


#: The top-level modules of the optional extras (pyproject's envs and cluster): a test that needs one
#: skips without it, so the README's test command passes with only the test extra.
OPTIONAL_MODULES = ("gymnasium", "pettingzoo", "dask", "distributed")


def skip_if_extra_missing(err: ModuleNotFoundError) -> None:
    """Skip the running test when ``err`` is an optional extra's module missing; else re-raise it."""
    if (err.name or "").split(".")[0] in OPTIONAL_MODULES:
        pytest.skip(f"needs {err.name} (an optional extra: pip install -e '.[envs,cluster]')")
    raise err


@pytest.fixture(scope="session")
def paper_model():
    from semiotics import load

    return load(PAPER)


def train_agent(model, agent, learner, world, *, steps, runs=1, seed=0, episode=1000, initial_table=None, jobs=1):
    """``train`` by the names in a model (the tests' shorthand)."""
    from semiotics.learning.train import Budget, train
    from semiotics.logic.inference import evaluate
    from semiotics.worlds.sensing import build_observer

    observer = build_observer(evaluate(model), agent, model.world(world))
    return train(observer, model.learner(learner), Budget(steps, runs, episode), seed, initial_table, jobs=jobs)
