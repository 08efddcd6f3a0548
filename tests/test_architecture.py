"""The package's layers point only down, with no import cycle and no private cross-imports.

Every import statement of every module is read (module level, inside
functions, and under ``TYPE_CHECKING``): a lazy import that points up is a
cycle all the same.
"""

import ast
import importlib.util

import networkx as nx
import pytest

from tests.test_doctests import MODULES

#: Stages in data-flow order: a module may import from its own stage or a lower one.
LAYERS = {
    "semiotics.errors": 0, "semiotics.positions": 0, "semiotics.files": 0, "semiotics.version": 0,
    "semiotics.figures": 0, "semiotics.limits": 0,
    "semiotics.grammar": 1,
    "semiotics.model": 2,
    "semiotics.logic": 3,
    "semiotics.network": 4,
    "semiotics.worlds": 5,
    "semiotics.learning": 6,
    "semiotics.cli": 7,
    "semiotics": 8,  # the package's front door re-exports from below
    "semiotics.__main__": 8,
}


def _layer(module: str) -> int:
    parts = module.split(".")
    for k in range(len(parts), 0, -1):
        prefix = ".".join(parts[:k])
        if prefix in LAYERS:
            return LAYERS[prefix]
    raise AssertionError(f"{module} belongs to no layer")


def _imports(module: str) -> list[tuple[str, list[str], int]]:
    """(imported module, names imported from it, line) for each import in ``module``."""
    spec = importlib.util.find_spec(module)
    assert spec is not None and spec.origin is not None
    tree = ast.parse(open(spec.origin, encoding="utf-8").read(), spec.origin)
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.extend((alias.name, [], node.lineno) for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            for alias in node.names:
                # ``from package import module`` imports the module, not the package.
                submodule = f"{node.module}.{alias.name}"
                if submodule in MODULES:
                    found.append((submodule, [], node.lineno))
                else:
                    found.append((node.module, [alias.name], node.lineno))
    return [item for item in found if item[0] == "semiotics" or item[0].startswith("semiotics.")]


GRAPH = nx.MultiDiGraph()
for _name in MODULES:
    GRAPH.add_node(_name)
    for _target, _names, _line in _imports(_name):
        GRAPH.add_edge(_name, _target, line=_line, names=_names)


def test_every_module_belongs_to_a_layer():
    for name in MODULES:
        _layer(name)


def test_no_import_cycle():
    inner = GRAPH.subgraph(n for n in GRAPH if n not in ("semiotics", "semiotics.__main__"))
    cycles = list(nx.simple_cycles(inner))
    assert cycles == [], f"import cycles: {cycles[:5]}"


@pytest.mark.parametrize("module", MODULES)
def test_imports_point_down(module):
    upward = [(target, data["line"]) for _, target, data in GRAPH.out_edges(module, data=True)
              if _layer(target) > _layer(module)]
    assert upward == [], f"{module} imports from a higher layer: {upward}"


@pytest.mark.parametrize("module", MODULES)
def test_no_private_name_of_another_module(module):
    private = [(target, name) for _, target, data in GRAPH.out_edges(module, data=True)
               for name in data["names"] if name.startswith("_") and not name.endswith("__") and target != module]
    assert private == [], f"{module} imports private names: {private}"


def test_nothing_imports_the_front_door_from_inside():
    inside = [m for m, target, _ in GRAPH.edges if target == "semiotics" and m not in ("semiotics", "semiotics.__main__")]
    assert inside == []


@pytest.mark.parametrize(("file", "experiment"), [("paper", "fig5_aggregate"), ("beyond", "rotations_softmax"),
                                                  ("king", "king_to_rook")])
def test_an_experiment_interprets_its_model_once(file, experiment, monkeypatch):
    """Observers, the mapping, the symmetries and every arm share one interpretation."""
    import semiotics.logic.inference as inference
    from semiotics import load
    from semiotics.learning.experiment import run_experiment
    from semiotics.learning.experiments import run as runner
    from tests.conftest import ROOT

    runner._interpretation.cache_clear()  # an earlier test in this process may have interpreted an equal model
    model = load(ROOT / "examples" / f"{file}.sign")
    calls = []
    original = inference.evaluate_program

    def counting(*args, **kwargs):
        calls.append(1)
        return original(*args, **kwargs)

    runner._cached_plan.cache_clear()
    monkeypatch.setattr(inference, "evaluate_program", counting)
    run_experiment(model, experiment, runs=2, steps=300, episode=100)
    assert len(calls) == 1


@pytest.mark.parametrize("module", ["semiotics.learning.engine", "semiotics.learning.reference",
                                    "semiotics.learning.train", "semiotics.learning.policy"])
def test_the_learners_reach_the_world_only_through_its_interface(module):
    worlds = sorted({target for _, target, _ in GRAPH.out_edges(module, data=True)
                     if target.startswith("semiotics.worlds")})
    assert worlds == ["semiotics.worlds.core"]
