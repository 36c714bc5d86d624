"""The house's structure: layers that import only downwards, and no import cycle (every import,
module-level or inside a function, read with ast)."""

from __future__ import annotations

import ast
from pathlib import Path

import subgoal

ROOT = Path(subgoal.__file__).resolve().parent
# Lower first: a module may import from its own layer and the layers before it.
LAYERS = ["errors", "processes", "inputs", "worlds", "learners", "hierarchy", "algorithms", "experiments", "api", "cli"]


def module_name(path: Path) -> str:
    parts = path.relative_to(ROOT.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imports() -> dict[str, set[str]]:
    modules = {module_name(p): p for p in ROOT.rglob("*.py")}
    graph: dict[str, set[str]] = {}
    for name, path in modules.items():
        found = set()
        for node in ast.walk(ast.parse(path.read_text())):
            targets = []
            if isinstance(node, ast.Import):
                targets = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                targets = [node.module] + [f"{node.module}.{alias.name}" for alias in node.names]
            found.update(t for t in targets if t in modules and t != name)
        graph[name] = found
    return graph


def layer(module: str) -> int:
    parts = module.split(".")
    return LAYERS.index(parts[1]) if len(parts) > 1 else len(LAYERS)  # the package itself: the top


def test_every_import_goes_down_the_layers():
    upward = [
        (a, b)
        for a, targets in imports().items()
        for b in targets
        if b != "subgoal" and layer(b) > layer(a) and a != "subgoal"
    ]
    assert upward == []


def test_no_import_cycle():
    graph = imports()
    state: dict[str, int] = {}
    cycles = []

    def visit(node, path):
        state[node] = 1
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                cycles.append(path[path.index(nxt) :] + [nxt])
            elif nxt not in state:
                visit(nxt, path + [nxt])
        state[node] = 2

    for node in sorted(graph):
        if node not in state:
            visit(node, [node])
    assert cycles == []


# Inside the experiments layer: its shared base (configuration, files, the machine) -> one run ->
# studies of runs -> reports read from both -> the commands.
EXPERIMENTS = ["base", "runs", "studies", "reports", "commands"]


def experiments_part(module: str) -> int:
    parts = module.split(".")
    if parts[:2] != ["subgoal", "experiments"] or len(parts) < 3:
        return -1
    return EXPERIMENTS.index(parts[2]) if parts[2] in EXPERIMENTS else 0


def test_the_experiments_layer_runs_studies_reports_in_order():
    upward = [
        (a, b)
        for a, targets in imports().items()
        for b in targets
        if experiments_part(a) >= 0 and experiments_part(b) > experiments_part(a)
    ]
    assert upward == []
