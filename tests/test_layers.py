"""The package's layers: data flows one way, suite -> plan -> runs -> results -> report, over
a base of small utilities. No module imports one of a higher layer (function-level imports
included), so there is no cycle between packages either."""

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "benchsuite"

LAYERS = [
    # utilities that know nothing of the benchmark's parts
    ["errors", "budget", "files", "recording", "devices", "registry", "metrics", "verdicts"],
    ["located", "records"],  # configs read with their errors located; run summaries, curves
    ["tasks", "provenance"],  # task families; what a result was made with
    ["evaluation", "humans"],  # the agent alone on fixed goals; the humans in the loop
    ["control", "experts", "datasets"],  # shared control; recorded humans and their data
    ["video"],  # episodes rendered offscreen: a policy alone, a dataset replayed
    ["algorithms"],
    ["training", "inspection"],  # one run; one human over stand-in agents
    ["config", "saved", "perf"],  # suites; a finished run's policy; training speed
    ["plan"],  # a suite's runs
    ["report"],  # results -> leaderboard, comparisons, plots
    ["runner"],  # runs -> results, in rounds of seeds
    ["studies", "teleop"],  # Optuna studies over the runner; a person through the browser
    ["cli"],
]
LAYER = {name: level for level, names in enumerate(LAYERS) for name in names}


def _part(module: str) -> str:
    """benchsuite.humans.simulated -> humans."""
    return module.split(".")[1] if module.count(".") else ""


def _imports(path: Path) -> list[str]:
    names = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names += [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.append(node.module)
            names += [f"{node.module}.{alias.name}" for alias in node.names]
    return [name for name in names if name.startswith("benchsuite.")]


MODULES = sorted(PACKAGE.rglob("*.py"))


def test_every_part_of_the_package_has_a_layer():
    parts = {path.relative_to(PACKAGE).parts[0].removesuffix(".py") for path in MODULES}
    assert parts - {"__init__"} == set(LAYER)


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(PACKAGE)))
def test_no_module_imports_a_higher_layer(path):
    part = path.relative_to(PACKAGE).parts[0].removesuffix(".py")
    if part == "__init__":
        return
    upward = [
        name for name in _imports(path) if _part(name) in LAYER and LAYER[_part(name)] > LAYER[part]
    ]
    assert upward == [], f"{part} (layer {LAYER[part]}) imports from above: {upward}"
